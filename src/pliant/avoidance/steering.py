"""End-effector-only obstacle avoidance: the classic DMP steering term of Hoffmann et al. (2009), a baseline.

Hoffmann, Pastor, Park and Schaal, "Biologically-inspired dynamical systems for movement generation: automatic
real-time goal adaptation and obstacle avoidance", ICRA 2009, eqs. 7-8: an acceleration coupling of the DMP's
transformation system that turns the *reference* velocity away from each obstacle,

    τ ż = α_z (β_z e − z − c_e e_p) + S F_P(x) + p,     p = Σ_j γ R_j z φ_j exp(−β φ_j),

with ``z`` the scaled velocity (``τ ẏ`` without the paper's obstacle velocity), ``φ_j`` the angle between ``z`` and
the direction ``d_j`` from the reference point ``y`` to obstacle ``j``, and ``R_j`` the rotation by +90° about
``d_j × z`` (it turns ``z`` away from ``d_j``). γ = 1000 and β = 20/π are the paper's values. Only the reference
point (the flange) avoids anything: the rest of the arm and the nullspace are ignored, which is what the comparison
with the full-body scheme is about.

Departures, both so that the baseline can run the same cells as the full-body scheme: an obstacle counts only while
its surface is within ``influence`` of the point (the classic term has no distance at all, so a sphere 5 m away
would steer as hard as one 5 cm away); and ``d_j`` points to the nearest point of a capsule's axis (the classic term
is for point obstacles). Planes and boxes are ignored.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pliant._types import FloatArray
from pliant.errors import ConfigError
from pliant.geometry.obstacles import Obstacles


@dataclass(frozen=True)
class SteeringParams:
    """Parameters of the steering term.

    Attributes:
        gamma: Gain γ [-] (Hoffmann 2009: 1000).
        beta: Angular decay β [1/rad] (Hoffmann 2009: 20/π).
        influence: Surface distance [m] below which an obstacle steers (0.38: the full-body scheme's ρ).
    """

    gamma: float = 1000.0
    beta: float = 20.0 / math.pi
    influence: float = 0.38

    def __post_init__(self) -> None:
        for name in ("gamma", "beta", "influence"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f"SteeringParams.{name}: expected a finite value > 0, got {value}")


def _nearest_on_segment(y: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    ab = b - a
    den = float(ab @ ab)
    s = 0.0 if den < 1e-18 else min(max(float((y - a) @ ab) / den, 0.0), 1.0)
    return a + s * ab


def _targets(y: FloatArray, obstacles: Obstacles, influence: float) -> list[FloatArray]:
    """The points ``o_j`` of the obstacles within ``influence`` of ``y`` (finite rows only)."""
    out = []
    for c, r in zip(obstacles.sphere_centers, obstacles.sphere_radii, strict=False):
        if np.all(np.isfinite(c)) and math.isfinite(r) and float(np.linalg.norm(c - y)) - r < influence:
            out.append(np.asarray(c, dtype=float))
    for a, b, r in zip(obstacles.capsule_A, obstacles.capsule_B, obstacles.capsule_radii, strict=False):
        if np.all(np.isfinite(a)) and np.all(np.isfinite(b)) and math.isfinite(r):
            o = _nearest_on_segment(y, np.asarray(a, dtype=float), np.asarray(b, dtype=float))
            if float(np.linalg.norm(o - y)) - r < influence:
                out.append(o)
    return out


def steering_acceleration(
    y: FloatArray, z: FloatArray, obstacles: Obstacles | None, params: SteeringParams
) -> FloatArray:
    """The coupling ``p`` (3,) [m] of the module docstring at reference point ``y`` [m] with scaled velocity ``z``
    [m] (``τ ẏ``); zeros without obstacles in range or when ``z`` is zero (the term only turns a motion)."""
    p = np.zeros(3)
    speed = float(np.linalg.norm(z))
    if obstacles is None or speed < 1e-9:
        return p
    for o in _targets(np.asarray(y, dtype=float), obstacles, params.influence):
        d = o - y
        dist = float(np.linalg.norm(d))
        axis = np.cross(d, z)
        norm_axis = float(np.linalg.norm(axis))
        if dist < 1e-9 or norm_axis < 1e-12:  # at the obstacle, or heading straight at or away from it
            continue
        phi = math.acos(min(max(float(d @ z) / (dist * speed), -1.0), 1.0))
        turned = np.cross(axis / norm_axis, z)  # R z: z rotated by +90° about d × z (away from d)
        p += params.gamma * turned * phi * math.exp(-params.beta * phi)
    return p
