"""The human worker's kinematic skeleton: 19 joints, the 17 spheres that cover them, and its pure geometry.

Lengths are in metres at 1.75 m stature (callers scale them by ``stature / 1.75``); angles are in radians.
Everything here is in the body frame: x forward, y to the worker's left, z up from the floor. The helpers
are pure functions of their arguments: the yaw rotation to the world, the standing pose, the forward lean
of the upper body about the pelvis, the lean that brings a target within reach, and two-link arm IK.
"""

from __future__ import annotations

import math

import numpy as np

from pliant._types import FloatArray
from pliant.body.iso15066 import BodyRegion
from pliant.errors import ConfigError

JOINTS = (
    "pelvis",
    "abdomen",
    "chest",
    "neck",
    "head",
    "shoulder_l",
    "shoulder_r",
    "elbow_l",
    "elbow_r",
    "wrist_l",
    "wrist_r",
    "hand_l",
    "hand_r",
    "hip_l",
    "hip_r",
    "knee_l",
    "knee_r",
    "ankle_l",
    "ankle_r",
)
JOINT_INDEX = {n: i for i, n in enumerate(JOINTS)}

# (sphere name, ISO region, radius [m] at 1.75 m stature, joint a, joint b): centre = midpoint of a and b.
SPHERES = (
    ("head", BodyRegion.SKULL_FOREHEAD, 0.11, "head", "head"),
    ("neck", BodyRegion.NECK, 0.065, "neck", "neck"),
    ("chest", BodyRegion.CHEST, 0.15, "chest", "chest"),
    ("abdomen", BodyRegion.ABDOMEN, 0.14, "abdomen", "abdomen"),
    ("pelvis", BodyRegion.PELVIS, 0.15, "pelvis", "pelvis"),
    ("shoulder_l", BodyRegion.BACK_SHOULDERS, 0.075, "shoulder_l", "shoulder_l"),
    ("shoulder_r", BodyRegion.BACK_SHOULDERS, 0.075, "shoulder_r", "shoulder_r"),
    ("upper_arm_l", BodyRegion.UPPER_ARM, 0.065, "shoulder_l", "elbow_l"),
    ("upper_arm_r", BodyRegion.UPPER_ARM, 0.065, "shoulder_r", "elbow_r"),
    ("forearm_l", BodyRegion.LOWER_ARM, 0.055, "elbow_l", "wrist_l"),
    ("forearm_r", BodyRegion.LOWER_ARM, 0.055, "elbow_r", "wrist_r"),
    ("hand_l", BodyRegion.HAND, 0.06, "hand_l", "hand_l"),
    ("hand_r", BodyRegion.HAND, 0.06, "hand_r", "hand_r"),
    ("thigh_l", BodyRegion.THIGH, 0.09, "hip_l", "knee_l"),
    ("thigh_r", BodyRegion.THIGH, 0.09, "hip_r", "knee_r"),
    ("knee_l", BodyRegion.THIGH, 0.07, "knee_l", "knee_l"),
    ("knee_r", BodyRegion.THIGH, 0.07, "knee_r", "knee_r"),
)

# Anthropometry at 1.75 m stature [m] (rounded segment fractions of a standing adult), body frame.
PELVIS = np.array([0.0, 0.0, 0.95])
UPPER = {
    "abdomen": (0.0, 0.0, 1.10),
    "chest": (0.0, 0.0, 1.28),
    "neck": (0.0, 0.0, 1.50),
    "head": (0.0, 0.0, 1.63),
    "shoulder_l": (0.0, 0.19, 1.43),
    "shoulder_r": (0.0, -0.19, 1.43),
}
HIP_Y, HIP_Z = 0.09, 0.90
THIGH, SHANK = 0.44, 0.40
UPPER_ARM, FOREARM, WRIST_HAND = 0.30, 0.26, 0.08
REST_HAND = np.array([0.0, 0.04, -0.60])  # shoulder -> hand at rest (left arm; y mirrored for the right)
ELBOW_POLE = np.array([-0.3, 0.6, -1.0])  # elbows point back, out and down (left arm)
STEP = 0.70  # nominal step length [m]
LEG_SWING, ARM_SWING = 0.25, 0.20  # gait amplitudes [rad]
MAX_LEAN = 0.7  # [rad]


def rot_yaw(psi: float) -> FloatArray:
    """Rotation matrix (3, 3) about +z by ``psi`` [rad]: body frame -> world."""
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def standing_template(k: float) -> FloatArray:
    """Standing joint positions (J, 3) [m] in the body frame, scaled by ``k`` = stature / 1.75.

    Pelvis, upper body and hips only; the legs and arms are placed by the pose from these.
    """
    template = np.zeros((len(JOINTS), 3))
    template[JOINT_INDEX["pelvis"]] = PELVIS * k
    for n, xyz in UPPER.items():
        template[JOINT_INDEX[n]] = np.array(xyz) * k
    for s_, sign in (("l", 1.0), ("r", -1.0)):
        template[JOINT_INDEX["hip_" + s_]] = np.array([0.0, sign * HIP_Y, HIP_Z]) * k
    return template


def lean_points(pts: FloatArray, pivot: FloatArray, lean: FloatArray) -> FloatArray:
    """Rotate body-frame points (T, P, 3) forward about the body y axis through ``pivot`` by ``lean`` (T,)."""
    c, s = np.cos(lean)[:, None], np.sin(lean)[:, None]
    rel = pts - pivot
    out = np.empty_like(rel)
    out[..., 0] = rel[..., 0] * c + rel[..., 2] * s
    out[..., 1] = rel[..., 1]
    out[..., 2] = -rel[..., 0] * s + rel[..., 2] * c
    return out + pivot


def solve_lean(target_b: FloatArray, shoulder: FloatArray, pivot: FloatArray, reach_len: float) -> float:
    """Smallest forward lean [rad] that brings the target within 95 % of the arm's length (bisection)."""
    limit = 0.95 * reach_len

    def gap(lam: float) -> float:
        sh = lean_points(shoulder[None, None, :], pivot, np.array([lam]))[0, 0]
        return float(np.linalg.norm(target_b - sh)) - limit

    if float(np.linalg.norm(target_b - shoulder)) < 0.2 * reach_len:
        raise ConfigError(f"reach_target: too close to the shoulder (body frame {target_b})")
    if gap(0.0) <= 0.0:
        return 0.0
    if gap(MAX_LEAN) > 0.0:
        raise ConfigError(
            f"reach_target: out of reach from work_position even leaning {MAX_LEAN} rad "
            f"(body frame {np.round(target_b, 3)}); move the work position closer"
        )
    lo, hi = 0.0, MAX_LEAN
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap(mid) > 0.0 else (lo, mid)
    return hi


def arm_ik(
    shoulder: FloatArray, hand: FloatArray, pole: FloatArray, k: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Two-link arm: elbow and wrist for a hand target (T, 3); the hand is pulled in if out of reach."""
    l1, l2 = UPPER_ARM * k, (FOREARM + WRIST_HAND) * k
    v = hand - shoulder
    d = np.linalg.norm(v, axis=1)
    u = v / d[:, None]
    dc = np.clip(d, 0.2 * (l1 + l2), 0.98 * (l1 + l2))
    hand = shoulder + u * dc[:, None]
    a = (l1 * l1 - l2 * l2 + dc * dc) / (2.0 * dc)
    h = np.sqrt(np.maximum(l1 * l1 - a * a, 0.0))
    w = pole - (u @ pole)[:, None] * u
    w /= np.linalg.norm(w, axis=1)[:, None]
    elbow = shoulder + a[:, None] * u + h[:, None] * w
    wrist = elbow + (hand - elbow) * (FOREARM / (FOREARM + WRIST_HAND))
    return elbow, wrist, hand
