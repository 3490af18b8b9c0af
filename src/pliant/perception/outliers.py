"""Outlier points of a skeleton tracker: random jumps and scripted events (the sensor's outlier stream).

Part of :class:`pliant.perception.sensor.Perception`: which frame rows an event moves (its target, by slot form or
name), and each frame's displacements. Rows are in the *outlier row order*: detected sphere centres, capsule
endpoints A, then B, then box centres. Random outliers draw from their own stream, ``default_rng((seed, 3))``, for
every row of every frame taken, so the stream does not depend on which points jump or on the other features.
"""

from __future__ import annotations

import re
from collections import deque
from collections.abc import Sequence

import numpy as np

from pliant._types import BoolArray, FloatArray
from pliant.errors import ConfigError
from pliant.perception.sensor_model import PerceptionModel

#: A sample instant k/rate counts as reached when t is within this of it (ticks are float sums of dt).
EPS_T = 1e-9

#: The slot form of an outlier event's target: ``"sphere:3"``, ``"capsule:0"``, ``"box:1"`` (shape, truth slot).
_SLOT = re.compile(r"^(sphere|capsule|box):(\d+)$")


class OutlierScript:
    """The outlier displacements of each frame (:meth:`jumps`), with their counters.

    Args:
        model: The sensor's parameters at construction (its ``outlier_events`` name the targets).
        names: Names of the sphere, capsule and box slots (``None``: slot forms only), by shape kind.

    Raises:
        ConfigError: a target that is neither a slot form nor one of the names.
    """

    def __init__(self, model: PerceptionModel, names: dict[str, Sequence[str] | None]) -> None:
        self._names = {k: tuple(v) if v is not None else None for k, v in names.items()}
        self._events_given = model.outlier_events
        self._targets = [self._target(target) for _, target, _ in model.outlier_events]
        self.reset(model.seed)

    def _target(self, target: str) -> tuple[str, int]:
        """(shape, truth slot) of an outlier event's target (the slot range is checked with the layout)."""
        slot = _SLOT.match(target)
        if slot:
            return slot.group(1), int(slot.group(2))
        for shape, names in self._names.items():
            if names is not None and target in names:
                return shape, names.index(target)
        known = [n for names in self._names.values() if names for n in names]
        raise ConfigError(
            f"outlier_events: expected a target 'sphere:i', 'capsule:i', 'box:i' or one of the names {known}, "
            f"got {target!r}"
        )

    def check(self, sizes: dict[str, int], detected: dict[str, BoolArray]) -> None:
        """Every target within its kind's ``sizes`` and ``detected`` (the mask of the rows the sensor sees).

        Raises:
            ConfigError: a slot beyond the layout, or an undetected target.
        """
        for (_, name, _), (shape, slot) in zip(self._events_given, self._targets, strict=True):
            if slot >= sizes[shape]:
                raise ConfigError(
                    f"outlier_events: expected a {shape} slot below {sizes[shape]} for target {name!r}, got {slot}"
                )
            if not detected[shape][slot]:
                raise ConfigError(f"outlier_events: target {name!r} is undetected: the sensor never sees it")

    def reset(self, seed: int) -> None:
        """Restart the random stream and forget the events and counters (the layout comes with :meth:`start`)."""
        self._rng = np.random.default_rng((seed, 3))
        # Scripted events, in time order: (time, perceived rows in the outlier row order, displacement).
        self._events: deque[tuple[float, tuple[int, ...], FloatArray]] = deque()
        self._rows = 0
        #: Random outlier points drawn so far.
        self.random_count = 0
        #: Scripted events applied so far.
        self.events_applied = 0

    def start(self, sizes: dict[str, int], detected: dict[str, BoolArray]) -> None:
        """Fix the layout at the sensor's first call: check the targets, place the events on their rows.

        Raises:
            ConfigError: as :meth:`check`.
        """
        self.check(sizes, detected)
        s, c, b = detected["sphere"], detected["capsule"], detected["box"]
        ns, nc, nb = int(s.sum()), int(c.sum()), int(b.sum())
        self._rows = ns + 2 * nc + nb
        events = []
        for (t_ev, _, disp), (shape, slot) in zip(self._events_given, self._targets, strict=True):
            if shape == "sphere":
                rows: tuple[int, ...] = (int(s[:slot].sum()),)
            elif shape == "capsule":
                i = int(c[:slot].sum())
                rows = (ns + i, ns + nc + i)  # a whole capsule: both endpoints
            else:
                rows = (ns + 2 * nc + int(b[:slot].sum()),)
            events.append((t_ev, rows, np.array(disp)))
        events.sort(key=lambda e: e[0])
        self._events = deque(events)

    def jumps(self, t: float, model: PerceptionModel) -> FloatArray | None:
        """The displacements [m] of the frame taken at ``t`` (outlier row order), or None when no point jumps;
        ``model``: the sensor's parameters now (its outlier probability and magnitude)."""
        rows = self._rows
        jump: FloatArray | None = None
        if model.outlier_probability > 0.0:
            # Drawn for every row and frame, so the stream does not depend on which points jump.
            hit = self._rng.random(rows) < model.outlier_probability
            direction = self._rng.standard_normal((rows, 3))
            if hit.any():
                norm = np.linalg.norm(direction, axis=1, keepdims=True)
                unit = np.divide(direction, norm, out=np.zeros_like(direction), where=norm > 0.0)
                jump = np.where(hit[:, None], model.outlier_magnitude * unit, 0.0)
                self.random_count += int(hit.sum())
        while self._events and self._events[0][0] <= t + EPS_T:
            _, hit_rows, disp = self._events.popleft()
            if jump is None:
                jump = np.zeros((rows, 3))
            jump[list(hit_rows)] += disp
            self.events_applied += 1
        return jump
