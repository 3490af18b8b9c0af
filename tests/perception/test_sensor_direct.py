"""The ideal sensor without delay skips the frame queue: the same frames, counters and held objects as the queue."""

from __future__ import annotations

import numpy as np
import pytest

from pliant.geometry.obstacles import Obstacles
from pliant.perception.sensor import Perception, PerceptionModel

FIELDS = (*Obstacles.__slots__,)


def _truth(t: float) -> Obstacles:
    """Two spheres, a capsule, a box and the workbench, all moving with t (true velocities non-zero)."""
    c = np.array([0.5 + 0.1 * np.sin(3.0 * t), 0.2 * t, 0.4])
    v = np.array([0.3 * np.cos(3.0 * t), 0.2, 0.0])
    return Obstacles(
        sphere_centers=[c, c + 0.3],
        sphere_radii=[0.1, 0.05],
        sphere_velocities=[v, v],
        capsule_A=[c - 0.2],
        capsule_B=[c + 0.2],
        capsule_radii=[0.04],
        plane_points=[[0.0, 0.0, 0.0]],
        plane_normals=[[0.0, 0.0, 1.0]],
        timestamp=t,
    ).with_boxes([c + 1.0], [np.eye(3)], [[0.1, 0.2, 0.3]], [v])


def _frames(model: PerceptionModel, direct: bool, detected: dict[str, np.ndarray]) -> tuple[list, Perception]:
    per = Perception(model, **detected)
    assert per._direct
    per._direct = direct  # False: the general path (take, queue, deliver) for the same model
    t, out = 0.0, []
    for _ in range(400):
        out.append(per.step(t, _truth(t)))
        t += 1e-3
    return out, per


@pytest.mark.parametrize(
    "model",
    [PerceptionModel(), PerceptionModel(rate=30.0), PerceptionModel(rate=100.0, velocities=True, seed=3)],
    ids=["1kHz", "30Hz", "velocities"],
)
@pytest.mark.parametrize("masked", [False, True], ids=["all", "undetected"])
def test_direct_path_delivers_what_the_queue_delivers(model: PerceptionModel, masked: bool) -> None:
    detected = (
        {
            "detected_spheres": np.array([True, False]),
            "detected_capsules": np.array([True]),
            "detected_boxes": np.array([False]),
        }
        if masked
        else {}
    )
    fast, per_fast = _frames(model, True, detected)
    slow, per_slow = _frames(model, False, detected)
    for i, (a, b) in enumerate(zip(fast, slow, strict=True)):
        for name in FIELDS:
            x, y = getattr(a, name), getattr(b, name)
            if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
                assert np.array_equal(x, y, equal_nan=True) and x.dtype == y.dtype, (i, name)
            else:
                assert x == y, (i, name)
        if i:  # a held frame is the same object until a newer one is delivered
            assert (a is fast[i - 1]) == (b is slow[i - 1]), i
    counters = ("frames_taken", "frames_dropped", "frames_late", "outliers", "outlier_events_applied")
    assert [getattr(per_fast, c) for c in counters] == [getattr(per_slow, c) for c in counters]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"latency": 0.01},
        {"latency_jitter": 0.01},
        {"noise_std": 0.001},
        {"dropout": 0.1},
        {"blackouts": ((1.0, 2.0),)},
        {"outlier_probability": 0.1},
        {"outlier_events": ((0.5, "sphere:0", (0.1, 0.0, 0.0)),)},
    ],
)
def test_any_delay_noise_or_fault_takes_the_queue(kwargs: dict) -> None:
    assert Perception(PerceptionModel())._direct
    assert not Perception(PerceptionModel(**kwargs))._direct


def test_a_model_set_after_the_reset_decides_the_path() -> None:
    per = Perception(PerceptionModel())
    per.model = PerceptionModel(latency=0.05)
    first = per.step(0.0, _truth(0.0))
    assert not per._direct
    assert per.step(0.01, _truth(0.01)) is first  # the latency holds the first frame
