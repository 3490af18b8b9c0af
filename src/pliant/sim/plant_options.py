"""The simulated plant's physical options (:class:`PlantOptions`): time step, joint friction, payload, integrator,
and how a physical body touches the robot (the ISO/TS 15066 tissue contact of :mod:`pliant.sim.tissue`)."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from pliant.errors import ConfigError
from pliant.robot.description import DEFAULT_JOINT_DAMPING


@dataclass(frozen=True, slots=True)
class PlantOptions:
    """Physical properties of the simulated plant.

    Attributes:
        timestep: Physics step [s].
        armature: Rotor inertia per joint [kg m^2]; use the controller model's value (None: the robot
            description's).
        joint_damping: Viscous joint friction [Nms/rad].
        joint_friction: Coulomb joint friction (MuJoCo frictionloss) [Nm].
        payload_mass: Unmodelled point-like payload at the flange [kg] (0: none).
        payload_offset: Payload centre in the flange frame [m].
        integrator: MuJoCo integrator name: "implicitfast", "Euler" or "RK4".
        floor: Add the workbench plane z = 0 as a contact surface.
        body_contact: How a physical body (an ISO/TS 15066 body region) touches the robot. ``"tissue"``
            (default): the region's Table A.3 spring K and a damper at the contact are the only compliance
            (:mod:`pliant.sim.tissue`; MuJoCo's own contact between the body and the robot is off), so the force
            follows the body model and not the solver. ``"mujoco"``: MuJoCo's soft contact (``solref`` /
            ``solimp``, the version-1 model, kept to show the difference; docs/decisions.md).
        tissue_damping_ratio: Damping ratio ζ of the tissue contact, c = 2 ζ √(K m_H) [-] (``"tissue"`` only;
            0.1: Annex A's model is a pure spring, a little damping keeps a chattering contact from ringing).
        contact_solref: MuJoCo ``solref`` (time constant [s], damping ratio [-]) of the body spheres' geoms,
            or None for MuJoCo's default (0.02, 1). It acts only with ``body_contact="mujoco"``: the tissue contact
            does not use MuJoCo's solver, which is what makes its force independent of these settings.
        body_hold_ratio: Stiffness of the spring that holds a physical body at its anchor (the person's arm behind
            the region) as a fraction of the region's K [-], 0 < r <= 1. 0.1: the hold is firm enough to carry the
            anchor's motion into a push, and its period (≥ 3x the tissue's) leaves the region's effective mass m_H as
            the mass of a transient impact, as in Annex A's two-body model (1.0, the version-1 hold, made the
            kinematic anchor part of the impact: S3's hand peak 270 N instead of 127 N; docs/decisions.md).
        tissue_friction: Coulomb friction coefficient μ of the tissue contact [-] (``"tissue"`` only; 1: MuJoCo's
            default sliding friction, which the version-1 contact had; 0: frictionless).
        contact_solimp: MuJoCo ``solimp`` (d0, d_width, width [m], midpoint, power) of the body spheres' geoms,
            or None for MuJoCo's default (0.9, 0.95, 0.001, 0.5, 2); ``body_contact="mujoco"`` only.
    """

    timestep: float = 0.001
    armature: float | None = None
    joint_damping: float = DEFAULT_JOINT_DAMPING
    joint_friction: float = 0.0
    payload_mass: float = 0.0
    payload_offset: tuple[float, float, float] = (0.0, 0.0, 0.05)
    integrator: str = "implicitfast"
    floor: bool = True
    body_contact: str = "tissue"
    tissue_damping_ratio: float = 0.1
    contact_solref: tuple[float, float] | None = None
    contact_solimp: tuple[float, float, float, float, float] | None = None
    body_hold_ratio: float = 0.1
    tissue_friction: float = 1.0

    def __post_init__(self) -> None:
        if self.body_contact not in BODY_CONTACTS:
            raise ConfigError(f"body_contact: expected one of {list(BODY_CONTACTS)}, got {self.body_contact!r}")
        if not (np.isfinite(self.tissue_damping_ratio) and 0.0 <= self.tissue_damping_ratio <= 2.0):
            raise ConfigError(f"tissue_damping_ratio: expected 0 <= zeta <= 2, got {self.tissue_damping_ratio}")
        if self.contact_solref is not None and not (
            len(self.contact_solref) == 2 and all(np.isfinite(v) and v > 0.0 for v in self.contact_solref)
        ):
            raise ConfigError(
                f"contact_solref: expected (time constant > 0 s, damping ratio > 0), got {self.contact_solref}"
            )
        if not (np.isfinite(self.tissue_friction) and 0.0 <= self.tissue_friction <= 5.0):
            raise ConfigError(f"tissue_friction: expected 0 <= mu <= 5, got {self.tissue_friction}")
        if not (np.isfinite(self.body_hold_ratio) and 0.0 < self.body_hold_ratio <= 1.0):
            raise ConfigError(f"body_hold_ratio: expected 0 < ratio <= 1, got {self.body_hold_ratio}")
        if self.contact_solimp is not None and not _valid_solimp(self.contact_solimp):
            raise ConfigError(
                "contact_solimp: expected (d0, d_width, width, midpoint, power) with 0 < d0, d_width < 1, "
                f"width > 0 m, 0 < midpoint < 1, power >= 1, got {self.contact_solimp}"
            )
        if not 0.0 < self.timestep <= 0.01:
            raise ConfigError(f"timestep: expected 0 < dt <= 0.01 s, got {self.timestep}")
        for name in ("armature", "joint_damping", "joint_friction", "payload_mass"):
            value = getattr(self, name)
            if value is None and name == "armature":
                continue
            if not np.isfinite(value) or value < 0.0:
                raise ConfigError(f"{name}: expected a finite value >= 0, got {value}")
        if self.integrator not in INTEGRATORS:
            raise ConfigError(f"integrator: expected one of {sorted(INTEGRATORS)}, got {self.integrator!r}")


#: Values of ``PlantOptions.body_contact``.
BODY_CONTACTS = ("tissue", "mujoco")


def _valid_solimp(v: tuple[float, ...]) -> bool:
    """MuJoCo's ``solimp`` ranges (impedance d0, d_width in (0, 1), width > 0 m, midpoint in (0, 1), power >= 1)."""
    if len(v) != 5 or not all(np.isfinite(x) for x in v):
        return False
    d0, dw, width, mid, power = v
    return 0.0 < d0 < 1.0 and 0.0 < dw < 1.0 and width > 0.0 and 0.0 < mid < 1.0 and power >= 1.0


#: MuJoCo's integrators by their ``PlantOptions.integrator`` name.
INTEGRATORS = {
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
}
