"""The fast constructors of the tick's records build the same objects as the dataclasses' own ``__init__``."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pliant._records import slot_constructor, slot_setter
from pliant.control.output import ControlOutput
from pliant.dmp.reference import Reference


def test_a_slot_constructor_builds_what_init_builds():
    v = np.arange(3.0)
    args = (v, v + 1, v + 2, np.array([1.0, 0, 0, 0]), v + 3, v + 4, 2.5, 0.75)
    fast, slow = slot_constructor(Reference)(*args), Reference(*args)
    for f in dataclasses.fields(Reference):
        assert getattr(fast, f.name) is getattr(slow, f.name)
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.x = 0.0  # still frozen


def test_a_slot_constructor_needs_a_slotted_dataclass():
    @dataclasses.dataclass(frozen=True)
    class Plain:
        a: int

    with pytest.raises(TypeError, match="slotted dataclass"):
        slot_constructor(Plain)
    with pytest.raises(TypeError):
        slot_constructor(ControlOutput)(1.0)  # every field, positionally


def test_a_slot_setter_writes_the_named_fields_in_place():
    v = np.arange(3.0)
    ref = Reference(v, v + 1, v + 2, np.array([1.0, 0, 0, 0]), v + 3, v + 4, 2.5, 0.75)
    set_scalars = slot_setter(Reference, ("time_scale", "x"))
    set_scalars(ref, 3.0, 0.5)
    assert (ref.time_scale, ref.x) == (3.0, 0.5) and ref.y is v
    with pytest.raises(TypeError, match="field names"):
        slot_setter(Reference, ("time_scale", "phase"))
