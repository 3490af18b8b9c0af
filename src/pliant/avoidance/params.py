"""Parameters of the full-body avoidance signal (paper eqs. 11-14, docs/algorithm.md §6)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from pliant.errors import ConfigError

LawName = Literal["B'", "A", "L"]
#: Law codes used inside the numba kernel.
LAW_CODES: dict[str, int] = {"B'": 0, "A": 1, "L": 2}
#: Self-collision pairs (1-based capsule indices C1..C6, docs/algorithm.md §6.7): upper arm {C1, C2} vs hand {C5, C6}.
DEFAULT_SELF_PAIRS: tuple[tuple[int, int], ...] = ((1, 5), (1, 6), (2, 5), (2, 6))


@dataclass(frozen=True, slots=True)
class AvoidanceParams:
    """Avoidance signal parameters; the capsule weights come from the robot's ``CapsuleCover``.

    Attributes:
        kappa: Gain κ of eq. (14) (its unit depends on the law) [paper: 8].
        rho: Reference level ρ of the metric and saturation distance d_max [m] [paper: 0.38].
        d_min: Distance floor that keeps m > 0 at and inside contact [m] (docs/algorithm.md §6.2). It applies to the
            scaled distance ``d'`` below, so a pair with a shorter influence distance is floored at the
            physical distance ``d_min · influence / ρ`` (the floor is a numerical guard, not a clearance).
        influence: Influence distance of spheres and capsules [m]; ``None`` means ρ. A pair's distance is
            scaled ``d' = d ρ / influence`` before saturation at ρ, so it is active for ``d < influence``.
            Planes use ``Obstacles.plane_influence`` (NaN there falls back to this value).
        box_influence: Influence distance of oriented boxes (fixtures, a conveyor's parts) [m]; ``None`` means
            that of spheres and capsules (``influence``, thus ρ by default).
        law: ``"B'"`` (default, denominator ``1 + |ξ| ||q̇_c||^2``), ``"A"`` (PPC pseudo-inverse) or ``"L"``
            (the printed eq. 14, one-sided; reproduction only: its denominator can turn negative).
        lambda_c: Regulariser λ_c of law A, in the units of ||q̇_c|| = ||∂m/∂q|| [m/rad].
        velocity_fraction: q̇_obs is scaled uniformly so that ``|q̇_obs,k| <= fraction * limit_k``.
        self_collision: Add the robot's own capsules as virtual obstacles (docs/algorithm.md §6.7).
        self_pairs: Unordered capsule pairs (1-based) used when ``self_collision`` is on (None: the robot
            description's ``self_collision_pairs``, filled in by the :class:`~pliant.control.controller.Controller`;
            :data:`DEFAULT_SELF_PAIRS`, the iiwa14's, where no robot is known).
        obstacle_slots: Fixed number of obstacle slots N of eq. (11); absent slots count as H = ρ so that m
            does not jump when obstacles appear (docs/algorithm.md §6.3). 0 means N = number of obstacles present.
        saturation: ``"hard"`` (``min(d, ρ)``, default) or ``"soft"`` (softplus with steepness ``beta``).
        beta: Steepness of the soft saturation [1/m].
        max_task_speed: Bound on the translational speed the avoidance adds to the DMP reference,
            ``‖v_obs,P‖`` [m/s]; a faster ``v_obs`` is scaled down as a whole twist (the nullspace share
            ``q̇_obs`` is not). ``None`` (default) turns it off. 0.4 m/s keeps the flange ≤ 0.5 m/s after an
            obstacle teleports next to capsules C5/C6, but not C1–C4 (the DMP's own return speed) and it slows
            the escape from a sphere spawned inside the elbow past 1 s (docs/decisions.md, catalogue #3, #18).
        velocity_aware: Velocity-aware barrier (docs/algorithm.md §6.9, beyond the paper): the obstacle velocities
            give the metric's explicit time rate ∂m/∂t, and when the obstacles shrink m faster than
            ``α(m) = velocity_gain · m`` allows, ``max(0, -∂m/∂t - α(m)) q̇_c / max(‖q̇_c‖², λ_v²)`` is added to
            the law's q̇_obs (before the uniform saturation). Off: the law of eq. (14) alone, bit for bit.
        velocity_gain: γ of the class-K function ``α(m) = γ m`` [1/s]: how fast the obstacles may shrink the
            metric before the robot's motion cancels them. 0 (default): cancel every approach; at 0.3-1 m/s
            γ = 0.5 leaves most of the approach to B' and γ = 2 never acts (docs/decisions.md).
        velocity_lambda: λ_v, lower bound on ``‖q̇_c‖`` in the compensation's division [m/rad]: a witness point
            that hardly moves with q gets a bounded compensation.
    """

    kappa: float = 8.0
    rho: float = 0.38
    d_min: float = 1e-3
    influence: float | None = None
    box_influence: float | None = None
    law: LawName = "B'"
    lambda_c: float = 0.1
    velocity_fraction: float = 0.5
    self_collision: bool = False
    self_pairs: tuple[tuple[int, int], ...] | None = None
    obstacle_slots: int = 0
    saturation: Literal["hard", "soft"] = "hard"
    beta: float = 50.0
    max_task_speed: float | None = None
    velocity_aware: bool = False
    velocity_gain: float = 0.0
    velocity_lambda: float = 0.05

    def __post_init__(self) -> None:
        for name in ("kappa", "rho", "d_min", "lambda_c", "velocity_fraction", "beta", "velocity_lambda"):
            value = getattr(self, name)
            if not isinstance(value, int | float) or not math.isfinite(value) or value <= 0.0:
                raise ConfigError(f"AvoidanceParams.{name}: expected a finite number > 0, got {value!r}")
        if not isinstance(self.velocity_aware, bool):
            raise ConfigError(f"AvoidanceParams.velocity_aware: expected a bool, got {self.velocity_aware!r}")
        g = self.velocity_gain
        if isinstance(g, bool) or not isinstance(g, int | float) or not math.isfinite(g) or g < 0.0:
            raise ConfigError(f"AvoidanceParams.velocity_gain: expected a finite number >= 0 [1/s], got {g!r}")
        v = self.max_task_speed
        if v is not None and (not isinstance(v, int | float) or not math.isfinite(v) or v <= 0.0):
            raise ConfigError(f"AvoidanceParams.max_task_speed: expected None or a finite number > 0 [m/s], got {v!r}")
        if self.d_min >= self.rho:
            raise ConfigError(f"AvoidanceParams.d_min: expected d_min < rho = {self.rho}, got {self.d_min}")
        if self.influence is not None and (not math.isfinite(self.influence) or self.influence <= 0.0):
            raise ConfigError(
                f"AvoidanceParams.influence: expected None or a finite number > 0 [m], got {self.influence!r}"
            )
        if self.box_influence is not None and (
            isinstance(self.box_influence, bool)
            or not isinstance(self.box_influence, int | float)
            or not math.isfinite(self.box_influence)
            or self.box_influence <= 0.0
        ):
            raise ConfigError(
                f"AvoidanceParams.box_influence: expected None or a finite number > 0 [m], got {self.box_influence!r}"
            )
        if self.law not in LAW_CODES:
            raise ConfigError(f"AvoidanceParams.law: expected one of {sorted(LAW_CODES)}, got {self.law!r}")
        if self.saturation not in ("hard", "soft"):
            raise ConfigError(f"AvoidanceParams.saturation: expected 'hard' or 'soft', got {self.saturation!r}")
        if not isinstance(self.obstacle_slots, int) or self.obstacle_slots < 0:
            raise ConfigError(f"AvoidanceParams.obstacle_slots: expected an int >= 0, got {self.obstacle_slots!r}")
        if self.self_pairs is None:
            return
        pairs = tuple(tuple(p) for p in self.self_pairs)
        for p in pairs:
            if len(p) != 2 or not all(isinstance(k, int) and k >= 1 for k in p) or p[0] == p[1]:
                raise ConfigError(f"AvoidanceParams.self_pairs: expected pairs of distinct 1-based ints, got {p!r}")
        if len({frozenset(p) for p in pairs}) != len(pairs):
            raise ConfigError(f"AvoidanceParams.self_pairs: each unordered pair once, got {pairs!r}")
        object.__setattr__(self, "self_pairs", pairs)

    @property
    def default_influence(self) -> float:
        """Influence distance of spheres and capsules [m] (ρ unless set)."""
        return self.rho if self.influence is None else float(self.influence)

    @property
    def box_influence_distance(self) -> float:
        """Influence distance of oriented boxes [m] (:attr:`default_influence` unless set)."""
        return self.default_influence if self.box_influence is None else float(self.box_influence)

    @property
    def law_code(self) -> int:
        """Integer code of :attr:`law` for the kernel."""
        return LAW_CODES[self.law]
