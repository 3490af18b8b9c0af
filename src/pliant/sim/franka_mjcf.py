"""The mesh-free MJCF that franka-sim simulates, generated from pliant's own FR3 URDF (pliant's MuJoCo writes it;
franka-sim's MuJoCo 3.2 reads it: tests/drivers/test_franka.py checks both)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco

from pliant.errors import ModelError


def write_mjcf(out: str | Path, urdf: str | Path, armature: float) -> Path:
    """Write the simulator's mesh-free MJCF of a 7-joint FR3 URDF (pliant's MuJoCo; MuJoCo 3.2 compiles it too).

    Every ``<visual>`` and ``<collision>`` is dropped (no meshes: the simulator's self-collision reflex is then off),
    ``fusestatic="false"`` keeps the fixed links (``link0``, the flange ``link8``) as bodies, and every joint gets
    ``armature`` [kg m^2]. The simulator itself sets gravity compensation on every body and its 1 ms step.

    Raises:
        ModelError: the URDF cannot be read or MuJoCo cannot compile it.
    """
    try:
        root = ET.parse(urdf).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ModelError(f"FR3 URDF {urdf}: cannot be read as XML ({exc})") from exc
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for child in link.findall(tag):
                link.remove(child)
    ET.SubElement(ET.SubElement(root, "mujoco"), "compiler", fusestatic="false")
    try:
        spec = mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
        for joint in spec.joints:
            joint.armature = armature
        spec.compile()
        xml = spec.to_xml()
    except Exception as exc:  # mujoco raises ValueError / its own errors
        raise ModelError(f"FR3 URDF {urdf}: MuJoCo could not compile it ({exc})") from exc
    path = Path(out)
    path.write_text(xml)
    return path
