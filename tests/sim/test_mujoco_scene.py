"""The MuJoCo plant and the Pinocchio model agree: one URDF, two engines."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pliant.errors import ConfigError
from pliant.robot.model import RobotModel
from pliant.sim.scene import FLANGE_SITE, PlantOptions, SceneBuilder, build_robot_model


@pytest.fixture(scope="module")
def plant():
    m = build_robot_model()
    return m, mujoco.MjData(m)


def _mj_quantities(m, d, q):
    d.qpos[:] = q
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    M = np.zeros((7, 7))
    mujoco.mj_fullM(m, d, M)
    sid = m.site(FLANGE_SITE).id
    jp, jr = np.zeros((3, 7)), np.zeros((3, 7))
    mujoco.mj_jacSite(m, d, jp, jr, sid)
    return (
        d.site_xpos[sid].copy(),
        d.site_xmat[sid].reshape(3, 3).copy(),
        np.vstack([jp, jr]),
        M,
        d.qfrc_bias.copy(),
    )


def test_pinocchio_and_mujoco_agree_on_200_configurations(robot, plant, random_configs):
    m, d = plant
    for q in random_configs:
        p, R, J, M, g = _mj_quantities(m, d, q)
        kin = robot.update(q, np.zeros(7))
        np.testing.assert_allclose(kin.p, p, atol=1e-8)
        np.testing.assert_allclose(kin.R, R, atol=1e-8)
        np.testing.assert_allclose(kin.J, J, atol=1e-8)
        np.testing.assert_allclose(kin.M, M, atol=1e-8)
        np.testing.assert_allclose(kin.g, g, atol=1e-8)


def test_mass_matrix_agrees_without_armature(random_configs):
    m = build_robot_model(PlantOptions(armature=0.0))
    d = mujoco.MjData(m)
    bare = RobotModel(armature=0.0)
    for q in random_configs[:50]:
        np.testing.assert_allclose(bare.update(q, np.zeros(7)).M, _mj_quantities(m, d, q)[3], atol=1e-8)


def test_capsule_geoms_equal_model_capsules(robot, plant, random_configs):
    m, d = plant
    for q in random_configs[:30]:
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        caps = robot.update(q, np.zeros(7)).capsules
        for i, spec in enumerate(robot.description.capsules):
            gid = m.geom(f"capsule_{spec.name}").id
            axis = d.geom_xmat[gid].reshape(3, 3)[:, 2]
            half = m.geom_size[gid, 1]
            ends = {tuple(np.round(d.geom_xpos[gid] + s * half * axis, 9)) for s in (-1, 1)}
            assert ends == {tuple(np.round(caps.A[i], 9)), tuple(np.round(caps.B[i], 9))}
            assert m.geom_size[gid, 0] == pytest.approx(caps.radius[i])


def test_actuators_are_torque_motors_with_effort_ranges(plant, robot):
    m, _ = plant
    assert m.nu == 7
    np.testing.assert_allclose(m.actuator_ctrlrange[:, 1], robot.effort_limit)
    np.testing.assert_allclose(m.actuator_gainprm[:, 0], 1.0)
    np.testing.assert_allclose(m.actuator_biasprm[:, :3], 0.0)
    np.testing.assert_allclose(m.dof_damping, 0.5)
    np.testing.assert_allclose(m.dof_armature, 0.1)


def test_payload_adds_gravity_torque(robot):
    m = build_robot_model(PlantOptions(payload_mass=1.0))
    d = mujoco.MjData(m)
    q = np.array([0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0])
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    extra = d.qfrc_bias - robot.update(q, np.zeros(7)).g
    # 1 kg at the flange: joint 2's extra torque is 9.81 N times the horizontal lever arm (~0.62 m)
    assert extra[1] == pytest.approx(-9.81 * 0.62, rel=0.05)


def test_obstacle_bodies(robot):
    b = SceneBuilder()
    b.add_virtual_sphere("s1", 0.1)
    b.add_virtual_capsule("limb", 0.05, 0.2)
    b.add_compliant_sphere("hand", 0.05, mass=0.6, stiffness=75_000.0)
    m = b.compile()
    assert m.nmocap == 3 and m.nq == 7 + 3
    hand = m.geom("hand_geom").id
    assert (m.geom_contype[hand], m.geom_conaffinity[hand]) == (0, 0)  # the tissue contact, not MuJoCo's
    assert m.body_gravcomp[m.body("hand").id] == 1.0
    soft = SceneBuilder(PlantOptions(body_contact="mujoco", contact_solref=(0.005, 1.0)))
    soft.add_compliant_sphere("hand", 0.05, mass=0.6, stiffness=75_000.0)
    ms = soft.compile()
    g = ms.geom("hand_geom").id
    assert (ms.geom_contype[g], ms.geom_conaffinity[g]) == (2, 1)
    np.testing.assert_allclose(ms.geom_solref[g], [0.005, 1.0])
    with pytest.raises(ConfigError, match="used twice"):
        b.add_virtual_sphere("s1", 0.1)
    with pytest.raises(ConfigError, match="radius"):
        b.add_virtual_sphere("s2", -0.1)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"timestep": 0.0}, "timestep"),
        ({"armature": -1}, "armature"),
        ({"payload_mass": np.nan}, "payload_mass"),
        ({"integrator": "Verlet"}, "integrator"),
        ({"body_contact": "rigid"}, "body_contact"),
        ({"tissue_damping_ratio": -0.1}, "tissue_damping_ratio"),
        ({"contact_solref": (0.0, 1.0)}, "contact_solref"),
        ({"contact_solimp": (0.9, 0.95, 0.001, 0.5)}, "contact_solimp"),
        ({"contact_solimp": (1.2, 0.95, 0.001, 0.5, 2.0)}, "contact_solimp"),
        ({"body_hold_ratio": 0.0}, "body_hold_ratio"),
        ({"body_hold_ratio": 2.0}, "body_hold_ratio"),
        ({"tissue_friction": -1.0}, "tissue_friction"),
    ],
)
def test_bad_plant_options_raise(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        PlantOptions(**kwargs)
