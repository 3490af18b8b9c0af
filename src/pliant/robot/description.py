"""The robot description: the shipped iiwa14 URDF, its limits and its capsule cover.

One URDF is the single source of truth: Pinocchio loads it for the controller's model and MuJoCo
compiles it for the plant. The capsule cover lives in the same file as ``<pliant_capsule>`` elements,
which URDF parsers ignore.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from pliant._types import FloatArray
from pliant.errors import ModelError

#: Rotor inertia (armature) added to every joint in plant AND model [kg m^2].
#: An assumption of the order of reflected motor inertias, not an iiwa datum (docs/algorithm.md §2.3):
#: without it the paper's orientation damping (20 Nms/rad) is unstable on joint 7 at a 1-3 ms cycle.
DEFAULT_ARMATURE = 0.1

#: Viscous joint damping of the plant [Nms/rad] (Drake's iiwa URDF value).
DEFAULT_JOINT_DAMPING = 0.5

#: A start configuration well away from singularities with a genuine elbow self-motion (docs/algorithm.md §2.5) [rad].
Q_START = np.array([0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0])
Q_START.setflags(write=False)  # a shared module constant: copy it to modify

FLANGE_FRAME = "iiwa_link_ee"


def default_urdf_path() -> Path:
    """Path of the iiwa14 URDF shipped with pliant."""
    return Path(str(resources.files("pliant.robot") / "assets" / "iiwa14.urdf"))


@dataclass(frozen=True, slots=True)
class CapsuleSpec:
    """One capsule of the cover, fixed in one link.

    Attributes:
        name: Capsule name (C1..C6).
        link: Name of the carrying link.
        link_index: 1-based index of the carrying link (= index of the last joint that moves it).
        a: First endpoint in the link frame [m], shape (3,).
        b: Second endpoint in the link frame [m], shape (3,).
        radius: Radius [m].
        weight: Weight w_i of the harmonic mean, paper eq. (12).
    """

    name: str
    link: str
    link_index: int
    a: FloatArray
    b: FloatArray
    radius: float
    weight: float


@dataclass(frozen=True, slots=True)
class RobotDescription:
    """Limits, joint names and capsule cover read from a URDF.

    Attributes:
        urdf_path: The URDF file.
        joint_names: Actuated joints in chain order.
        link_names: Links 0..n in chain order.
        position_lower: Lower position limits [rad], shape (n,).
        position_upper: Upper position limits [rad], shape (n,).
        velocity_limit: Velocity limits [rad/s], shape (n,).
        effort_limit: Torque limits [Nm], shape (n,).
        damping: Joint damping from the URDF [Nms/rad], shape (n,).
        flange_offset: Flange origin in the last link's frame [m], shape (3,).
        capsules: The capsule cover.
    """

    urdf_path: Path
    joint_names: tuple[str, ...]
    link_names: tuple[str, ...]
    position_lower: FloatArray
    position_upper: FloatArray
    velocity_limit: FloatArray
    effort_limit: FloatArray
    damping: FloatArray
    flange_offset: FloatArray
    capsules: tuple[CapsuleSpec, ...]

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    @classmethod
    def load(cls, urdf_path: str | Path | None = None, tool_length: float = 0.0) -> RobotDescription:
        """Parse a serial-chain URDF with revolute joints and ``<pliant_capsule>`` elements.

        Args:
            urdf_path: URDF file; the shipped iiwa14 when ``None``.
            tool_length: Extra length of the last capsule beyond the flange along its axis [m].

        Raises:
            ModelError: the file is missing, not a serial chain, or has no capsule cover.
        """
        path = Path(urdf_path) if urdf_path is not None else default_urdf_path()
        if not path.is_file():
            raise ModelError(f"URDF not found: expected a file at {path}")
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as exc:
            raise ModelError(f"URDF {path} is not valid XML: {exc}") from exc
        revolute = [j for j in root.findall("joint") if j.get("type") in ("revolute", "continuous")]
        if not revolute:
            raise ModelError(f"URDF {path}: expected revolute joints, found none")
        links = [revolute[0].find("parent").get("link")]  # type: ignore[union-attr]
        for j in revolute:
            parent = j.find("parent").get("link")  # type: ignore[union-attr]
            if parent != links[-1]:
                raise ModelError(f"URDF {path}: expected a serial chain, joint {j.get('name')} hangs off {parent}")
            links.append(j.find("child").get("link"))  # type: ignore[union-attr,arg-type]
        lim = [j.find("limit") for j in revolute]
        if any(x is None for x in lim):
            raise ModelError(f"URDF {path}: every joint needs a <limit> element")
        dyn = [j.find("dynamics") for j in revolute]

        def arr(key: str, elems: list[ET.Element | None], default: float = 0.0) -> FloatArray:
            return np.array([float(e.get(key, default)) if e is not None else default for e in elems])

        flange = np.zeros(3)
        for j in root.findall("joint"):
            if j.get("type") == "fixed" and j.find("child").get("link") == FLANGE_FRAME:  # type: ignore[union-attr]
                flange = _vec(j.find("origin").get("xyz", "0 0 0"))  # type: ignore[union-attr]
        capsules: list[CapsuleSpec] = []
        for c in root.findall("pliant_capsule"):
            link = c.get("link", "")
            if link not in links[1:]:
                raise ModelError(f"URDF {path}: capsule {c.get('name')} on unknown moving link {link!r}")
            b = _vec(c.get("b", "0 0 0"))
            if c is root.findall("pliant_capsule")[-1] and tool_length > 0.0:
                axis = b - _vec(c.get("a", "0 0 0"))
                b = b + tool_length * axis / max(float(np.linalg.norm(axis)), 1e-12)
            capsules.append(
                CapsuleSpec(
                    name=c.get("name", f"C{len(capsules) + 1}"),
                    link=link,
                    link_index=links.index(link),
                    a=_vec(c.get("a", "0 0 0")),
                    b=b,
                    radius=float(c.get("radius", "nan")),
                    weight=float(c.get("weight", "1")),
                )
            )
        if not capsules:
            raise ModelError(f"URDF {path}: expected <pliant_capsule> elements (the capsule cover), found none")
        return cls(
            urdf_path=path,
            joint_names=tuple(str(j.get("name")) for j in revolute),
            link_names=tuple(str(x) for x in links),
            position_lower=arr("lower", lim),
            position_upper=arr("upper", lim),
            velocity_limit=arr("velocity", lim),
            effort_limit=arr("effort", lim),
            damping=arr("damping", dyn),
            flange_offset=flange,
            capsules=tuple(capsules),
        )


def _vec(text: str) -> FloatArray:
    return np.array([float(v) for v in text.split()])
