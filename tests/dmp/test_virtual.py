"""The coupled virtual DMP: reproduction, generalisation, equivariance, time scaling, moving goal, couplings."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from dmp_testdata import P0, G, make_demo

from pliant.dmp import Demonstration, DMPParams, VirtualDMP
from pliant.dmp.orientation import orientation_derivatives, orientation_outputs
from pliant.dmp.position import position_derivatives
from pliant.errors import ConfigError, DemonstrationError, NonFiniteError, QuaternionError, ShapeError
from pliant.geometry.quaternion import (
    quat_conj,
    quat_error,
    quat_exp,
    quat_mul,
    quat_to_rotmat,
    rotmat_to_quat,
)

Z3, Z6 = np.zeros(3), np.zeros(6)


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum(a * a, axis=1))))


def test_reproduction_with_80_kernels(demo: Demonstration) -> None:
    for params in (DMPParams(), DMPParams(regression="lwr")):
        dmp = VirtualDMP.learn(demo, params)
        r = dmp.rollout(len(demo.t) - 1, 1e-3)
        pos_rms = _rms(r["y"] - demo.position)
        ori_rms = np.degrees(_rms(quat_error(r["Q_d"], demo.quaternion)))
        assert pos_rms < 1e-3, f"{params.regression}: position RMS {pos_rms * 1e3:.3f} mm"
        assert ori_rms < 0.5, f"{params.regression}: orientation RMS {ori_rms:.4f} deg"


def test_goal_reached_by_1p5_tau0_with_unit_quaternions(dmp: VirtualDMP) -> None:
    r = dmp.rollout(15000, 1e-3)
    assert np.linalg.norm(r["y"][-1] - G) < 1e-3
    assert np.linalg.norm(quat_error(r["Q_d"][-1], dmp.goal_Q)) < np.radians(0.1)
    assert np.max(np.abs(np.linalg.norm(r["Q_d"], axis=1) - 1.0)) < 1e-12
    assert dmp.done
    assert np.allclose(r["y"][0], P0, atol=1e-15)


def test_generalisation_is_the_scaled_demo_rollout(demo: Demonstration) -> None:
    """The DMP is linear in (e, z): a new start/goal gives e_new(t) = S e_demo(t) exactly, and the new goal."""
    dmp = VirtualDMP.learn(demo)
    base = dmp.rollout(15000, 1e-3)
    p0, g = np.array([0.5, -0.2, 0.3]), np.array([0.3, 0.4, 0.6])
    q0 = quat_mul(quat_exp(np.array([0.1, 0.2, -0.1])), dmp.demo_endpoints[2])
    qg = quat_mul(quat_exp(np.array([-0.2, 0.1, 0.3])), dmp.demo_endpoints[3])
    dmp.reset(p0, q0, g, qg)
    new = dmp.rollout(15000, 1e-3)
    s = dmp.scaling_p
    assert np.allclose(s @ (G - P0), g - p0, atol=1e-12)
    predicted = g - (G - base["y"]) @ s.T
    assert np.max(np.abs(new["y"] - predicted)) < 1e-9
    assert np.allclose(new["y"][0], p0, atol=1e-15)
    assert np.linalg.norm(new["y"][-1] - g) < 1e-3
    assert np.linalg.norm(quat_error(new["Q_d"][-1], qg)) < np.radians(0.1)
    assert np.linalg.norm(quat_error(new["Q_d"][0], q0)) < 1e-12


def _rotz(a: float) -> np.ndarray:
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])


@pytest.mark.parametrize(
    ("kind", "rot"),
    [
        ("rot-min", quat_to_rotmat(quat_exp(np.array([0.4, -0.7, 0.3])))),
        ("rot-wb", _rotz(1.1)),
    ],
)
def test_rotating_demo_and_goal_rotates_the_trajectory(kind: str, rot: np.ndarray) -> None:
    demo = make_demo(duration=2.0, dt=2e-3)
    qr = rotmat_to_quat(rot)
    rdemo = Demonstration(
        demo.t,
        demo.position @ rot.T,
        quat_mul(qr, demo.quaternion),
        demo.velocity @ rot.T,
        demo.acceleration @ rot.T,
        demo.angular_velocity @ rot.T,
        demo.angular_acceleration @ rot.T,
    )
    p0, g = np.array([0.5, -0.2, 0.3]), np.array([0.2, 0.5, 0.6])
    q0 = quat_mul(quat_exp(np.array([0.1, 0.2, -0.1])), demo.quaternion[0])
    qg = quat_mul(quat_exp(np.array([-0.2, 0.1, 0.3])), demo.quaternion[-1])
    a = VirtualDMP.learn(demo, DMPParams(scaling=kind))
    b = VirtualDMP.learn(rdemo, DMPParams(scaling=kind))
    a.reset(p0, q0, g, qg)
    b.reset(rot @ p0, quat_mul(qr, q0), rot @ g, quat_mul(qr, qg))
    ra, rb = a.rollout(1500, 2e-3), b.rollout(1500, 2e-3)
    for name in ("y", "dy", "ddy", "w_d", "dw_d"):
        assert np.max(np.abs(ra[name] @ rot.T - rb[name])) < 1e-9, name
    assert np.max(np.abs(quat_error(quat_mul(qr, ra["Q_d"]), rb["Q_d"]))) < 1e-9


def _fd_checks(r: dict, dt: float) -> dict[str, float]:
    """Relative errors of the reference derivatives against central differences of the reference itself."""
    q = r["Q_d"]
    w_fd = 2 * quat_mul((q[2:] - q[:-2]) / (2 * dt), quat_conj(q[1:-1]))[:, 1:]
    out = {}
    pairs = {
        "dy": ((r["y"][2:] - r["y"][:-2]) / (2 * dt), r["dy"][1:-1]),
        "ddy": ((r["dy"][2:] - r["dy"][:-2]) / (2 * dt), r["ddy"][1:-1]),
        "w_d": (w_fd, r["w_d"][1:-1]),
        "dw_d": ((r["w_d"][2:] - r["w_d"][:-2]) / (2 * dt), r["dw_d"][1:-1]),
    }
    for name, (fd, an) in pairs.items():
        out[name] = float(np.max(np.abs(fd - an)) / np.max(np.abs(an)))
    return out


@pytest.mark.parametrize("mode", ["literal", "exact"])
def test_reference_derivatives_match_finite_differences(demo: Demonstration, mode: str) -> None:
    dmp = VirtualDMP.learn(demo, DMPParams(obstacle_q=mode))
    dt = 1e-3
    names = ("y", "dy", "ddy", "Q_d", "w_d", "dw_d")
    rows: dict[str, list] = {n: [] for n in names}
    ref = dmp.reference
    for k in range(6000):
        for n in names:
            rows[n].append(getattr(ref, n))
        t = k * dt
        # A constant obstacle push (ÿ and ω̇_d neglect v̇_obs by design, docs/algorithm.md §3.3) and a smooth tracking
        # error (τ and τ̇ vary) exercise every coupling term.
        v = np.array([0.02, -0.03, 0.015, 0.05, 0.1, -0.04])
        e_p = 0.03 * np.array([np.sin(0.7 * t), np.sin(0.5 * t), 1 - np.cos(0.3 * t)])
        de_p = 0.03 * np.array([0.7 * np.cos(0.7 * t), 0.5 * np.cos(0.5 * t), 0.3 * np.sin(0.3 * t)])
        ref = dmp.step(dt, e_p, de_p, v)
    # Skip the reset reference (v_obs steps from 0 to v there) and the 20 ms start-up jerk of the DMP.
    err = _fd_checks({n: np.array(v)[20:] for n, v in rows.items()}, dt)
    # The next reference uses the e_p of this tick, so ÿ lags its FD by c_e α_z |ė_p| dt / τ ≈ 4.5e-4 m/s²
    # (≈ 0.9 % of max |ÿ|); the other terms are O(dt). A missing τ̇ term (≈ 40 %), a wrong sign or J_r vs
    # J_rᵀ (≈ 20 %) are far above 2 %.
    limits = {"dy": 1e-3, "ddy": 2e-2, "w_d": 1e-3, "dw_d": 2e-2}
    for name, e in err.items():
        assert e < limits[name], f"{name}: relative FD error {e:.2e}"


def _numpy_step(state: dict, dmp: VirtualDMP, dt: float, e_p: np.ndarray, v: np.ndarray) -> None:
    """Independent re-implementation of one tick with the numpy reference functions."""
    from pliant.dmp.basis import forcing, kernel_centres, kernel_widths
    from pliant.dmp.phase import time_scale

    p = dmp.params
    c = kernel_centres(p.n_kernels, p.alpha_x)
    h = kernel_widths(c)
    wp, wq = dmp.weights
    tau = time_scale(float(np.linalg.norm(e_p)), dmp.tau0, p.a_sig, p.c_sig, p.sigmoid_normalized)
    fp = forcing(np.array([state["x"]]), wp, c, h)[0]
    fq = forcing(np.array([state["x"]]), wq, c, h)[0]
    kv = p.k_v_value(dmp.tau0)
    dz, _ = position_derivatives(
        state["e"], state["z"], fp, dmp.scaling_p, e_p, v[:3], tau, p.alpha_z, p.beta_z, p.c_e_value, kv
    )
    state["z"] = state["z"] + dt * dz
    state["e"] = state["e"] - dt * (state["z"] + kv * v[:3]) / tau
    dzq, _ = orientation_derivatives(
        state["eq"], state["zq"], fq, dmp.scaling_q, v[3:], tau, p.alpha_z, p.beta_z, kv, True
    )
    from pliant.geometry.quaternion import jr_inv

    vq = jr_inv(state["eq"]) @ v[3:]  # exact mode, J_r⁻¹ at the state before the update
    state["zq"] = state["zq"] + dt * dzq
    state["eq"] = state["eq"] + dt * (state["zq"] - kv * vq) / tau
    state["x"] *= np.exp(-p.alpha_x * dt / tau)
    state["tau"] = tau


def test_kernel_matches_the_numpy_reference(demo: Demonstration) -> None:
    dmp = VirtualDMP.learn(demo, DMPParams(obstacle_q="exact"))
    rng = np.random.default_rng(3)
    state = {"x": 1.0, "e": G - P0, "z": np.zeros(3), "zq": np.zeros(3)}
    state["eq"] = quat_error(dmp.goal_Q, demo.quaternion[0])
    for _ in range(300):
        e_p = rng.normal(scale=0.02, size=3)
        v = rng.normal(scale=0.05, size=6)
        _numpy_step(state, dmp, 1e-3, e_p, v)
        ref = dmp.step(1e-3, e_p, Z3, v)
    assert abs(ref.x - state["x"]) < 1e-14
    assert np.max(np.abs(ref.y - (G - state["e"]))) < 1e-12
    q_d, _, _ = orientation_outputs(state["eq"], Z3, Z3, dmp.goal_Q)
    assert np.max(np.abs(quat_error(ref.Q_d, q_d))) < 1e-12
    assert abs(ref.time_scale - state["tau"]) < 1e-12


def test_time_scaling_freezes_and_resumes(demo: Demonstration) -> None:
    dmp = VirtualDMP.learn(demo)
    dt = 1e-3
    for _ in range(3000):
        dmp.step(dt, Z3, Z3, Z6)
    x0 = dmp.reference.x
    rate0 = -np.log(dmp.step(dt, Z3, Z3, Z6).x / x0) / dt  # nominal log-phase rate α_x/τ
    results = {}
    for err in (0.10, 0.15):
        d = VirtualDMP.learn(demo)
        for _ in range(3001):
            d.step(dt, Z3, Z3, Z6)
        xa, ya = d.reference.x, d.reference.y.copy()
        e_p = np.array([0.6, 0.0, 0.8]) * err
        for _ in range(2000):
            d.step(dt, e_p, Z3, Z6)
        results[err] = (-np.log(d.reference.x / xa) / 2.0 / rate0, float(np.linalg.norm(d.reference.y - ya)))
        # The error goes: the phase runs at the nominal rate again and the goal is still reached.
        xb = d.reference.x
        d.step(dt, Z3, Z3, Z6)
        assert -np.log(d.reference.x / xb) / dt / rate0 == pytest.approx(1.0, rel=1e-9)
        for _ in range(15000):
            d.step(dt, Z3, Z3, Z6)
        assert np.linalg.norm(d.reference.y - G) < 1e-3
    # Eq. 4: the phase runs at τ0/τ of its nominal rate, 1/21.1 at 0.10 m and 1/2982 at 0.15 m.
    assert results[0.10][0] == pytest.approx(1.000912 / 21.09, rel=2e-3)
    assert results[0.15][0] < 1e-3
    # Frozen: over the 2 s hold at 0.15 m the reference moved less than 1 mm.
    assert results[0.15][1] < 1e-3


def test_moving_goal_is_tracked(demo: Demonstration) -> None:
    direction = np.array([0.0, 0.6, 0.8])
    for give_velocity in (True, False):
        dmp = VirtualDMP.learn(demo)
        dt, n = 1e-3, 15000
        for k in range(n):
            g = G + 0.1 * direction * (k + 1) * dt
            ref = dmp.step(dt, Z3, Z3, Z6, goal_p=g, dgoal_p=0.1 * direction if give_velocity else None)
        assert np.linalg.norm(ref.y - g) < 5e-3
        assert np.allclose(ref.dy, 0.1 * direction, atol=2e-3)  # follows the goal velocity at the end


def test_ep_coupling_gain_compensates_a_static_offset() -> None:
    demo = make_demo(duration=2.0, dt=2e-3)
    d = np.array([0.03, -0.02, 0.01])
    finals = {}
    for name, params in (("beta_z", DMPParams()), ("literal", DMPParams.paper_literal())):
        dmp = VirtualDMP.learn(demo, params)
        for _ in range(4000):  # 4 τ0: the robot sits at p = y + d (a constant load)
            dmp.step(2e-3, d, Z3, Z6)
        finals[name] = dmp.reference.y + d - G
    assert np.linalg.norm(finals["beta_z"]) < 1e-6  # c_e = β_z: exact static compensation
    assert np.allclose(finals["literal"], d * (1 - 1 / 7.5), atol=1e-6)  # c_e = 1: only 1/β_z of it


def test_obstacle_velocity_gain() -> None:
    demo = make_demo(duration=2.0, dt=2e-3)
    v = np.array([0.02, 0.0, -0.01, 0.0, 0.0, 0.0])
    for params, k_v in ((DMPParams(), 2.0), (DMPParams.paper_literal(), 1.0)):
        dmp = VirtualDMP.learn(demo, params)
        for _ in range(5000):
            ref = dmp.step(2e-3, Z3, Z3, v)
        # Persistent v_obs: steady offset k_v v / β_z from the goal.
        assert np.allclose(ref.y - G, k_v * v[:3] / 7.5, atol=1e-6)


def test_exact_orientation_obstacle_term() -> None:
    """exact: the obstacle adds k_v v_obs,Q/τ to ω_d; literal adds J_r(e_Q) k_v v_obs,Q/τ (docs/algorithm.md §3.5)."""
    demo = make_demo(duration=2.0, dt=2e-3)
    vq = np.array([0.0, 0.0, 0.0, 0.1, -0.05, 0.08])
    for mode in ("exact", "literal"):
        dmp = VirtualDMP.learn(demo, DMPParams(obstacle_q=mode))
        dmp.reset(P0, quat_mul(quat_exp(np.array([0.5, 0.4, -0.3])), dmp.goal_Q))
        w0 = dmp.step(1e-6, Z3, Z3, Z6).w_d
        dmp.reset(P0, quat_mul(quat_exp(np.array([0.5, 0.4, -0.3])), dmp.goal_Q))
        ref = dmp.step(1e-6, Z3, Z3, vq)
        added = (ref.w_d - w0) * ref.time_scale / dmp.tau0
        if mode == "exact":
            assert np.allclose(added, vq[3:], atol=1e-6)
        else:
            assert np.linalg.norm(added - vq[3:]) > 0.05 * np.linalg.norm(vq[3:])


def test_closed_demo_is_rejected_and_a_degenerate_goal_warns() -> None:
    """Catalogue #9: a closed demonstration (g_d = y0_d) is a DemonstrationError for a scaling that needs its span;
    with ``scaling="none"`` (S = I by definition) it is learned and reproduced. A new goal at the start warns."""
    t = np.linspace(0, 4.0, 2001)
    u = t / 4.0
    s = u**3 * (10 - 15 * u + 6 * u**2)
    pos = np.column_stack((0.5 + 0.1 * np.cos(2 * np.pi * s) - 0.1, 0.1 * np.sin(2 * np.pi * s), 0.4 + 0 * s))
    quat = np.tile([1.0, 0, 0, 0], (len(t), 1))
    demo = Demonstration(t, pos, quat)
    with pytest.raises(DemonstrationError, match=r"closed demonstration .*scaling='none'"):
        VirtualDMP.learn(demo)
    dmp = VirtualDMP.learn(demo, DMPParams(scaling="none"))
    r = dmp.rollout(2000, 2e-3)
    assert _rms(r["y"] - pos) < 1e-3
    assert np.array_equal(dmp.scaling_p, np.eye(3))
    good = VirtualDMP.learn(make_demo(2.0, 2e-3))
    with pytest.warns(UserWarning, match="new start and goal coincide"):
        good.reset(P0, good.demo_endpoints[2], goal_p=P0)
    assert np.array_equal(good.scaling_p, np.eye(3))


def test_bad_inputs_raise_clear_errors(dmp: VirtualDMP) -> None:
    before = dmp.reference
    with pytest.raises(ShapeError):
        dmp.step(1e-3, np.zeros(2), Z3, Z6)
    with pytest.raises(ShapeError):
        dmp.step(1e-3, Z3, Z3, Z3)
    with pytest.raises(NonFiniteError):
        dmp.step(1e-3, np.array([np.nan, 0, 0]), Z3, Z6)
    with pytest.raises(NonFiniteError):
        dmp.step(1e-3, Z3, Z3, Z6, goal_p=np.array([np.inf, 0, 0]))
    with pytest.raises(ConfigError):
        dmp.step(0.0, Z3, Z3, Z6)
    assert dmp.step.__self__ is dmp and np.array_equal(dmp.reference.y, before.y)
    with pytest.raises(QuaternionError):
        dmp.reset(P0, [1.0, 0.5, 0.0, 0.0])
    with pytest.raises(ShapeError):
        dmp.reset(P0[:2], [1.0, 0.0, 0.0, 0.0])
    with pytest.raises(DemonstrationError):
        VirtualDMP.learn("not a demo")  # type: ignore[arg-type]
    with pytest.raises(ConfigError):
        VirtualDMP.learn(make_demo(2.0, 2e-3), tau0=-1.0)


def test_orientation_wrap_in_the_demo_is_rejected() -> None:
    t = np.linspace(0, 1, 101)
    quat = quat_exp(np.column_stack((0 * t, 0 * t, 0.5 * 1.8 * np.pi * t)))  # 0 → 324° about z
    with pytest.raises(DemonstrationError, match="below π"):
        VirtualDMP.learn(Demonstration(t, np.zeros((101, 3)), quat))


def test_reference_is_immutable(dmp: VirtualDMP) -> None:
    ref = dmp.step(1e-3, Z3, Z3, Z6)
    with pytest.raises(ValueError):
        ref.y[0] = 1.0
    y = ref.y.copy()
    dmp.step(1e-3, Z3, Z3, Z6)
    assert np.array_equal(ref.y, y)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        dmp.reset(P0, dmp.demo_endpoints[2])
