"""The paper's figures (Figs. 4-8) and diagnostic plots, drawn from a :class:`~pliant.sim.log.RunLog` only.

Each ``fig_*`` function returns a matplotlib ``Figure``, or ``None`` when the log lacks its data (e.g. no
``contact_force`` in a run without physical bodies). :func:`save_figures` writes every available figure
as PNG and PDF. The Agg backend is selected before pyplot is imported, so no window ever opens.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from pliant._types import FloatArray
from pliant.analysis.contact import TRANSIENT_WINDOW, contact_forces, force_episodes
from pliant.analysis.log_access import c_sig, channel, find_config, scenario_name, static, tau0
from pliant.body import iso15066
from pliant.errors import ConfigError
from pliant.sim.log import RunLog

FigureFn = Callable[[RunLog], "Figure | None"]


def _title(log: RunLog, what: str) -> str:
    return f"{scenario_name(log)}: {what}"


def _new(log: RunLog, what: str, rows: int = 1, height: float = 3.0, sharex: bool = True):  # type: ignore[no-untyped-def]
    fig, axes = plt.subplots(rows, 1, figsize=(7.0, height * rows), sharex=sharex, squeeze=False)
    fig.suptitle(_title(log, what))
    return fig, axes[:, 0]


def _finish(fig: Figure, axes) -> Figure:  # type: ignore[no-untyped-def]
    axes[-1].set_xlabel("time t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def fig_metric(log: RunLog) -> Figure | None:
    """Harmonic-mean distance metric m(t) [m], paper eq. (12) and Fig. 4, with m = 0 drawn."""
    m = channel(log, "m")
    if m is None:
        return None
    fig, (ax,) = _new(log, "distance metric m(t)")
    ax.plot(log["t"], m, label="m")
    ax.axhline(0.0, color="k", lw=0.8, ls="--", label="m = 0 (contact)")
    ax.set_ylabel("metric m [m]")
    ax.legend(loc="best")
    return _finish(fig, [ax])


def fig_path(log: RunLog, t_start: float | None = None) -> Figure | None:
    """Demonstrated vs executed flange path in 3-D with the obstacles the robot had to avoid (Figs. 5-7).

    Drawn obstacles (:func:`avoided_obstacles`): every perceived one that comes near the path, and every one
    whose true clearance fell below the avoidance influence distance. Each is drawn as its sphere where it
    came closest to the robot (so a static obstacle shows) with its centre path when it moves. Spheres of a
    group (names ``group/part``, e.g. the worker's 17) share one colour and one legend entry; the legend
    sits outside the axes, right of them, so it never covers the data.

    Args:
        log: The run.
        t_start: Draw only from this time on [s] (Fig. 6 starts at 8.8 s); everything when None.
    """
    p = channel(log, "p")
    if p is None:
        return None
    t = log["t"]
    sel = np.ones(len(t), bool) if t_start is None else t >= t_start
    fig = plt.figure(figsize=(9.0, 6.0))
    ax: Any = fig.add_axes((0.0, 0.02, 0.68, 0.9), projection="3d")  # an Axes3D
    demo = static(log, "demo_p")
    if demo is not None:
        ax.plot(*demo.T, "k--", lw=1.2, label="demonstrated")
    ref = static(log, "reference_free_p")
    if ref is not None:
        ax.plot(*ref.T, color="0.6", lw=1.0, label="obstacle-free run")
    ax.plot(*p[sel].T, color="C0", lw=1.8, label="executed")
    ax.scatter(*p[sel][0], color="C2", marker="o", label="start")
    ax.scatter(*p[sel][-1], color="C3", marker="x", label="end")
    centers = channel(log, "obstacle_centers")
    if centers is not None:
        names = list(log.meta.get("obstacle_names") or [f"obstacle {i}" for i in range(centers.shape[1])])
        radii = channel(log, "obstacle_radii")
        colours: dict[str, str] = {}
        for i in avoided_obstacles(log, sel):
            group = _group(names[i] if i < len(names) else f"obstacle {i}")
            first = group not in colours
            colour = colours.setdefault(group, f"C{4 + len(colours) % 6}")
            c = centers[sel, i]
            ok = np.isfinite(c).all(axis=1) & _near(c, p[sel])
            label = _group_label(group, names) if first else "_nolegend_"
            if np.ptp(c[ok], axis=0).max() > 1e-3:  # it moves: its centre path
                ax.plot(*c[ok].T, color=colour, lw=0.9, alpha=0.8, label=label + " centre")
                label = "_nolegend_"
            k = _closest_tick(log, i, sel, ok)
            r = float(radii[sel][k, i]) if radii is not None else 0.02
            _sphere(ax, c[k], r, colour, label)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_aspect("equal")  # a bent path must look as bent as it is
    ax.set_title(_title(log, "demonstrated and executed path"))
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 0.95), fontsize="small", borderaxespad=0.0)
    return fig


#: Obstacles farther than this from the executed path's bounding box are not drawn [m] (parked ones).
PATH_VIEW = 0.6


def _near(c: FloatArray, p: FloatArray) -> NDArray[np.bool_]:
    lo, hi = np.nanmin(p, axis=0) - PATH_VIEW, np.nanmax(p, axis=0) + PATH_VIEW
    return np.all((c >= lo) & (c <= hi), axis=1)


def avoided_obstacles(log: RunLog, sel: NDArray[np.bool_] | None = None) -> list[int]:
    """Indices of the obstacles the robot had to avoid in the ticks ``sel`` (all when None).

    An obstacle counts when it is perceived (``meta["obstacle_detected"]``, all when absent) and comes within
    :data:`PATH_VIEW` of the executed path's bounding box, or when its true clearance (``obstacle_clearance``)
    fell below the avoidance influence distance (the config's ``influence``, else ``rho``).
    """
    centers, p = channel(log, "obstacle_centers"), channel(log, "p")
    if centers is None or p is None:
        return []
    sel = np.ones(len(p), bool) if sel is None else sel
    n = centers.shape[1]
    detected = list(log.meta.get("obstacle_detected") or [True] * n)
    clearance = channel(log, "obstacle_clearance")
    influence = find_config(log.config, "influence") or find_config(log.config, "rho")
    out = []
    for i in range(n):
        c = centers[sel, i]
        near = (np.isfinite(c).all(axis=1) & _near(c, p[sel])).any()
        close = (
            clearance is not None
            and influence is not None
            and bool(np.nanmin(clearance[sel, i], initial=np.inf) < float(influence))
        )
        if (near and bool(detected[i] if i < len(detected) else True)) or close:
            out.append(i)
    return out


def _group(name: str) -> str:
    return name.split("/", 1)[0] if "/" in name else name


def _group_label(group: str, names: list[str]) -> str:
    members = sum(_group(n) == group for n in names)
    return f"{group} ({members} spheres)" if members > 1 else group


def _closest_tick(log: RunLog, i: int, sel: NDArray[np.bool_], ok: NDArray[np.bool_]) -> int:
    """Index (into the selected ticks) where obstacle i came closest to the robot, among the ``ok`` ticks."""
    clearance = channel(log, "obstacle_clearance")
    idx = np.flatnonzero(ok)
    if clearance is None or not len(idx) or not np.isfinite(clearance[sel][idx, i]).any():
        return int(idx[len(idx) // 2]) if len(idx) else 0
    return int(idx[np.nanargmin(clearance[sel][idx, i])])


def _sphere(ax, centre: FloatArray, radius: float, colour: str, label: str) -> None:  # type: ignore[no-untyped-def]
    """A sphere as three great circles (lines: cheap in 3-D, and they never hide the path)."""
    a = np.linspace(0.0, 2.0 * np.pi, 49)
    ring = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1) * radius
    for k, perm in enumerate(((0, 1, 2), (0, 2, 1), (2, 0, 1))):
        pts = centre + ring[:, perm]
        ax.plot(*pts.T, color=colour, lw=0.8, alpha=0.7, label=label if k == 0 else "_nolegend_")


def fig_error_time_scale(log: RunLog) -> Figure | None:
    """‖e_p‖ = ‖p − y‖ [m] with c_sig drawn, and τ/τ0 on a log scale (paper eqs. 4, Fig. 8)."""
    e = channel(log, "e_p")
    ts = channel(log, "time_scale")
    if e is None or ts is None:
        return None
    fig, (a1, a2) = _new(log, "tracking error and time scaling", rows=2)
    t = log["t"]
    a1.plot(t, np.linalg.norm(e, axis=1), label="‖e_p‖")
    try:
        a1.axhline(c_sig(log), color="C3", ls="--", label="c_sig")
    except ConfigError:  # an old log without the run's c_sig: no line rather than a default's
        pass
    a1.set_ylabel("‖e_p‖ [m]")
    a1.legend(loc="best")
    ratio = ts / tau0(log)
    a2.semilogy(t, ratio, color="C1", label="τ/τ0")
    # At least a decade, so a run without slow-down reads as a flat line at 1, not as noise.
    a2.set_ylim(min(0.9, float(np.nanmin(ratio))), max(10.0, 1.5 * float(np.nanmax(ratio))))
    a2.set_ylabel("τ/τ0 [-]")
    a2.legend(loc="best")
    return _finish(fig, [a1, a2])


#: Upper end of the clearance plot [m]: above ~rho + 0.2 m nothing avoids anything.
CLEARANCE_VIEW = 0.6


def fig_clearance(log: RunLog) -> Figure | None:
    """True minimum signed distance [m] of each capsule C1..C6 to any obstacle over time, zero drawn."""
    d = channel(log, "true_clearance")
    if d is None:
        return None
    fig, (ax,) = _new(log, "true clearance per capsule", height=3.5)
    for i in range(d.shape[1]):
        ax.plot(log["t"], d[:, i], label=f"C{i + 1}")
    ax.axhline(0.0, color="k", lw=0.8, ls="--")
    ax.set_ylabel("min. distance [m]")
    ax.legend(loc="best", ncol=3, fontsize="small")
    finite = d[np.isfinite(d)]
    if finite.size:  # the interesting range is near contact: parked obstacles would flatten it
        lo = min(float(finite.min()), 0.0) - 0.02
        ax.set_ylim(lo, max(min(float(finite.max()), CLEARANCE_VIEW), lo + 0.1))
    return _finish(fig, [ax])


def fig_contact_force(log: RunLog) -> Figure | None:
    """Normal contact force [N] per body with its ISO/TS 15066 quasi-static and transient limits, its contact
    episodes (shaded; darker: the quasi-static part the steady force is the median of), the peak and the steady
    force (:mod:`pliant.analysis.contact`)."""
    f = channel(log, "contact_force")
    if f is None:
        return None
    f = f.reshape(len(f), -1)
    bodies = list(log.meta.get("contact_bodies") or [f"body {i}" for i in range(f.shape[1])])
    regions = list(log.meta.get("contact_regions") or [None] * f.shape[1])
    fig, axes = _new(log, "contact force vs ISO/TS 15066", rows=f.shape[1], height=2.6)
    t = log["t"]
    summary = contact_forces(log) if len(regions) == f.shape[1] and None not in regions else None
    for b, ax in enumerate(axes):
        ax.plot(t, f[:, b], label="|F_n|")
        title = str(bodies[b])
        if b < len(regions) and regions[b] is not None:
            qs, tr = iso15066.limits(regions[b])
            ax.axhline(qs, color="C1", ls="--", label=f"quasi-static {qs:g} N")
            if tr is not None:
                ax.axhline(tr, color="C3", ls=":", label=f"transient {tr:g} N")
            title += f" ({iso15066.BodyRegion.parse(regions[b]).value})"
        for i, (s, e) in enumerate(force_episodes(np.nan_to_num(f[:, b]), t)):  # episodes (analysis.contact)
            t0, t1 = float(t[s]), float(t[e - 1])
            ax.axvspan(t0, t1, color="0.9", zorder=0, label="contact episode" if i == 0 else None)
            if t1 > t0 + TRANSIENT_WINDOW:
                ax.axvspan(t0 + TRANSIENT_WINDOW, t1, color="0.78", zorder=0, label="quasi-static" if i == 0 else None)
        if summary is not None:
            c = summary[b]
            ax.plot([c.t_peak], [c.peak], "v", color="C3", label=f"peak {c.peak:.0f} N")
            if c.steady is not None:
                ax.axhline(c.steady, color="C2", lw=0.9, label=f"steady {c.steady:.0f} N")
        ax.set_title(title, fontsize="medium")
        ax.set_ylabel("force [N]")
        ax.legend(loc="best", fontsize="small")
    return _finish(fig, axes)


def fig_joint_torques(log: RunLog) -> Figure | None:
    """Commanded joint torques τ_cmd [Nm] against the URDF effort limits ±τ_max."""
    from pliant.robot.description import RobotDescription

    tau = channel(log, "tau_cmd")
    if tau is None:
        return None
    logged = log.meta.get("robot_limits", {}).get("tau_max")
    lim = np.asarray(logged) if logged else RobotDescription.load().effort_limit
    fig, axes = plt.subplots(4, 2, figsize=(9.0, 8.0), sharex=True)
    fig.suptitle(_title(log, "joint torques vs limits"))
    flat = axes.ravel()
    for j in range(tau.shape[1]):
        ax = flat[j]
        ax.plot(log["t"], tau[:, j], lw=1.0)
        ax.axhline(lim[j], color="C3", ls="--", lw=0.8)
        ax.axhline(-lim[j], color="C3", ls="--", lw=0.8)
        ax.set_ylabel(f"τ{j + 1} [Nm]")
        ax.grid(True, alpha=0.3)
    flat[-1].axis("off")
    flat[-2].set_xlabel("time t [s]")
    flat[-3].set_xlabel("time t [s]")
    flat[-3].xaxis.set_tick_params(labelbottom=True)  # its lower neighbour is switched off
    fig.tight_layout()
    return fig


def fig_avoidance_split(log: RunLog) -> Figure | None:
    """Task / nullspace split of the avoidance: ‖v_obs‖ (eq. 6) and ‖q̇_obs‖ (eq. 14) over time."""
    v = channel(log, "v_obs")
    dq = channel(log, "dq_obs")
    if v is None or dq is None:
        return None
    fig, (a1, a2) = _new(log, "avoidance: task space vs joint space", rows=2)
    t = log["t"]
    a1.plot(t, np.linalg.norm(v[:, :3], axis=1), label="‖v_obs,P‖ (linear)")
    a1.set_ylabel("‖v_obs,P‖ [m/s]")
    a1b = a1.twinx()
    a1b.plot(t, np.linalg.norm(v[:, 3:], axis=1), color="C1", lw=0.9, label="‖v_obs,Q‖ (angular)")
    a1b.set_ylabel("‖v_obs,Q‖ [rad/s]")
    a1.legend(loc="upper left", fontsize="small")
    a1b.legend(loc="upper right", fontsize="small")
    a2.plot(t, np.linalg.norm(dq, axis=1), color="C2", label="‖q̇_obs‖")
    a2.set_ylabel("‖q̇_obs‖ [rad/s]")
    a2.legend(loc="best")
    return _finish(fig, [a1, a2])


#: name -> figure function, in the order :func:`save_figures` writes them.
FIGURES: dict[str, FigureFn] = {
    "metric": fig_metric,
    "path": fig_path,
    "error_time_scale": fig_error_time_scale,
    "clearance": fig_clearance,
    "contact_force": fig_contact_force,
    "joint_torques": fig_joint_torques,
    "avoidance_split": fig_avoidance_split,
}


def save_figures(
    log: RunLog,
    out_dir: str | Path,
    formats: tuple[str, ...] = ("png", "pdf"),
    dpi: int = 150,
    path_t_start: float | None = None,
) -> list[Path]:
    """Write every figure the log has data for to ``out_dir/<name>.<fmt>``; returns the paths written.

    Args:
        log: The run.
        out_dir: Output folder (created).
        formats: File formats matplotlib can write.
        dpi: Raster resolution [dots/inch].
        path_t_start: Start time of the path figure [s] (default ``meta["plot_t_start"]``, else all).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t_start = path_t_start if path_t_start is not None else log.meta.get("plot_t_start")
    written: list[Path] = []
    for name, fn in FIGURES.items():
        fig = fn(log, t_start) if name == "path" else fn(log)  # type: ignore[call-arg]
        if fig is None:
            continue
        try:
            for fmt in formats:
                path = out / f"{name}.{fmt}"
                fig.savefig(path, dpi=dpi)
                written.append(path)
        finally:
            plt.close(fig)
    return written
