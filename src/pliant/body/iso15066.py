"""ISO/TS 15066:2016 Annex A body model: contact limits, effective mass and stiffness per body region.

The numbers live in one data file, ``body/data/iso15066.yaml`` (Tables A.2 and A.3, with the citation);
this module only loads and exposes them. The transient-contact energy model of Annex A is
:func:`max_relative_speed`. These are thresholds for reporting simulated contacts, not a certified safety
function (docs/safety.md §1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from functools import cache
from importlib import resources
from typing import Any, Literal

import yaml

from pliant.errors import ConfigError

#: Moving mass of the KUKA LBR iiwa 14 R820, links 1-7 (base excluded) [kg] (docs/safety.md §1.2).
IIWA14_MOVING_MASS = 25.6

#: Pressure unit conversion: 1 N/cm² = 1e4 Pa.
_N_PER_CM2_TO_PA = 1.0e4


class BodyRegion(str, Enum):
    """The twelve body regions of ISO/TS 15066 Table A.3 (Table A.2 groups its specific areas by them)."""

    SKULL_FOREHEAD = "skull_forehead"
    FACE = "face"
    NECK = "neck"
    BACK_SHOULDERS = "back_shoulders"
    CHEST = "chest"
    ABDOMEN = "abdomen"
    PELVIS = "pelvis"
    UPPER_ARM = "upper_arm"
    LOWER_ARM = "lower_arm"
    HAND = "hand"
    THIGH = "thigh"
    LOWER_LEG = "lower_leg"

    @classmethod
    def parse(cls, value: BodyRegion | str) -> BodyRegion:
        """Return the region named ``value`` (case-insensitive; a few plural/short aliases accepted).

        Raises:
            ConfigError: the name is not an ISO/TS 15066 body region.
        """
        if isinstance(value, BodyRegion):
            return value
        if not isinstance(value, str):
            raise ConfigError(f"body region: expected a region name (str), got {value!r}")
        key = "_".join(value.strip().lower().replace("-", " ").replace("&", " ").split())
        key = _ALIASES.get(key, key)
        try:
            return cls(key)
        except ValueError:
            names = ", ".join(r.value for r in cls)
            raise ConfigError(f"body region: expected one of {names}; got {value!r}") from None


_ALIASES = {
    "skull": "skull_forehead",
    "forehead": "skull_forehead",
    "head": "skull_forehead",
    "back": "back_shoulders",
    "shoulders": "back_shoulders",
    "shoulder": "back_shoulders",
    "hands": "hand",
    "hands_fingers": "hand",
    "forearm": "lower_arm",
    "upper_arms": "upper_arm",
    "lower_arms": "lower_arm",
    "thighs": "thigh",
    "thighs_knees": "thigh",
    "lower_legs": "lower_leg",
}


@dataclass(frozen=True, slots=True)
class RegionData:
    """ISO/TS 15066 Annex A data of one body region.

    Attributes:
        region: The body region.
        quasi_static_force: Permissible quasi-static contact force [N] (Table A.2).
        transient_force: Permissible transient contact force [N], or None when transient contact is not
            permitted (skull/forehead, face).
        pressures: Specific area -> (quasi-static, transient or None) permissible pressure [Pa].
        stiffness: Effective spring constant K [N/m] (Table A.3, given there in N/mm).
        effective_mass: Effective mass m_H [kg] (Table A.3).
    """

    region: BodyRegion
    quasi_static_force: float
    transient_force: float | None
    pressures: dict[str, tuple[float, float | None]]
    stiffness: float
    effective_mass: float

    @property
    def min_quasi_static_pressure(self) -> float:
        """Smallest quasi-static pressure limit over the region's specific areas [Pa] (conservative)."""
        return min(p for p, _ in self.pressures.values())

    @property
    def min_transient_pressure(self) -> float | None:
        """Smallest transient pressure limit [Pa], or None when transient contact is not permitted."""
        vals = [p for _, p in self.pressures.values() if p is not None]
        return min(vals) if vals else None


@cache
def table() -> dict[BodyRegion, RegionData]:
    """Load the Annex A tables from the package data file (cached)."""
    text = resources.files("pliant.body").joinpath("data/iso15066.yaml").read_text(encoding="utf-8")
    raw: dict[str, Any] = yaml.safe_load(text)
    out: dict[BodyRegion, RegionData] = {}
    for name, entry in raw["regions"].items():
        region = BodyRegion(name)
        tr = entry["transient_force_N"]
        pressures = {
            area: (float(qs) * _N_PER_CM2_TO_PA, None if t is None else float(t) * _N_PER_CM2_TO_PA)
            for area, (qs, t) in entry["pressures_N_per_cm2"].items()
        }
        out[region] = RegionData(
            region=region,
            quasi_static_force=float(entry["quasi_static_force_N"]),
            transient_force=None if tr is None else float(tr),
            pressures=pressures,
            stiffness=float(entry["stiffness_N_per_m"]),
            effective_mass=float(entry["effective_mass_kg"]),
        )
    if set(out) != set(BodyRegion):
        raise ConfigError(f"iso15066.yaml: expected all {len(BodyRegion)} regions, got {sorted(out)}")
    return out


def region_data(region: BodyRegion | str) -> RegionData:
    """All Annex A data of ``region`` (a :class:`BodyRegion` or its name)."""
    return table()[BodyRegion.parse(region)]


def limits(region: BodyRegion | str) -> tuple[float, float | None]:
    """Permissible contact forces of ``region``: (quasi-static [N], transient [N] or None = not permitted)."""
    d = region_data(region)
    return d.quasi_static_force, d.transient_force


def effective_mass(region: BodyRegion | str) -> float:
    """Effective mass m_H of ``region`` [kg] (Table A.3)."""
    return region_data(region).effective_mass


def stiffness(region: BodyRegion | str) -> float:
    """Effective spring constant K of ``region`` [N/m] (Table A.3)."""
    return region_data(region).stiffness


def reduced_mass(region: BodyRegion | str, robot_moving_mass: float, payload: float = 0.0) -> float:
    """Two-body reduced mass μ = (1/m_H + 1/m_R)⁻¹ with m_R = M/2 + m_L [kg] (Annex A, eq. A.4/A.5).

    Args:
        region: Body region hit.
        robot_moving_mass: Total moving mass M of the robot [kg] (> 0).
        payload: Effective payload m_L [kg] (≥ 0).
    """
    if not (math.isfinite(robot_moving_mass) and robot_moving_mass > 0.0):
        raise ConfigError(f"robot_moving_mass: expected a finite mass > 0 kg, got {robot_moving_mass!r}")
    if not (math.isfinite(payload) and payload >= 0.0):
        raise ConfigError(f"payload: expected a finite mass >= 0 kg, got {payload!r}")
    m_r = 0.5 * robot_moving_mass + payload
    m_h = effective_mass(region)
    return 1.0 / (1.0 / m_h + 1.0 / m_r)


def max_relative_speed(
    region: BodyRegion | str,
    robot_moving_mass: float = IIWA14_MOVING_MASS,
    payload: float = 0.0,
    *,
    contact: Literal["transient", "quasi_static"] = "transient",
    contact_area: float | None = None,
) -> float:
    """Largest robot-human relative speed whose contact stays within the limit [m/s] (Annex A energy model).

    The contact energy ``E = F²/(2k) = ½ μ v_rel²`` gives ``v_rel,max = F_max / √(μ k)``; when a contact
    area is given and the pressure limit governs, ``F_max = min(F_limit, p_max · A)`` with the region's
    smallest pressure limit (conservative over its specific areas).

    Args:
        region: Body region hit.
        robot_moving_mass: Total moving mass M of the robot [kg] (default: iiwa 14, 25.6 kg).
        payload: Payload m_L [kg].
        contact: ``"transient"`` (limits ×2) or ``"quasi_static"``.
        contact_area: Smaller of the two contact surfaces [m²], or None to use the force limit only.

    Returns:
        v_rel,max [m/s]; 0.0 for a transient contact where none is permitted (skull/forehead, face).

    Raises:
        ConfigError: unknown region, non-positive mass, negative payload or area, unknown contact type.
    """
    d = region_data(region)
    mu = reduced_mass(d.region, robot_moving_mass, payload)
    if contact == "transient":
        force, pressure = d.transient_force, d.min_transient_pressure
    elif contact == "quasi_static":
        force, pressure = d.quasi_static_force, d.min_quasi_static_pressure
    else:
        raise ConfigError(f"contact: expected 'transient' or 'quasi_static', got {contact!r}")
    if force is None:
        return 0.0
    if contact_area is not None:
        if not (math.isfinite(contact_area) and contact_area > 0.0):
            raise ConfigError(f"contact_area: expected a finite area > 0 m², got {contact_area!r}")
        if pressure is not None:
            force = min(force, pressure * contact_area)
    return force / math.sqrt(mu * d.stiffness)
