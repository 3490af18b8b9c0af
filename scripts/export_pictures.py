"""The README pictures of `pliant export`, drawn from the exported files READ BACK with their own libraries.

    pliant run s1_three_spheres --out runs/s1 --no-figures
    pliant export runs/s1 --rerun runs/s1/run.rrd --mcap runs/s1/run.mcap
    python scripts/export_pictures.py runs/s1/run.rrd runs/s1/run.mcap docs/img

docs/img/export_rerun.png: the time series and the paths of the .rrd (rerun's chunk reader);
docs/img/export_mcap.png: the robot's capsule markers, the TF frames and the obstacle markers of the .mcap at three
instants (mcap-ros2-support's decoder).
"""

from __future__ import annotations

import sys
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from mcap_ros2.reader import read_ros2_messages
from rerun.chunk import RrdReader

from pliant.geometry.quaternion import quat_to_rotmat


def rerun_picture(rrd: Path, out: Path) -> None:
    series: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    strips: dict[str, np.ndarray] = {}
    for chunk in RrdReader(rrd).stream():
        rb = chunk.to_record_batch()
        path = chunk.entity_path
        if path.startswith("/series/") and "Scalars:scalars" in rb.schema.names:
            t = np.array([x.total_seconds() for x in rb.column("time").to_pylist()])
            v = np.concatenate(rb.column("Scalars:scalars").to_pylist())
            old = series.get(path, (np.zeros(0), np.zeros(0)))
            series[path] = (np.concatenate([old[0], t]), np.concatenate([old[1], v]))
        if path.startswith("/world/paths/") and chunk.is_static:
            strips[path.rsplit("/", 1)[1]] = np.array(rb.column("LineStrips3D:strips").to_pylist()[0][0])
    fig = plt.figure(figsize=(11, 4.2))
    ax1 = fig.add_subplot(1, 3, (1, 2))
    for name, label, colour in (
        ("/series/clearance/true_min", "true clearance (min over capsules) [m]", "tab:blue"),
        ("/series/clearance/perceived_min", "perceived d_min [m]", "tab:cyan"),
    ):
        t, v = series[name]
        order = np.argsort(t)
        dashed = "perceived" in name
        ax1.plot(t[order], v[order], color=colour, label=label, ls="--" if dashed else "-", lw=1.0 if dashed else 2.2)
    ax1.set_xlabel("time [s]")
    ax1.set_ylabel("distance [m]")
    ax1.set_ylim(0.0, 0.45)  # S1's spheres leave at 7 s: the clearance then jumps out of range
    ax2 = ax1.twinx()
    t, v = series["/series/time_scale/tau_over_tau0"]
    order = np.argsort(t)
    ax2.plot(t[order], v[order], color="tab:red", label="τ/τ0 [-]")
    ax2.set_ylabel("τ/τ0 [-]", color="tab:red")
    lines = ax1.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax1.legend(lines[0] + lines2[0], lines[1] + lines2[1], loc="upper right", fontsize=8)
    ax1.set_title(f"{rrd.name}: series/* read back with rerun.chunk.RrdReader")
    ax3 = fig.add_subplot(1, 3, 3)
    for name, colour in (("demo", "0.6"), ("reference", "tab:orange"), ("flange", "k")):
        if name in strips:
            ax3.plot(strips[name][:, 0], strips[name][:, 1], color=colour, label=f"world/paths/{name}")
    ax3.set_aspect("equal")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.legend(fontsize=7, loc="lower left")
    ax3.set_title("paths (top view)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def _p(o) -> np.ndarray:
    return np.array([o.x, o.y, o.z])


def _q(o) -> np.ndarray:
    return np.array([o.w, o.x, o.y, o.z])


def mcap_picture(bag: Path, out: Path, times: tuple[float, ...] = (0.0, 2.5, 4.5)) -> None:
    msgs: dict[str, list] = defaultdict(list)
    for m in read_ros2_messages(bag):
        msgs[m.channel.topic].append(m)
    static = {tf.child_frame_id: tf for tf in msgs["/tf_static"][0].ros_msg.transforms}
    fig = plt.figure(figsize=(12, 4.4))
    for k, when in enumerate(times):
        ax = fig.add_subplot(1, len(times), k + 1, projection="3d")

        def nearest(topic: str, when: float = when):
            return min(msgs[topic], key=lambda m: abs(m.log_time_ns * 1e-9 - when))

        for mk in nearest("/pliant/robot_capsules").ros_msg.markers:
            if mk.type == 3:  # CYLINDER: the capsule's segment
                R = quat_to_rotmat(_q(mk.pose.orientation))
                c, half = _p(mk.pose.position), 0.5 * mk.scale.z * R[:, 2]
                seg = np.array([c - half, c + half])
                ax.plot(*seg.T, color=(mk.color.r, mk.color.g, mk.color.b), lw=mk.scale.x * 110, alpha=0.8)
        u, v = np.mgrid[0 : 2 * np.pi : 18j, 0 : np.pi : 10j]
        for mk in nearest("/pliant/obstacles").ros_msg.markers:
            if mk.type == 2 and mk.ns == "spheres":
                r, c = 0.5 * mk.scale.x, _p(mk.pose.position)
                xs, ys, zs = (c[0] + r * np.cos(u) * np.sin(v), c[1] + r * np.sin(u) * np.sin(v), c[2] + r * np.cos(v))
                ax.plot_surface(xs, ys, zs, color=(mk.color.r, mk.color.g, mk.color.b), alpha=0.5, lw=0)
        # TF: compose world -> link 0 -> ... -> flange and draw each frame's axes
        tfs = {tf.child_frame_id: tf for tf in nearest("/tf").ros_msg.transforms}
        R, p = np.eye(3), np.zeros(3)
        for child in ["iiwa_link_0", *(f"iiwa_link_{i}" for i in range(1, 8)), "iiwa_link_ee"]:
            tf = tfs[child] if child in tfs else static[child]
            Rl, pl = quat_to_rotmat(_q(tf.transform.rotation)), _p(tf.transform.translation)
            R, p = R @ Rl, p + R @ pl
            for axis, colour in zip(range(3), ("r", "g", "b"), strict=True):
                ax.plot(*np.array([p, p + 0.07 * R[:, axis]]).T, color=colour, lw=1)
        ref = nearest("/pliant/reference").ros_msg.pose.position
        ax.scatter([ref.x], [ref.y], [ref.z], color="tab:orange", s=25, label="/pliant/reference")
        ax.set_xlim(-0.1, 0.9)
        ax.set_ylim(-0.5, 0.5)
        ax.set_zlim(0.0, 1.0)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=22, azim=-120)
        ax.set_title(f"t = {nearest('/tf').log_time_ns * 1e-9:.2f} s", fontsize=10)
        ax.tick_params(labelsize=7)
        if k == 0:
            ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"{bag.name} read back with mcap_ros2: /pliant/robot_capsules, /tf, /pliant/obstacles", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    rrd, bag, folder = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
    folder.mkdir(parents=True, exist_ok=True)
    rerun_picture(rrd, folder / "export_rerun.png")
    mcap_picture(bag, folder / "export_mcap.png")
    print(f"wrote {folder / 'export_rerun.png'} and {folder / 'export_mcap.png'}")
