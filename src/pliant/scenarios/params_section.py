"""Config sections generated from the parameter dataclasses: one field list, the dataclass's own.

:func:`params_section` turns a frozen parameter dataclass (``ControllerParams``, ``DMPParams``,
``HumanWorker``, ...) into a pydantic model with exactly its init fields, their types (where pydantic can
check them; numpy-array fields are left to the dataclass) and their defaults, with unknown keys refused.
Validating a section also builds the dataclass once, so its ``__post_init__`` checks run at load time
and their message surfaces under the section's key (``controller.stiffness: expected 6 finite values``).
"""

from __future__ import annotations

import dataclasses
import re
import typing
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, TypeAdapter, create_model, model_validator
from pydantic_core import PydanticCustomError

from pliant.errors import PliantError

#: A parameter error message that names its field first: ``"name: ..."`` or ``"Class.name: ..."``.
_NAMED = re.compile(r"^(?:[A-Za-z_]\w*\.)?([A-Za-z_]\w*):\s*(.*)$", re.DOTALL)


class StrictSection(BaseModel):
    """Base of every config model: an unknown key is an error that lists the allowed ones."""

    model_config = ConfigDict(extra="forbid")

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            allowed = sorted(cls.model_fields)
            unknown = sorted(str(k) for k in data if k not in cls.model_fields)
            if unknown:
                raise PydanticCustomError(
                    "unknown_key",
                    "unknown key; expected one of {allowed}",
                    {"key": unknown[0], "keys": unknown, "allowed": allowed},
                )
        return data


class ParamsSection(StrictSection):
    """A config section that builds one parameter dataclass (``PARAMS``) from its fields."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    PARAMS: ClassVar[type]
    #: Fields of the section that are not the dataclass's (scenario-level settings such as ``human.floor``).
    EXTRA: ClassVar[tuple[str, ...]] = ()

    def params_kwargs(self) -> dict[str, Any]:
        """The dataclass's keyword arguments from this section."""
        return {k: getattr(self, k) for k in type(self).model_fields if k not in self.EXTRA}

    def to_params(self, **fixed: Any) -> Any:
        """The parameter dataclass; ``fixed`` sets fields the config does not own (e.g. ``floor``)."""
        return self.PARAMS(**self.params_kwargs(), **fixed)

    @model_validator(mode="after")
    def _build_once(self) -> ParamsSection:
        """Run the dataclass's own validation (``__post_init__``) and report it under the key it names."""
        try:
            self.to_params(**_probe_fixed(self.PARAMS, type(self).model_fields))
        except PliantError as exc:
            text = str(exc)
            match = _NAMED.match(text)
            if match and match.group(1) in type(self).model_fields:
                raise PydanticCustomError(
                    "params_error", "{message}", {"key": match.group(1), "message": match.group(2)}
                ) from None
            raise PydanticCustomError("params_error", "{message}", {"message": text}) from None
        return self


def _probe_fixed(cls: type, section_fields: dict[str, Any]) -> dict[str, Any]:
    """Defaults of dataclass init fields that the section leaves out (set by the caller at build time)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.init and not f.name.startswith("_") and f.name not in section_fields:
            if f.default is not dataclasses.MISSING:
                out[f.name] = f.default
            elif f.default_factory is not dataclasses.MISSING:
                out[f.name] = f.default_factory()
    return out


def _checkable(hint: Any) -> Any:
    """``hint`` if pydantic can validate it, else ``Any`` (numpy arrays: the dataclass checks those)."""
    try:
        TypeAdapter(hint)
    except Exception:  # pydantic raises several schema errors for types it cannot handle
        return Any
    return hint


def _plain(value: Any) -> Any:
    """A default as a JSON-ready value (numpy arrays and scalars to lists and floats)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def params_section(
    cls: type,
    *,
    exclude: tuple[str, ...] = (),
    base: type[ParamsSection] = ParamsSection,
    doc: str | None = None,
) -> type[ParamsSection]:
    """A pydantic model of the init fields of the dataclass ``cls`` (minus ``exclude``).

    Args:
        cls: A parameter dataclass whose ``__post_init__`` validates its values.
        exclude: Fields the config does not set (the builder passes them to :meth:`ParamsSection.to_params`).
        base: A :class:`ParamsSection` subclass with extra scenario-level fields (listed in its ``EXTRA``).
        doc: Docstring of the model (default: the dataclass's).
    """
    hints = typing.get_type_hints(cls)
    columns: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if not f.init or f.name.startswith("_") or f.name in exclude:
            continue
        if f.default is not dataclasses.MISSING:
            default: Any = _plain(f.default)
        elif f.default_factory is not dataclasses.MISSING:
            default = _plain(f.default_factory())
        else:
            default = ...
        columns[f.name] = (_checkable(hints[f.name]), default)
    model = create_model(f"{cls.__name__}Section", __base__=base, __doc__=doc or cls.__doc__, **columns)
    model.PARAMS = cls
    return model
