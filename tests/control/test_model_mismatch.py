"""The plant is not the controller's model: Coulomb joint friction, wrong link masses, an unmodelled payload.

Requirement: the flange is within 1 cm of the goal by t = 2 T, T the demonstration's duration (10 s), counted
from the start of the motion, and settled there: the error is the largest over the last ``SETTLE_WINDOW`` before
2 T, never one tick (2 Nm of friction makes the flange hunt around the goal). The controller knows none of
the mismatch (its Pinocchio model is the nominal iiwa14); the only compensation of a constant load is the DMP's
``-c_e e_p`` coupling (paper eq. 1, c_e = beta_z).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pytest

from pliant.avoidance.params import AvoidanceParams
from pliant.control.controller import Controller
from pliant.dmp.params import DMPParams
from pliant.dmp.virtual import VirtualDMP
from pliant.robot.description import Q_START
from pliant.sim.plant import MuJoCoPlant
from pliant.sim.scene import PlantOptions, SceneBuilder

pytestmark = pytest.mark.slow
GOAL_TOLERANCE = 0.01  # [m]
DEADLINE_FACTOR = 2.0  # goal deadline in nominal durations T [-]
SETTLE_WINDOW = 0.5  # the goal error is the maximum over [2 T - SETTLE_WINDOW, 2 T] [s]
C_SIG = DMPParams().c_sig  # [m]


class Run(NamedTuple):
    goal_error: float  # max ||p - g|| over [2 T - SETTLE_WINDOW, 2 T] [m]
    e_p: np.ndarray  # tracking error p - y per tick [m], shape (n, 3)
    slow: np.ndarray  # tau / tau0 per tick [-]


def _run(robot, demo, workbench, options: PlantOptions, mass_scale: float = 1.0) -> Run:
    """Reach from Q_START for 2 T at 1 kHz; the links' masses and inertias in the plant scaled by ``mass_scale``."""
    dt = 0.001
    ctrl = Controller(robot, VirtualDMP.learn(demo, DMPParams()), avoidance=AvoidanceParams(), dt=dt)
    model = SceneBuilder(options).compile()
    links = [i for i in range(model.nbody) if model.body(i).name in {f"iiwa_link_{k}" for k in range(1, 8)}]
    assert len(links) == 7
    model.body_mass[links] *= mass_scale
    model.body_inertia[links] *= mass_scale
    plant = MuJoCoPlant(model, dt, robot.description.joint_names)
    plant.reset(Q_START)
    ctrl.reset(plant.read())
    n = round(DEADLINE_FACTOR * demo.duration / dt)
    e_p, slow, p = np.empty((n, 3)), np.empty(n), np.empty((n + 1, 3))
    for k in range(n):
        out = ctrl.step(plant.read(), workbench)
        plant.send(out.tau_cmd)
        e_p[k], slow[k], p[k] = out.e_p, out.reference.time_scale / ctrl.dmp.tau0, out.p
    final = plant.read()
    assert final.t == pytest.approx(DEADLINE_FACTOR * demo.duration)
    p[n] = robot.update(final.q, final.dq).p
    window = p[n - round(SETTLE_WINDOW / dt) :]
    return Run(float(np.linalg.norm(window - demo.position[-1], axis=1).max()), e_p, slow)


@pytest.mark.parametrize("friction", [0.5, 2.0])
def test_coulomb_joint_friction_reaches_the_goal_by_2T(robot, reaching_demo, workbench, friction):
    """Coulomb friction [Nm] per joint (MuJoCo frictionloss) on top of the 0.5 Nms/rad viscous damping."""
    run = _run(robot, reaching_demo, workbench, PlantOptions(joint_friction=friction))
    assert run.goal_error <= GOAL_TOLERANCE


@pytest.mark.parametrize(
    "mass_scale",
    [
        0.9,
        pytest.param(
            1.1,
            marks=pytest.mark.xfail(
                strict=True,
                reason="measured 21.5 mm at 2 T: 10 % missing gravity compensation has a nullspace part that the "
                "damped-only nullspace (eq. 7) cannot hold; the elbow falls until joint 6 meets its soft limit "
                "at ~19 s and the limit torque's task part moves the flange (docs/decisions.md)",
            ),
        ),
    ],
    ids=["links-10%", "links+10%"],
)
def test_link_masses_off_by_10_percent_reach_the_goal_by_2T(robot, reaching_demo, workbench, mass_scale):
    run = _run(robot, reaching_demo, workbench, PlantOptions(), mass_scale=mass_scale)
    assert run.goal_error <= GOAL_TOLERANCE


@pytest.fixture(scope="module")
def payload_run(robot, reaching_demo, workbench):
    """2 kg unmodelled payload at the flange: it sags 2 g / K = 98 mm > c_sig."""
    return _run(robot, reaching_demo, workbench, PlantOptions(payload_mass=2.0))


def test_heavy_payload_stalls_the_dmp(payload_run):
    """Eq. (4) reads the sag as a contact: tau/tau0 = 2 at c_sig, 10 at c_sig + ln 9 / a_sig = 92 mm."""
    ep = np.linalg.norm(payload_run.e_p, axis=1)
    slow = payload_run.slow
    assert np.median(slow[ep > C_SIG]) > 10.0
    assert np.all(slow[ep > 0.095] > 10.0)


@pytest.mark.xfail(
    strict=True,
    reason="measured 471 mm at 2 T: the 98 mm sag exceeds c_sig, so the sigmoid time scaling (eq. 4) slows the "
    "DMP ~20x; a static unmodelled load and a steady push look the same to the controller (docs/decisions.md)",
)
def test_heavy_payload_reaches_the_goal_by_2T(payload_run):
    assert payload_run.goal_error <= GOAL_TOLERANCE
