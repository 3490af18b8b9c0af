"""The tissue contact (pliant.sim.tissue): the body region's ISO/TS 15066 spring is the contact's only compliance,
so the force follows K δ whatever MuJoCo's solver settings, and a straight impact gives Annex A's two-body force."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pliant.body.iso15066 import BodyRegion, effective_mass, stiffness
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel
from pliant.sim.cell import SphereBody, build_cell
from pliant.sim.scene import PlantOptions

HAND = BodyRegion.parse("hand")


def _press(options: PlantOptions, depth: float = 0.01, steps: int = 400):
    """A hand held ``depth`` [m] closer to capsule C3 than touching; the robot held still. (tissue force, overlap)."""
    robot = RobotModel()
    cell = build_cell([SphereBody("hand", 0.05, region=HAND)], options)
    plant = cell.make_plant(0.001, Q_START)
    caps = robot.update(Q_START, np.zeros(7)).capsules
    mid = 0.5 * (caps.A[2] + caps.B[2])
    cell.ground_truth.place(plant, (mid + np.array([0.0, caps.radius[2] + 0.05 - depth, 0.0]))[None, :])
    for _ in range(steps):
        s = plant.read()
        plant.send(plant.bias_torque() + 3000.0 * (Q_START - s.q) - 100.0 * s.dq)
    body = plant.data.xpos[cell.physical[0].body_id]
    a = plant.data.geom_xpos[cell.model.geom("capsule_C3").id]  # MuJoCo's capsule centre, where it is now
    axis = plant.data.geom_xmat[cell.model.geom("capsule_C3").id].reshape(3, 3)[:, 2]
    half = cell.model.geom_size[cell.model.geom("capsule_C3").id, 1]
    s = np.clip((body - a) @ axis, -half, half)
    overlap = caps.radius[2] + 0.05 - np.linalg.norm(body - (a + s * axis))
    assert cell.tissue is not None
    return float(cell.tissue.forces[0]), float(overlap), cell


def test_the_contact_force_is_the_regions_spring_and_ignores_the_solver():
    """At rest the normal force is K δ (75 N/mm hand) to 2 %, and the same with MuJoCo's stiffest and softest
    solref / solimp on the body geom: MuJoCo's contact is off for a tissue body."""
    force, overlap, cell = _press(PlantOptions())
    assert force > 30.0  # it does press
    assert force == pytest.approx(stiffness(HAND) * overlap, rel=0.02)
    g = cell.physical[0].geom_id
    assert cell.model.geom_contype[g] == 0 and cell.model.geom_conaffinity[g] == 0
    for solver in ({"contact_solref": (0.002, 1.0)}, {"contact_solref": (0.1, 0.5)},
                   {"contact_solimp": (0.99, 0.999, 0.0005, 0.5, 2.0)}):  # fmt: skip
        other, _, _ = _press(PlantOptions(**solver))
        assert other == pytest.approx(force, rel=1e-9)


def test_the_tissue_damper_is_the_stated_one():
    """c = 2 ζ √(K m_H) on the body's TissueBody."""
    cell = build_cell([SphereBody("hand", 0.05, region=HAND)], PlantOptions(tissue_damping_ratio=0.3))
    assert cell.tissue is not None
    c = cell.tissue.bodies[0].damping
    assert c == pytest.approx(2 * 0.3 * np.sqrt(stiffness(HAND) * effective_mass(HAND)))
    assert build_cell([SphereBody("hand", 0.05, region=HAND)], PlantOptions(body_contact="mujoco")).tissue is None


@pytest.mark.parametrize(("region", "speed"), [("hand", 0.5), ("chest", 0.5), ("thigh", 0.25), ("skull", 0.6)])
def test_a_straight_impact_gives_the_annex_a_two_body_force(region, speed):
    """ISO/TS 15066 Annex A: F = v_rel √(μ K), μ = (1/m_R + 1/m_H)⁻¹, m_R = 1/(u^T Λ⁻¹ u) of the robot at the
    contact point (MuJoCo's M and J there), v_rel the link's measured speed along the normal: within 20 %."""
    from pliant.reliability.collision_rig import impact

    trial = impact(region, speed)
    assert trial.v_contact == pytest.approx(speed, rel=0.06)  # the link really hit at that speed
    assert 2.0 < trial.m_robot < 15.0  # the iiwa's wrist, not a unit mix-up
    assert trial.peak == pytest.approx(trial.annex_a(), rel=0.2)


def test_the_robots_effective_mass_at_a_point_is_pinocchios():
    """MuJoCoPlant.point_motion at the flange: m_R = 1/(u^T J M^-1 J^T u) and u^T J q̇ agree with the controller's
    independent Pinocchio model (J, M with armature) to 1e-6."""
    robot = RobotModel()
    cell = build_cell([])
    q, dq = Q_START + 0.1, np.linspace(-0.2, 0.2, 7)
    plant = cell.make_plant(0.001)
    plant.reset(q, dq)
    mujoco.mj_forward(plant.model, plant.data)  # MuJoCo's M and J at (q, dq)
    kin = robot.update(q, dq)
    flange = plant.model.site_bodyid[plant.model.site("flange").id]
    for u in np.eye(3):
        speed, mass = plant.point_motion(plant.flange_position(), u, flange)
        jv = kin.J[:3]
        assert mass == pytest.approx(1.0 / (u @ jv @ np.linalg.solve(kin.M, jv.T) @ u), rel=1e-6)
        assert speed == pytest.approx(u @ jv @ dq, abs=1e-9)


def test_rk4_with_the_tissue_contact_is_a_config_error():
    """The tissue force is applied between mj_step1 and mj_step2, which MuJoCo runs only with Euler or implicit
    integrators: RK4 there was silently Euler (bit-identical runs)."""
    import pytest

    from pliant.errors import PliantError
    from pliant.scenarios import registry
    from pliant.scenarios.build import build

    with pytest.raises(PliantError, match="RK4"):
        build(registry.load("s3_push", ["plant.integrator=RK4"]))
    build(registry.load("s3_push", ["plant.integrator=RK4", "plant.body_contact=mujoco"]))  # MuJoCo's contact: fine
