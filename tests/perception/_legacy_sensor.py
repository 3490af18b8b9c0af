"""The obstacle sensor as it was before issue 10 (frozen copy): the reference of the bit-identical-defaults test.

Do not edit: tests/perception/test_sensor_realistic.py checks that :class:`pliant.perception.sensor.Perception`
with the new fields at their defaults gives the same frames as this one.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from pliant._types import BoolArray, FloatArray
from pliant.errors import ConfigError
from pliant.geometry.obstacles import Obstacles

# A sample instant k/rate counts as reached when t is within this of it (ticks are float sums of dt).
_EPS_T = 1e-9


@dataclass(frozen=True, slots=True)
class PerceptionModel:
    """Parameters of the obstacle sensor.

    Attributes:
        rate: Sampling rate [Hz] (> 0); 1000 = every tick of a 1 kHz loop. Samples are taken at the first
            tick at or after each instant ``k / rate``.
        latency: Delay between taking a sample and delivering it [s] (≥ 0).
        noise_std: Std of the Gaussian noise on each coordinate of each centre and endpoint [m] (≥ 0): sphere
            centres, capsule endpoints, box centres.
        dropout: Probability that a frame is lost [-], in [0, 1].
        blackouts: Windows ``(start, end)`` [s] in which every frame is lost (start < end).
        seed: Seed of the noise and dropout generator (same seed, same output).
    """

    rate: float = 1000.0
    latency: float = 0.0
    noise_std: float = 0.0
    dropout: float = 0.0
    blackouts: tuple[tuple[float, float], ...] = ()
    seed: int = 0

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
        set_(self, "rate", rate)
        set_(self, "latency", latency)
        set_(self, "noise_std", noise)
        set_(self, "dropout", p)
        set_(self, "blackouts", tuple(windows))
        set_(self, "seed", int(self.seed))

    @property
    def period(self) -> float:
        """Sample period 1/rate [s]."""
        return 1.0 / self.rate

    def in_blackout(self, t: float) -> bool:
        """Whether a frame taken at ``t`` [s] falls in a blackout window ``[start, end)``."""
        return any(a <= t < b for a, b in self.blackouts)


class _Frame(NamedTuple):
    """One kept sample (only the detected rows), waiting in the latency queue."""

    t: float
    centers: FloatArray
    radii: FloatArray
    velocities: FloatArray
    A: FloatArray
    B: FloatArray
    capsule_radii: FloatArray
    box_centers: FloatArray
    box_rotations: FloatArray
    box_half_extents: FloatArray


def _mask(mask: ArrayLike | None, n: int, name: str) -> BoolArray:
    if mask is None:
        return np.ones(n, dtype=bool)
    m = np.asarray(mask)
    if m.shape != (n,) or m.dtype != np.bool_:
        raise ConfigError(f"{name}: expected a boolean mask of shape ({n},), got {m.dtype} {m.shape}")
    return m.copy()


class Perception:
    """Stateful obstacle sensor: call :meth:`step` once per tick with the true obstacles (fixed row order).

    Args:
        model: Sensor parameters.
        detected_spheres: Boolean mask (N,) of the sphere rows the sensor can see (None: all).
        detected_capsules: Boolean mask (K,) of the capsule rows it can see (None: all).
        detected_boxes: Boolean mask (M,) of the box rows it can see (None: all).

    Before the first frame has been delivered (t < t0 + latency), the first frame (taken at the first call,
    t0) is returned: the scene is assumed to have been at rest before the run starts.
    """

    def __init__(
        self,
        model: PerceptionModel,
        detected_spheres: ArrayLike | None = None,
        detected_capsules: ArrayLike | None = None,
        detected_boxes: ArrayLike | None = None,
    ) -> None:
        if not isinstance(model, PerceptionModel):
            raise ConfigError(f"model: expected a PerceptionModel, got {type(model).__name__}")
        self.model = model
        self._det_s_in = detected_spheres
        self._det_c_in = detected_capsules
        self._det_b_in = detected_boxes
        self.reset()

    def reset(self) -> None:
        """Forget every frame and restart the random generator from the seed."""
        self._rng = np.random.default_rng(self.model.seed)
        # Box centres draw from a stream of their own: adding a box changes no sphere or capsule value.
        self._rng_box = np.random.default_rng((self.model.seed, 1))
        self._last_k = -(2**62)
        self._last_t = -math.inf
        self._queue: deque[_Frame] = deque()
        self._held: Obstacles | None = None
        self._det_s: BoolArray = np.zeros(0, dtype=bool)
        self._det_c: BoolArray = np.zeros(0, dtype=bool)
        self._det_b: BoolArray = np.zeros(0, dtype=bool)
        self._started = False
        self._all_detected = True
        self.frames_taken = 0
        self.frames_dropped = 0

    def _frame(
        self, t: float, truth: Obstacles, noise: FloatArray | None, box_noise: FloatArray | None = None
    ) -> _Frame:
        vel = truth.sphere_velocities
        assert vel is not None  # Obstacles fills zeros
        s, c, k = self._det_s, self._det_c, self._det_b
        bc, brot, bhalf = truth.box_centers, truth.box_rotations, truth.box_half_extents
        if self._all_detected:  # no copy needed: Obstacles arrays are never written to
            centers, a, b, radii, cradii = (
                truth.sphere_centers,
                truth.capsule_A,
                truth.capsule_B,
                truth.sphere_radii,
                truth.capsule_radii,
            )
        else:
            centers, a, b = truth.sphere_centers[s], truth.capsule_A[c], truth.capsule_B[c]
            radii, cradii, vel = truth.sphere_radii[s], truth.capsule_radii[c], vel[s]
            bc, brot, bhalf = bc[k], brot[k], bhalf[k]
        if noise is not None:  # rows: sphere centres, capsule endpoints A, then B
            ns, nc = centers.shape[0], a.shape[0]
            centers = centers + noise[:ns]
            a = a + noise[ns : ns + nc]
            b = b + noise[ns + nc :]
        if box_noise is not None:
            bc = bc + box_noise
        return _Frame(t, centers, radii, vel, a, b, cradii, bc, brot, bhalf)

    def _take(self, t: float, truth: Obstacles) -> _Frame | None:
        """Sample the truth at ``t``; None when the frame is lost."""
        self.frames_taken += 1
        m = self.model
        # Noise is drawn for every frame, kept or not, so the noise stream does not depend on the drops.
        rows = int(self._det_s.sum()) + 2 * int(self._det_c.sum())
        noise = self._rng.standard_normal((rows, 3)) * m.noise_std if m.noise_std > 0.0 else None
        n_box = int(self._det_b.sum())
        box_noise = self._rng_box.standard_normal((n_box, 3)) * m.noise_std if m.noise_std > 0.0 and n_box else None
        lost = m.dropout > 0.0 and self._rng.random() < m.dropout
        if lost or m.in_blackout(t):
            self.frames_dropped += 1
            return None
        return self._frame(t, truth, noise, box_noise)

    def step(self, t: float, truth: Obstacles) -> Obstacles:
        """Feed the truth at time ``t`` [s]; return the obstacles the controller sees now.

        The returned object is reused until a newer frame is delivered (treat it as read-only).

        Raises:
            ConfigError: ``t`` goes backwards, or the number of rows differs from the first call.
        """
        if t < self._last_t:
            raise ConfigError(f"t: expected non-decreasing time, got {t} s after {self._last_t} s")
        self._last_t = t
        if not self._started:
            self._started = True
            self._det_s = _mask(self._det_s_in, truth.n_spheres, "detected_spheres")
            self._det_c = _mask(self._det_c_in, truth.n_capsules, "detected_capsules")
            self._det_b = _mask(self._det_b_in, truth.n_boxes, "detected_boxes")
            self._all_detected = bool(self._det_s.all() and self._det_c.all() and self._det_b.all())
        elif (
            truth.n_spheres != self._det_s.shape[0]
            or truth.n_capsules != self._det_c.shape[0]
            or truth.n_boxes != self._det_b.shape[0]
        ):
            raise ConfigError(
                f"truth: expected a fixed slot layout of {self._det_s.shape[0]} spheres, "
                f"{self._det_c.shape[0]} capsules and {self._det_b.shape[0]} boxes, got {truth.n_spheres}, "
                f"{truth.n_capsules} and {truth.n_boxes}"
            )
        m = self.model
        k = math.floor(t * m.rate + _EPS_T)
        if k > self._last_k:
            self._last_k = k
            frame = self._take(t, truth)
            if frame is None and self._held is None and not self._queue:
                frame = self._frame(t, truth, None)  # the first frame is never lost: start from the truth
            if frame is not None:
                self._queue.append(frame)
        due: _Frame | None = None
        if self._held is None and self._queue:
            due = self._queue.popleft()  # the first frame is delivered at once, later ones after the latency
        deadline = t - m.latency + _EPS_T
        while self._queue and self._queue[0].t <= deadline:
            due = self._queue.popleft()
        if due is not None:
            assert truth.plane_influence is not None
            self._held = Obstacles.trusted(
                sphere_centers=due.centers,
                sphere_radii=due.radii,
                sphere_velocities=due.velocities,
                plane_points=truth.plane_points,
                plane_normals=truth.plane_normals,
                plane_influence=truth.plane_influence,
                capsule_A=due.A,
                capsule_B=due.B,
                capsule_radii=due.capsule_radii,
                box_centers=due.box_centers,
                box_rotations=due.box_rotations,
                box_half_extents=due.box_half_extents,
                timestamp=due.t,
            )
        assert self._held is not None
        return self._held

    @property
    def dropout_fraction(self) -> float:
        """Fraction of the frames taken so far that were lost (random drops and blackouts)."""
        return self.frames_dropped / self.frames_taken if self.frames_taken else 0.0
