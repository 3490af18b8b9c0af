"""A sensed obstacle stream for the estimator tests: the truth through a :class:`Perception`, each new frame fed to
an :class:`ObstacleEstimator` as the controller does (on arrival), one control tick at a time."""

from __future__ import annotations

from collections.abc import Callable, Iterator

from pliant.estimation import ObstacleEstimator
from pliant.geometry.obstacles import Obstacles
from pliant.perception.sensor import Perception


def fed_ticks(
    sensor: Perception, est: ObstacleEstimator, truth: Callable[[float], Obstacles], duration: float, dt: float
) -> Iterator[tuple[float, Obstacles]]:
    """Yield (t, truth at t) per tick of ``dt`` [s] over ``duration`` [s], after ``est`` took any frame that arrived."""
    last = None
    for i in range(int(duration / dt)):
        t = i * dt
        now = truth(t)
        seen = sensor.step(t, now)
        if seen is not last:
            est.update(seen, received=t)
            last = seen
        yield t, now
