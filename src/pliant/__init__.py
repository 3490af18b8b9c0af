"""pliant: compliant robots that avoid moving obstacles with their whole body.

An implementation of *Enforcing Constraints for Dynamic Obstacle Avoidance by Compliant Robots*:
a virtual DMP, a low-stiffness Cartesian impedance controller of a KUKA LBR iiwa 14, full-body
capsule avoidance with a harmonic-mean barrier, and a MuJoCo simulator of the paper's experiments.
"""

from pliant.errors import (
    ConfigError,
    DemonstrationError,
    ModelError,
    NonFiniteError,
    PliantError,
    QuaternionError,
    ScenarioError,
    ShapeError,
)

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "DemonstrationError",
    "ModelError",
    "NonFiniteError",
    "PliantError",
    "QuaternionError",
    "ScenarioError",
    "ShapeError",
    "__version__",
]
