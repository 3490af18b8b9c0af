"""The per-tick kinematic and dynamic snapshot of the robot (one Pinocchio pass makes it)."""

from __future__ import annotations

from dataclasses import dataclass

from pliant._types import FloatArray


@dataclass(frozen=True, slots=True)
class CapsuleCover:
    """The robot's capsule cover at one configuration (links 2..7, paper Sec. III-C).

    Capsule ``i`` is the segment ``A[i] -> B[i]`` swept by a ball of ``radius[i]``; both endpoints are
    fixed in the same link, so the velocity Jacobian of the point ``(1-t) A + t B`` is
    ``(1-t) J_A[i] + t J_B[i]`` (world-aligned, linear part only).

    Attributes:
        A: First endpoints, world frame [m], shape (C, 3).
        B: Second endpoints, world frame [m], shape (C, 3).
        J_A: Linear Jacobians of ``A`` w.r.t. q [m/rad], shape (C, 3, n).
        J_B: Linear Jacobians of ``B`` w.r.t. q [m/rad], shape (C, 3, n).
        radius: Capsule radii [m], shape (C,).
        weight: Harmonic-mean weights w_i of paper eq. (12), shape (C,).
    """

    A: FloatArray
    B: FloatArray
    J_A: FloatArray
    J_B: FloatArray
    radius: FloatArray
    weight: FloatArray

    @property
    def count(self) -> int:
        """Number of capsules C."""
        return int(self.A.shape[0])


@dataclass(frozen=True, slots=True)
class Kinematics:
    """Everything one control tick needs about the robot, computed once by ``RobotModel.update``.

    Attributes:
        q: Joint positions [rad], shape (n,).
        dq: Joint velocities [rad/s], shape (n,).
        p: Flange position in the world frame [m], shape (3,).
        Q: Flange orientation, unit quaternion [w, x, y, z], shape (4,).
        R: Flange rotation matrix (world from flange), shape (3, 3).
        J: Flange Jacobian, world-aligned, rows [v; omega], shape (6, n).
        M: Joint-space inertia matrix incl. rotor armature [kg m^2], shape (n, n).
        g: Gravity torque [Nm], shape (n,).
        origins: World positions of the joint-frame origins J1..Jn and the flange [m], shape (n+1, 3).
        capsules: The capsule cover with endpoint Jacobians.
        nle: ``C(q, dq) dq + g(q)`` [Nm], shape (n,), or ``None`` when not requested.
    """

    q: FloatArray
    dq: FloatArray
    p: FloatArray
    Q: FloatArray
    R: FloatArray
    J: FloatArray
    M: FloatArray
    g: FloatArray
    origins: FloatArray
    capsules: CapsuleCover
    nle: FloatArray | None = None

    @property
    def twist(self) -> FloatArray:
        """Flange twist ``[v; omega] = J dq`` [m/s; rad/s], shape (6,) (the controller's e_p rate, §1.5)."""
        return self.J @ self.dq
