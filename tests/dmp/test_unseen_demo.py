"""DMP reproduction of demonstrations it was not built from (issue 9, item 9).

The demonstration is generated here: an 8 s lifted arc sampled at 500 Hz with a 70° reorientation about a slowly
turning axis, positions and quaternions only (as a recorded CSV gives them), so the derivatives come from the
demonstration's own smoothed differentiation. It is none of the shipped ``scenarios/demos`` and not the synthetic
minimum-jerk + bump family of :func:`pliant.dmp.min_jerk_demo`.
"""

from __future__ import annotations

import numpy as np

from pliant.dmp import Demonstration, DMPParams, VirtualDMP
from pliant.geometry.quaternion import quat_error, quat_exp, quat_mul

#: Requirement: at least as accurate as dfki-ric's movement_primitives on a smooth demonstration (issue 9).
MAX_POS_RMS = 0.3e-3  # [m]
MAX_ORI_RMS = 0.03  # [deg]


def lifted_arc_demo(duration: float = 8.0, rate: float = 500.0) -> Demonstration:
    """A 100° arc of radius 0.5 m (0.87 m path, peak 0.2 m/s) lifted by up to 15 cm, turning the flange by 70°."""
    t = np.linspace(0.0, duration, round(duration * rate) + 1)
    u = t / duration
    s = u**3 * (10 - 15 * u + 6 * u**2)  # rest to rest
    th = np.radians(-40.0 + 100.0 * s)
    pos = np.column_stack((0.1 + 0.5 * np.cos(th), 0.5 * np.sin(th), 0.35 + 0.15 * np.sin(np.pi * s) + 0.05 * s))
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    axes = axis + 0.1 * np.sin(np.pi * s)[:, None] * np.array([1.0, 0.0, 0.0])  # the axis turns on the way
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    quat = quat_mul(quat_exp(0.5 * np.radians(70.0) * s[:, None] * axes), np.array([0.0, 1.0, 0.0, 0.0]))
    return Demonstration(t, pos, quat)


def reproduction_errors(demo: Demonstration, params: DMPParams) -> tuple[float, float, float]:
    """Uncoupled rollout at nominal speed on the demo's own time grid: RMS, max position [m], RMS angle [deg]."""
    dmp = VirtualDMP.learn(demo, params)
    r = dmp.rollout(demo.n_samples - 1, float(demo.t[1] - demo.t[0]))
    ep = np.linalg.norm(r["y"] - demo.position, axis=1)
    eo = np.linalg.norm(quat_error(r["Q_d"], demo.quaternion), axis=1)
    return float(np.sqrt(np.mean(ep**2))), float(ep.max()), float(np.degrees(np.sqrt(np.mean(eo**2))))


def test_the_generated_demo_is_the_stated_one() -> None:
    demo = lifted_arc_demo()
    assert demo.duration == 8.0 and demo.n_samples == 4001 and demo.velocity is None
    turn = np.degrees(np.linalg.norm(quat_error(demo.quaternion[-1], demo.quaternion[0])))
    assert abs(turn - 70.0) < 1e-9
    assert np.ptp(demo.position[:, 2]) > 0.15  # lifted


def test_default_learning_reproduces_an_unseen_demo() -> None:
    demo = lifted_arc_demo()
    pos_rms, pos_max, ori_rms = reproduction_errors(demo, DMPParams(n_kernels=80))
    msg = f"position RMS {pos_rms * 1e3:.3f} mm (max {pos_max * 1e3:.3f} mm), orientation RMS {ori_rms:.4f}°"
    assert pos_rms <= MAX_POS_RMS, msg
    assert ori_rms <= MAX_ORI_RMS, msg


def test_a_sparsely_sampled_demo_is_reproduced_between_its_samples() -> None:
    """10 Hz for 80 kernels: the regression must not swing between the samples (1 mm, as for the shipped demos)."""
    dense = lifted_arc_demo(duration=4.0, rate=1000.0)
    sparse = Demonstration(dense.t[::100], dense.position[::100], dense.quaternion[::100])
    dmp = VirtualDMP.learn(sparse)
    r = dmp.rollout(dense.n_samples - 1, 1e-3)
    pos_rms = float(np.sqrt(np.mean(np.sum((r["y"] - dense.position) ** 2, axis=1))))
    assert pos_rms < 1e-3, f"position RMS {pos_rms * 1e3:.3f} mm against the 1 kHz motion"
