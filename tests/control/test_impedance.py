"""Cartesian impedance (eq. 5): the wrench against an independent numpy formula, Q/-Q symmetry, ideal mode."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from pliant.control.impedance import ImpedanceLaw
from pliant.control.params import ControllerParams
from pliant.errors import ConfigError
from pliant.geometry import quaternion as quat


def _random_reference(rng, kin):
    y = kin.p + rng.normal(0, 0.05, 3)
    axis = rng.normal(size=3)
    Q_d = quat.quat_mul(quat.quat_exp(0.5 * rng.uniform(0, 2.5) * axis / np.linalg.norm(axis)), kin.Q)
    return y, rng.normal(0, 0.1, 3), rng.normal(0, 0.1, 3), Q_d, rng.normal(0, 0.3, 3), rng.normal(0, 0.3, 3)


def _rot(Q):
    return pin.Quaternion(Q[0], Q[1], Q[2], Q[3]).toRotationMatrix()


def test_wrench_equals_independent_formula(robot, random_configs):
    rng = np.random.default_rng(11)
    law = ImpedanceLaw(ControllerParams(), robot)
    K = np.array([200.0, 200, 200, 100, 100, 100])
    D = np.array([35.0, 35, 35, 20, 20, 20])
    for q in random_configs[:100]:
        kin = robot.update(q, rng.normal(0, 0.5, 7))
        y, dy, ddy, Q_d, w_d, dw_d = _random_reference(rng, kin)
        terms = law.torque(kin, y, dy, ddy, Q_d, w_d, dw_d)
        tau = terms.tau
        R_e = kin.R @ _rot(Q_d).T
        e_o = pin.log3(R_e)  # rotation vector of R R_d^T, angle in [0, pi]
        v = kin.J @ kin.dq
        e = np.concatenate([kin.p - y, e_o])
        e_v = np.concatenate([v[:3] - dy, v[3:] - R_e @ w_d])
        np.testing.assert_allclose(tau, kin.J.T @ (-K * e - D * e_v), atol=1e-9)
        np.testing.assert_allclose(terms.e, e, atol=1e-9)
        np.testing.assert_array_equal(terms.e_p, terms.e[:3])
        np.testing.assert_array_equal(terms.e_o, terms.e[3:])


def test_q_and_minus_q_give_the_same_torque(robot, random_configs):
    """Flipping the sign of the desired and of the measured quaternion leaves the torque unchanged (1e-9)."""
    rng = np.random.default_rng(12)
    law = ImpedanceLaw(ControllerParams(), robot)
    for q in random_configs[:100]:
        kin = robot.update(q, rng.normal(0, 0.5, 7))
        flipped = replace(kin, Q=-kin.Q)
        y, dy, ddy, Q_d, w_d, dw_d = _random_reference(rng, kin)
        t1 = law.torque(kin, y, dy, ddy, Q_d, w_d, dw_d).tau
        np.testing.assert_allclose(law.torque(kin, y, dy, ddy, -Q_d, w_d, dw_d).tau, t1, atol=1e-9)
        np.testing.assert_allclose(law.torque(flipped, y, dy, ddy, Q_d, w_d, dw_d).tau, t1, atol=1e-9)
        np.testing.assert_allclose(law.torque(flipped, y, dy, ddy, -Q_d, w_d, dw_d).tau, t1, atol=1e-9)


def _about_z(kin, deg):
    """Q_d such that Q conj(Q_d) is a rotation by -deg about world z."""
    return quat.quat_mul(quat.quat_exp(0.5 * np.radians(deg) * np.array([0, 0, 1.0])), kin.Q)


def test_error_across_180_degrees_is_the_mirrored_shortest_rotation(robot):
    """Without memory (a fresh law per call) 179.9 and 180.1 degrees give errors of the same magnitude
    (179.9 degrees, never 2 pi wrapped) and opposite sign; the torques are mirror images of equal norm."""
    law = ImpedanceLaw(ControllerParams(), robot)
    kin = robot.update(np.array([0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0]), np.zeros(7))
    z = np.zeros(3)
    taus, errors = [], []
    for deg in (179.9, 180.1):
        law.reset()
        terms = law.torque(kin, kin.p, z, z, _about_z(kin, deg), z, z)
        taus.append(terms.tau)
        errors.append(terms.e_o)
    for e in errors:
        assert np.linalg.norm(e) == pytest.approx(np.radians(179.9), abs=1e-9)
    np.testing.assert_allclose(errors[0], -errors[1], atol=1e-9)
    assert np.linalg.norm(taus[0]) == pytest.approx(np.linalg.norm(taus[1]), rel=1e-9)
    k_rot = ControllerParams().stiffness[3]
    assert np.linalg.norm(taus[0]) <= np.linalg.norm(kin.J[3:].T, 2) * k_rot * np.pi


def test_hysteresis_keeps_the_branch_across_180_degrees(robot):
    """Sweeping the desired orientation through a half turn: the error continues past pi (no flip) until it is
    more than the band beyond, then takes the shortest path again; sweeping back flips at pi - band."""
    params = ControllerParams()
    band = params.orientation_hysteresis
    law = ImpedanceLaw(params, robot)
    kin = robot.update(np.array([0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0]), np.zeros(7))
    z = np.zeros(3)
    sweep = np.linspace(170.0, 190.0, 201)
    angles, taus = [], []
    for deg in np.concatenate([sweep, sweep[::-1]]):
        terms = law.torque(kin, kin.p, z, z, _about_z(kin, deg), z, z)
        taus.append(terms.tau)
        angles.append(-terms.e[5])  # the error about z, signed: -(rotation of Q_d relative to Q)
    angles = np.degrees(np.array(angles))
    band_deg = np.degrees(band)
    up, down = angles[:201], angles[201:]
    # Going up, the signed error follows the angle up to 180 + band, then wraps once to the shortest path.
    np.testing.assert_allclose(up[sweep <= 180.0 + band_deg - 0.05], sweep[sweep <= 180.0 + band_deg - 0.05], atol=1e-9)
    assert np.sum(np.abs(np.diff(up)) > 1.0) == 1
    # Coming back it stays on the short branch down to 180 - band (hysteresis), then wraps back once.
    back = sweep[::-1]
    low = back < 180.0 - band_deg - 0.05
    np.testing.assert_allclose(down[low], back[low], atol=1e-9)
    assert np.sum(np.abs(np.diff(down)) > 1.0) == 1
    # Between the steps 0.1 degree apart the torque changes by far less than the 1 Nm the catalogue allows.
    jumps = np.linalg.norm(np.diff(np.array(taus), axis=0), axis=1)
    assert np.sort(jumps)[-3] < 1.0  # all but the two wraps (and the turn-around step)


def test_hysteresis_needs_a_previous_error_near_180_degrees(robot):
    """A jump from a small error to 177 degrees the other way is a new error, not a crossing: shortest path."""
    law = ImpedanceLaw(ControllerParams(), robot)
    kin = robot.update(np.array([0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0]), np.zeros(7))
    z = np.zeros(3)
    law.torque(kin, kin.p, z, z, _about_z(kin, -10.0), z, z)  # previous error +10 deg about z
    now = law.torque(kin, kin.p, z, z, _about_z(kin, 177.0), z, z)  # -177 deg: opposite sign, not a crossing
    assert np.linalg.norm(now.e_o) == pytest.approx(np.radians(177.0), abs=1e-9)


def test_ideal_mode_realises_the_reference_acceleration(robot):
    """With zero error, tau of the ideal mode (no nullspace) makes J ddq + dJ dq = dv_R (eq. 5 with M_d = Lambda)."""
    rng = np.random.default_rng(2)
    law = ImpedanceLaw(ControllerParams(mode="ideal"), robot)
    m = robot.pin_model
    d = m.createData()
    for _ in range(20):
        q = np.array([0.1, 0.6, -0.2, -1.4, 0.3, 1.0, 0.2]) + rng.normal(0, 0.1, 7)
        dq = rng.normal(0, 0.3, 7)
        kin = robot.update(q, dq)
        v = kin.J @ dq
        Q_d, w_d = kin.Q, v[3:]
        ddy, dw_d = rng.normal(0, 0.5, 3), rng.normal(0, 0.5, 3)
        tau = law.torque(kin, kin.p, v[:3], ddy, Q_d, w_d, dw_d).tau + kin.g
        ddq = pin.aba(m, d, q, dq, tau)
        pin.forwardKinematics(m, d, q, dq, ddq)
        acc = pin.getFrameClassicalAcceleration(m, d, robot.flange_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(acc.linear, ddy, atol=1e-8)
        np.testing.assert_allclose(acc.angular, dw_d, atol=1e-8)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"stiffness": [1, 2, 3]}, "stiffness"),
        ({"damping": -1.0}, "damping"),
        ({"mode": "osc"}, "mode"),
        ({"nullspace_damping": -1}, "nullspace_damping"),
        ({"nullspace_basis": "j3"}, "nullspace_basis"),
    ],
)
def test_bad_controller_params_raise(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        ControllerParams(**kwargs)


def test_ideal_mode_needs_the_robot_model():
    with pytest.raises(ConfigError, match="ideal"):
        ImpedanceLaw(ControllerParams(mode="ideal"))


def test_impedance_imports_neither_pinocchio_nor_mujoco():
    """Robot model calls stay in robot/ (issue 9, item 1): a small AST scan of control/impedance.py."""
    import ast
    import inspect

    import pliant.control.impedance as module

    tree = ast.parse(inspect.getsource(module))
    names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert not {m for m in names if m.split(".")[0] in ("pinocchio", "mujoco")}


def test_paper_literal_params():
    assert ControllerParams.paper_literal().nullspace_damping == 1.0
    assert ControllerParams().nullspace_damping == 10.0
