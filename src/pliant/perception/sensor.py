"""What the controller sees of the obstacles: a camera or skeleton tracker with its rate, delay, noise and faults.

A :class:`Perception` is called once per control tick with the *true* obstacles. It samples them at the sensor rate,
adds Gaussian noise to every sphere centre, capsule endpoint and box centre (a box's orientation and extents, like
every radius, are passed as they are), lets single points jump (skeleton-tracker outliers, random or scripted:
:mod:`pliant.perception.outliers`), drops whole frames at random or inside blackout windows, and delivers each kept
frame when its own delay (``latency`` plus an optional jitter) has passed. Between deliveries the last delivered
frame is held, and its ``timestamp`` is the time it was *taken*, so the controller can measure staleness
(docs/safety.md §3, catalogue #15-17). Undetected rows are removed from every frame; each delivered frame carries
the truth slot index of its rows as track ids (``sphere_ids``, ``capsule_ids``, ``box_ids``), so a consumer (the
estimator, :mod:`pliant.estimation`) associates rows with bodies even when rows are missing. A camera measures
positions: the delivered velocities are zeros unless ``velocities`` asks for the truth. Planes (the workbench) are
passed through: they are known, not sensed.

Random streams: noise and dropouts draw from ``default_rng(seed)``, box noise from ``default_rng((seed, 1))``,
delay jitter from ``(seed, 2)``, outliers from ``(seed, 3)``. A stream is drawn for every frame taken (kept
or lost) and only when its feature is on, so turning a feature on or off leaves the other streams' values as
they were (with the new fields at their defaults the frames are those of the sensor before them).
"""

from __future__ import annotations

import heapq
import math
from collections import deque
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from pliant._types import BoolArray, FloatArray, IntArray
from pliant.errors import ConfigError
from pliant.geometry.obstacles import Obstacles, obstacles_from_fields
from pliant.perception.outliers import EPS_T, OutlierScript
from pliant.perception.sensor_model import OutlierEvent, PerceptionModel

__all__ = ["OutlierEvent", "Perception", "PerceptionModel"]


#: Redraws of a jittered delay below zero before the nominal latency is used instead (p(reject) <= 1/2 each).
_JITTER_TRIES = 64


class _Frame(NamedTuple):
    """One kept sample (only the detected rows), waiting in the delivery queue."""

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
    velocities_A: FloatArray
    velocities_B: FloatArray
    box_velocities: FloatArray
    delay: float


def _direct(m: PerceptionModel) -> bool:
    """Whether ``m`` is an ideal sensor without delay (no noise, drops, blackouts, outliers, latency or jitter): it
    delivers each frame in the tick it is taken and draws no random number, so :meth:`Perception.step` skips the
    frame queue for it."""
    return (
        m.latency == 0.0
        and m.latency_jitter == 0.0
        and m.noise_std == 0.0
        and m.dropout == 0.0
        and not m.blackouts
        and m.outlier_probability == 0.0
        and not m.outlier_events
    )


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
        sphere_names: Names of the sphere slots (N,), for ``outlier_events`` targets (None: slot forms only).
        capsule_names: Names of the capsule slots (K,).
        box_names: Names of the box slots (M,).

    Before the first frame has been delivered (t < t0 + delay), the first frame (taken at the first call,
    t0) is returned: the scene is assumed to have been at rest before the run starts.

    Counters: ``frames_taken``, ``frames_dropped`` (random drops and blackouts), ``frames_late`` (arrived after
    or with a newer frame: never delivered), ``outliers`` (random outlier points), ``outlier_events_applied``.

    Raises:
        ConfigError: an outlier event names an unknown or undetected body (here when names are given, else at
            the first :meth:`step`).
    """

    def __init__(
        self,
        model: PerceptionModel,
        detected_spheres: ArrayLike | None = None,
        detected_capsules: ArrayLike | None = None,
        detected_boxes: ArrayLike | None = None,
        *,
        sphere_names: Sequence[str] | None = None,
        capsule_names: Sequence[str] | None = None,
        box_names: Sequence[str] | None = None,
    ) -> None:
        if not isinstance(model, PerceptionModel):
            raise ConfigError(f"model: expected a PerceptionModel, got {type(model).__name__}")
        self.model = model
        self._det_s_in = detected_spheres
        self._det_c_in = detected_capsules
        self._det_b_in = detected_boxes
        names = {"sphere": sphere_names, "capsule": capsule_names, "box": box_names}
        self._outliers = OutlierScript(model, names)
        if all(v is not None for v in names.values()):  # layout known: check the events now
            sizes = {k: len(v) for k, v in names.items() if v is not None}
            masks = {"sphere": detected_spheres, "capsule": detected_capsules, "box": detected_boxes}
            self._outliers.check(sizes, {k: _mask(masks[k], sizes[k], f"detected_{k}s") for k in sizes})
        self.reset()

    def reset(self) -> None:
        """Forget every frame and restart the random generators from the seed."""
        seed = self.model.seed
        self._rng = np.random.default_rng(seed)
        # Box centres, delays and outliers draw from streams of their own: adding a box or turning jitter or
        # outliers on changes no other value.
        self._rng_box = np.random.default_rng((seed, 1))
        self._rng_delay = np.random.default_rng((seed, 2))
        self._outliers.reset(seed)
        self._last_k = -(2**62)
        self._last_t = -math.inf
        self._queue: deque[_Frame] = deque()  # no jitter: frames in take order are also in arrival order
        self._heap: list[tuple[float, int, _Frame]] = []  # jitter: (arrival time, take count, frame)
        self._held: Obstacles | None = None
        self._det_s: BoolArray = np.zeros(0, dtype=bool)
        self._det_c: BoolArray = np.zeros(0, dtype=bool)
        self._det_b: BoolArray = np.zeros(0, dtype=bool)
        self._started = False
        self._all_detected = True
        self._direct_model, self._direct = self.model, _direct(self.model)
        self._n_noise_rows = self._n_box = 0
        self.frames_taken = 0
        self.frames_dropped = 0
        self.frames_late = 0

    def _start(self, truth: Obstacles) -> None:
        """Fix the slot layout at the first call: masks, ids, zero velocities, the scripted events' rows."""
        self._started = True
        self._det_s = _mask(self._det_s_in, truth.n_spheres, "detected_spheres")
        self._det_c = _mask(self._det_c_in, truth.n_capsules, "detected_capsules")
        self._det_b = _mask(self._det_b_in, truth.n_boxes, "detected_boxes")
        self._all_detected = bool(self._det_s.all() and self._det_c.all() and self._det_b.all())
        self._layout = (truth.n_spheres, truth.n_capsules, truth.n_boxes)  # the rows each later call must have
        s, c, b = self._det_s, self._det_c, self._det_b
        # Track ids = truth slots of the detected rows: stable when undetected rows are left out.
        self._ids: tuple[IntArray, IntArray, IntArray] = (
            np.flatnonzero(s).astype(np.int64),
            np.flatnonzero(c).astype(np.int64),
            np.flatnonzero(b).astype(np.int64),
        )
        ns, nc, nb = int(s.sum()), int(c.sum()), int(b.sum())
        self._n_noise_rows, self._n_box = ns + 2 * nc, nb  # the rows each frame draws noise for
        self._zero_v = (np.zeros((ns, 3)), np.zeros((nc, 3)), np.zeros((nb, 3)))
        self._outliers.start(
            {"sphere": truth.n_spheres, "capsule": truth.n_capsules, "box": truth.n_boxes},
            {"sphere": s, "capsule": c, "box": b},
        )

    def _frame(
        self,
        t: float,
        truth: Obstacles,
        noise: FloatArray | None,
        box_noise: FloatArray | None = None,
        jump: FloatArray | None = None,
        delay: float | None = None,
    ) -> _Frame:
        """The detected rows of ``truth`` plus noise and outlier displacements ``jump`` (outlier row order)."""
        vel = truth.sphere_velocities
        va, vb, vx = truth.capsule_velocities_A, truth.capsule_velocities_B, truth.box_velocities
        assert vel is not None and va is not None and vb is not None and vx is not None  # Obstacles fills zeros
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
            va, vb, vx = va[c], vb[c], vx[k]
        if not self.model.velocities:
            vel, va, vb = self._zero_v[0], self._zero_v[1], self._zero_v[1]
            vx = self._zero_v[2]
        if noise is not None:  # rows: sphere centres, capsule endpoints A, then B
            ns, nc = centers.shape[0], a.shape[0]
            centers = centers + noise[:ns]
            a = a + noise[ns : ns + nc]
            b = b + noise[ns + nc :]
        if box_noise is not None:
            bc = bc + box_noise
        if jump is not None:  # rows: sphere centres, capsule endpoints A, B, box centres
            ns, nc = centers.shape[0], a.shape[0]
            centers = centers + jump[:ns]
            a = a + jump[ns : ns + nc]
            b = b + jump[ns + nc : ns + 2 * nc]
            bc = bc + jump[ns + 2 * nc :]
        d = self.model.latency if delay is None else delay
        return _Frame(t, centers, radii, vel, a, b, cradii, bc, brot, bhalf, va, vb, vx, d)

    def _delay(self) -> float:
        """This frame's delay [s]: N(latency, jitter²) truncated to >= 0 (redrawn); the latency without jitter."""
        m = self.model
        if m.latency_jitter == 0.0:
            return m.latency
        for _ in range(_JITTER_TRIES):
            d = m.latency + m.latency_jitter * float(self._rng_delay.standard_normal())
            if d >= 0.0:
                return d
        return m.latency

    def _take(self, t: float, truth: Obstacles) -> _Frame | None:
        """Sample the truth at ``t``; None when the frame is lost."""
        self.frames_taken += 1
        m = self.model
        # Noise is drawn for every frame, kept or not, so the noise stream does not depend on the drops.
        rows, n_box = self._n_noise_rows, self._n_box  # detected sphere centres + capsule endpoints; boxes
        noise = self._rng.standard_normal((rows, 3)) * m.noise_std if m.noise_std > 0.0 else None
        box_noise = self._rng_box.standard_normal((n_box, 3)) * m.noise_std if m.noise_std > 0.0 and n_box else None
        jump = self._outliers.jumps(t, m)
        delay = self._delay()
        lost = m.dropout > 0.0 and self._rng.random() < m.dropout
        if lost or (m.blackouts and m.in_blackout(t)):
            self.frames_dropped += 1
            return None
        return self._frame(t, truth, noise, box_noise, jump, delay)

    def _due_fifo(self, t: float) -> _Frame | None:
        """No jitter: every frame has the same delay, so the newest due frame is the last one popped."""
        due: _Frame | None = None
        if self._held is None and self._queue:
            due = self._queue.popleft()  # the first frame is delivered at once, later ones after the latency
        deadline = t - self.model.latency + EPS_T
        while self._queue and self._queue[0].t <= deadline:
            due = self._queue.popleft()
        return due

    def _due_jitter(self, t: float) -> _Frame | None:
        """Jitter: pop every frame whose own delay has passed; deliver the newest if it is newer than the held
        one, drop and count the rest (they arrived after, or together with, a newer frame)."""
        heap, due = self._heap, None
        newest = self._held.timestamp if self._held is not None else None
        while heap and heap[0][0] <= t + EPS_T:
            frame = heapq.heappop(heap)[2]
            if newest is None or frame.t > newest:
                if due is not None:
                    self.frames_late += 1  # the frame it replaces arrived in this tick with a newer one
                due, newest = frame, frame.t
            else:
                self.frames_late += 1
        return due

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
            self._start(truth)
        elif (truth.sphere_centers.shape[0], truth.capsule_A.shape[0], truth.box_centers.shape[0]) != self._layout:
            raise ConfigError(
                f"truth: expected a fixed slot layout of {self._det_s.shape[0]} spheres, "
                f"{self._det_c.shape[0]} capsules and {self._det_b.shape[0]} boxes, got {truth.n_spheres}, "
                f"{truth.n_capsules} and {truth.n_boxes}"
            )
        m = self.model
        if m is not self._direct_model:  # a model set after the reset
            self._direct_model, self._direct = m, _direct(m)
        jitter = m.latency_jitter > 0.0
        k = math.floor(t * m.rate + EPS_T)
        if k > self._last_k:
            self._last_k = k
            if self._direct:  # what _take, the queue and _due_fifo do for it: the frame of now, delivered now
                self.frames_taken += 1
                held = self._now(t, truth) if self._all_detected else self._deliver(self._frame(t, truth, None), truth)
                self._held = held
                return held
            frame = self._take(t, truth)
            if frame is None and self._held is None and not self._queue and not self._heap:
                frame = self._frame(t, truth, None)  # the first frame is never lost: start from the truth
            if frame is not None:
                if jitter and self._held is None:
                    self._queue.append(frame)  # the first frame is delivered at once
                elif jitter:
                    heapq.heappush(self._heap, (frame.t + frame.delay, self.frames_taken, frame))
                else:
                    self._queue.append(frame)
        if jitter:
            due = self._queue.popleft() if self._queue else self._due_jitter(t)
        else:
            due = self._due_fifo(t)
        if due is not None:
            self._held = self._deliver(due, truth)
        assert self._held is not None
        return self._held

    def _now(self, t: float, truth: Obstacles) -> Obstacles:
        """``_deliver(_frame(t, truth, None), truth)`` when every row is detected: the truth's own arrays (zero
        velocities unless the model reports them), taken at ``t``, without the frame in between."""
        if self.model.velocities:
            vel, va, vb, vx = (
                truth.sphere_velocities,
                truth.capsule_velocities_A,
                truth.capsule_velocities_B,
                truth.box_velocities,
            )
        else:
            vel, va, vx = self._zero_v
            vb = va
        ids = self._ids
        return obstacles_from_fields(
            truth.sphere_centers, truth.sphere_radii, vel, truth.plane_points, truth.plane_normals,
            truth.plane_influence, truth.capsule_A, truth.capsule_B, truth.capsule_radii, t, truth.box_centers,
            truth.box_rotations, truth.box_half_extents, va, vb, vx, ids[0], ids[1], ids[2],
        )  # fmt: skip

    def _deliver(self, due: _Frame, truth: Obstacles) -> Obstacles:
        """The obstacles of the delivered frame ``due``, with this tick's planes from ``truth`` (known, not sensed)."""
        assert truth.plane_influence is not None
        ids = self._ids
        # positional: a call with 19 keywords costs about a microsecond more, once per delivered frame
        return Obstacles.trusted(
            due.centers, due.radii, due.velocities, truth.plane_points, truth.plane_normals, truth.plane_influence,
            due.A, due.B, due.capsule_radii, due.t, due.box_centers, due.box_rotations, due.box_half_extents,
            due.velocities_A, due.velocities_B, due.box_velocities, ids[0], ids[1], ids[2],
        )  # fmt: skip

    @property
    def outliers(self) -> int:
        """Random outlier points drawn so far."""
        return self._outliers.random_count

    @property
    def outlier_events_applied(self) -> int:
        """Scripted outlier events applied so far."""
        return self._outliers.events_applied

    @property
    def dropout_fraction(self) -> float:
        """Fraction of the frames taken so far that were lost (random drops and blackouts)."""
        return self.frames_dropped / self.frames_taken if self.frames_taken else 0.0
