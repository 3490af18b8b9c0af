"""``Obstacles.trusted``: every argument lands in its own field, by position as by keyword (no copy, no check)."""

from __future__ import annotations

import inspect

import numpy as np

from pliant.geometry.obstacles import Obstacles


def _arguments() -> dict[str, object]:
    """A distinct object per parameter of ``trusted`` (arrays of consistent shapes, a float time stamp)."""
    out: dict[str, object] = {}
    for name in inspect.signature(Obstacles.trusted).parameters:
        if name == "timestamp":
            out[name] = 1.25
        elif name.endswith("_ids"):
            out[name] = np.arange(2, dtype=np.int64)
        elif name in ("sphere_radii", "capsule_radii", "plane_influence"):
            out[name] = np.full(2, 0.1)
        elif name == "box_rotations":
            out[name] = np.tile(np.eye(3), (2, 1, 1))
        else:
            out[name] = np.zeros((2, 3))
    return out


def test_every_parameter_sets_its_own_field_by_position_and_by_keyword() -> None:
    args = _arguments()
    assert set(args) == set(Obstacles.__slots__)
    for ob in (Obstacles.trusted(*args.values()), Obstacles.trusted(**args)):  # type: ignore[arg-type]
        for name, value in args.items():
            assert getattr(ob, name) is value, name


def test_left_out_velocities_are_zeros_and_ids_none() -> None:
    args = _arguments()
    for name in ("capsule_velocities_A", "capsule_velocities_B", "box_velocities", *(n for n in args if "ids" in n)):
        del args[name]
    ob = Obstacles.trusted(**args)  # type: ignore[arg-type]
    assert ob.capsule_velocities_A is not None and ob.box_velocities is not None
    assert ob.capsule_velocities_A.shape == (2, 3) and not ob.capsule_velocities_A.any()
    assert ob.box_velocities.shape == (2, 3) and not ob.box_velocities.any()
    assert ob.sphere_ids is None and ob.capsule_ids is None and ob.box_ids is None
