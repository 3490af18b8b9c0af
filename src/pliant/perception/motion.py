"""Scripted obstacle trajectories with exact analytic velocities.

Every motion maps time ``t`` [s] to a position [m] and a velocity [m/s]. ``t`` may be a float (returns shape
(3,)) or a 1-D array of times (returns (T, 3)); the evaluation is plain numpy with no per-sample loop. The
scenarios S1 and S2 (docs/algorithm.md §8.2, §8.3) use :class:`Sinusoid` (``c(t) = P − a·u·cos(2π f t)``) wrapped in
:class:`Park` (the spheres leave after ~7 s).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from bisect import bisect_right
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant._validate import as_array
from pliant.errors import ConfigError


def _finite(value: float, name: str, *, positive: bool = False, nonneg: bool = False) -> float:
    v = float(value)
    if not math.isfinite(v) or (positive and v <= 0.0) or (nonneg and v < 0.0):
        want = "> 0" if positive else (">= 0" if nonneg else "finite")
        raise ConfigError(f"{name}: expected a finite value {want}, got {value!r}")
    return v


def min_jerk(u: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Minimum-jerk blend s(u) = 10u³ − 15u⁴ + 6u⁵ on u clipped to [0, 1], and ds/du (zero outside)."""
    uc = np.clip(u, 0.0, 1.0)
    s = uc**3 * (10.0 + uc * (-15.0 + 6.0 * uc))
    ds = 30.0 * uc**2 * (1.0 - uc) ** 2
    return s, ds


class Motion(ABC):
    """A trajectory ``t -> position [m]`` with its exact derivative ``t -> velocity [m/s]``."""

    @abstractmethod
    def _eval(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Positions and velocities (T, 3) at times ``t`` (T,)."""

    def position(self, t: ArrayLike) -> FloatArray:
        """Position [m]: (3,) for a scalar ``t`` [s], (T, 3) for a 1-D array of times."""
        return self.state(t)[0]

    def velocity(self, t: ArrayLike) -> FloatArray:
        """Velocity [m/s]: (3,) for a scalar ``t`` [s], (T, 3) for a 1-D array of times."""
        return self.state(t)[1]

    def _eval1(self, t: float) -> tuple[FloatArray, FloatArray]:
        """Position and velocity (3,) at one time; subclasses override it (the per-tick path)."""
        p, v = self._eval(np.array([t]))
        return p[0], v[0]

    def state(self, t: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(position [m], velocity [m/s]) at ``t`` [s], both evaluated in one pass."""
        if isinstance(t, float | int):
            return self._eval1(float(t))
        ta = np.asarray(t, dtype=np.float64)
        if ta.ndim > 1:
            raise ConfigError(f"t: expected a scalar or a 1-D array of times [s], got shape {ta.shape}")
        p, v = self._eval(np.atleast_1d(ta))
        if ta.ndim == 0:
            return p[0], v[0]
        return p, v

    def parked(self, after: float, to: ArrayLike, duration: float = 0.0) -> Park:
        """This motion until ``after`` [s], then moved to ``to`` [m] (see :class:`Park`)."""
        return Park(self, after=after, to=to, duration=duration)


@dataclass(frozen=True)
class Static(Motion):
    """A fixed point [m]."""

    point: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", as_array(self.point, (3,), "point"))

    def _eval(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        n = t.shape[0]
        return np.broadcast_to(self.point, (n, 3)).copy(), np.zeros((n, 3))

    def _eval1(self, t: float) -> tuple[FloatArray, FloatArray]:
        return self.point.copy(), np.zeros(3)


@dataclass(frozen=True)
class Sinusoid(Motion):
    """Harmonic motion between two points: ``c(t) = m − h·cos(2π f t + φ)``, ``m = (a+b)/2``, ``h = (b−a)/2``.

    With ``phase = 0`` it starts at ``a`` (t = 0) and reaches ``b`` at t = 1/(2f). The sine form
    ``c_mid + ½Δ sin(2πft + φ')`` is ``phase = φ' − π/2``.

    Attributes:
        a: First turning point [m], (3,).
        b: Second turning point [m], (3,).
        frequency: Oscillation frequency f [Hz] (> 0).
        phase: Phase φ [rad].
    """

    a: FloatArray
    b: FloatArray
    frequency: float
    phase: float = 0.0
    _mid: FloatArray = field(init=False, repr=False)
    _half: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "a", as_array(self.a, (3,), "a"))
        set_(self, "b", as_array(self.b, (3,), "b"))
        set_(self, "frequency", _finite(self.frequency, "frequency [Hz]", positive=True))
        set_(self, "phase", _finite(self.phase, "phase [rad]"))
        set_(self, "_mid", 0.5 * (self.a + self.b))
        set_(self, "_half", 0.5 * (self.b - self.a))

    @classmethod
    def centered(
        cls, center: ArrayLike, amplitude: float, direction: ArrayLike, frequency: float, phase: float = 0.0
    ) -> Sinusoid:
        """The form ``c(t) = P − a·u·cos(2π f t + φ)`` of S1's spheres (docs/algorithm.md §8.2).

        Args:
            center: Mid point P [m], (3,).
            amplitude: a [m] (> 0).
            direction: u, normalised here (non-zero), (3,).
            frequency: f [Hz].
            phase: φ [rad].
        """
        p = as_array(center, (3,), "center")
        u = as_array(direction, (3,), "direction")
        amp = _finite(amplitude, "amplitude [m]", positive=True)
        nu = float(np.linalg.norm(u))
        if nu < 1e-12:
            raise ConfigError("direction: expected a non-zero vector, got zeros")
        h = amp * u / nu
        return cls(a=p - h, b=p + h, frequency=frequency, phase=phase)

    def _eval(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        w = 2.0 * math.pi * self.frequency
        arg = w * t + self.phase
        p = self._mid - np.cos(arg)[:, None] * self._half
        v = (w * np.sin(arg))[:, None] * self._half
        return p, v

    def _eval1(self, t: float) -> tuple[FloatArray, FloatArray]:
        w = 2.0 * math.pi * self.frequency
        arg = w * t + self.phase
        return self._mid - math.cos(arg) * self._half, (w * math.sin(arg)) * self._half


@dataclass(frozen=True)
class Waypoints(Motion):
    """Minimum-jerk segments between waypoints; rest (zero velocity and acceleration) at each waypoint.

    Before ``times[0]`` it holds ``points[0]``, after ``times[-1]`` it holds ``points[-1]``.

    Attributes:
        times: Waypoint times [s], strictly increasing, (W,), W ≥ 2.
        points: Waypoints [m], (W, 3).
    """

    times: FloatArray
    points: FloatArray
    _tlist: list[float] = field(init=False, repr=False)
    _delta: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        times = as_array(self.times, (None,), "times")
        set_(self, "times", times)
        set_(self, "points", as_array(self.points, (times.shape[0], 3), "points"))
        if times.shape[0] < 2:
            raise ConfigError(f"times: expected at least 2 waypoints, got {times.shape[0]}")
        if np.any(np.diff(times) <= 0.0):
            raise ConfigError(f"times: expected strictly increasing waypoint times [s], got {times}")
        set_(self, "_tlist", [float(x) for x in times])
        set_(self, "_delta", np.diff(self.points, axis=0))

    def _eval(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        tw = self.times
        k = np.clip(np.searchsorted(tw, t, side="right") - 1, 0, tw.shape[0] - 2)
        dt = tw[k + 1] - tw[k]
        s, ds = min_jerk((t - tw[k]) / dt)
        delta = self.points[k + 1] - self.points[k]
        return self.points[k] + s[:, None] * delta, (ds / dt)[:, None] * delta

    def _eval1(self, t: float) -> tuple[FloatArray, FloatArray]:
        tw = self._tlist
        k = min(max(bisect_right(tw, t) - 1, 0), len(tw) - 2)
        dt = tw[k + 1] - tw[k]
        u = min(max((t - tw[k]) / dt, 0.0), 1.0)
        s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
        ds = 30.0 * u * u * (1.0 - u) * (1.0 - u) / dt
        delta = self._delta[k]
        return self.points[k] + s * delta, ds * delta


@dataclass(frozen=True)
class Conveyor(Motion):
    """Constant velocity between ``t_start`` and ``t_stop``; at rest at ``start`` before and at the end after.

    Attributes:
        start: Position at ``t_start`` [m], (3,).
        belt_velocity: Belt velocity [m/s], (3,).
        t_start: Time the belt starts [s].
        t_stop: Time it stops [s] (> t_start; ``inf`` = never).
    """

    start: FloatArray
    belt_velocity: FloatArray
    t_start: float = 0.0
    t_stop: float = math.inf

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "start", as_array(self.start, (3,), "start"))
        set_(self, "belt_velocity", as_array(self.belt_velocity, (3,), "belt_velocity"))
        set_(self, "t_start", _finite(self.t_start, "t_start [s]"))
        t_stop = float(self.t_stop)
        if math.isnan(t_stop) or t_stop <= self.t_start:
            raise ConfigError(f"t_stop: expected a time > t_start = {self.t_start} s, got {self.t_stop!r}")
        set_(self, "t_stop", t_stop)

    def _eval(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        moving = (t >= self.t_start) & (t < self.t_stop)
        elapsed = np.clip(t, self.t_start, self.t_stop) - self.t_start
        p = self.start + elapsed[:, None] * self.belt_velocity
        v = moving[:, None] * self.belt_velocity
        return p, v

    def _eval1(self, t: float) -> tuple[FloatArray, FloatArray]:
        elapsed = min(max(t, self.t_start), self.t_stop) - self.t_start
        moving = self.t_start <= t < self.t_stop
        return self.start + elapsed * self.belt_velocity, self.belt_velocity * (1.0 if moving else 0.0)


@dataclass(frozen=True)
class Park(Motion):
    """``motion`` until ``after``, then at ``to``: a jump (``duration = 0``) or a min-jerk blend.

    During the blend ``p = (1−s)·m(t) + s·to`` with the min-jerk ``s`` over ``duration``; the velocity
    includes ``ṡ (to − m(t))``, so it stays the exact derivative.

    Attributes:
        motion: The motion before parking.
        after: Time the exit starts [s].
        to: Parking position [m], (3,) (e.g. far outside the workspace).
        duration: Length of the smooth exit [s] (≥ 0; 0 = jump, as S1's spheres do).
    """

    motion: Motion
    after: float
    to: ArrayLike
    duration: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.motion, Motion):
            raise ConfigError(f"motion: expected a Motion, got {type(self.motion).__name__}")
        set_ = object.__setattr__
        set_(self, "after", _finite(self.after, "after [s]"))
        set_(self, "to", as_array(self.to, (3,), "to"))
        set_(self, "duration", _finite(self.duration, "duration [s]", nonneg=True))

    def _eval(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        p, v = self.motion._eval(t)
        if self.duration == 0.0:
            gone = t >= self.after
            p[gone] = self.to
            v[gone] = 0.0
            return p, v
        s, ds = min_jerk((t - self.after) / self.duration)
        gap = np.asarray(self.to) - p
        return p + s[:, None] * gap, (1.0 - s)[:, None] * v + (ds / self.duration)[:, None] * gap

    def _eval1(self, t: float) -> tuple[FloatArray, FloatArray]:
        to = np.asarray(self.to)
        if t >= self.after + self.duration:
            return to.copy(), np.zeros(3)
        p, v = self.motion._eval1(t)
        if t < self.after:
            return p, v
        u = (t - self.after) / self.duration  # duration > 0 here
        s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
        ds = 30.0 * u * u * (1.0 - u) * (1.0 - u) / self.duration
        gap = to - p
        return p + s * gap, (1.0 - s) * v + ds * gap
