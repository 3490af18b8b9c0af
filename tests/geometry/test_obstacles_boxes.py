"""The oriented-box rows of ``Obstacles``: shape validation, the helpers, and ``sanitized`` (docs/algorithm.md §6.8)."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.errors import ShapeError
from pliant.geometry.obstacles import ROTATION_TOLERANCE, Obstacles, proper_rotations


def _rz(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_box_rows_default_empty_and_count() -> None:
    for ob in (Obstacles(), Obstacles.none(), Obstacles.workbench()):
        assert ob.box_centers.shape == (0, 3) and ob.box_rotations.shape == (0, 3, 3)
        assert ob.box_half_extents.shape == (0, 3) and ob.n_boxes == 0
    ob = Obstacles.workbench().with_boxes([[0.5, 0, 0.2], [0, 0.5, 0.1]], [np.eye(3), _rz(0.3)], [[0.1] * 3] * 2)
    assert ob.n_boxes == 2 and ob.count == 3 and ob.n_planes == 1
    assert ob.box_rotations.dtype == np.float64 and ob.box_rotations.shape == (2, 3, 3)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"box_centers": [[0, 0, 0]], "box_rotations": np.eye(3)[None], "box_half_extents": [[0.1] * 3] * 2}, "box"),
        ({"box_centers": [[0, 0, 0]], "box_rotations": np.eye(3), "box_half_extents": [[0.1] * 3]}, "box_rotations"),
        ({"box_centers": [[0, 0]], "box_rotations": np.eye(3)[None], "box_half_extents": [[0.1] * 3]}, "box_centers"),
        ({"box_centers": [[0, 0, 0]], "box_half_extents": [[0.1] * 3]}, "box_rotations"),
        ({"box_centers": [[0, 0, 0]], "box_rotations": np.eye(3)[None], "box_half_extents": [0.1] * 3}, "half"),
    ],
)
def test_box_shapes_are_validated(kwargs: dict, match: str) -> None:
    with pytest.raises(ShapeError, match=match):
        Obstacles(**kwargs)


def test_box_values_are_not_validated_but_sanitized() -> None:
    """Like the other rows: NaN, negative extents and bad rotations construct, and ``sanitized`` drops them."""
    good_r = _rz(0.7)
    rots = np.array([good_r, good_r, 1.001 * good_r, good_r @ np.diag([1, 1, -1.0]), good_r, np.zeros((3, 3))])
    rots[1, 0, 0] = np.nan
    centers = np.array([[0.5, 0, 0.2]] * 6)
    centers[4, 2] = np.inf
    half = np.array([[0.1, 0.2, 0.3]] * 6)
    half[5, 0] = -0.1
    bad_extra = Obstacles(box_centers=[[0, 0, 0]], box_rotations=np.eye(3)[None], box_half_extents=[[0.1, -1e-9, 0.1]])
    ob = Obstacles(box_centers=centers, box_rotations=rots, box_half_extents=half, timestamp=2.0)
    clean, dropped = ob.sanitized()
    assert dropped == 5 and clean.n_boxes == 1 and clean.timestamp == 2.0
    np.testing.assert_array_equal(clean.box_rotations[0], good_r)
    assert bad_extra.sanitized()[1] == 1
    same, none = Obstacles().with_boxes(centers[:1], rots[:1], half[:1]).sanitized()
    assert none == 0 and same.n_boxes == 1


def test_proper_rotations_tolerance() -> None:
    r = _rz(1.2)
    tiny = r + 0.1 * ROTATION_TOLERANCE
    big = r.copy()
    big[0, 0] += 10 * ROTATION_TOLERANCE
    mask = proper_rotations(np.array([r, tiny, big, -r, np.full((3, 3), np.nan)]))
    assert mask.tolist() == [True, True, False, False, False]
    assert proper_rotations(np.zeros((0, 3, 3))).shape == (0,)


def test_trusted_without_boxes_shares_empty_rows() -> None:
    e3, e1 = np.zeros((0, 3)), np.zeros(0)
    a = Obstacles.trusted(e3, e1, e3, e3, e3, e1, e3, e3, e1, None)
    b = Obstacles.trusted(e3, e1, e3, e3, e3, e1, e3, e3, e1, 1.0, e3, np.zeros((0, 3, 3)), e3)
    assert a.n_boxes == 0 and b.n_boxes == 0 and a.count == 0
    assert a.box_rotations.shape == (0, 3, 3) and a.box_rotations.flags.writeable  # one numba type
