"""Randomized trials: obstacles that cross a task's nominal path, perception quality, an undetected body, a payload.

A trial is drawn from ``(campaign seed, trial index)`` alone (``numpy.random.SeedSequence([seed, index])``), so
the same seed gives the same trials in any order, on any number of workers. Every obstacle is put on a collision
course with the *nominal* flange path (the first movement's demonstration): it passes within ``miss`` of the path
point ``P = p(t_c)`` at the time ``t_c`` the flange is there, moving at a constant speed along a direction
perpendicular to the path's tangent, then leaves the scene. An undetected body (an ISO/TS 15066 region as a
spring-mass) waits on the path where the robot will hit it unless something else moves the flange.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from pliant._types import FloatArray
from pliant.dmp.demonstration import Demonstration
from pliant.errors import ConfigError
from pliant.scenarios.build import demo_path

#: Body regions an undetected body is drawn from (ISO/TS 15066 Table A.2 regions the arm can reach at a bench).
UNDETECTED_REGIONS = ("hand", "lower_arm", "upper_arm", "chest", "abdomen")
#: Where along the nominal duration an undetected body waits [-]: ahead of the start, so the robot runs into it at
#: its own speed (at the start it would already overlap the arm).
UNDETECTED_AT = (0.3, 0.8)
#: An undetected body waits at least this far from the flange's start [m] (clear of the arm at t = 0).
UNDETECTED_CLEAR_OF_START = 0.25
#: Radius of an undetected body [m].
UNDETECTED_RADIUS = 0.05
#: Where parked obstacles go [m] (far outside every influence distance).
PARK_TO = (3.0, -3.0, 1.5)


@dataclass(frozen=True)
class TrialRanges:
    """The distribution of a trial's parameters (uniform in each range unless stated).

    Attributes:
        obstacles: Fewest and most crossing obstacles (integers).
        speed: Obstacle speed [m/s].
        sphere_radius, capsule_radius: [m]; capsule_length: axis length [m].
        capsule_fraction: Probability that an obstacle is a capsule [-].
        crossing: Fraction of the nominal duration at which an obstacle crosses the path [-].
        miss: Distance from the path point at the crossing time [m] (0: head-on).
        latency: Perception latency [s]; noise: its noise std per coordinate [m]; rate: its frame rate [Hz].
        undetected_fraction: Probability of an undetected body on the path [-].
        payload: Unmodelled flange payload [kg] (0, 0: none).
    """

    obstacles: tuple[int, int] = (1, 5)
    speed: tuple[float, float] = (0.1, 1.0)
    sphere_radius: tuple[float, float] = (0.05, 0.12)
    capsule_radius: tuple[float, float] = (0.03, 0.06)
    capsule_length: tuple[float, float] = (0.2, 0.4)
    capsule_fraction: float = 0.3
    crossing: tuple[float, float] = (0.15, 0.85)
    miss: tuple[float, float] = (0.0, 0.05)
    latency: tuple[float, float] = (0.0, 0.2)
    noise: tuple[float, float] = (0.0, 0.02)
    rate: tuple[float, float] = (15.0, 60.0)
    undetected_fraction: float = 0.3
    payload: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class CrossingObstacle:
    """One obstacle of a trial: ``shape`` sphere or capsule, ``radius`` [m], ``length`` [m] (capsule), ``speed``
    [m/s], ``crossing_time`` [s], ``miss`` [m], ``direction`` (3,) of motion, ``axis`` (3,) (capsule)."""

    shape: str
    radius: float
    length: float
    speed: float
    crossing_time: float
    miss: float
    direction: tuple[float, float, float]
    axis: tuple[float, float, float]


@dataclass(frozen=True)
class Trial:
    """A sampled trial (everything a controller's run depends on besides the controller)."""

    seed: int
    index: int
    obstacles: tuple[CrossingObstacle, ...]
    latency: float
    noise: float
    rate: float
    perception_seed: int
    undetected_region: str | None = None
    undetected_time: float = 0.0
    payload: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    def parameters(self) -> dict[str, Any]:
        """The sampled parameters as flat columns (for the results table)."""
        speeds = [o.speed for o in self.obstacles]
        return {
            "seed": self.seed,
            "trial": self.index,
            "n_obstacles": len(self.obstacles),
            "n_capsules": sum(o.shape == "capsule" for o in self.obstacles),
            "max_obstacle_speed": max(speeds),
            "mean_obstacle_speed": float(np.mean(speeds)),
            "min_miss": min(o.miss for o in self.obstacles),
            "latency": self.latency,
            "noise": self.noise,
            "rate": self.rate,
            "undetected_region": self.undetected_region or "",
            "payload": self.payload,
            "obstacles_json": repr([asdict(o) for o in self.obstacles]),
        }


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    lo, hi = bounds
    return float(lo if hi <= lo else rng.uniform(lo, hi))


def _perpendicular(rng: np.random.Generator, tangent: FloatArray) -> FloatArray:
    """A random unit vector perpendicular to ``tangent``."""
    t = tangent / max(float(np.linalg.norm(tangent)), 1e-12)
    while True:
        v = rng.normal(size=3)
        v -= (v @ t) * t
        n = float(np.linalg.norm(v))
        if n > 1e-6:
            return v / n


class NominalPath:
    """The flange path a trial's obstacles cross: the base scenario's first demonstration, ``p(t)`` [m]."""

    def __init__(self, demo: Demonstration) -> None:
        self.t = np.asarray(demo.t, dtype=float) - float(demo.t[0])
        self.p = np.asarray(demo.position, dtype=float)
        self.duration = float(self.t[-1])

    @classmethod
    def of_config(cls, config_data: dict[str, Any]) -> NominalPath:
        task = config_data.get("task") or []
        if not task or not isinstance(task[0], dict) or "demo" not in task[0]:
            raise ConfigError("campaign base scenario: expected a task whose first movement names a demo, got none")
        return cls(Demonstration.from_npz(demo_path(str(task[0]["demo"]))))

    def window(self, fractions: tuple[float, float], clear_of_start: float) -> tuple[float, float]:
        """Times [s] between the two fractions of the duration, starting no earlier than where the path is
        ``clear_of_start`` [m] away from its start."""
        away = np.flatnonzero(np.linalg.norm(self.p - self.p[0], axis=1) >= clear_of_start)
        first = float(self.t[away[0]]) if away.size else self.duration
        lo = max(fractions[0] * self.duration, first)
        return lo, max(lo, fractions[1] * self.duration)

    def at(self, t: float) -> tuple[FloatArray, FloatArray]:
        """Position [m] and unit tangent at time ``t`` [s]."""
        k = int(np.clip(np.searchsorted(self.t, t), 1, len(self.t) - 1))
        tangent = self.p[min(k + 5, len(self.t) - 1)] - self.p[max(k - 5, 0)]
        return self.p[k].copy(), tangent / max(float(np.linalg.norm(tangent)), 1e-12)


def sample_trial(seed: int, index: int, path: NominalPath, ranges: TrialRanges | None = None) -> Trial:
    """Trial ``index`` of the campaign ``seed`` (a function of the two numbers and the ranges only)."""
    r = ranges or TrialRanges()
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), int(index)]))
    n = int(rng.integers(r.obstacles[0], r.obstacles[1] + 1))
    obstacles = []
    for _ in range(n):
        capsule = bool(rng.uniform() < r.capsule_fraction)
        t_c = _uniform(rng, r.crossing) * path.duration
        _, tangent = path.at(t_c)
        direction = _perpendicular(rng, tangent)
        axis = _perpendicular(rng, direction)
        obstacles.append(
            CrossingObstacle(
                shape="capsule" if capsule else "sphere",
                radius=_uniform(rng, r.capsule_radius if capsule else r.sphere_radius),
                length=_uniform(rng, r.capsule_length) if capsule else 0.0,
                speed=_uniform(rng, r.speed),
                crossing_time=t_c,
                miss=_uniform(rng, r.miss),
                direction=tuple(float(x) for x in direction),  # type: ignore[arg-type]
                axis=tuple(float(x) for x in axis),  # type: ignore[arg-type]
            )
        )
    undetected = rng.uniform() < r.undetected_fraction
    region = str(rng.choice(UNDETECTED_REGIONS)) if undetected else None
    return Trial(
        seed=int(seed),
        index=int(index),
        obstacles=tuple(obstacles),
        latency=_uniform(rng, r.latency),
        noise=_uniform(rng, r.noise),
        rate=_uniform(rng, r.rate),
        perception_seed=int(rng.integers(0, 2**31 - 1)),
        undetected_region=region,
        undetected_time=_uniform(rng, path.window(UNDETECTED_AT, UNDETECTED_CLEAR_OF_START)) if undetected else 0.0,
        payload=_uniform(rng, r.payload),
    )


def _obstacle_entry(k: int, o: CrossingObstacle, path: NominalPath) -> dict[str, Any]:
    """The scenario entry of one crossing obstacle: a conveyor motion through ``P + miss`` at ``t_c``."""
    p, tangent = path.at(o.crossing_time)
    u = np.asarray(o.direction)
    side = np.cross(u, tangent)
    side /= max(float(np.linalg.norm(side)), 1e-12)
    through = p + o.miss * side
    start = through - u * o.speed * o.crossing_time
    leave = o.crossing_time + 1.0 / o.speed  # a metre past the path
    entry: dict[str, Any] = {
        "name": f"obstacle{k}",
        "radius": o.radius,
        "motion": {
            "type": "conveyor",
            "position": [float(x) for x in start],
            "velocity": [float(x) for x in u * o.speed],
            "park_after": leave,
            "park_to": list(PARK_TO),
        },
    }
    if o.shape == "capsule":
        entry |= {"shape": "capsule", "length": o.length, "axis": list(o.axis)}
    return entry


def trial_config(base: dict[str, Any], trial: Trial, path: NominalPath) -> dict[str, Any]:
    """The scenario config of ``trial`` on the ``base`` scenario's task (its obstacles, human, pushes replaced)."""
    data = {k: v for k, v in base.items() if k not in ("obstacles", "human", "pushes", "checks", "video")}
    data["name"] = f"trial_{trial.seed}_{trial.index}"
    data["description"] = "a randomized campaign trial"
    obstacles = [_obstacle_entry(k, o, path) for k, o in enumerate(trial.obstacles)]
    if trial.undetected_region is not None:
        p, _ = path.at(trial.undetected_time)
        obstacles.append(
            {
                "name": f"undetected_{trial.undetected_region}",
                "radius": UNDETECTED_RADIUS,
                "detected": False,
                "physical": True,
                "region": trial.undetected_region,
                "motion": {"type": "static", "position": [float(x) for x in p]},
            }
        )
    data["obstacles"] = obstacles
    perception = dict(base.get("perception") or {})
    perception |= {
        "rate": trial.rate,
        "latency": trial.latency,
        "noise_std": trial.noise,
        "seed": trial.perception_seed,
    }
    data["perception"] = perception
    if trial.payload > 0:
        data["plant"] = dict(base.get("plant") or {}) | {"payload_mass": trial.payload}
    return data
