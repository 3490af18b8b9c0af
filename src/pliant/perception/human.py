"""A scripted human co-worker: a kinematic skeleton covered by 17 spheres, each with an ISO/TS 15066 region.

Script (all phases continuous in position and velocity):

1. **idle** at ``start`` until ``t_enter``;
2. **walk** to ``work_position`` along a straight line with a min-jerk speed profile (peak ``walk_speed``),
   a stiff-legged gait locked to the distance travelled (an integer number of steps, so the legs close at the
   end) with the pelvis dropping so the stance ankle keeps its height, and counter-swinging arms;
3. **reach** after ``reach_pause``: the working hand moves on a straight min-jerk line to ``reach_target``
   (peak ``reach_speed``) while the upper body leans forward about the pelvis just as far as the target needs;
   the elbow follows from two-link inverse kinematics;
4. **work**: the hand oscillates around the target, ``½A(1 − cos 2πf(t − t_work))`` along ``work_direction``.

The body frame has x forward (``heading``), y to the worker's left and z up from the floor. The construction
samples the whole script and raises :class:`ConfigError` if any sphere centre would exceed ``max_body_speed``
(1.6 m/s, the ISO 13855 walking speed) or, for the hands, ``max_hand_speed`` (2.0 m/s).

The skeleton geometry (joints, spheres, lengths, lean and arm IK) is in :mod:`pliant.perception.skeleton`,
the sphere table's interpolation in :mod:`pliant.perception.hermite`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant._validate import as_array
from pliant.body.iso15066 import BodyRegion, effective_mass, stiffness
from pliant.errors import ConfigError
from pliant.perception.hermite import HermiteTable
from pliant.perception.motion import min_jerk
from pliant.perception.skeleton import (
    ARM_SWING,
    ELBOW_POLE,
    FOREARM,
    JOINT_INDEX,
    JOINTS,
    LEG_SWING,
    REST_HAND,
    SHANK,
    SPHERES,
    STEP,
    THIGH,
    UPPER,
    UPPER_ARM,
    WRIST_HAND,
    arm_ik,
    lean_points,
    rot_yaw,
    solve_lean,
    standing_template,
)

__all__ = ["JOINTS", "HumanWorker"]


_H = 1e-6  # central-difference step of the sphere velocities [s] (small: the work onset is only C1)
_KNOT = 2e-3  # knot spacing of the sphere table [s]


@dataclass(frozen=True)
class HumanWorker:
    """A human co-worker who walks in, reaches toward a target with one hand and works there.

    Attributes:
        start: Floor position (x, y) where the worker stands at first [m].
        work_position: Floor position (x, y) of the pelvis while working [m].
        reach_target: Point the working hand reaches to [m], (3,).
        heading: Direction the worker faces [rad] (yaw about +z); None = from ``work_position`` toward
            ``reach_target``.
        arm: The working arm, ``"right"`` or ``"left"``.
        t_enter: Time the walk starts [s].
        walk_speed: Peak pelvis speed of the walk [m/s] (> 0).
        reach_pause: Pause between arriving and reaching [s] (≥ 0).
        reach_speed: Peak hand speed of the reach [m/s] (> 0).
        work_amplitude: Peak-to-peak hand oscillation while working [m] (≥ 0).
        work_frequency: Oscillation frequency [Hz] (> 0).
        work_direction: Oscillation direction in the world [m], (3,); None = the worker's lateral axis.
        stature: Body height [m] (1.4-2.1); every length and radius scales with it.
        max_body_speed: Checked bound on every non-hand sphere speed [m/s].
        max_hand_speed: Checked bound on the hand sphere speeds [m/s].
    """

    start: FloatArray
    work_position: FloatArray
    reach_target: FloatArray
    heading: float | None = None
    arm: Literal["right", "left"] = "right"
    t_enter: float = 0.0
    walk_speed: float = 1.0
    reach_pause: float = 0.3
    reach_speed: float = 1.5
    work_amplitude: float = 0.03
    work_frequency: float = 1.0
    work_direction: FloatArray | None = None
    stature: float = 1.75
    max_body_speed: float = 1.6
    max_hand_speed: float = 2.0
    _p: dict = field(init=False, repr=False, compare=False)

    # -- construction ---------------------------------------------------------------------------
    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "start", as_array(self.start, (2,), "start"))
        set_(self, "work_position", as_array(self.work_position, (2,), "work_position"))
        set_(self, "reach_target", as_array(self.reach_target, (3,), "reach_target"))
        if self.arm not in ("right", "left"):
            raise ConfigError(f"arm: expected 'right' or 'left', got {self.arm!r}")
        for name, lo in (("walk_speed", 0.0), ("reach_speed", 0.0), ("work_frequency", 0.0)):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > lo):
                raise ConfigError(f"{name}: expected a finite value > 0, got {v!r}")
        for name in ("reach_pause", "work_amplitude"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v >= 0.0):
                raise ConfigError(f"{name}: expected a finite value >= 0, got {v!r}")
        if not math.isfinite(self.t_enter):
            raise ConfigError(f"t_enter: expected a finite time [s], got {self.t_enter!r}")
        if not (1.4 <= self.stature <= 2.1):
            raise ConfigError(f"stature: expected a body height in [1.4, 2.1] m, got {self.stature!r}")
        p = self._derive()
        set_(self, "_p", p)
        self._tabulate()
        self._check_speeds()

    def _derive(self) -> dict:
        k = self.stature / 1.75
        side = 1.0 if self.arm == "left" else -1.0
        work3 = np.array([*self.work_position, 0.0])
        if self.heading is None:
            d = self.reach_target[:2] - self.work_position
            if np.linalg.norm(d) < 1e-6:
                raise ConfigError("heading: reach_target is straight above work_position; give a heading [rad]")
            psi = math.atan2(d[1], d[0])
        else:
            psi = float(self.heading)
            if not math.isfinite(psi):
                raise ConfigError(f"heading: expected a finite yaw [rad], got {self.heading!r}")
        R = rot_yaw(psi)
        walk = self.work_position - self.start
        dist = float(np.linalg.norm(walk))
        w_dir = np.array([*(walk / dist), 0.0]) if dist > 1e-9 else np.array([math.cos(psi), math.sin(psi), 0.0])
        t_walk = 1.875 * dist / self.walk_speed  # min-jerk peak speed = 1.875 * mean speed
        n_steps = max(1, round(dist / (STEP * k)))
        template = standing_template(k)
        mirror = np.array([1.0, side, 1.0])
        rest_hand = np.array([REST_HAND * mirror * k, REST_HAND * np.array([1, -side, 1]) * k])  # work, other
        pole = np.array([ELBOW_POLE * mirror, ELBOW_POLE * np.array([1, -side, 1])])
        arm_s = "l" if side > 0 else "r"
        other_s = "r" if side > 0 else "l"
        sh_work = template[JOINT_INDEX["shoulder_" + arm_s]]
        target_b = R.T @ (self.reach_target - work3)
        reach_len = (UPPER_ARM + FOREARM + WRIST_HAND) * k
        lean = solve_lean(target_b, sh_work, template[JOINT_INDEX["pelvis"]], reach_len)
        rest_world = work3 + R @ (sh_work + rest_hand[0])
        hand_dist = float(np.linalg.norm(self.reach_target - rest_world))
        t_reach = max(1.875 * hand_dist / self.reach_speed, 0.05)
        if self.work_direction is None:
            work_dir_b = np.array([0.0, 1.0, 0.0])
        else:
            wd = as_array(self.work_direction, (3,), "work_direction")
            nw = float(np.linalg.norm(wd))
            if nw < 1e-12:
                raise ConfigError("work_direction: expected a non-zero vector, got zeros")
            work_dir_b = R.T @ (wd / nw)
        t_walk_end = self.t_enter + t_walk
        t_reach0 = t_walk_end + self.reach_pause
        return {
            "k": k,
            "R": R,
            "psi": psi,
            "dist": dist,
            "w_b": R.T @ w_dir,
            "t_walk": t_walk,
            "n_steps": n_steps,
            "template": template,
            "rest_hand": rest_hand,
            "pole": pole,
            "arm": (arm_s, other_s),
            "target_b": target_b,
            "lean": lean,
            "t_reach": t_reach,
            "t_walk_end": t_walk_end,
            "t_reach0": t_reach0,
            "t_work": t_reach0 + t_reach,
            "work_dir_b": work_dir_b,
            "reach_len": reach_len,
            "radii": np.array([r for _, _, r, _, _ in SPHERES]) * k,
            "ia": np.array([JOINT_INDEX[a] for *_, a, _ in SPHERES]),
            "ib": np.array([JOINT_INDEX[b] for *_, b in SPHERES]),
        }

    def _tabulate(self) -> None:
        p = self._p
        period = 1.0 / self.work_frequency
        # A knot exactly at t_work: the acceleration jumps there (reach ends, oscillation starts).
        n_before = math.ceil((p["t_work"] - self.t_enter) / _KNOT)
        t0 = p["t_work"] - n_before * _KNOT
        knots = t0 + _KNOT * np.arange(n_before + math.ceil(period / _KNOT) + 2)
        c, v = self.exact_spheres(knots)
        p["table"] = HermiteTable(t0, _KNOT, c, v, p["t_work"], period)
        p["knot_speeds"] = np.linalg.norm(v, axis=2)

    def _check_speeds(self) -> None:
        speed = self._p["knot_speeds"].max(axis=0)
        for i, (name, region, *_) in enumerate(SPHERES):
            lim = self.max_hand_speed if region is BodyRegion.HAND else self.max_body_speed
            if speed[i] > lim + 1e-9:
                raise ConfigError(
                    f"HumanWorker: sphere {name!r} reaches {speed[i]:.3f} m/s > {lim} m/s; lower walk_speed, "
                    "reach_speed or the work oscillation (or raise max_body_speed / max_hand_speed)"
                )

    # -- pose -----------------------------------------------------------------------------------
    def joints(self, t: ArrayLike) -> FloatArray:
        """World joint positions [m]: (J, 3) for a scalar ``t`` [s], (T, J, 3) for an array (see JOINTS)."""
        ta = np.asarray(t, dtype=np.float64)
        out = self._pose(np.atleast_1d(ta))
        return out[0] if ta.ndim == 0 else out

    def _pose(self, t: FloatArray) -> FloatArray:
        p = self._p
        T = t.shape[0]
        k, tmpl = p["k"], p["template"]
        if p["t_walk"] > 0.0:
            sw, _ = min_jerk((t - self.t_enter) / p["t_walk"])
        else:
            sw = (t >= self.t_enter).astype(np.float64)
        phi = math.pi * p["n_steps"] * sw
        th_leg = LEG_SWING * np.sin(phi)  # left leg forward for th_leg > 0
        th_arm = ARM_SWING * np.sin(phi)
        leg = (THIGH + SHANK) * k
        bob = leg * (1.0 - np.cos(th_leg))  # keeps the stance ankle at its standing height
        sr, _ = min_jerk((t - p["t_reach0"]) / p["t_reach"])
        lean = p["lean"] * sr
        tau = np.maximum(t - p["t_work"], 0.0)
        osc = 0.5 * self.work_amplitude * (1.0 - np.cos(2.0 * math.pi * self.work_frequency * tau))
        w_b = p["w_b"]
        down = np.array([0.0, 0.0, -1.0])
        J = np.empty((T, len(JOINTS), 3))
        drop = np.zeros((T, 3))
        drop[:, 2] = -bob
        J[:, JOINT_INDEX["pelvis"]] = tmpl[JOINT_INDEX["pelvis"]] + drop
        names = list(UPPER)
        idx = [JOINT_INDEX[n] for n in names]
        J[:, idx] = lean_points(np.broadcast_to(tmpl[idx], (T, len(idx), 3)), tmpl[JOINT_INDEX["pelvis"]], lean)
        J[:, idx] += drop[:, None, :]
        for s_, sign in (("l", 1.0), ("r", -1.0)):
            th = sign * th_leg
            d = np.sin(th)[:, None] * w_b + np.cos(th)[:, None] * down
            hip = tmpl[JOINT_INDEX["hip_" + s_]] + drop
            J[:, JOINT_INDEX["hip_" + s_]] = hip
            J[:, JOINT_INDEX["knee_" + s_]] = hip + THIGH * k * d
            J[:, JOINT_INDEX["ankle_" + s_]] = hip + leg * d
        # Arms: the working arm follows its hand path, the other hangs and swings from its shoulder.
        arm_s, other_s = p["arm"]
        for i, s_ in enumerate((arm_s, other_s)):
            sign = 1.0 if s_ == "l" else -1.0
            rest = p["rest_hand"][i]
            th = -sign * th_arm  # arms counter-swing the legs
            lr = abs(float(rest[2]))
            swung = rest * np.array([1.0, 1.0, 0.0]) + np.sin(th)[:, None] * lr * w_b
            swung[:, 2] = -lr * np.cos(th)
            sh = J[:, JOINT_INDEX["shoulder_" + s_]]
            if i == 0:
                sh0 = tmpl[JOINT_INDEX["shoulder_" + s_]]
                hand = sh0 + drop + swung
                hand += sr[:, None] * (p["target_b"] - (sh0 + rest))
                hand += osc[:, None] * p["work_dir_b"]
            else:
                hand = sh + swung
            elbow, wrist, hand = arm_ik(sh, hand, p["pole"][i], k)
            J[:, JOINT_INDEX["elbow_" + s_]] = elbow
            J[:, JOINT_INDEX["wrist_" + s_]] = wrist
            J[:, JOINT_INDEX["hand_" + s_]] = hand
        # Body frame -> world: yaw, then the pelvis floor position.
        xy = self.start + sw[:, None] * (self.work_position - self.start)
        world = J @ p["R"].T
        world[:, :, :2] += xy[:, None, :]
        return world

    def exact_spheres(self, t: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Sphere centres [m] and velocities [m/s] from the pose itself (T, S, 3) at times ``t`` (T,) [s].

        Velocities are central differences of the pose (step 1e-6 s; error < 1e-6 m/s). This is the reference
        :meth:`spheres` is tabulated from; it costs ~100 µs per call.
        """
        t1 = np.atleast_1d(np.asarray(t, dtype=np.float64))
        n = t1.shape[0]
        joints = self._pose(np.concatenate((t1, t1 - _H, t1 + _H)))
        ia, ib = self._p["ia"], self._p["ib"]
        c = 0.5 * (joints[:, ia] + joints[:, ib])
        return c[:n], (c[2 * n :] - c[n : 2 * n]) / (2.0 * _H)

    def spheres(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Sphere centres [m], radii [m] and centre velocities [m/s] at ``t`` [s].

        Shapes (S, 3), (S,), (S, 3) for a scalar ``t``; (T, S, 3), (S,), (T, S, 3) for an array of T times.
        Evaluated from a cubic Hermite table of :meth:`exact_spheres` (2 ms knots, error < 1e-9 m), so a call
        costs a few µs; the velocity is the exact derivative of the interpolated position.
        """
        radii = self._p["radii"]
        ta = np.asarray(t, dtype=np.float64)
        if ta.ndim == 0:
            c, v = self._p["table"].scalar(float(ta))
            return c, radii, v
        c, v = self._p["table"].array(np.atleast_1d(ta))
        return c, radii, v

    # -- data -----------------------------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        """Sphere names, in slot order."""
        return tuple(s[0] for s in SPHERES)

    @property
    def regions(self) -> tuple[BodyRegion, ...]:
        """ISO/TS 15066 body region of each sphere."""
        return tuple(s[1] for s in SPHERES)

    @property
    def radii(self) -> FloatArray:
        """Sphere radii [m], (S,)."""
        return self._p["radii"].copy()

    @property
    def effective_masses(self) -> FloatArray:
        """ISO/TS 15066 Table A.3 effective mass m_H of each sphere's region [kg], (S,)."""
        return np.array([effective_mass(r) for r in self.regions])

    @property
    def stiffnesses(self) -> FloatArray:
        """ISO/TS 15066 Table A.3 effective spring constant of each sphere's region [N/m], (S,)."""
        return np.array([stiffness(r) for r in self.regions])

    @property
    def n_spheres(self) -> int:
        return len(SPHERES)

    def sphere_index(self, name: str) -> int:
        """Slot of the sphere called ``name``."""
        for i, s in enumerate(SPHERES):
            if s[0] == name:
                return i
        raise ConfigError(f"sphere name: expected one of {', '.join(self.names)}; got {name!r}")

    @property
    def timeline(self) -> dict[str, float]:
        """Phase boundaries [s]: walk start/end, reach start, work start; and the lean used [rad]."""
        p = self._p
        return {
            "walk_start": self.t_enter,
            "walk_end": p["t_walk_end"],
            "reach_start": p["t_reach0"],
            "work_start": p["t_work"],
            "lean": p["lean"],
        }
