"""OutlierScript: scripted events land on the right rows of the outlier row order, in time order; bad targets are
refused with the reason; random outliers come from their own stream."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.errors import ConfigError
from pliant.perception.outliers import OutlierScript
from pliant.perception.sensor_model import PerceptionModel

NAMES = {"sphere": ("head", "hand"), "capsule": ("arm",), "box": ("crate",)}
SIZES = {"sphere": 2, "capsule": 1, "box": 1}


def _mask(*values: bool) -> np.ndarray:
    return np.array(values, dtype=bool)


def test_events_move_their_rows_in_time_order_and_a_capsule_moves_both_endpoints():
    model = PerceptionModel(outlier_events=((0.2, "crate", (0.0, 0.0, 1.0)), (0.1, "arm", (0.5, 0.0, 0.0))))
    script = OutlierScript(model, NAMES)
    # the head is undetected: rows are hand, arm A, arm B, crate
    script.start(SIZES, {"sphere": _mask(False, True), "capsule": _mask(True), "box": _mask(True)})
    assert script.jumps(0.05, model) is None
    arm = script.jumps(0.1 - 1e-10, model)  # within EPS_T of the event: this frame
    assert arm is not None
    np.testing.assert_array_equal(arm, [[0, 0, 0], [0.5, 0, 0], [0.5, 0, 0], [0, 0, 0]])
    crate = script.jumps(0.3, model)
    assert crate is not None
    np.testing.assert_array_equal(crate, [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 1.0]])
    assert script.jumps(0.4, model) is None and script.events_applied == 2 and script.random_count == 0


@pytest.mark.parametrize(
    ("target", "detected", "match"),
    [
        ("leg", None, "one of the names"),
        ("sphere:7", None, "slot below 2"),
        ("head", {"sphere": _mask(False, True), "capsule": _mask(True), "box": _mask(True)}, "undetected"),
    ],
)
def test_a_bad_target_is_refused_with_the_reason(target, detected, match):
    model = PerceptionModel(outlier_events=((0.1, target, (0.1, 0.0, 0.0)),))
    with pytest.raises(ConfigError, match=match):
        script = OutlierScript(model, NAMES)
        script.check(SIZES, detected or {k: np.ones(n, dtype=bool) for k, n in SIZES.items()})


def test_random_outliers_draw_every_row_of_every_frame_from_their_own_seeded_stream():
    model = PerceptionModel(outlier_probability=0.3, outlier_magnitude=0.2, seed=5)
    runs = []
    for _ in range(2):
        script = OutlierScript(model, {"sphere": None, "capsule": None, "box": None})
        script.start(SIZES, {k: np.ones(n, dtype=bool) for k, n in SIZES.items()})
        runs.append([script.jumps(0.01 * k, model) for k in range(200)])
    hits = np.concatenate([np.linalg.norm(j, axis=1) for j in runs[0] if j is not None])
    moved = hits[hits > 0]
    np.testing.assert_allclose(moved, 0.2)  # every jump has the stated magnitude
    assert abs(moved.size / (200 * 5) - 0.3) < 0.05  # 5 rows a frame (2 spheres, 2 endpoints, 1 box)
    for a, b in zip(*runs, strict=True):  # the same seed: the same stream
        assert (a is None and b is None) or np.array_equal(a, b)
