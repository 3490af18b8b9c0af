"""The robot's private matrix -> quaternion kernel (``robot._kernels.rotation_to_quaternion``, numba, per tick)
held against the geometry version (``geometry.quaternion.rotmat_to_quat``, numpy).

Convention (docs/algorithm.md §1.2): ``Q = [w, x, y, z]``, unit norm, ``w >= 0``. Both use Shepperd's method but
pick the pivot differently (the robot kernel: trace > 0 first; the geometry one: the largest pivot), so they agree
to round-off everywhere, and to the sign only up to ±Q where w = 0 (a half turn, where Q and -Q both have w = 0).
"""

from __future__ import annotations

import numpy as np
import pytest

from pliant.geometry.quaternion import quat_to_rotmat, rotmat_to_quat
from pliant.robot._kernels import rotation_to_quaternion


def _random_quats(rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _near_half_turns(rng: np.random.Generator, n: int) -> np.ndarray:
    """Rotations by pi - eps about random axes, eps from 1e-12 to 1e-2 (w = sin(eps/2) ~ 0), and exact half turns."""
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    eps = np.concatenate([np.zeros(n // 4), 10.0 ** rng.uniform(-12, -2, n - n // 4)])
    angle = np.pi - eps * rng.choice([-1.0, 1.0], n)
    return np.column_stack([np.cos(angle / 2), np.sin(angle / 2)[:, None] * axis])


def _kernel(R: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    rotation_to_quaternion(np.ascontiguousarray(R), out)
    return out


@pytest.mark.parametrize("kind", ["random", "near_half_turn", "axis_aligned"])
def test_robot_kernel_equals_geometry_rotmat_to_quat(kind: str) -> None:
    rng = np.random.default_rng(11)
    if kind == "random":
        quats = _random_quats(rng, 3000)
    elif kind == "near_half_turn":
        quats = _near_half_turns(rng, 3000)
    else:  # the 24 rotations that map axes to axes (every branch of Shepperd's method, exact half turns)
        mats = []
        for perm in ([0, 1, 2], [1, 2, 0], [2, 0, 1], [1, 0, 2], [0, 2, 1], [2, 1, 0]):
            for signs in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3):
                m = np.eye(3)[perm] * signs[:, None]
                if np.linalg.det(m) > 0:
                    mats.append(m)
        quats = rotmat_to_quat(np.array(mats))
        assert len(quats) == 24
    rots = quat_to_rotmat(quats)
    geo = rotmat_to_quat(rots)
    for R, q_in, g in zip(rots, quats, geo, strict=True):
        k = _kernel(R)
        assert abs(np.linalg.norm(k) - 1.0) < 1e-14
        assert k[0] >= 0.0 and g[0] >= 0.0  # the convention: w >= 0
        # same rotation: the kernel's quaternion reproduces R and equals the input up to sign
        np.testing.assert_allclose(quat_to_rotmat(k), R, atol=1e-13)
        assert min(np.abs(k - q_in).max(), np.abs(k + q_in).max()) < 1e-12
        if g[0] > 1e-9:  # away from the half turn the sign is fixed by w > 0: the two agree exactly
            np.testing.assert_allclose(k, g, atol=1e-12)
        else:  # w ~ 0: Q and -Q are the same rotation; each is valid
            assert min(np.abs(k - g).max(), np.abs(k + g).max()) < 1e-12
