"""Controller and safety parameters: the paper's Table I defaults and the measured departures (docs/decisions.md)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pliant._types import FloatArray
from pliant.errors import ConfigError

IMPEDANCE_MODES = ("pd_gravity", "ideal")
NULLSPACE_BASES = ("max", "unit")
#: Rules of ``SafetyParams.obstacle_inflation``.
OBSTACLE_INFLATIONS = ("uncertainty", "age")
OBSTACLE_SPLITS = ("paper", "nullspace_first")
OBSTACLE_COUPLINGS = ("full_body", "flange_steering")

#: Nullspace damping of the paper (Table I) [Nms/rad]; the default is 10 (see ``ControllerParams``).
PAPER_NULLSPACE_DAMPING = 1.0


def _vec6(value: object, name: str) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if arr.shape == ():
        arr = np.full(6, float(arr))
    if arr.shape != (6,) or not np.all(np.isfinite(arr)) or np.any(arr < 0.0):
        raise ConfigError(f"{name}: expected 6 finite values >= 0 ([translation x3, rotation x3]), got {value!r}")
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True)
class ControllerParams:
    """Gains of the compliant controller.

    Attributes:
        stiffness: Cartesian stiffness K_d, [N/m x3, Nm/rad x3] (paper Table I: 200, 100).
        damping: Cartesian damping D_d, [Ns/m x3, Nms/rad x3] (paper Table I: 35, 20).
        mode: ``"pd_gravity"`` (tau = g + J^T F, the paper's hardware: no inertia shaping) or ``"ideal"``
            (the exact eq. 5 with M_d = Lambda and feed-forward of the reference acceleration).
        nullspace_damping: D_N of eq. (7) [Nms/rad]. Default 10, not the paper's 1: with 0.5 Nms/rad joint
            friction, D_N = 1 realises only 48 % of the commanded nullspace velocity (docs/decisions.md).
        nullspace_basis: ``"max"`` (Z = z^T / z_k*, k* = argmax |z_k|, the paper's form) or ``"unit"``.
        use_nullspace: Add the nullspace torque tau_n.
        use_avoidance: Compute the avoidance signal (False: obstacles are ignored).
        singular_damping: Damping of Lambda's inverse in ``"ideal"`` mode when sigma_min(J) < 0.02.
        joint_limit_margin: Soft joint limits act this far inside each position limit [rad]; 0 turns them off
            (the paper has none; S1 drove joint 4 into its -120 deg stop without them, docs/decisions.md).
        joint_limit_stiffness: Spring of the soft joint limits [Nm/rad].
        joint_limit_damping: Damping of the soft joint limits on motion towards the limit [Nms/rad].
        velocity_limit_onset: Fraction of each joint's velocity limit past which the joint-velocity barrier brakes
            it (catalogue #11 asks |q_dot| <= 0.9 x the limit; docs/algorithm.md §7.8) [-], in [0, 1); 0 turns it
            off (the paper has none).
        velocity_limit_rate: Rate of the joint-velocity barrier [1/s]: past the onset a damping torque
            -rate M_kk (|q_dot_k| - onset q_dot_max,k) sign(q_dot_k), M_kk the joint's own inertia, so every joint is
            braked with the same time constant 1/rate.
        advance_tolerance: A movement of a task sequence ends when its phase has decayed and the *flange* is
            this close to the movement's (possibly moving) goal [m]. The DMP's own ``done`` looks at y, which
            the e_p coupling deliberately moves ahead of a moving goal to cancel the robot's lag.
        orientation_hysteresis: Band [rad] around a 180 deg orientation error in which the error keeps the
            branch it came from instead of flipping to the other shortest rotation (which would step the
            torque by ~2 K pi through J^T; safety catalogue #8). 0 gives the memoryless shortest path.
        discount_own_torques: The time scaling (eq. 4) ignores the part of e_p that the soft joint-limit torque
            explains (its flange force balanced by K_p, docs/algorithm.md §3.9): a robot held off its reference by
            our own joint limits is not a robot held by a contact, and must not freeze the task for good.
        obstacle_split: How the avoidance velocity q_dot_obs is divided: ``"paper"`` (eq. 6: all of J q_dot_obs
            to the DMP, the nullspace realises the rest) or ``"nullspace_first"`` (the nullspace delivers what it
            can of the barrier's metric rate within the avoidance's joint velocity bound [rad/s], the DMP only the
            remainder; docs/algorithm.md §5.6).
        obstacle_coupling: ``"full_body"`` (the paper: every capsule, the barrier of eqs. 11-14, nullspace
            avoidance) or ``"flange_steering"`` (a baseline: only the reference point avoids, by the classic DMP
            steering term of Hoffmann et al. 2009 in the transformation system; no full-body avoidance, no
            nullspace avoidance; :mod:`pliant.avoidance.steering`).
    """

    stiffness: FloatArray = field(default_factory=lambda: np.array([200.0, 200, 200, 100, 100, 100]))
    damping: FloatArray = field(default_factory=lambda: np.array([35.0, 35, 35, 20, 20, 20]))
    mode: str = "pd_gravity"
    nullspace_damping: float = 10.0
    nullspace_basis: str = "max"
    use_nullspace: bool = True
    use_avoidance: bool = True
    singular_damping: float = 1e-3
    joint_limit_margin: float = 0.15
    joint_limit_stiffness: float = 200.0
    joint_limit_damping: float = 10.0
    velocity_limit_onset: float = 0.8
    velocity_limit_rate: float = 100.0
    advance_tolerance: float = 0.002
    orientation_hysteresis: float = 0.1
    discount_own_torques: bool = True
    obstacle_split: str = "paper"
    obstacle_coupling: str = "full_body"

    def __post_init__(self) -> None:
        nonnegative = (
            "joint_limit_margin", "joint_limit_stiffness", "joint_limit_damping", "advance_tolerance",
            "velocity_limit_rate",
        )  # fmt: skip
        for name in (*nonnegative, "orientation_hysteresis"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ConfigError(f"{name}: expected a finite value >= 0, got {value}")
        if not (np.isfinite(self.velocity_limit_onset) and 0.0 <= self.velocity_limit_onset < 1.0):
            raise ConfigError(f"velocity_limit_onset: expected a fraction 0 <= f < 1, got {self.velocity_limit_onset}")
        if self.orientation_hysteresis >= np.pi / 2:
            raise ConfigError(f"orientation_hysteresis: expected < pi/2 rad, got {self.orientation_hysteresis}")
        object.__setattr__(self, "stiffness", _vec6(self.stiffness, "stiffness"))
        object.__setattr__(self, "damping", _vec6(self.damping, "damping"))
        if self.mode not in IMPEDANCE_MODES:
            raise ConfigError(f"mode: expected one of {IMPEDANCE_MODES}, got {self.mode!r}")
        if self.obstacle_split not in OBSTACLE_SPLITS:
            raise ConfigError(f"obstacle_split: expected one of {OBSTACLE_SPLITS}, got {self.obstacle_split!r}")
        if self.obstacle_coupling not in OBSTACLE_COUPLINGS:
            raise ConfigError(
                f"obstacle_coupling: expected one of {OBSTACLE_COUPLINGS}, got {self.obstacle_coupling!r}"
            )
        if self.nullspace_basis not in NULLSPACE_BASES:
            raise ConfigError(f"nullspace_basis: expected one of {NULLSPACE_BASES}, got {self.nullspace_basis!r}")
        if not np.isfinite(self.nullspace_damping) or self.nullspace_damping < 0.0:
            raise ConfigError(f"nullspace_damping: expected a finite value >= 0 Nms/rad, got {self.nullspace_damping}")
        if not np.isfinite(self.singular_damping) or self.singular_damping < 0.0:
            raise ConfigError(f"singular_damping: expected a finite value >= 0, got {self.singular_damping}")

    @classmethod
    def paper_literal(cls, **overrides: object) -> ControllerParams:
        """The paper's Table I values everywhere (D_N = 1), and none of our additions (soft joint limits,
        orientation hysteresis)."""
        base = {"nullspace_damping": PAPER_NULLSPACE_DAMPING, "joint_limit_margin": 0.0, "orientation_hysteresis": 0.0}
        return cls(**{**base, **overrides})  # type: ignore[arg-type]


@dataclass(frozen=True)
class SafetyParams:
    """Limits and fault policies of the safety layer (docs/algorithm.md §7).

    Attributes:
        torque_limit_fraction: Fraction of the joint torque limits that commands are clipped to (per joint).
        torque_rate_limit: Maximum |d tau / dt| per joint [Nm/s] (libfranka's 1000 Nm/s).
        obstacle_speed_bound: Speed assumed for an obstacle nobody sees [m/s]: with ``obstacle_inflation = "age"``
            its radius grows by this times its age; with ``"uncertainty"`` by this times its age beyond
            ``outage_after``.
        stale_timeout: Past this obstacle age [s] (the newest frame's) the DMP is paused until fresh data arrives.
        obstacle_inflation: How obstacles are grown for what the controller does not know: ``"uncertainty"`` (each
            radius and box half extent grows by ``min(inflation_sigmas * sigma, inflation_bound)``, sigma the
            estimator's predicted position std of the row, docs/algorithm.md §9.4) or ``"age"`` (by
            ``obstacle_speed_bound`` times the observation's age, §7.3; also the rule of a controller without an
            estimator).
        inflation_sigmas: The multiple k of the predicted position std sigma that obstacles grow by [-]. 2: the
            clearance error is the error's component along the line of closest approach (1-D), which 2 sigma covers
            on 97.7 % of the ticks; 3 slowed S3's resume after the push past its check with a 30 Hz, 1 cm sensor
            (docs/decisions.md).
        inflation_bound: The largest growth the ``"uncertainty"`` rule adds to a radius or half extent [m].
        outage_after: With ``"uncertainty"``: a newest frame older than this [s] is an outage, not latency, and
            every size grows by a further ``obstacle_speed_bound * (age - outage_after)`` (unbounded, as the age
            rule), so a body that starts moving while the sensor is silent is covered by the speed bound, not only
            by the constant-velocity model's sigma. 0.25 s: above the slowest latency of a real cell (150 ms) plus
            a 15 Hz frame period (67 ms); docs/algorithm.md §9.4.
        max_missed_cycles: Consecutive cycles with a lost packet or a repeated/backward timestamp that latch a fault.
        hold_damping: Joint damping while holding after a fault [Nms/rad].
        state_position_margin: A measured q this far beyond a position limit is implausible: fault [rad].
        state_velocity_factor: A measured |dq| above this multiple of the velocity limit is implausible: fault.
        obstacle_bound: An obstacle observation with a finite coordinate [m] or sphere speed [m/s] beyond this
            magnitude, or a radius or plane influence [m] above it, is rejected as a whole (a corrupt message, not
            a workcell; a witness point on such a segment carries ~1e-16 of it in round-off). docs/algorithm.md §7.3.
            A moving goal [m] or its velocity [m/s] beyond it is a malformed goal (a fault).
        max_obstacle_rows: An observation with more rows than this (spheres + planes + capsules + boxes) is rejected
            as a whole: the per-tick cost grows linearly (about 0.15 us per sphere row), and 10^4 rows would take
            ~0.1 s, a hundred 1 kHz cycles.
    """

    torque_limit_fraction: float = 1.0
    torque_rate_limit: float = 1000.0
    obstacle_speed_bound: float = 2.0
    stale_timeout: float = 0.5
    max_missed_cycles: int = 20
    hold_damping: float = 5.0
    state_position_margin: float = 0.2
    state_velocity_factor: float = 3.0
    obstacle_bound: float = 1000.0
    max_obstacle_rows: int = 2000
    obstacle_inflation: str = "uncertainty"
    inflation_sigmas: float = 2.0
    inflation_bound: float = 0.2
    outage_after: float = 0.25

    def __post_init__(self) -> None:
        if self.obstacle_inflation not in OBSTACLE_INFLATIONS:
            raise ConfigError(
                f"obstacle_inflation: expected one of {OBSTACLE_INFLATIONS}, got {self.obstacle_inflation!r}"
            )
        if not 0.0 < self.torque_limit_fraction <= 1.0:
            raise ConfigError(f"torque_limit_fraction: expected 0 < f <= 1, got {self.torque_limit_fraction}")
        for name in ("torque_rate_limit", "stale_timeout"):
            value = getattr(self, name)
            if not value > 0.0:
                raise ConfigError(f"{name}: expected a value > 0, got {value}")
        if not (self.obstacle_bound > 0.0 and np.isfinite(self.obstacle_bound)):
            raise ConfigError(f"obstacle_bound: expected a finite value > 0 m, got {self.obstacle_bound}")
        names = ("obstacle_speed_bound", "hold_damping", "state_position_margin", "state_velocity_factor")
        for name in (*names, "inflation_sigmas", "inflation_bound", "outage_after"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ConfigError(f"{name}: expected a finite value >= 0, got {value}")
        if int(self.max_obstacle_rows) != self.max_obstacle_rows or self.max_obstacle_rows < 1:
            raise ConfigError(f"max_obstacle_rows: expected an integer >= 1, got {self.max_obstacle_rows}")
        if int(self.max_missed_cycles) != self.max_missed_cycles or self.max_missed_cycles < 1:
            raise ConfigError(f"max_missed_cycles: expected an integer >= 1, got {self.max_missed_cycles}")
