"""The obstacle half of the safety layer: which observations the controller may use, and how they are grown for
what it does not know (docs/algorithm.md §7.3, §9.4). :class:`ObstacleGate` is a base class of
:class:`~pliant.control.safety.SafetyLayer`, which holds the state it works on (its parameters, the bound and the
inflation's buffers).
"""

from __future__ import annotations

import math
from numbers import Real
from types import SimpleNamespace
from typing import NamedTuple

import numpy as np

from pliant._types import FloatArray
from pliant.body.flags import SafetyFlag
from pliant.control._kernels import observation_check
from pliant.control.params import SafetyParams
from pliant.estimation._kernels import inflate_sizes
from pliant.estimation.estimate import EstimatedObstacles
from pliant.estimation.estimator import ObstacleEstimator
from pliant.geometry.obstacles import Obstacles

#: The flag values as plain ints: IntFlag arithmetic costs ~1 us per operation, several times per tick.
_F = SimpleNamespace(**{name: int(member) for name, member in SafetyFlag.__members__.items()})
#: Builds a record from a tuple, as ``NamedTuple._make`` does, without the generated ``__new__``.
_new = tuple.__new__
_set = object.__setattr__


class ObstacleView(NamedTuple):
    """The obstacles the avoidance uses this tick (:meth:`SafetyLayer.filter_obstacles`).

    Attributes:
        obstacles: The observation, with radii inflated when it is stale (``"age"``), or the estimate predicted to
            this tick with radii inflated by its uncertainty (``"uncertainty"``).
        pause: The newest frame is older than ``stale_timeout`` (or its age is not finite): pause the DMP.
        flags: ``OBSTACLES_STALE`` (the newest frame is older than this tick) and ``DMP_PAUSED`` bits.
    """

    obstacles: Obstacles
    pause: bool
    flags: int


def _finite_real(value: Real) -> bool:
    """``math.isfinite`` that also answers for ints beyond the float range (``10**400`` is not finite here)."""
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


class ObstacleGate:
    """Checks obstacle observations and grows them by their age or their uncertainty (the ``SafetyLayer``'s
    obstacle methods; the layer sets the attributes below in its ``__init__``)."""

    params: SafetyParams
    _bound: float
    _outage_after: float
    _grown_version: int
    _grown: FloatArray
    _grown_obstacles: Obstacles
    _grown_views: tuple[ObstacleView, ObstacleView, ObstacleView]
    _k: float
    _grow_max: float

    def check_obstacles(self, obstacles: object) -> str:
        """Why an obstacle observation must be rejected as a whole, or ``""`` when it may be used.

        Rejected: a value that is not an :class:`Obstacles`; a time stamp that is neither ``None`` nor a finite
        real number; arrays of the wrong rank or whose row counts do not match; a finite coordinate or sphere
        speed [m/s] beyond ``SafetyParams.obstacle_bound`` in magnitude, or a radius, influence or box half extent [m]
        above it (1e3 by default: no workcell measurement is that large, and a witness point on such a segment carries
        ~1e-16 of it in round-off). Rows with NaN/inf or a negative radius are not judged here: the avoidance
        kernel drops them row by row (docs/algorithm.md §6.8). Never raises.
        """
        if type(obstacles) is not Obstacles:
            return f"not an Obstacles: {type(obstacles).__name__}"
        ts = obstacles.timestamp
        if ts is None or (type(ts) is float and math.isfinite(ts)):  # the common cases first (the ABC check: ~0.3 us)
            pass
        elif isinstance(ts, bool) or not isinstance(ts, Real) or not _finite_real(ts):
            return f"time stamp not a finite real number: {ts!r}"
        o = obstacles
        try:
            rows = len(o.sphere_centers) + len(o.plane_points) + len(o.capsule_A) + len(o.box_centers)
        except TypeError:
            return "malformed arrays: not sized"
        if rows > self.params.max_obstacle_rows:
            return f"{rows} obstacle rows; expected at most max_obstacle_rows = {self.params.max_obstacle_rows}"
        try:
            code = observation_check(
                o.sphere_centers, o.sphere_radii, o.sphere_velocities, o.plane_points, o.plane_normals,
                o.plane_influence, o.capsule_A, o.capsule_B, o.capsule_radii, self._bound,
            )  # fmt: skip
            if code == 0 and (o.box_centers.shape[0] or o.box_rotations.shape[0] or o.box_half_extents.shape[0]):
                code = _box_check(o.box_centers, o.box_rotations, o.box_half_extents, self._bound)
            if code == 0 and (o.capsule_A.shape[0] or o.box_centers.shape[0]):
                code = _velocity_check(o, self._bound)
        except Exception as exc:  # arrays of the wrong type or rank (an unvalidated ``Obstacles.trusted``)
            return f"malformed arrays: {type(exc).__name__}"
        if code == 1:
            return "malformed arrays: row counts, widths or ranks do not match"
        if code == 2:
            return f"a value beyond the physical bound of {self._bound:g} m (or m/s)"
        return ""

    def filter_obstacles(self, obstacles: Obstacles, t: float, received: float | None = None) -> ObstacleView:
        """The ``"age"`` rule: inflate stale obstacles and decide whether to pause the DMP (docs/algorithm.md §7.3).

        The age is ``t`` minus the observation's own time stamp, or minus ``received`` (when the controller
        got it) for an observation without one; with neither it counts as fresh. A time stamp later than its
        arrival counts from the arrival, so that a reused observation always ages.
        """
        stamp = obstacles.timestamp
        if stamp is None:
            stamp = received
        elif received is not None and stamp > received:
            stamp = received
        if stamp is None:
            return ObstacleView(obstacles, False, _F.NONE)
        age = t - stamp
        if not math.isfinite(age):
            return ObstacleView(obstacles, True, _F.OBSTACLES_STALE | _F.DMP_PAUSED)
        if age <= 1e-9:
            return _new(ObstacleView, (obstacles, False, _F.NONE))
        grow = self.params.obstacle_speed_bound * age
        o = obstacles
        assert o.sphere_velocities is not None and o.plane_influence is not None
        inflated = Obstacles.trusted(
            o.sphere_centers,
            o.sphere_radii + grow,
            o.sphere_velocities,
            o.plane_points,
            o.plane_normals,
            o.plane_influence,
            o.capsule_A,
            o.capsule_B,
            o.capsule_radii + grow,
            o.timestamp,
            o.box_centers,
            o.box_rotations,
            o.box_half_extents + grow,  # the grown box contains the box swept by ``grow`` in every direction
            o.capsule_velocities_A,
            o.capsule_velocities_B,
            o.box_velocities,
            o.sphere_ids,
            o.capsule_ids,
            o.box_ids,
        )
        pause = age > self.params.stale_timeout
        return ObstacleView(inflated, pause, _F.OBSTACLES_STALE | (_F.DMP_PAUSED if pause else _F.NONE))

    def filter_estimated(self, estimate: EstimatedObstacles, t: float) -> ObstacleView:
        """The estimate predicted to ``t`` with every radius and box half extent grown by its uncertainty, and the
        DMP pause of an outage (docs/algorithm.md §9.4).

        Each size grows by ``min(inflation_sigmas * sigma_row, inflation_bound)``, sigma the row's predicted position
        std. The age is ``t`` minus the newest frame's time stamp (``estimate.measured``): above 0 the flag
        ``OBSTACLES_STALE`` says that the obstacles are predicted from a frame older than this tick (latency,
        a dropped frame); above ``outage_after`` every size grows by ``obstacle_speed_bound * (age - outage_after)``
        on top (an outage: the speed bound covers what the sensor has not shown); above ``stale_timeout``, or not
        finite, the DMP pauses (``DMP_PAUSED``): no frame for that long is an outage, whatever the estimate says.
        No frame yet: nothing to pause for. Allocation-free while the track set stays the same; never raises.
        """
        if estimate.version != self._grown_version:
            self._grow_into(estimate)
        inflate_sizes(estimate.sizes, estimate.size_row, estimate.row_sigma, self._k, self._grow_max, self._grown)
        return self._estimated_view(estimate, t)

    def predict_estimated(self, estimator: ObstacleEstimator, t: float) -> ObstacleView:
        """``filter_estimated(estimator.predict(t), t)`` with the prediction and the inflation in one compiled call
        (:meth:`~pliant.estimation.ObstacleEstimator.predict_inflated`; the control tick's path, the same numbers)."""
        estimate = estimator.estimate
        if estimate.version != self._grown_version:
            self._grow_into(estimate)
        estimator.predict_inflated(t, self._k, self._grow_max)
        return self._estimated_view(estimate, t)

    def _estimated_view(self, estimate: EstimatedObstacles, t: float) -> ObstacleView:
        """The inflated obstacles stamped ``estimate.t`` and the stale flag and DMP pause of the frame's age (one of
        three records made by :meth:`_grow_into`: immutable, and building one costs ~0.4 us of the tick)."""
        _set(self._grown_obstacles, "timestamp", estimate.t)
        fresh, stale, paused = self._grown_views
        stamp = estimate.measured
        if stamp is None:
            return fresh
        age = t - stamp
        if age <= 1e-9:
            return fresh
        if age > self._outage_after:  # an outage: the speed bound covers what the sensor has not shown (§9.4)
            self._grown += self.params.obstacle_speed_bound * (age - self._outage_after) if math.isfinite(age) else 0.0
        if age > self.params.stale_timeout or not math.isfinite(age):
            return paused
        return stale

    def _grow_into(self, estimate: EstimatedObstacles) -> None:
        """A new track set: an ``Obstacles`` sharing the estimate's arrays, its sizes views of ``estimate.inflated``
        (where :meth:`predict_estimated`'s kernel writes them)."""
        o = estimate.obstacles
        n, k, m = o.n_spheres, o.n_capsules, o.n_boxes
        grown = estimate.inflated
        assert o.sphere_velocities is not None and o.plane_influence is not None
        self._grown_obstacles = Obstacles.trusted(
            o.sphere_centers, grown[:n], o.sphere_velocities, o.plane_points, o.plane_normals, o.plane_influence,
            o.capsule_A, o.capsule_B, grown[n : n + k], o.timestamp, o.box_centers, o.box_rotations,
            grown[n + k :].reshape(m, 3), o.capsule_velocities_A, o.capsule_velocities_B, o.box_velocities,
            o.sphere_ids, o.capsule_ids, o.box_ids,
        )  # fmt: skip
        self._grown = grown
        self._grown_version = estimate.version
        out = self._grown_obstacles
        self._grown_views = (
            ObstacleView(out, False, _F.NONE),
            ObstacleView(out, False, _F.OBSTACLES_STALE),
            ObstacleView(out, True, _F.OBSTACLES_STALE | _F.DMP_PAUSED),
        )


def _box_check(bc: FloatArray, br: FloatArray, bh: FloatArray, bound: float) -> int:
    """``observation_check``'s codes for the box rows (run only when there are boxes; rotation entries and centre
    coordinates are judged by magnitude, half extents by value; non-finite and bad rotations are the kernel's)."""
    if bc.ndim != 2 or br.ndim != 3 or bh.ndim != 2 or bc.shape[1] != 3 or br.shape[1:] != (3, 3) or bh.shape[1] != 3:
        return 1
    if br.shape[0] != bc.shape[0] or bh.shape[0] != bc.shape[0]:
        return 1
    beyond = np.any((np.abs(bc) > bound) & np.isfinite(bc)) or np.any((np.abs(br) > bound) & np.isfinite(br))
    return 2 if beyond or np.any((bh > bound) & np.isfinite(bh)) else 0


def _velocity_check(o: Obstacles, bound: float) -> int:
    """``observation_check``'s codes for the capsule endpoint and box velocities [m/s] (run only when there are
    capsules or boxes): rows that match their shapes, finite speeds within ``bound``."""
    va, vb, vx = o.capsule_velocities_A, o.capsule_velocities_B, o.box_velocities
    if va is None or vb is None or vx is None:
        return 1
    k, m = o.capsule_A.shape[0], o.box_centers.shape[0]
    if va.shape != (k, 3) or vb.shape != (k, 3) or vx.shape != (m, 3):
        return 1
    beyond = [np.any((np.abs(v) > bound) & np.isfinite(v)) for v in (va, vb, vx) if v.shape[0]]
    return 2 if any(beyond) else 0
