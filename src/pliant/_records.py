"""Fast constructors of frozen, slotted dataclasses for the records a control tick hands out.

A frozen dataclass's ``__init__`` sets each field through ``object.__setattr__`` (~70 ns a field: 1.8 µs for a
``ControlOutput``, a tenth of the fused tick). The constructor made here writes the slots through their member
descriptors instead (the same object, ~3x faster); it takes every field positionally and checks nothing, so it is
for the library's own hot paths, which build the records from values of the right types.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")


def slot_constructor(cls: type[T]) -> Callable[..., T]:
    """``make(*values) -> cls`` with one positional argument per field, in field order.

    Raises:
        TypeError: ``cls`` is not a dataclass with ``__slots__``.
    """
    if not dataclasses.is_dataclass(cls) or not hasattr(cls, "__slots__"):
        raise TypeError(f"expected a slotted dataclass, got {cls!r}")
    names = [f.name for f in dataclasses.fields(cls)]
    namespace: dict[str, Any] = {"_new": object.__new__, "_cls": cls}
    namespace.update({f"_set_{n}": getattr(cls, n).__set__ for n in names})
    body = "".join(f"    _set_{n}(o, {n})\n" for n in names)
    # generated like dataclasses' own __init__: one assignment per field, no loop
    exec(f"def make({', '.join(names)}):\n    o = _new(_cls)\n{body}    return o\n", namespace)
    make: Callable[..., T] = namespace["make"]
    make.__doc__ = f"A {cls.__name__} from all of its fields, positionally (unchecked)."
    return make


def slot_setter(cls: type[T], names: tuple[str, ...]) -> Callable[..., None]:
    """``set(obj, *values)``: write the fields ``names`` of an existing ``cls`` record through their slots.

    For records a hot path reuses instead of rebuilding (``Controller(reuse_outputs=True)``): a frozen record is
    changed in place, so only objects the caller was told are reused may be passed.

    Raises:
        TypeError: ``cls`` is not a slotted dataclass, or a name is not one of its fields.
    """
    if not dataclasses.is_dataclass(cls) or not hasattr(cls, "__slots__"):
        raise TypeError(f"expected a slotted dataclass, got {cls!r}")
    fields = {f.name for f in dataclasses.fields(cls)}
    unknown = [n for n in names if n not in fields]
    if unknown:
        raise TypeError(f"{cls.__name__}: expected field names, got {unknown}")
    namespace: dict[str, Any] = {f"_set_{n}": getattr(cls, n).__set__ for n in names}
    body = "".join(f"    _set_{n}(_record_, {n})\n" for n in names)  # a name no field has (a field ``o``...)
    exec(f"def set_fields(_record_, {', '.join(names)}):\n{body}", namespace)
    setter: Callable[..., None] = namespace["set_fields"]
    setter.__doc__ = f"Write {', '.join(names)} of a {cls.__name__} in place (unchecked)."
    return setter
