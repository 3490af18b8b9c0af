"""The compiled own-torque discount (control/_discount.py) against its NumPy reference (dmp/held.py, §3.9)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from pliant.control._discount import discounted_error, work_size
from pliant.dmp.held import explained_torque, own_error, time_scaling_error
from pliant.robot.model import RobotModel

TOL = 1e-12  # [m]: the bound for the compiled kernels against their references
K_P = np.array([200.0, 200.0, 200.0, 100.0, 100.0, 100.0])  # the impedance's K (the kernel reads its first 3)
MARGIN = 0.15  # [rad]


def _reference(q, J, M, tau_jl, lo, hi, e_p, kp=K_P):
    return time_scaling_error(e_p, own_error(J, M, explained_torque(tau_jl, q, lo, hi, MARGIN), kp[:3]))


def _kernel(q, J, M, tau_jl, lo, hi, e_p, kp=K_P):
    out = np.full(3, np.nan)
    done = discounted_error(q, J, M, tau_jl, lo, hi, MARGIN, kp, e_p, np.zeros(work_size(q.shape[0])), out)
    return out, bool(done)


def test_the_kernel_matches_the_reference_on_random_configurations(robot, random_configs):
    """Random joint-limit torques (some joints idle), errors with and against them, configurations near the
    limits (the fade) and far from them."""
    lo, hi = robot.position_limits
    rng = np.random.default_rng(3)
    removed = 0
    for q in random_configs:
        kin = robot.update(q, np.zeros(robot.dof))
        tau_jl = rng.normal(0.0, 20.0, robot.dof) * (rng.random(robot.dof) < 0.5)
        e_p = rng.normal(0.0, 0.05, 3)
        out, done = _kernel(q, kin.J, kin.M, tau_jl, lo, hi, e_p)
        np.testing.assert_allclose(out, _reference(q, kin.J, kin.M, tau_jl, lo, hi, e_p), rtol=0, atol=TOL)
        removed += done
    assert removed > 100  # most of the errors had a share along the explained offset


def test_the_kernel_matches_the_reference_on_the_fr3_near_its_limits():
    """The FR3 (other link lengths and limits), every joint within 0.2 rad of a limit: the fade is at work."""
    fr3 = RobotModel("fr3")
    lo, hi = fr3.position_limits
    rng = np.random.default_rng(4)
    for _ in range(100):
        near_hi = rng.random(fr3.dof) < 0.5
        q = np.where(near_hi, hi - rng.uniform(0.0, 0.2, fr3.dof), lo + rng.uniform(0.0, 0.2, fr3.dof))
        kin = fr3.update(q, np.zeros(fr3.dof))
        tau_jl = np.where(near_hi, -1.0, 1.0) * rng.uniform(0.0, 30.0, fr3.dof)  # the limit pushes back
        e_p = rng.normal(0.0, 0.05, 3)
        out, _ = _kernel(q, kin.J, kin.M, tau_jl, lo, hi, e_p)
        np.testing.assert_allclose(out, _reference(q, kin.J, kin.M, tau_jl, lo, hi, e_p), rtol=0, atol=TOL)


def test_the_kernel_keeps_the_error_where_the_reference_does(robot):
    """No stiffness, no torque, a torque beyond the fade, and a factorisation that fails: e_p unchanged."""
    lo, hi = robot.position_limits
    q = 0.5 * (lo + hi)
    kin = robot.update(q, np.zeros(robot.dof))
    e_p = np.array([0.03, -0.01, 0.02])
    cases = {
        "no stiffness": (q, kin.M, np.ones(robot.dof), np.array([200.0, 0.0, 200.0])),
        "no torque": (q, kin.M, np.zeros(robot.dof), K_P),
        "at the limit": (hi.copy(), kin.M, np.ones(robot.dof), K_P),  # the discount has faded to nothing
        "M not finite": (q, np.full_like(kin.M, np.nan), np.ones(robot.dof), K_P),
        "M indefinite": (q, -kin.M, np.ones(robot.dof), K_P),
    }
    for why, (qq, M, tau, kp) in cases.items():
        out, done = _kernel(qq, kin.J, M, tau, lo, hi, e_p, kp)
        assert not done, why
        np.testing.assert_array_equal(out, e_p, err_msg=why)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_only_the_explained_share_is_removed(robot, sign):
    """An error along the offset the torque explains goes (up to that offset); one against it stays whole."""
    lo, hi = robot.position_limits
    q = 0.5 * (lo + hi)
    kin = robot.update(q, np.zeros(robot.dof))
    tau = np.zeros(robot.dof)
    tau[3] = 5.0
    e_own = own_error(kin.J, kin.M, tau, K_P[:3])
    out, done = _kernel(q, kin.J, kin.M, tau, lo, hi, sign * 0.5 * e_own)
    assert done == (sign > 0)
    np.testing.assert_allclose(out, 0.0 if sign > 0 else -0.5 * e_own, atol=TOL)


def test_a_staged_controller_loads_the_kernel_when_it_is_built():
    """Not at its first tick in a soft band, inside the loop: building it loads the signature its ticks use (a fresh
    interpreter: nothing loaded before; numba types read-only limits apart from writable ones)."""
    code = (
        "import numpy as np\n"
        "from pliant.control._discount import discounted_error\n"
        "from pliant.control.controller import Controller\n"
        "from pliant.control.state import RobotState\n"
        "from pliant.dmp.synthetic import min_jerk_demo\n"
        "from pliant.dmp.virtual import VirtualDMP\n"
        "from pliant.robot.description import Q_START\n"
        "from pliant.robot.model import RobotModel\n"
        "robot = RobotModel()\n"
        "p = robot.update(Q_START, np.zeros(7)).p\n"
        "demo = min_jerk_demo(p, p + 0.1, duration=1.0)\n"
        "Controller(robot, VirtualDMP.learn(demo), fused=True)\n"
        "print(len(discounted_error.signatures), end=' ')\n"
        "ctrl = Controller(robot, VirtualDMP.learn(demo), fused=False)\n"
        "print(len(discounted_error.signatures), end=' ')\n"
        "q = Q_START.copy()\n"
        "q[3] = robot.position_limits[0][3] + 0.08\n"
        "ctrl.reset(RobotState(0.0, q, np.zeros(7)))\n"
        "for k in range(1, 4):\n"
        "    ctrl.step(RobotState(k * 1e-3, q, np.zeros(7)))\n"
        "assert ctrl._tau_jl.any()\n"
        "print(len(discounted_error.signatures))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    # a fused controller needs none (the fused kernel has it inside); the banded ticks compile nothing more
    assert out.split() == ["0", "1", "1"]


def _joint4_case(robot, depth: float) -> tuple[np.ndarray, object, np.ndarray, np.ndarray]:
    """q with joint 4 ``depth`` [rad] into its soft band from the lower limit (beyond it when depth > MARGIN), its
    kinematics, a limit torque on joint 4 pushing back, and the offset that torque explains in full."""
    lo, _ = robot.position_limits
    q = np.array([0.2, 0.6, -0.3, lo[3] + MARGIN - depth, 0.4, 1.0, 0.1])
    kin = robot.update(q, np.zeros(robot.dof))
    tau = np.zeros(robot.dof)
    tau[3] = 200.0 * 0.07
    return q, kin, tau, own_error(kin.J, kin.M, tau, K_P[:3])


@pytest.mark.parametrize(
    ("along", "expected"),
    [(2.5, 1.5), (1.0, 0.0), (0.4, 0.0), (-1.2, -1.2)],
    ids=["beyond the offset: the rest kept", "the offset: all explained", "not yet settled: nothing added",
         "against the torque: kept whole"],
)  # fmt: skip
def test_the_kernel_removes_only_the_explained_share(robot, along, expected):
    """e_p = along · e_own (+ a perpendicular push, always kept): at most ‖e_own‖ of it goes, and only along e_own."""
    lo, hi = robot.position_limits
    q, kin, tau, e_own = _joint4_case(robot, 0.07)  # the band's outer half: the whole torque counts
    side = np.cross(e_own, [0.0, 0.0, 1.0])
    side *= 0.03 / np.linalg.norm(side)
    out, _ = _kernel(q, kin.J, kin.M, tau, lo, hi, along * e_own + side)
    np.testing.assert_allclose(out, expected * e_own + side, rtol=0, atol=TOL)


@pytest.mark.parametrize(("depth", "share"), [(0.05, 1.0), (0.1125, 0.5), (0.15, 0.0), (0.16, 0.0), (0.4, 0.0)])
def test_the_kernel_fades_the_discount_to_nothing_at_and_beyond_the_limit(robot, depth, share):
    """All of the torque counts in the band's outer half, half of it 3/4 of the way in, none at the limit or past it
    (a push into the limit must then stop the reference: it is kept whole)."""
    lo, hi = robot.position_limits
    q, kin, tau, e_own = _joint4_case(robot, depth)
    out, _ = _kernel(q, kin.J, kin.M, tau, lo, hi, 2.0 * e_own)
    np.testing.assert_allclose(out, (2.0 - share) * e_own, rtol=0, atol=TOL)
    push = -0.05 * e_own / np.linalg.norm(e_own)  # into the limit, against its torque
    out, _ = _kernel(q, kin.J, kin.M, tau, lo, hi, push)
    np.testing.assert_array_equal(out, push)
