"""Figures regenerated from a saved log: the files exist, are not blank, and plot the logged data."""

from __future__ import annotations

import matplotlib
import matplotlib.image
import matplotlib.pyplot as plt
import numpy as np
import pytest

from pliant.analysis import figures as fg
from pliant.body import iso15066
from pliant.robot.description import RobotDescription
from pliant.sim.log import RunLog

T, DT, TAU0 = 600, 0.01, 3.0


def _log(extra: bool = True) -> RunLog:
    shapes = {"true_clearance": (6,), "contact_force": (1,), "obstacle_centers": (2, 3)} if extra else None
    log = RunLog.allocate(T, shapes)
    log.length = T
    rng = np.random.default_rng(0)
    t = np.arange(T) * DT
    c = log.channels
    c["t"][:] = t
    c["p"][:] = np.stack([0.5 + 0.1 * np.cos(t), 0.1 * np.sin(t), 0.4 + 0.01 * t], axis=1)
    c["e_p"][:] = 0.01 * rng.standard_normal((T, 3))
    c["time_scale"][:] = TAU0 * (1.0 + 50.0 * np.exp(-(((t - 3.0) / 0.3) ** 2)))
    c["m"][:] = 0.2 + 0.1 * np.sin(2 * t)
    c["tau_cmd"][:] = 10.0 * rng.standard_normal((T, 7))
    c["v_obs"][:] = rng.standard_normal((T, 6))
    c["dq_obs"][:] = rng.standard_normal((T, 7))
    log.static["demo_p"] = c["p"][::10] + 0.02
    log.meta.update(scenario="figure_test", tau0=TAU0)
    log.config = {"dmp": {"c_sig": 0.05}}
    if extra:
        c["true_clearance"][:] = 0.1 * np.sin(t[:, None] + np.arange(6)) + 0.05
        c["contact_force"][:, 0] = np.where((t > 2) & (t < 4), 60.0, 0.0)
        c["obstacle_centers"][:] = np.stack([t, t, t], axis=1)[:, None, :] * [[0.1], [-0.1]]
        log.meta.update(contact_bodies=["hand"], contact_regions=["hands"], obstacle_names=["a", "b"])
    return log


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> RunLog:
    path = tmp_path_factory.mktemp("log") / "log.h5"
    _log().save(path)
    return RunLog.load(path)


def test_backend_is_agg():
    assert matplotlib.get_backend().lower() == "agg"


def test_save_figures_writes_png_and_pdf_of_every_figure(saved, tmp_path):
    paths = fg.save_figures(saved, tmp_path)
    assert {p.name for p in paths} == {f"{n}.{ext}" for n in fg.FIGURES for ext in ("png", "pdf")}
    for p in paths:
        assert p.is_file() and p.stat().st_size > 5_000, p
        if p.suffix == ".pdf":
            assert p.read_bytes()[:5] == b"%PDF-"
        else:
            img = matplotlib.image.imread(p)
            assert img.shape[0] > 300 and img[..., :3].std() > 0.05, p  # not a blank canvas


def test_missing_data_skips_figures(tmp_path):
    log = _log(extra=False)
    assert fg.fig_clearance(log) is None and fg.fig_contact_force(log) is None
    names = {p.stem for p in fg.save_figures(log, tmp_path, formats=("png",))}
    assert names == set(fg.FIGURES) - {"clearance", "contact_force"}
    log.channels["m"][:] = np.nan  # a run without perceived obstacles logs no metric
    assert fg.fig_metric(log) is None


def test_metric_and_clearance_lines_are_the_logged_channels(saved):
    ax = fg.fig_metric(saved).axes[0]
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), saved["m"])
    np.testing.assert_array_equal(ax.lines[0].get_xdata(), saved["t"])
    ax = fg.fig_clearance(saved).axes[0]
    for i in range(6):
        np.testing.assert_array_equal(ax.lines[i].get_ydata(), saved["true_clearance"][:, i])
    assert ax.lines[6].get_ydata()[0] == 0.0  # the zero line


def test_error_and_time_scale_figure(saved):
    a1, a2 = fg.fig_error_time_scale(saved).axes
    np.testing.assert_allclose(a1.lines[0].get_ydata(), np.linalg.norm(saved["e_p"], axis=1))
    assert a1.lines[1].get_ydata()[0] == 0.05  # c_sig from the config
    np.testing.assert_allclose(a2.lines[0].get_ydata(), saved["time_scale"] / TAU0)
    assert a2.get_yscale() == "log"


def test_contact_force_draws_region_limits(saved):
    ax = fg.fig_contact_force(saved).axes[0]
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), saved["contact_force"][:, 0])
    qs, tr = iso15066.limits("hand")
    assert [ln.get_ydata()[0] for ln in ax.lines[1:3]] == [qs, tr]  # then the peak and steady markers
    assert "hand" in ax.get_title()


def test_path_figure_draws_demo_executed_and_obstacles(saved):
    fig = fg.fig_path(saved)
    ax = fig.axes[0]
    by_label = {ln.get_label(): ln for ln in ax.lines}
    np.testing.assert_allclose(np.array(by_label["executed"].get_data_3d()).T, saved["p"])
    np.testing.assert_allclose(np.array(by_label["demonstrated"].get_data_3d()).T, saved.static["demo_p"])
    # obstacle paths are drawn where they are within 0.6 m of the executed path's bounding box
    b = saved["obstacle_centers"][:, 1]
    lo, hi = saved["p"].min(axis=0) - 0.6, saved["p"].max(axis=0) + 0.6
    near = np.all((b >= lo) & (b <= hi), axis=1)
    assert 0 < near.sum() < len(b)  # the test data leaves the box: the rule is exercised
    np.testing.assert_allclose(np.array(by_label["b centre"].get_data_3d()).T, b[near])
    assert "figure_test" in ax.get_title()
    late = fg.fig_path(saved, t_start=3.0).axes[0]
    executed = next(ln for ln in late.lines if ln.get_label() == "executed")
    assert len(executed.get_data_3d()[0]) == int((saved["t"] >= 3.0).sum())


def test_joint_torques_and_split(saved):
    fig = fg.fig_joint_torques(saved)
    lim = RobotDescription.load().effort_limit
    for j in range(7):
        ax = fig.axes[j]
        np.testing.assert_array_equal(ax.lines[0].get_ydata(), saved["tau_cmd"][:, j])
        assert ax.lines[1].get_ydata()[0] == lim[j] and ax.lines[2].get_ydata()[0] == -lim[j]
    a1, a2 = fg.fig_avoidance_split(saved).axes[:2]
    np.testing.assert_allclose(a1.lines[0].get_ydata(), np.linalg.norm(saved["v_obs"][:, :3], axis=1))
    np.testing.assert_allclose(a2.lines[0].get_ydata(), np.linalg.norm(saved["dq_obs"], axis=1))


def test_save_figures_path_start_from_meta(saved, tmp_path, monkeypatch):
    seen = []

    def spy(log, t_start=None):
        seen.append(t_start)
        return fg.fig_path(log, t_start)

    monkeypatch.setitem(fg.FIGURES, "path", spy)
    monkeypatch.setitem(saved.meta, "plot_t_start", 3.0)
    assert tmp_path / "path.png" in fg.save_figures(saved, tmp_path, formats=("png",))
    fg.save_figures(saved, tmp_path, formats=("png",), path_t_start=1.0)
    assert seen == [3.0, 1.0]


def _obstacle_log(names, centres, radii, clearance, detected, influence=0.2) -> RunLog:
    """A path log with obstacles: centres (T, N, 3) [m], radii (N,), clearance (T, N) [m]."""
    n = len(names)
    log = RunLog.allocate(T, {"obstacle_centers": (n, 3), "obstacle_radii": (n,), "obstacle_clearance": (n,)})
    log.length = T
    t = np.arange(T) * DT
    log.channels["t"][:] = t
    log.channels["p"][:] = np.stack([0.5 + 0.1 * np.cos(t), 0.1 * np.sin(t), 0.4 + 0.01 * t], axis=1)
    log.channels["obstacle_centers"][:] = centres
    log.channels["obstacle_radii"][:] = radii
    log.channels["obstacle_clearance"][:] = clearance
    log.meta.update(scenario="path_test", obstacle_names=list(names), obstacle_detected=list(detected))
    log.config = {"avoidance": {"influence": influence, "rho": 0.38}}
    return log


def test_path_figure_draws_a_static_obstacle_as_its_sphere():
    """S3's static sphere: a constant centre is no path, so it is drawn as its sphere (great circles of radius r)."""
    centre = np.array([0.4, 0.03, 0.45])
    log = _obstacle_log(["big_sphere"], np.broadcast_to(centre, (T, 1, 3)), [0.12], np.full((T, 1), 0.09), [True])
    ax = fg.fig_path(log).axes[0]
    rings = [ln for ln in ax.lines if ln.get_color() == ax.lines[-1].get_color() and ln.get_label() != "executed"]
    assert len(rings) == 3
    for ln in rings:
        pts = np.array(ln.get_data_3d()).T
        np.testing.assert_allclose(np.linalg.norm(pts - centre, axis=1), 0.12)
    assert "big_sphere" in [t.get_text() for t in ax.get_legend().get_texts()]


def test_path_figure_draws_every_obstacle_the_robot_had_to_avoid():
    """An undetected obstacle is drawn when its true clearance fell below the influence distance, not otherwise."""
    c = np.broadcast_to([0.5, 0.0, 0.5], (T, 2, 3)).copy()
    clearance = np.stack([np.full(T, 0.15), np.full(T, 0.35)], axis=1)  # influence 0.2: the first one counts
    log = _obstacle_log(["touched", "far"], c, [0.05, 0.05], clearance, [False, False])
    assert fg.avoided_obstacles(log) == [0]
    labels = [t.get_text() for t in fg.fig_path(log).axes[0].get_legend().get_texts()]
    assert "touched" in labels and "far" not in labels


def test_path_legend_groups_the_worker_and_stays_outside_the_axes():
    """S4: 17 worker spheres and the robot path give at most 6 legend entries, and the legend covers no data."""
    parts = [f"human/part{i}" for i in range(17)]
    rng = np.random.default_rng(1)
    c = np.broadcast_to(np.array([0.7, -0.2, 0.4]) + 0.2 * rng.standard_normal((17, 3)), (T, 17, 3))
    log = _obstacle_log(parts, c, np.full(17, 0.06), np.full((T, 17), 0.1), [True] * 17)
    log.static["demo_p"] = log.channels["p"][::10] + 0.02
    fig = fg.fig_path(log)
    ax = fig.axes[0]
    legend = ax.get_legend()
    texts = [t.get_text() for t in legend.get_texts()]
    assert len(texts) <= 6 and "human (17 spheres)" in texts
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    box, axes_box = legend.get_window_extent(renderer), ax.get_window_extent(renderer)
    assert box.x0 >= axes_box.x1 - 1.0, (box, axes_box)  # right of the axes: it never covers the path
    assert box.x1 <= fig.bbox.x1 + 1.0  # and inside the figure
