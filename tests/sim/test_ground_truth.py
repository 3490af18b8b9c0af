"""Ground truth: true clearances from MuJoCo's geoms agree with an independent (Pinocchio + numpy) reference, a
physical body is measured where its springs carried it, and a contact force balances the body's spring."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.body.iso15066 import BodyRegion, stiffness
from pliant.geometry.obstacles import Obstacles
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel
from pliant.sim.cell import SphereBody, build_cell
from pliant.sim.ground_truth import GroundTruth, _rows
from pliant.sim.scene import PlantOptions

HAND = BodyRegion.parse("hand")


def _segment_distance(p, A, B):
    """|p - closest point of each segment A[i] B[i]| (C,) [m] (numpy reference)."""
    ab = B - A
    t = np.clip(np.einsum("ij,ij->i", p - A, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    return np.linalg.norm(A + t[:, None] * ab - p, axis=1)


def _hold(plant, q0, steps, kp=3000.0, kd=100.0):
    """Hold the robot at q0 with gravity compensation and a stiff joint PD for ``steps`` control periods."""
    for _ in range(steps):
        s = plant.read()
        plant.send(plant.bias_torque() + kp * (q0 - s.q) - kd * s.dq)


@pytest.fixture(scope="module")
def robot():
    return RobotModel()


def test_true_clearance_matches_an_independent_capsule_model(robot):
    cell = build_cell([SphereBody("ball", 0.05), SphereBody("far", 0.1, detected=False)])
    plant = cell.make_plant(0.001, Q_START)
    centers = np.array([[0.45, 0.25, 0.55], [1.5, -1.0, 0.3]])
    truth = Obstacles.workbench().with_spheres(centers, [0.05, 0.1])
    cell.ground_truth.place(plant, centers)
    out = cell.ground_truth.measure(plant, truth)
    caps = robot.update(Q_START, np.zeros(7)).capsules
    radii = [0.05, 0.1]
    gaps = [_segment_distance(c, caps.A, caps.B) - caps.radius - r for c, r in zip(centers, radii, strict=True)]
    ref = np.stack(gaps)
    np.testing.assert_allclose(out["true_clearance"], ref.min(axis=0), atol=1e-9)
    np.testing.assert_allclose(out["obstacle_clearance"], ref.min(axis=1), atol=1e-9)
    assert out["table_clearance"] == pytest.approx(float((np.minimum(caps.A[:, 2], caps.B[:, 2]) - caps.radius).min()))
    np.testing.assert_array_equal(out["obstacle_centers"], centers)
    assert out["contact_force"].shape == (0,) and out["table_contact_force"] == 0.0
    # place() moved the mocap bodies: MuJoCo draws them where the truth is
    np.testing.assert_array_equal(plant.data.mocap_pos[[plant.mocap_index("ball"), plant.mocap_index("far")]], centers)
    assert set(out) == set(cell.ground_truth.channels)


def test_a_pressing_body_is_measured_where_it_is_and_its_contact_force_balances_its_spring(robot):
    """A hand (75 N/mm) pressed 10 mm into the side of capsule C3: normal force = hold spring force at equilibrium."""
    cell = build_cell([SphereBody("hand", 0.05, region=HAND)])
    plant = cell.make_plant(0.001, Q_START)
    caps = robot.update(Q_START, np.zeros(7)).capsules
    mid = 0.5 * (caps.A[2] + caps.B[2])
    anchor = mid + np.array([0.0, caps.radius[2] + 0.05 - 0.01, 0.0])  # 10 mm closer than touching
    wrong = np.array([[9.0, 9.0, 9.0]])  # the truth row of a physical body is its anchor's target only
    cell.ground_truth.place(plant, anchor[None, :])
    _hold(plant, Q_START, 400)
    out = cell.ground_truth.measure(plant, Obstacles().with_spheres(wrong, [0.05]))
    body = plant.data.xpos[cell.physical[0].body_id]
    np.testing.assert_array_equal(out["obstacle_centers"][0], body)
    hold = PlantOptions().body_hold_ratio * stiffness(HAND)  # the spring from the anchor to the hand [N/m]
    spring = hold * abs(body[1] - anchor[1])  # horizontal spring force on the hand [N]
    assert spring > 50.0  # it does press
    assert out["contact_force"][0] == pytest.approx(spring, rel=0.05)
    assert out["true_clearance"].min() < 0.0 < out["true_clearance"].max()  # penetrates C3 only


# -- capsule and box obstacles --------------------------------------------------------------------------
def _yaw(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _shape_cell():
    """A sphere, a bar across the forearm and a turned box beside it, in the column order box, sphere, bar."""
    from pliant.geometry.quaternion import rotmat_to_quat
    from pliant.sim.cell import BoxBody, CapsuleBody

    seg = np.array([0.0, 0.6, 0.2])
    rot = _yaw(0.4)
    cell = build_cell(
        [SphereBody("ball", 0.05)],
        capsules=[CapsuleBody("bar", 0.03, tuple(seg))],
        solids=[BoxBody("fixture", (0.1, 0.08, 0.15), tuple(rotmat_to_quat(rot)), detected=False)],
        columns=[("box", 0), ("sphere", 0), ("capsule", 0)],
    )
    mid = np.array([0.45, 0.05, 0.85])
    truth = Obstacles.workbench().with_spheres([[0.45, 0.3, 0.6]], [0.05])
    truth = truth.with_boxes([[0.55, -0.3, 0.15]], [rot], [[0.1, 0.08, 0.15]])
    truth = Obstacles(
        sphere_centers=truth.sphere_centers,
        sphere_radii=truth.sphere_radii,
        plane_points=truth.plane_points,
        plane_normals=truth.plane_normals,
        plane_influence=truth.plane_influence,
        capsule_A=[mid - seg / 2],
        capsule_B=[mid + seg / 2],
        capsule_radii=[0.03],
        box_centers=truth.box_centers,
        box_rotations=truth.box_rotations,
        box_half_extents=truth.box_half_extents,
    )
    return cell, truth


def test_capsule_and_box_clearances_match_pinocchio_capsules_and_mujoco_geom_distance(robot):
    import mujoco

    from pliant.geometry.box import capsule_box
    from pliant.geometry.distances import capsule_capsule

    cell, truth = _shape_cell()
    plant = cell.make_plant(0.001, Q_START)
    gt = cell.ground_truth
    gt.place(plant, truth.sphere_centers, None, truth)
    out = gt.measure(plant, truth)  # straight after place(): the geoms' poses come from the mocap state
    assert gt.channels["obstacle_clearance"] == (3,) and out["obstacle_clearance"].shape == (3,)
    # Independent: the controller's Pinocchio capsules against the truth rows.
    caps = robot.update(Q_START, np.zeros(7)).capsules
    d_box = capsule_box(caps.A, caps.B, caps.radius, truth.box_centers, truth.box_rotations, truth.box_half_extents)
    d_bar = capsule_capsule(caps.A, caps.B, caps.radius, truth.capsule_A, truth.capsule_B, truth.capsule_radii)
    d_ball = np.stack([_segment_distance(truth.sphere_centers[0], caps.A, caps.B) - caps.radius - 0.05], axis=1)
    ref = np.concatenate([d_box.distance, d_ball, d_bar.distance], axis=1)  # the cell's column order
    np.testing.assert_allclose(out["obstacle_clearance"], ref.min(axis=0), atol=1e-9)
    np.testing.assert_allclose(out["true_clearance"], ref.min(axis=1), atol=1e-9)
    # finite, apart, and well inside the 1 m search distance of mj_geomDistance below
    assert np.all(np.isfinite(out["obstacle_clearance"])) and 0.0 < out["obstacle_clearance"].min()
    assert out["obstacle_clearance"].max() < 0.5
    np.testing.assert_allclose(out["obstacle_centers"][0], truth.box_centers[0], atol=1e-12)
    np.testing.assert_allclose(out["obstacle_centers"][2], [0.45, 0.05, 0.85], atol=1e-12)
    assert np.isnan(out["obstacle_radii"][0]) and out["obstacle_radii"][2] == pytest.approx(0.03)
    # Independent again: MuJoCo's own geom distance between the robot's capsule geoms and the obstacle geoms.
    mujoco.mj_forward(plant.model, plant.data)
    m, d = plant.model, plant.data
    robot_geoms = [m.geom(f"capsule_{c.name}").id for c in cell_capsules()]
    for col, body in ((0, "fixture"), (2, "bar")):
        g = int(m.body_geomadr[m.body(body).id])
        best = min(mujoco.mj_geomDistance(m, d, r, g, 1.0, None) for r in robot_geoms)
        assert out["obstacle_clearance"][col] == pytest.approx(best, abs=1e-6)


def cell_capsules():
    from pliant.robot.description import RobotDescription

    return RobotDescription.load().capsules


def test_capsule_and_box_bodies_are_drawn_without_contact_in_their_colours():
    from pliant.sim.cell import SEEN_RGBA, UNSEEN_RGBA

    cell, _ = _shape_cell()
    m = cell.model
    for body, rgba in (("bar", SEEN_RGBA), ("fixture", UNSEEN_RGBA)):
        g = int(m.body_geomadr[m.body(body).id])
        assert m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0
        np.testing.assert_allclose(m.geom_rgba[g], rgba, atol=1e-6)
        assert m.body_mocapid[m.body(body).id] >= 0


def test_columns_must_name_every_row_once():
    from pliant.errors import ConfigError
    from pliant.sim.cell import CapsuleBody

    with pytest.raises(ConfigError, match="columns: expected each"):
        build_cell(
            [SphereBody("ball", 0.05)],
            capsules=[CapsuleBody("bar", 0.03, (0.0, 0.5, 0.0))],
            columns=[("sphere", 0), ("sphere", 0)],
        )


def test_place_writes_the_mocap_rows_through_the_plants_view_in_any_row_order():
    """Consecutive mocap rows are written as a slice, others by index: the same rows either way."""
    assert _rows(np.array([2, 3, 4])) == slice(2, 5)
    np.testing.assert_array_equal(_rows(np.array([4, 2])), [4, 2])
    assert isinstance(_rows(np.array([], dtype=np.intp)), np.ndarray)
    cell = build_cell([SphereBody("ball", 0.05), SphereBody("far", 0.1)])
    plant = cell.make_plant(0.001, Q_START)
    assert np.shares_memory(plant.mocap_pos, plant.data.mocap_pos)
    gt = cell.ground_truth
    names = [cell.model.geom(int(g)).name for g in gt._cap]
    centers = np.array([[0.45, 0.25, 0.55], [1.5, -1.0, 0.3]])
    for order in (["ball", "far"], ["far", "ball"]):
        swapped = GroundTruth(cell.model, names, order)
        swapped.place(plant, centers)
        rows = [plant.mocap_index(n) for n in order]
        np.testing.assert_array_equal(plant.data.mocap_pos[rows], centers)
