"""A random 7-joint serial chain with exact capsule-endpoint Jacobians (numpy only, independent of robot/)."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.geometry.distances import capsule_capsule, capsule_sphere
from pliant.geometry.obstacles import Obstacles
from pliant.robot.kinematics import CapsuleCover, Kinematics

WEIGHTS = np.array([1.0, 1.0, 2.0, 2.0, 2.0, 2.0])
#: iiwa-like joint velocity limits [rad/s] (docs/algorithm.md §2.2).
VEL_LIMITS = np.array([1.4835, 1.4835, 1.7453, 1.3090, 2.2689, 2.3562, 2.3562])


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


class RandomChain:
    """Joint k (1..7) sits at ``o_k = p_{k-1} + R_{k-1} offset_k`` and turns about ``z_k = R_{k-1} axis_k``.

    Capsule on link L (2..7) runs from ``o_L`` to ``o_{L+1}`` (``o_8`` = flange), both fixed in link L,
    so its point Jacobian has columns ``z_j x (P - o_j)`` for ``j <= L`` (docs/algorithm.md §1.4).
    """

    def __init__(self, seed: int) -> None:
        rng = np.random.default_rng(seed)
        self.offsets = rng.normal(0.0, 0.12, (8, 3)) + np.array([0.0, 0.0, 0.2])
        self.offsets[0] = [0.0, 0.0, 0.3]
        axes = rng.normal(size=(7, 3))
        self.axes = axes / np.linalg.norm(axes, axis=1)[:, None]
        self.radius = rng.uniform(0.05, 0.12, 6)

    def frames(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint origins o_1..o_8 (8, 3), world axes z_1..z_7 (7, 3), flange rotation."""
        p, R = np.zeros(3), np.eye(3)
        o, z = np.zeros((8, 3)), np.zeros((7, 3))
        for k in range(7):
            o[k] = p + R @ self.offsets[k]
            z[k] = R @ self.axes[k]
            R = R @ _rot(self.axes[k], q[k])
            p = o[k]
        o[7] = p + R @ self.offsets[7]
        return o, z, R

    def point_jacobian(self, o: np.ndarray, z: np.ndarray, point: np.ndarray, link: int) -> np.ndarray:
        """Linear Jacobian (3, 7) of a point fixed in ``link`` (1-based)."""
        jac = np.zeros((3, 7))
        for j in range(link):
            jac[:, j] = np.cross(z[j], point - o[j])
        return jac

    def kin(self, q: np.ndarray, dq: np.ndarray | None = None) -> Kinematics:
        q = np.asarray(q, float)
        o, z, R = self.frames(q)
        A, B = o[1:7].copy(), o[2:8].copy()
        JA = np.stack([self.point_jacobian(o, z, A[i], i + 2) for i in range(6)])
        JB = np.stack([self.point_jacobian(o, z, B[i], i + 2) for i in range(6)])
        J = np.zeros((6, 7))
        J[:3] = self.point_jacobian(o, z, o[7], 7)
        J[3:] = z.T
        caps = CapsuleCover(A, B, JA, JB, self.radius.copy(), WEIGHTS.copy())
        n = 7
        return Kinematics(
            q=q,
            dq=np.zeros(n) if dq is None else dq,
            p=o[7].copy(),
            Q=np.array([1.0, 0, 0, 0]),
            R=R,
            J=J,
            M=np.eye(n),
            g=np.zeros(n),
            origins=o,
            capsules=caps,
        )


def clear_scene(chain: RandomChain, q: np.ndarray, n_spheres: int, rng: np.random.Generator) -> Obstacles:
    """Spheres and a limb capsule near the arm but clear of it (most within ρ), a workbench under the base."""
    caps = chain.kin(q).capsules
    pick = rng.integers(0, 6, 400)
    base = caps.A[pick] + rng.uniform(0, 1, (400, 1)) * (caps.B[pick] - caps.A[pick])
    centres = base + rng.normal(0.0, 0.3, (400, 3))
    radii = rng.uniform(0.03, 0.1, 400)
    clear = capsule_sphere(caps.A, caps.B, caps.radius, centres, radii).distance.min(axis=0) > 0.01
    centres, radii = centres[clear][:n_spheres], radii[clear][:n_spheres]
    assert centres.shape[0] == n_spheres
    for _ in range(100):
        limb_a = caps.B[2] + rng.normal(0, 0.3, 3)
        limb_b = limb_a + rng.normal(0, 0.2, 3)
        if capsule_capsule(caps.A, caps.B, caps.radius, [limb_a], [limb_b], [0.05]).distance.min() > 0.01:
            break
    return Obstacles(
        sphere_centers=centres,
        sphere_radii=radii,
        plane_points=[[0.0, 0.0, caps.A.min(axis=0)[2] - 0.15]],
        plane_normals=[[0.0, 0.0, 1.0]],
        plane_influence=[0.3],
        capsule_A=[limb_a],
        capsule_B=[limb_b],
        capsule_radii=[0.05],
    )


@pytest.fixture
def chain() -> RandomChain:
    return RandomChain(7)


@pytest.fixture
def vel_limits() -> np.ndarray:
    return VEL_LIMITS.copy()
