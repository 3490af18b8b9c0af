"""The controller's obstacle intake: each tick's observation checked, accepted or rejected as a whole, fed to the
estimator, and the view the avoidance sees (predicted and inflated, or aged) (docs/algorithm.md §7.3, §9).

A part of :class:`~pliant.control.controller.Controller` (its base class).
"""

from __future__ import annotations

from pliant.body.flags import SafetyFlag
from pliant.control.safety import ObstacleView, SafetyLayer
from pliant.estimation.estimator import ObstacleEstimator
from pliant.geometry.obstacles import Obstacles

_DROPPED = int(SafetyFlag.OBSTACLES_DROPPED)


class ObstacleIntake:
    """The observation in force and its bookkeeping: :class:`~pliant.control.controller.Controller` sets the
    attributes below (``obstacles_rejected``, ``last_rejection`` are public there)."""

    safety: SafetyLayer
    estimator: ObstacleEstimator | None
    obstacles_rejected: int
    last_rejection: str
    _last_obstacles: Obstacles
    _obstacles_received: float | None
    _previous: tuple[Obstacles, float | None]

    def _obstacle_stage(self, obstacles: Obstacles | None, t: float) -> tuple[int, ObstacleView, bool]:
        """This tick's obstacle observation checked, aged or estimated: (flags, the view, it arrived now)."""
        flags = 0
        arrived = False
        if obstacles is self._last_obstacles:  # the observation in force again (already accepted): it arrived now
            self._obstacles_received = t
            if self.estimator is not None and obstacles.timestamp is None:  # measured "now" again
                flags |= self._estimate(obstacles, t, False)
        elif obstacles is not None:
            arrived, bits = self._observe(obstacles, t)
            flags |= bits
            if arrived and self.estimator is not None:
                flags |= self._estimate(self._last_obstacles, t, True)
        if self.estimator is not None:
            if self.estimator.frame_bad_rows:  # rows the estimator skipped (the kernel's own drops: step 5)
                flags |= _DROPPED
            view = self.safety.predict_estimated(self.estimator, t)  # prediction + inflation: one kernel call
        else:
            view = self.safety.filter_obstacles(self._last_obstacles, t, self._obstacles_received)
        return flags, view, arrived

    def _observe(self, obstacles: object, t: float) -> tuple[bool, int]:
        """Take this tick's new observation if the safety layer accepts it: (arrived, flags)."""
        reason = self.safety.check_obstacles(obstacles)
        if reason:
            return False, self._reject(t, reason, False)
        assert isinstance(obstacles, Obstacles)  # check_obstacles accepts nothing else
        self._previous = (self._last_obstacles, self._obstacles_received)
        self._last_obstacles, self._obstacles_received = obstacles, t
        return True, 0

    def _estimate(self, obstacles: Obstacles, t: float, arrived: bool) -> int:
        """Feed an accepted observation to the estimator; arrays it cannot read reject the observation (flags)."""
        assert self.estimator is not None
        try:
            self.estimator.update(obstacles, received=t)
        except Exception as exc:  # arrays check_obstacles could not judge (an unvalidated Obstacles.trusted)
            return self._reject(t, f"the estimator rejected the arrays: {type(exc).__name__}", arrived)
        return 0

    def _reject(self, t: float, reason: str, arrived: bool) -> int:
        """Count a rejected observation; forget it if it arrived this tick (the previous one stays in force)."""
        self.obstacles_rejected += 1
        self.last_rejection = f"t={t}: {reason}"
        if arrived:
            self._last_obstacles, self._obstacles_received = self._previous
        return _DROPPED
