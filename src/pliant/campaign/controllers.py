"""The controllers a campaign compares, by name, as overrides of a scenario config.

Every variant is the project's controller (the ``Controller`` of :mod:`pliant.control.controller`) with some
settings changed, so every variant runs the same trials through the same plant, perception and safety layer and
differs only where its name says (docs/campaigns.md has one paragraph per controller).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pliant.errors import ConfigError

#: Stiffness factor of the stiff baseline (b) [-]; damping scales with its square root (same damping ratio).
STIFF_FACTOR = 10.0
_K = (200.0, 200.0, 200.0, 100.0, 100.0, 100.0)  # paper Table I [N/m x3, Nm/rad x3]
_D = (35.0, 35.0, 35.0, 20.0, 20.0, 20.0)  # [Ns/m x3, Nms/rad x3]


def _vector(values: tuple[float, ...], factor: float) -> str:
    return "[" + ", ".join(f"{v * factor:.6g}" for v in values) + "]"


@dataclass(frozen=True)
class ControllerVariant:
    """A controller of the comparison.

    Attributes:
        name: What the command line and the results call it.
        label: The issue's letter and a short description, for tables and plots.
        overrides: ``key.sub=value`` overrides of the scenario config (the scenario's own settings otherwise).
    """

    name: str
    label: str
    overrides: tuple[str, ...]


VARIANTS: dict[str, ControllerVariant] = {
    v.name: v
    for v in (
        ControllerVariant("compliant", "(a) compliant impedance, no avoidance", ("controller.use_avoidance=false",)),
        ControllerVariant(
            "stiff",
            f"(b) stiff impedance ({STIFF_FACTOR:g}x K) with the proposed avoidance",
            (
                f"controller.stiffness={_vector(_K, STIFF_FACTOR)}",
                f"controller.damping={_vector(_D, math.sqrt(STIFF_FACTOR))}",
            ),
        ),
        ControllerVariant(
            "ee_only",
            "(c) flange-only avoidance, Hoffmann et al. 2009 steering",
            ("controller.obstacle_coupling=flange_steering",),
        ),
        ControllerVariant("proposed", "(d) the proposed scheme, defaults", ()),
        ControllerVariant("law_a", "(e) proposed, law A", ("avoidance.law=A",)),
        ControllerVariant("law_l", "(e) proposed, the printed law L", ("avoidance.law=L",)),
        ControllerVariant("velocity_aware", "(f) proposed, velocity-aware barrier", ("avoidance.velocity_aware=true",)),
        ControllerVariant(
            "nullspace_first", "(f) proposed, nullspace-first split", ("controller.obstacle_split=nullspace_first",)
        ),
    )
}

#: What ``pliant campaign --trials`` compares by default.
DEFAULT_CONTROLLERS = ("compliant", "stiff", "proposed")


def variant(name: str) -> ControllerVariant:
    """The variant called ``name``. Raises ConfigError listing the known ones."""
    try:
        return VARIANTS[name]
    except KeyError:
        raise ConfigError(f"controller {name!r}: expected one of {', '.join(VARIANTS)}") from None


def parse_controllers(text: str | None) -> tuple[str, ...]:
    """A comma-separated list of variant names (``None``: the defaults), checked, without repeats."""
    if text is None:
        return DEFAULT_CONTROLLERS
    names = tuple(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
    if not names:
        raise ConfigError(f"--controllers: expected a comma-separated list of {', '.join(VARIANTS)}, got {text!r}")
    for n in names:
        variant(n)
    return names
