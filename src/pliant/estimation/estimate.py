"""The estimator's output: the obstacles predicted to one time, with their uncertainty (docs/algorithm.md §9.3)."""

from __future__ import annotations

import math
from itertools import count

import numpy as np

from pliant._types import FloatArray, IntArray
from pliant.geometry.obstacles import Obstacles

#: Versions of the output layout, unique over every estimator (a consumer caching views compares them).
_VERSIONS = count(1)


class EstimatedObstacles:
    """The obstacles predicted to one time, with their uncertainty (reused: :meth:`ObstacleEstimator.predict`
    overwrites the arrays every tick; a new object and a new ``version`` come only when the track set changes).

    Attributes:
        obstacles: Positions and velocities predicted to ``t`` [m, m/s], radii, box rotations and half extents and
            planes of the latest frames (not inflated), the track ids; ``timestamp`` is ``t``.
        row_sigma: Predicted position std [m] per row, spheres then capsules then boxes, shape (N + K + M,):
            ``sqrt`` of the per-axis position variance; a capsule's is the larger of its endpoints'.
        sphere_sigma, capsule_sigma, box_sigma: Views of ``row_sigma`` per shape kind [m].
        sizes: Radii and half extents packed (sphere radii (N), capsule radii (K), box half extents (3M)) [m]; the
            radius arrays of ``obstacles`` are views of it.
        inflated: ``sizes`` grown by the uncertainty, laid out as ``sizes`` [m]: written by
            :meth:`ObstacleEstimator.predict_inflated` and by the safety layer's inflation (whose output views it).
        size_row: Row of ``row_sigma`` that each entry of ``sizes`` belongs to, shape (N + K + 3M,).
        t: Time the arrays are predicted to [s] (NaN before the first :meth:`ObstacleEstimator.predict`).
        measured: Time stamp of the newest frame the estimator took [s]; ``None`` before the first one.
        version: Changes whenever the arrays are reallocated (tracks opened or deleted, planes changed).
    """

    __slots__ = (
        "box_sigma",
        "capsule_sigma",
        "inflated",
        "measured",
        "obstacles",
        "row_sigma",
        "size_row",
        "sizes",
        "sphere_sigma",
        "t",
        "version",
    )

    def __init__(
        self,
        obstacles: Obstacles,
        row_sigma: FloatArray,
        sizes: FloatArray,
        size_row: IntArray,
        n: int,
        k: int,
        inflated: FloatArray | None = None,
    ) -> None:
        self.obstacles = obstacles
        self.row_sigma = row_sigma
        self.sphere_sigma = row_sigma[:n]
        self.capsule_sigma = row_sigma[n : n + k]
        self.box_sigma = row_sigma[n + k :]
        self.sizes = sizes
        self.inflated = np.zeros_like(sizes) if inflated is None else inflated
        self.size_row = size_row
        self.t = math.nan
        self.measured: float | None = None
        self.version = next(_VERSIONS)
