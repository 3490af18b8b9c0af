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
    """A hand (75 N/mm) pressed 5 mm into the side of capsule C3: normal force = spring force at equilibrium."""
    cell = build_cell([SphereBody("hand", 0.05, region=HAND)])
    plant = cell.make_plant(0.001, Q_START)
    caps = robot.update(Q_START, np.zeros(7)).capsules
    mid = 0.5 * (caps.A[2] + caps.B[2])
    anchor = mid + np.array([0.0, caps.radius[2] + 0.05 - 0.005, 0.0])  # 5 mm closer than touching
    wrong = np.array([[9.0, 9.0, 9.0]])  # the truth row of a physical body is its anchor's target only
    cell.ground_truth.place(plant, anchor[None, :])
    _hold(plant, Q_START, 400)
    out = cell.ground_truth.measure(plant, Obstacles().with_spheres(wrong, [0.05]))
    body = plant.data.xpos[cell.physical[0].body_id]
    np.testing.assert_array_equal(out["obstacle_centers"][0], body)
    spring = stiffness(HAND) * abs(body[1] - anchor[1])  # horizontal spring force on the hand [N]
    assert spring > 50.0  # it does press
    assert out["contact_force"][0] == pytest.approx(spring, rel=0.05)
    assert out["true_clearance"].min() < 0.0 < out["true_clearance"].max()  # penetrates C3 only
