"""The obstacle sensor's parameters: rate, delay and jitter, noise, dropouts, blackouts, outliers (docs/algorithm.md
§8.6). The sensor itself is :class:`pliant.perception.sensor.Perception`."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pliant.errors import ConfigError

#: One scripted outlier: (time [s], target, displacement [m]) with target a body name or ``"shape:slot"``.
OutlierEvent = tuple[float, str, tuple[float, float, float]]


@dataclass(frozen=True, slots=True)
class PerceptionModel:
    """Parameters of the obstacle sensor.

    Attributes:
        rate: Sampling rate [Hz] (> 0); 1000 = every tick of a 1 kHz loop. Samples are taken at the first
            tick at or after each instant ``k / rate``.
        latency: Nominal delay between taking a sample and delivering it [s] (≥ 0).
        noise_std: Std of the Gaussian noise on each coordinate of each centre and endpoint [m] (≥ 0): sphere
            centres, capsule endpoints, box centres.
        dropout: Probability that a frame is lost [-], in [0, 1].
        blackouts: Windows ``(start, end)`` [s] in which every frame is lost (start < end).
        seed: Seed of the noise, dropout, jitter and outlier generators (same seed, same output).
        latency_jitter: Std of the Gaussian spread of each frame's delay [s] (≥ 0): a frame's delay is drawn from
            N(latency, latency_jitter²) truncated to ≥ 0 (a draw below 0 is redrawn). Each frame is delivered when
            its own delay has passed; a frame that arrives after a newer one has been delivered (or in the same
            tick as a newer one) is dropped and counted (``Perception.frames_late``), never delivered out of order.
        outlier_probability: Probability that a point jumps in a frame [-], in [0, 1], drawn per point (sphere
            centre, each capsule endpoint, box centre) and per frame: a skeleton tracker's joint jumping for one
            frame.
        outlier_magnitude: Distance an outlier point jumps [m] (≥ 0), in a uniformly random direction.
        outlier_events: Scripted outliers [s, m], each ``[t, target, [dx, dy, dz]]``: the first frame taken at or
            after time t shows the body ``target`` displaced by (dx, dy, dz), for that one frame (if the frame is
            lost, so is the outlier). ``target`` is a body name (a track, ``human/<sphere>``) or a slot
            ``sphere:i``, ``capsule:i``, ``box:i`` (truth slot i); a whole body moves (a capsule's two endpoints).
        velocities: Whether the frames carry the true obstacle velocities [-] (sphere centres, capsule endpoints,
            box centres). False (a camera measures positions): zeros; the estimator estimates them.
    """

    rate: float = 1000.0
    latency: float = 0.0
    noise_std: float = 0.0
    dropout: float = 0.0
    blackouts: tuple[tuple[float, float], ...] = ()
    seed: int = 0
    latency_jitter: float = 0.0
    outlier_probability: float = 0.0
    outlier_magnitude: float = 0.3
    outlier_events: tuple[OutlierEvent, ...] = ()
    velocities: bool = False

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        rate = float(self.rate)
        if not (math.isfinite(rate) and rate > 0.0):
            raise ConfigError(f"rate: expected a finite sampling rate > 0 Hz, got {self.rate!r}")
        latency = float(self.latency)
        if not (math.isfinite(latency) and latency >= 0.0):
            raise ConfigError(f"latency: expected a finite delay >= 0 s, got {self.latency!r}")
        noise = float(self.noise_std)
        if not (math.isfinite(noise) and noise >= 0.0):
            raise ConfigError(f"noise_std: expected a finite standard deviation >= 0 m, got {self.noise_std!r}")
        p = float(self.dropout)
        if not (0.0 <= p <= 1.0):
            raise ConfigError(f"dropout: expected a probability in [0, 1], got {self.dropout!r}")
        windows = []
        for w in self.blackouts:
            try:
                a, b = (float(x) for x in w)
            except (TypeError, ValueError):
                raise ConfigError(f"blackouts: expected (start, end) pairs [s], got {w!r}") from None
            if not (math.isfinite(a) and not math.isnan(b) and a < b):
                raise ConfigError(f"blackouts: expected start < end with a finite start [s], got {w!r}")
            windows.append((a, b))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer) or self.seed < 0:
            raise ConfigError(f"seed: expected an integer >= 0, got {self.seed!r}")
        jitter = _number(self.latency_jitter, "latency_jitter", "a finite standard deviation >= 0 s")
        q = _number(self.outlier_probability, "outlier_probability", "a probability in [0, 1]")
        if q > 1.0:
            raise ConfigError(f"outlier_probability: expected a probability in [0, 1], got {q!r}")
        jump = _number(self.outlier_magnitude, "outlier_magnitude", "a finite distance >= 0 m")
        if not isinstance(self.velocities, bool | np.bool_):
            raise ConfigError(f"velocities: expected a bool, got {self.velocities!r}")
        set_(self, "rate", rate)
        set_(self, "latency", latency)
        set_(self, "noise_std", noise)
        set_(self, "dropout", p)
        set_(self, "blackouts", tuple(windows))
        set_(self, "seed", int(self.seed))
        set_(self, "latency_jitter", jitter)
        set_(self, "outlier_probability", q)
        set_(self, "outlier_magnitude", jump)
        set_(self, "outlier_events", tuple(_event(e) for e in self.outlier_events))
        set_(self, "velocities", bool(self.velocities))

    @property
    def period(self) -> float:
        """Sample period 1/rate [s]."""
        return 1.0 / self.rate

    def in_blackout(self, t: float) -> bool:
        """Whether a frame taken at ``t`` [s] falls in a blackout window ``[start, end)``."""
        return any(a <= t < b for a, b in self.blackouts)


def _number(value: object, name: str, expected: str) -> float:
    """``value`` as a finite float >= 0, else a ConfigError naming ``name`` and what was ``expected``."""
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: expected {expected}, got {value!r}") from None
    if isinstance(value, bool) or not (math.isfinite(x) and x >= 0.0):
        raise ConfigError(f"{name}: expected {expected}, got {value!r}")
    return x


def _event(e: object) -> OutlierEvent:
    """One validated ``(t, target, (dx, dy, dz))`` outlier event."""
    form = "(t [s] >= 0, target name or 'sphere:i' / 'capsule:i' / 'box:i', [dx, dy, dz] [m])"
    t_raw: object
    target: object
    disp: Sequence[object]
    try:
        t_raw, target, disp = e  # type: ignore[misc]
        t = float(t_raw)  # type: ignore[arg-type]
        d = tuple(float(x) for x in disp)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(f"outlier_events: expected {form}, got {e!r}") from None
    if not (math.isfinite(t) and t >= 0.0) or isinstance(t_raw, bool):
        raise ConfigError(f"outlier_events: expected a finite time t >= 0 s in {form}, got {e!r}")
    if not isinstance(target, str) or not target:
        raise ConfigError(f"outlier_events: expected a non-empty target name in {form}, got {e!r}")
    if len(d) != 3 or not all(math.isfinite(x) for x in d):
        raise ConfigError(f"outlier_events: expected a finite displacement [dx, dy, dz] in {form}, got {e!r}")
    return (t, target, (d[0], d[1], d[2]))
