"""The shipped Franka Research 3 (fr3.urdf + fr3.yaml) against Franka's published figures, MuJoCo and its own cover.

Published figures: Franka Robotics, "Robot and interface specifications" for the FR3 (modified-DH table, joint
limits). Self-collision volumes: franka_description ``robots/common/franka_arm.xacro`` (Apache-2.0), the coarse
capsules the robot itself checks, at ``safety_distance = 0``.
"""

from __future__ import annotations

import itertools
import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from pliant.robot.model import RobotModel
from pliant.robot.spec import load_robot_spec
from pliant.sim.scene import FLANGE_SITE, build_robot_model

# Modified (Craig) DH table of the FR3 datasheet: (a_{i-1}, d_i, alpha_{i-1}) [m, m, rad]; flange d = 0.107 m.
DH = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -math.pi / 2),
    (0.0, 0.316, math.pi / 2),
    (0.0825, 0.0, math.pi / 2),
    (-0.0825, 0.384, -math.pi / 2),
    (0.0, 0.0, math.pi / 2),
    (0.088, 0.0, math.pi / 2),
]
D_FLANGE = 0.107
# FR3 datasheet, "Robot and interface specifications", joint space limits.
Q_MIN = [-2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159]
Q_MAX = [2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159]
DQ_MAX = [2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26]
TAU_MAX = [87, 87, 87, 87, 12, 12, 12]
# franka_description's fr3 URDF <limit> (as served to libfranka, franka-sim 1.1.7 models/fr3.urdf): 3.6-8.1 mrad
# wider than the datasheet. pliant keeps the datasheet's; they must lie inside these.
URDF_Q_MIN = [-2.7501, -1.7918, -2.9065, -3.0481, -2.8101, 0.54092, -3.0196]
URDF_Q_MAX = [2.7501, 1.7918, 2.9065, -0.1458, 2.8101, 4.5205, 3.0196]
# franka_description fr3 inertials: link masses [kg] (link 0 is the fixed base).
MASSES = [2.3966, 2.9274653454, 2.9355370338, 2.2449013699, 2.6155955791, 2.3271207594, 1.8170376524, 0.6271432862]

# franka_description self-collision capsules, link-local (segment end points [m], radius [m]); link 7's sit in a
# frame turned by pi/4 about z. Link 1 carries no capsule (it only spins about its axis: the paper's rule).
_R7 = np.array(
    [[math.cos(math.pi / 4), -math.sin(math.pi / 4), 0], [math.sin(math.pi / 4), math.cos(math.pi / 4), 0], [0, 0, 1]]
)
FRANKA_SC = {
    2: [((0, 0, -0.06), (0, 0, 0.06), 0.06)],
    3: [((0, 0, -0.22), (0, 0, -0.07), 0.06)],
    4: [((0, 0, -0.06), (0, 0, 0.06), 0.06)],
    5: [((0, 0, -0.31), (0, 0, -0.21), 0.06), ((0, 0.08, -0.2), (0, 0.08, -0.06), 0.025)],
    6: [((0, 0, -0.07), (0, 0, 0.01), 0.05)],
    7: [((0, 0, -0.06), (0, 0, 0.08), 0.04), (_R7 @ (0.055, 0, 0.082), _R7 @ (0.065, 0, 0.082), 0.03)],
}
MARGIN = 0.005  # every enclosed surface point lies this far inside the cover [m]


@pytest.fixture(scope="module")
def fr3() -> RobotModel:
    return RobotModel("fr3")


@pytest.fixture(scope="module")
def pin_fr3(fr3):
    m = fr3.pin_model
    return m, m.createData()


@pytest.fixture(scope="module")
def configs() -> np.ndarray:
    rng = np.random.default_rng(3)
    return rng.uniform(Q_MIN, Q_MAX, size=(200, 7))


def _mj_own_compile(armature: float) -> mujoco.MjModel:
    """The URDF compiled by MuJoCo directly (no pliant scene): armature on every joint, a site at the flange."""
    spec = mujoco.MjSpec.from_file(str(load_robot_spec("fr3").urdf))
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.fusestatic = False
    for k in range(1, 8):
        spec.joint(f"fr3_joint{k}").armature = armature
    spec.body("fr3_link8").add_site(name="flange")
    return spec.compile()


# -- the URDF ----------------------------------------------------------------------------------
def test_urdf_is_a_mesh_free_seven_joint_chain():
    path = load_robot_spec("fr3").urdf
    root = ET.parse(path).getroot()
    joints = root.findall("joint")
    assert [j.get("name") for j in joints if j.get("type") == "revolute"] == [f"fr3_joint{k}" for k in range(1, 8)]
    assert [j.get("type") for j in joints].count("revolute") == 7 and len(joints) == 8
    assert [link.get("name") for link in root.findall("link")] == [f"fr3_link{k}" for k in range(9)]
    assert not root.findall(".//visual") and not root.findall(".//collision") and "package://" not in path.read_text()
    for j in joints[:7]:
        dyn = j.find("dynamics")
        assert dyn is not None and (float(dyn.get("damping")), float(dyn.get("friction"))) == (0.003, 0.2)
    assert pin.buildModelFromUrdf(str(path)).nq == 7
    assert mujoco.MjModel.from_xml_path(str(path)).nq == 7


def _dh_flange(q: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    for (a, d, alpha), th in zip(DH, q, strict=True):
        ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(th), math.sin(th)
        T = T @ np.array(
            [[ct, -st, 0, a], [st * ca, ct * ca, -sa, -d * sa], [st * sa, ct * sa, ca, d * ca], [0, 0, 0, 1]]
        )
    return T @ np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, D_FLANGE], [0, 0, 0, 1.0]])


def test_kinematics_equal_published_dh_table(fr3, configs):
    for q in configs:
        p, R, _ = fr3.reference_flange(q)
        T = _dh_flange(q)
        np.testing.assert_allclose(p, T[:3, 3], atol=1e-12)
        np.testing.assert_allclose(R, T[:3, :3], atol=1e-12)


def test_limits_equal_published_table(pin_fr3):
    m, _ = pin_fr3
    np.testing.assert_array_equal(m.lowerPositionLimit, Q_MIN)
    np.testing.assert_array_equal(m.upperPositionLimit, Q_MAX)
    np.testing.assert_array_equal(m.velocityLimit, DQ_MAX)
    np.testing.assert_array_equal(m.effortLimit, TAU_MAX)
    assert np.all(np.array(Q_MIN) > URDF_Q_MIN) and np.all(np.array(Q_MAX) < URDF_Q_MAX)


def test_inertials_equal_franka_description(pin_fr3):
    m, _ = pin_fr3
    # Pinocchio lumps the fixed base into the universe; links 1..7 are its bodies 1..7
    np.testing.assert_allclose([m.inertias[i].mass for i in range(1, 8)], MASSES[1:], atol=1e-12)
    root = ET.parse(load_robot_spec("fr3").urdf).getroot()
    assert float(root.find("link/inertial/mass").get("value")) == MASSES[0]
    assert sum(MASSES[1:]) == pytest.approx(15.495, abs=1e-3)


# -- Pinocchio against MuJoCo ------------------------------------------------------------------
def _mj(m: mujoco.MjModel, d: mujoco.MjData, q: np.ndarray, site: str):
    d.qpos[:] = q
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    sid = m.site(site).id
    M = np.zeros((7, 7))
    mujoco.mj_fullM(m, d, M)
    jp, jr = np.zeros((3, 7)), np.zeros((3, 7))
    mujoco.mj_jacSite(m, d, jp, jr, sid)
    return d.site_xpos[sid].copy(), d.site_xmat[sid].reshape(3, 3).copy(), np.vstack([jp, jr]), M, d.qfrc_bias.copy()


def test_pinocchio_equals_mujoco_on_the_urdf_itself(pin_fr3, configs):
    m_pin, d_pin = pin_fr3
    m = _mj_own_compile(0.195)
    d = mujoco.MjData(m)
    fid = m_pin.getFrameId("fr3_link8")
    for q in configs:
        p, R, _J, M, g = _mj(m, d, q, "flange")
        pin.framesForwardKinematics(m_pin, d_pin, q)
        np.testing.assert_allclose(d_pin.oMf[fid].translation, p, atol=1e-9)
        np.testing.assert_allclose(d_pin.oMf[fid].rotation, R, atol=1e-9)
        Mu = np.triu(pin.crba(m_pin, d_pin, q))  # RobotModel set the model's armature: CRBA includes it
        np.testing.assert_allclose(Mu + np.triu(Mu, 1).T, M, atol=1e-8)
        np.testing.assert_allclose(pin.computeGeneralizedGravity(m_pin, d_pin, q), g, atol=1e-8)
    np.testing.assert_allclose(m_pin.armature, 0.195)


def test_robot_model_equals_pliant_scene(fr3, configs):
    m = build_robot_model(robot="fr3")
    d = mujoco.MjData(m)
    np.testing.assert_allclose(m.dof_armature, 0.195)
    np.testing.assert_allclose(m.actuator_ctrlrange[:, 1], TAU_MAX)
    for q in configs:
        p, R, J, M, g = _mj(m, d, q, FLANGE_SITE)
        kin = fr3.update(q, np.zeros(7))
        np.testing.assert_allclose(kin.p, p, atol=1e-9)
        np.testing.assert_allclose(kin.R, R, atol=1e-9)
        np.testing.assert_allclose(kin.J, J, atol=1e-8)
        np.testing.assert_allclose(kin.M, M, atol=1e-8)
        np.testing.assert_allclose(kin.g, g, atol=1e-8)


# -- pliant's numba kinematics -----------------------------------------------------------------
def _fd(fun, q, h=1e-6):
    cols = []
    for k in range(q.size):
        e = np.zeros_like(q)
        e[k] = h
        cols.append((fun(q + e) - fun(q - e)) / (2 * h))
    return np.stack(cols, axis=-1)


def test_flange_and_capsule_jacobians_equal_finite_differences(fr3, configs):
    zero = np.zeros(7)
    for q in configs[:30]:
        kin = fr3.update(q, zero)
        np.testing.assert_allclose(kin.J[:3], _fd(lambda x: fr3.update(x, zero).p, q), atol=1e-6)
        Jw = np.empty((3, 7))
        for k in range(7):
            e = np.zeros(7)
            e[k] = 1e-6
            dR = fr3.update(q + e, zero).R @ fr3.update(q - e, zero).R.T
            Jw[:, k] = np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]]) / 4e-6
        np.testing.assert_allclose(kin.J[3:], Jw, atol=1e-6)
        np.testing.assert_allclose(kin.capsules.J_A, _fd(lambda x: fr3.update(x, zero).capsules.A, q), atol=1e-6)
        np.testing.assert_allclose(kin.capsules.J_B, _fd(lambda x: fr3.update(x, zero).capsules.B, q), atol=1e-6)


def test_kernel_equals_pinocchio_frames(fr3, configs):
    zero = np.zeros(7)
    for q in configs[:50]:
        kin = fr3.update(q, zero)
        p, R, J = fr3.reference_flange(q)
        np.testing.assert_allclose(kin.p, p, atol=1e-12)
        np.testing.assert_allclose(kin.R, R, atol=1e-12)
        np.testing.assert_allclose(kin.J, J, atol=1e-12)
        for i, cap in enumerate(fr3.description.capsules):
            np.testing.assert_allclose(
                kin.capsules.J_A[i], fr3.reference_point_jacobian(q, cap.link_index, cap.a), atol=1e-12
            )
            np.testing.assert_allclose(
                kin.capsules.J_B[i], fr3.reference_point_jacobian(q, cap.link_index, cap.b), atol=1e-12
            )


# -- the capsule cover -------------------------------------------------------------------------
def _link_poses(m, d, q):
    """World pose (R, p) of links 0..7 (Pinocchio joint k moves link k)."""
    pin.forwardKinematics(m, d, q)
    return [(np.eye(3), np.zeros(3))] + [(d.oMi[k].rotation.copy(), d.oMi[k].translation.copy()) for k in range(1, 8)]


def _seg_dist(P, A, B):
    AB = B - A
    t = np.clip(((P - A) @ AB) / max(float(AB @ AB), 1e-300), 0.0, 1.0)
    return np.linalg.norm(P - (A + t[..., None] * AB), axis=-1)


def _cover_depth(fr3, poses, P):
    """How far each world point P (k, 3) lies inside the cover: max over capsules of (radius - distance) [m]."""
    depth = np.full(len(P), -np.inf)
    for c in fr3.description.capsules:
        R, p = poses[c.link_index]
        depth = np.maximum(depth, c.radius - _seg_dist(P, R @ c.a + p, R @ c.b + p))
    return depth


def _capsule_surface(a, b, r, caps=True, n=24):
    a, b = np.asarray(a, float), np.asarray(b, float)
    axis = (b - a) / np.linalg.norm(b - a)
    u = np.cross(axis, [1.0, 0, 0] if abs(axis[0]) < 0.9 else [0, 1.0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v
    pts = [c + r * ring for c in np.linspace(a, b, 8)]
    if caps:
        for c, s in ((a, -1.0), (b, 1.0)):
            for el in np.linspace(0.2, np.pi / 2, 5):
                pts.append(c + r * (np.cos(el) * ring + s * np.sin(el) * axis))
    return np.concatenate(pts)


def test_cover_encloses_franka_self_collision_volumes(fr3, pin_fr3, configs):
    m, d = pin_fr3
    local = {k: np.concatenate([_capsule_surface(a, b, r) for a, b, r in v]) for k, v in FRANKA_SC.items()}
    for q in configs[:60]:
        poses = _link_poses(m, d, q)
        for k, pts in local.items():
            R, p = poses[k]
            depth = _cover_depth(fr3, poses, pts @ R.T + p)
            assert depth.min() >= MARGIN - 1e-12, f"link {k}: a surface point {depth.min():.4f} m inside the cover"


def test_joint_origins_and_link_segments_inside_the_cover(fr3, pin_fr3, configs):
    """The segment between consecutive joint origins (and to the flange) lies inside the cover, in any pose."""
    m, d = pin_fr3
    flange = m.getFrameId("fr3_link8")
    for q in configs[:60]:
        poses = _link_poses(m, d, q)
        pin.updateFramePlacements(m, d)
        origins = [poses[k][1] for k in range(1, 8)] + [d.oMf[flange].translation]
        pts = np.concatenate([np.linspace(a, b, 20) for a, b in itertools.pairwise(origins)])
        assert _cover_depth(fr3, poses, pts).min() >= MARGIN


def test_each_joint_origin_lies_in_a_capsule_of_its_two_links(fr3):
    """Joint k's origin is fixed in links k-1 and k: some capsule of those links holds it (pose-independent)."""
    zero = np.zeros(7)
    origins = np.vstack([fr3.joint_origins(zero)[:7]])
    kin = fr3.update(zero, zero)
    for k in range(2, 8):  # joint 1's origin is joint 2's (links 0 and 1 carry no capsule)
        held = [
            c.radius - _seg_dist(origins[k - 1], kin.capsules.A[i], kin.capsules.B[i])
            for i, c in enumerate(fr3.description.capsules)
            if c.link_index in (k - 1, k)
        ]
        assert max(held) >= MARGIN, f"joint {k} origin outside the capsules of links {k - 1}, {k}"


def test_capsule_radii_and_weights_plausible(fr3):
    caps = fr3.description.capsules
    assert all(0.04 <= c.radius <= 0.15 for c in caps)
    # every moving link but link 1 carries a capsule (link 1 only spins about its axis: the paper's rule)
    assert {c.link_index for c in caps} == set(range(2, 8))
    assert [c.weight for c in caps if c.link_index <= 2] == [1, 1]  # the paper: 1 at the shoulder, 2 elsewhere
    assert all(c.weight == 2 for c in caps if c.link_index > 2)


def test_self_collision_pairs_hand_and_forearm_against_the_shoulder(fr3, configs):
    names = [c.name for c in fr3.description.capsules]
    link = {i + 1: c.link_index for i, c in enumerate(fr3.description.capsules)}
    pairs = fr3.description.self_pairs
    assert pairs
    for i, j in pairs:
        assert link[i] <= 2 and link[j] >= 5, f"pair {names[i - 1]}, {names[j - 1]} is not shoulder vs forearm/hand"
    kin = fr3.update(fr3.description.start_q, np.zeros(7))
    caps = fr3.description.capsules
    apart = []
    for q in configs:
        k = fr3.update(q, np.zeros(7))
        apart.append([_capsule_gap(k, caps, i - 1, j - 1) for i, j in pairs])
    # no pair is a permanent overlap: each comes apart by > 0.2 m somewhere in the joint range
    apart_arr = np.array(apart)
    assert np.all(apart_arr.max(axis=0) > 0.2)
    for i, j in pairs:
        assert _capsule_gap(kin, caps, i - 1, j - 1) > 0.1  # clear at the start


def _capsule_gap(kin, caps, i, j):
    """Surface distance between capsules i and j [m] (sampled segment-segment distance)."""
    Ai, Bi, Aj, Bj = kin.capsules.A[i], kin.capsules.B[i], kin.capsules.A[j], kin.capsules.B[j]
    P = np.linspace(Ai, Bi, 60)
    return float(_seg_dist(P, Aj, Bj).min()) - caps[i].radius - caps[j].radius


# -- the start configuration ---------------------------------------------------------------------
def test_start_configuration_is_well_conditioned(fr3, pin_fr3):
    q0 = fr3.description.start_q
    assert np.all(q0 - np.array(Q_MIN) >= 0.1) and np.all(np.array(Q_MAX) - q0 >= 0.1)
    kin = fr3.update(q0, np.zeros(7))
    assert math.sqrt(np.linalg.det(kin.J @ kin.J.T)) > 0.05
    assert np.linalg.svd(kin.J, compute_uv=False)[-1] > 0.15
    assert kin.p[2] > 0.2
    assert (
        np.min(kin.capsules.A[:, 2] - kin.capsules.radius) > 0.03
        and np.min(kin.capsules.B[:, 2] - kin.capsules.radius) > 0.03
    )
    # the null vector swivels the elbow (not a wrist counter-rotation): the J4 origin moves >= 5 cm per unit
    z = np.linalg.svd(kin.J)[2][-1]
    m, d = pin_fr3
    pin.computeJointJacobians(m, d, q0)
    J4 = pin.getJointJacobian(m, d, 4, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
    assert np.linalg.norm(J4 @ z) > 0.05
