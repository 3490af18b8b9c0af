"""One sensor frame read for the estimator: per shape kind its ids, tracked points, sizes and valid rows (§9.2).

Also the association of a frame's rows to the tracks by id (:func:`track_slots`). Private to
:mod:`pliant.estimation`.
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np

from pliant._types import BoolArray, FloatArray, IntArray
from pliant.estimation._kernels import valid_rows
from pliant.geometry.obstacles import ROTATION_TOLERANCE, Obstacles

_NO_ROT = np.zeros((0, 3, 3))
#: One shape kind of a frame: ids, point blocks, sizes (rows, width), rotations (boxes) and the valid-row mask.
Kind: TypeAlias = tuple[IntArray, list[FloatArray], FloatArray, FloatArray | None, BoolArray]


def track_slots(known: IntArray, ids: IntArray, by_row: bool) -> IntArray:
    """Track slot of each frame row (-1: a new id); ``by_row``: the tracks are rows 0.. and so are the frame's."""
    if ids.shape == known.shape and (by_row or np.array_equal(ids, known)):
        return np.arange(ids.shape[0])
    index = {int(i): s for s, i in enumerate(known)}
    return np.array([index.get(int(i), -1) for i in ids], dtype=np.int64)


def read_frame(obs: Obstacles) -> list[Kind]:
    """Per kind: (ids, point blocks, sizes (rows, width), rotations or None, valid-row mask), as float64."""
    out: list[Kind] = []
    sc = np.asarray(obs.sphere_centers, dtype=np.float64).reshape(-1, 3)
    sr = np.asarray(obs.sphere_radii, dtype=np.float64).reshape(-1, 1)
    ca = np.asarray(obs.capsule_A, dtype=np.float64).reshape(-1, 3)
    cb = np.asarray(obs.capsule_B, dtype=np.float64).reshape(-1, 3)
    cr = np.asarray(obs.capsule_radii, dtype=np.float64).reshape(-1, 1)
    bc = np.asarray(obs.box_centers, dtype=np.float64).reshape(-1, 3)
    bh = np.asarray(obs.box_half_extents, dtype=np.float64).reshape(-1, 3)
    br = np.asarray(obs.box_rotations, dtype=np.float64).reshape(-1, 3, 3)
    if not (sc.shape[0] == sr.shape[0] and ca.shape[0] == cb.shape[0] == cr.shape[0]):
        raise ValueError("row counts of the sphere or capsule arrays do not match")
    if not bc.shape[0] == bh.shape[0] == br.shape[0]:
        raise ValueError("row counts of the box arrays do not match")
    for raw, rows, pts, size, rot in (
        (obs.sphere_ids, sc.shape[0], [sc], sr, None),
        (obs.capsule_ids, ca.shape[0], [ca, cb], cr, None),
        (obs.box_ids, bc.shape[0], [bc], bh, br),
    ):
        ids = np.arange(rows, dtype=np.int64) if raw is None else np.asarray(raw, dtype=np.int64).reshape(-1)
        if ids.shape[0] != rows:
            raise ValueError("an id array does not match its rows")
        valid: BoolArray = np.empty(rows, dtype=bool)
        valid_rows(pts[0], pts[-1], size, _NO_ROT if rot is None else rot, ROTATION_TOLERANCE, valid)
        if raw is not None and rows > 1:  # a repeated id: only its first row is a measurement
            first = np.unique(ids, return_index=True)[1]
            if first.shape[0] < rows:
                unique = np.zeros(rows, dtype=bool)
                unique[first] = True
                valid &= unique
        out.append((ids, pts, size, rot, valid))
    return out
