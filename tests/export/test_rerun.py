"""``export_rerun`` round trip: the .rrd read back with rerun's own chunk reader."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest

from pliant.export.rerun_log import export_rerun
from pliant.export.style import DETECTED_RGBA, UNDETECTED_RGBA
from pliant.geometry.quaternion import quat_to_rotmat

rr_chunk = pytest.importorskip("rerun.chunk")
TICKS = np.arange(0, 1001, 20)  # 1 s at 50 Hz


def read_rrd(path) -> tuple[dict[str, dict[str, list]], dict[str, dict[str, list]]]:
    """entity -> component column -> rows (time-stamped, sorted by time), and the static rows the same way."""
    timed: dict[str, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    static: dict[str, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    for chunk in rr_chunk.RrdReader(path).stream():
        rb = chunk.to_record_batch()
        target = static if chunk.is_static else timed
        for name in rb.schema.names:
            if name == "rerun.controls.RowId" or name == "log_time":
                continue
            target[chunk.entity_path][name] += rb.column(name).to_pylist()
    out = {}
    for entity, cols in timed.items():
        order = np.argsort(
            [t.total_seconds() if hasattr(t, "total_seconds") else t for t in cols["time"]], kind="stable"
        )
        out[entity] = {k: [v[i] for i in order] for k, v in cols.items()}
    return out, {k: dict(v) for k, v in static.items()}


@pytest.fixture(scope="module")
def rrd(synthetic_log, robot, tmp_path_factory):
    path = tmp_path_factory.mktemp("rrd") / "run.rrd"
    counts = export_rerun(synthetic_log, path, rate=50.0, robot=robot)
    return counts, *read_rrd(path)


def _seconds(col) -> np.ndarray:
    return np.array([t.total_seconds() for t in col])


def test_entity_paths(rrd):
    counts, timed, static = rrd
    links = [f"/world/robot/frames/iiwa_link_{i}" for i in range(8)] + ["/world/robot/frames/iiwa_link_ee"]
    expected_timed = {
        *links,
        "/world/robot/capsules",
        "/world/obstacles/spheres",
        "/world/obstacles/capsules",
        "/world/obstacles/boxes",
        "/series/clearance/true_min",
        "/series/clearance/perceived_min",
        "/series/time_scale/tau_over_tau0",
        "/series/tracking/e_p",
    }
    assert set(timed) == expected_timed
    assert {"/world/paths/flange", "/world/paths/reference", "/world/paths/demo"} <= set(static)
    assert {"/" + k for k in counts} == expected_timed
    for entity in expected_timed:
        assert len(timed[entity]["time"]) == counts[entity.lstrip("/")], entity


def test_series_lengths_and_values(rrd, synthetic_log):
    _, timed, _ = rrd
    ch = synthetic_log.channels
    t = ch["t"]
    tau = timed["/series/time_scale/tau_over_tau0"]
    np.testing.assert_allclose(_seconds(tau["time"]), t, atol=1e-9)
    np.testing.assert_allclose(
        np.concatenate(tau["Scalars:scalars"]), ch["time_scale"] / synthetic_log.meta["tau0"][0], rtol=1e-12
    )
    clear = timed["/series/clearance/true_min"]
    ok = np.isfinite(ch["true_clearance"]).all(axis=1)
    assert len(clear["time"]) == ok.sum() == len(t) - 10  # the NaN gap is left out, not written as NaN
    np.testing.assert_allclose(_seconds(clear["time"]), t[ok], atol=1e-9)
    np.testing.assert_allclose(
        np.concatenate(clear["Scalars:scalars"]), ch["true_clearance"][ok].min(axis=1), rtol=1e-12
    )
    d_min = timed["/series/clearance/perceived_min"]
    np.testing.assert_allclose(np.concatenate(d_min["Scalars:scalars"]), ch["d_min"], rtol=1e-12)
    e_p = timed["/series/tracking/e_p"]
    np.testing.assert_allclose(np.concatenate(e_p["Scalars:scalars"]), np.linalg.norm(ch["e_p"], axis=1), rtol=1e-12)


def test_robot_capsules_and_flange_frame(rrd, synthetic_log, robot):
    _, timed, static = rrd
    caps = timed["/world/robot/capsules"]
    np.testing.assert_allclose(_seconds(caps["time"]), synthetic_log["t"][TICKS], atol=1e-9)
    np.testing.assert_allclose(static["/world/robot/capsules"]["Capsules3D:radii"][0], robot.capsule_radius, rtol=1e-6)
    flange = timed["/world/robot/frames/iiwa_link_ee"]
    for f, tick in enumerate(TICKS):
        kin = robot.update(synthetic_log["q"][tick], np.zeros(7))
        A, B = kin.capsules.A, kin.capsules.B
        np.testing.assert_allclose(caps["Capsules3D:translations"][f], A, atol=1e-6)  # float32 in rerun
        np.testing.assert_allclose(caps["Capsules3D:lengths"][f], np.linalg.norm(B - A, axis=1), atol=1e-6)
        xyzw = np.array(caps["Capsules3D:quaternions"][f])
        axes = quat_to_rotmat(xyzw[:, [3, 0, 1, 2]])[:, :, 2]
        np.testing.assert_allclose(axes, (B - A) / np.linalg.norm(B - A, axis=1, keepdims=True), atol=1e-6)
        np.testing.assert_allclose(flange["Transform3D:translation"][f][0], kin.p, atol=1e-6)
        q = np.array(flange["Transform3D:quaternion"][f][0])[[3, 0, 1, 2]]
        np.testing.assert_allclose(quat_to_rotmat(q), kin.R, atol=1e-6)


def test_obstacles(rrd, truth):
    _, timed, _ = rrd
    spheres = timed["/world/obstacles/spheres"]
    assert len(spheres["time"]) == len(TICKS)
    for f, tick in enumerate(TICKS):
        np.testing.assert_allclose(spheres["Ellipsoids3D:centers"][f], truth["sphere_centers"][tick], atol=1e-6)
        np.testing.assert_allclose(
            spheres["Ellipsoids3D:half_sizes"][f], np.repeat(truth["sphere_radii"][tick, :, None], 3, axis=1), atol=1e-6
        )
    assert spheres["Ellipsoids3D:labels"][0] == ["ball", "hand"]
    rgba = [[(c >> s) & 0xFF for s in (24, 16, 8, 0)] for c in spheres["Ellipsoids3D:colors"][0]]
    np.testing.assert_allclose(np.array(rgba) / 255.0, [DETECTED_RGBA, UNDETECTED_RGBA], atol=1 / 255)
    boxes = timed["/world/obstacles/boxes"]
    xyzw = np.array(boxes["Boxes3D:quaternions"][-1])
    np.testing.assert_allclose(quat_to_rotmat(xyzw[:, [3, 0, 1, 2]]), truth["box_rotation"][None], atol=1e-6)
    np.testing.assert_allclose(boxes["Boxes3D:centers"][-1], truth["box_center"][1000:], atol=1e-6)
    bar = timed["/world/obstacles/capsules"]
    np.testing.assert_allclose(bar["Capsules3D:lengths"][0], [0.8], atol=1e-6)
    np.testing.assert_allclose(bar["Capsules3D:translations"][-1], truth["capsule_A"][1000:], atol=1e-6)
    np.testing.assert_allclose(bar["Capsules3D:radii"][-1], truth["capsule_radius"][1000:], atol=1e-6)


def test_paths_are_static_line_strips(rrd, synthetic_log):
    _, _, static = rrd
    strip = np.array(static["/world/paths/flange"]["LineStrips3D:strips"][0][0])
    np.testing.assert_allclose(strip, synthetic_log["p"], atol=1e-6)
    ref = np.array(static["/world/paths/reference"]["LineStrips3D:strips"][0][0])
    np.testing.assert_allclose(ref, synthetic_log["y"], atol=1e-6)
