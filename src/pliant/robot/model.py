"""The controller's robot model: Pinocchio on the robot's URDF, one update per control tick."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant._validate import as_array
from pliant.errors import ConfigError, ModelError, NonFiniteError
from pliant.robot._kernels import all_finite, chain_kinematics, rotation_to_quaternion
from pliant.robot.description import RobotDescription
from pliant.robot.kinematics import CapsuleCover, Kinematics


class RobotModel:
    """Kinematics and dynamics of the robot for the controller (Pinocchio + one numba kinematics pass).

    ``M(q)``, ``g(q)`` and ``C(q, dq) dq`` come from Pinocchio (CRBA and RNEA); the flange pose, its
    Jacobian and the capsule endpoints with their Jacobians come from one numba pass over the joint
    placements that Pinocchio read from the same URDF. Both are checked against Pinocchio's own frame
    Jacobians and against MuJoCo in the tests.

    Args:
        robot: Which robot: a shipped robot's name (``"iiwa14"``, ``"fr3"``), a description YAML, a URDF with its
            YAML beside it, or a loaded :class:`RobotDescription`; the iiwa14 when ``None``.
        armature: Rotor inertia added to every joint [kg m^2] (scalar or per joint); must equal the
            plant's (docs/algorithm.md §2.3). ``None``: the description's.
        tool_length: Extension of the last capsule beyond the flange [m].

    Raises:
        ModelError: the robot description or its URDF cannot be loaded.
        ConfigError: negative armature or tool length.
    """

    def __init__(
        self,
        robot: str | Path | RobotDescription | None = None,
        armature: float | ArrayLike | None = None,
        tool_length: float = 0.0,
    ) -> None:
        if tool_length < 0.0:
            raise ConfigError(f"tool_length: expected >= 0 m, got {tool_length}")
        if isinstance(robot, RobotDescription):
            if tool_length > 0.0:
                raise ConfigError("tool_length: give it to RobotDescription.load when passing a description")
            self.description = robot
        else:
            self.description = RobotDescription.load(robot, tool_length=tool_length)
        try:
            self.pin_model = pin.buildModelFromUrdf(str(self.description.urdf_path))
        except Exception as exc:  # pinocchio raises plain RuntimeError/ValueError
            raise ModelError(f"Pinocchio could not load {self.description.urdf_path}: {exc}") from exc
        n = self.pin_model.nv
        if n != self.description.dof:
            raise ModelError(f"expected {self.description.dof} joints in Pinocchio's model, got {n}")
        if armature is None:
            armature = self.description.armature
        arm = np.broadcast_to(np.asarray(armature, dtype=float), (n,)).copy()
        if np.any(arm < 0.0) or not np.all(np.isfinite(arm)):
            raise ConfigError(f"armature: expected finite values >= 0 kg m^2, got {arm}")
        self.armature = arm
        self.pin_model.armature = arm
        self.pin_data = self.pin_model.createData()
        self._dynamics_of: Any = None  # the Pinocchio data whose buffers _dynamics_views are
        self._dynamics_views: tuple[FloatArray, FloatArray] = (np.zeros((n, n)), np.zeros(n))
        self.dof = n
        self.flange_frame_id = self.pin_model.getFrameId(self.description.flange_frame)
        rot = self.description.flange_rotation
        self._flange_rotation = None if np.array_equal(rot, np.eye(3)) else np.ascontiguousarray(rot)
        self._place_R = np.ascontiguousarray([self.pin_model.jointPlacements[i].rotation for i in range(1, n + 1)])
        self._place_p = np.ascontiguousarray([self.pin_model.jointPlacements[i].translation for i in range(1, n + 1)])
        caps = self.description.capsules
        self._cap_link = np.array([c.link_index for c in caps], dtype=np.int64)
        self._cap_a = np.ascontiguousarray([c.a for c in caps], dtype=float)
        self._cap_b = np.ascontiguousarray([c.b for c in caps], dtype=float)
        self.capsule_radius = np.array([c.radius for c in caps])
        self.capsule_weight = np.array([c.weight for c in caps])
        self.capsule_radius.flags.writeable = False
        self.capsule_weight.flags.writeable = False
        self._flange = np.ascontiguousarray(self.description.flange_offset, dtype=float)
        self._R_links = np.empty((n, 3, 3))

    @classmethod
    def from_description(
        cls,
        robot: str | Path | RobotDescription | None = None,
        armature: float | ArrayLike | None = None,
        tool_length: float = 0.0,
    ) -> RobotModel:
        """The model of a robot description (see the class arguments); e.g. ``RobotModel.from_description("fr3")``."""
        return cls(robot, armature=armature, tool_length=tool_length)

    @property
    def name(self) -> str:
        """The robot's name (from its description)."""
        return self.description.name

    # -- limits --------------------------------------------------------------------------------
    @property
    def position_limits(self) -> tuple[FloatArray, FloatArray]:
        """(lower, upper) joint position limits [rad]."""
        return self.description.position_lower, self.description.position_upper

    @property
    def velocity_limit(self) -> FloatArray:
        """Joint velocity limits [rad/s]."""
        return self.description.velocity_limit

    @property
    def effort_limit(self) -> FloatArray:
        """Joint torque limits [Nm]."""
        return self.description.effort_limit

    # -- the per-tick update -------------------------------------------------------------------
    def update(self, q: ArrayLike, dq: ArrayLike, *, with_nle: bool = False) -> Kinematics:
        """Compute the tick's :class:`Kinematics` snapshot.

        Args:
            q: Joint positions [rad], shape (n,).
            dq: Joint velocities [rad/s], shape (n,).
            with_nle: Also compute ``C(q, dq) dq + g(q)`` [Nm].

        Raises:
            ShapeError: q or dq has the wrong shape.
            NonFiniteError: q or dq holds NaN/inf (or values so large their squares overflow).
        """
        n = self.dof
        if not isinstance(q, np.ndarray) or q.dtype != np.float64:
            q = as_array(q, (n,), "q", finite=False)
        if not isinstance(dq, np.ndarray) or dq.dtype != np.float64:
            dq = as_array(dq, (n,), "dq", finite=False)
        if q.shape != (n,) or dq.shape != (n,) or not all_finite(q, dq):
            self._raise_bad_state(q, dq)
        c = len(self._cap_link)
        origins = np.empty((n + 1, 3))
        R = np.empty((3, 3))
        J = np.empty((6, n))
        A = np.empty((c, 3))
        B = np.empty((c, 3))
        J_A = np.empty((c, 3, n))
        J_B = np.empty((c, 3, n))
        chain_kinematics(
            q,
            self._place_R,
            self._place_p,
            self._flange,
            self._cap_link,
            self._cap_a,
            self._cap_b,
            origins,
            R,
            J,
            A,
            B,
            J_A,
            J_B,
            self._R_links,
        )
        if self._flange_rotation is not None:  # a flange frame turned against the last joint's frame
            R = R @ self._flange_rotation
        Q = np.empty(4)
        rotation_to_quaternion(R, Q)
        M = pin.crba(self.pin_model, self.pin_data, q).copy()
        g = pin.computeGeneralizedGravity(self.pin_model, self.pin_data, q).copy()
        nle = pin.nonLinearEffects(self.pin_model, self.pin_data, q, dq).copy() if with_nle else None
        cover = CapsuleCover(A, B, J_A, J_B, self.capsule_radius, self.capsule_weight)
        return Kinematics(q, dq, origins[n].copy(), Q, R, J, M, g, origins, cover, nle)

    def mass_and_gravity(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``M(q)`` incl. armature [kg m^2] (n, n) and ``g(q)`` [Nm] (n,), fresh C-ordered arrays (Pinocchio's CRBA
        and RNEA; the fused control tick's dynamics, :meth:`update` computes the same). ``q``: finite (n,) float64."""
        return pin.crba(self.pin_model, self.pin_data, q).copy(), pin.computeGeneralizedGravity(
            self.pin_model, self.pin_data, q
        ).copy()

    def __getstate__(self) -> dict[str, Any]:
        """Copies and pickles leave the views of Pinocchio's buffers behind (a copy would be an array of its own):
        the copy's first :meth:`mass_and_gravity_in_place` makes them anew."""
        state = self.__dict__.copy()
        state["_dynamics_of"] = None
        return state

    def mass_and_gravity_in_place(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:meth:`mass_and_gravity` without the copies: ``M(q)`` and ``g(q)`` as views of Pinocchio's buffers.

        Both are overwritten by the model's next Pinocchio pass (this method, :meth:`update`, ...): read them at
        once. ``M`` is the transposed view of Pinocchio's column-major matrix, C-ordered (M is symmetric, and
        Pinocchio's CRBA fills both triangles). ``q``: finite (n,) float64.
        """
        model, data = self.pin_model, self.pin_data
        pin.crba(model, data, q)
        pin.computeGeneralizedGravity(model, data, q)
        if data is not self._dynamics_of:  # views of this data's buffers (a copied model has its own data)
            self._dynamics_views = (data.M.T, data.g)
            self._dynamics_of = data
        return self._dynamics_views

    def _raise_bad_state(self, q: FloatArray, dq: FloatArray) -> None:
        n = self.dof
        as_array(q, (n,), "q")
        as_array(dq, (n,), "dq")
        raise NonFiniteError(f"q, dq: expected finite joint values, got {q}, {dq}")

    def bias_terms(self, q: FloatArray, dq: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The velocity-product terms of the ``ideal`` impedance mode (docs/algorithm.md §4.3).

        Args:
            q: Joint positions [rad], shape (n,), finite.
            dq: Joint velocities [rad/s], shape (n,), finite.

        Returns:
            ``dJ/dt dq`` of the flange, world-aligned, rows [linear; angular] [m/s^2; rad/s^2], shape (6,) (the
            flange's classical acceleration at zero joint acceleration), and ``C(q, dq) dq + g(q)`` [Nm], shape (n,).
        """
        m, d = self.pin_model, self.pin_data
        pin.forwardKinematics(m, d, q, dq, np.zeros_like(q))
        acc = pin.getFrameClassicalAcceleration(m, d, self.flange_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        dJdq = np.concatenate([acc.linear, acc.angular])
        nle = pin.nonLinearEffects(m, d, q, dq).copy()
        return dJdq, nle

    # -- reference implementations (pure Pinocchio; for tests and cross-checks) ----------------
    def reference_flange(self, q: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Flange position [m], rotation matrix and 6xn world-aligned Jacobian from Pinocchio's frames."""
        q = as_array(q, (self.dof,), "q")
        m, d = self.pin_model, self.pin_data
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        pose = d.oMf[self.flange_frame_id]
        J = pin.getFrameJacobian(m, d, self.flange_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return pose.translation.copy(), pose.rotation.copy(), J.copy()

    def reference_point_jacobian(self, q: ArrayLike, link_index: int, point_local: ArrayLike) -> FloatArray:
        """3xn linear Jacobian of a point fixed in link ``link_index`` (1-based), from Pinocchio."""
        q = as_array(q, (self.dof,), "q")
        m, d = self.pin_model, self.pin_data
        pin.computeJointJacobians(m, d, q)
        placement = pin.SE3(np.eye(3), np.asarray(point_local, dtype=float))
        Jp = pin.getFrameJacobian(m, d, link_index, placement, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return Jp[:3].copy()

    def joint_origins(self, q: ArrayLike) -> FloatArray:
        """World positions of the joint origins J1..Jn and the flange [m], shape (n+1, 3), from Pinocchio."""
        q = as_array(q, (self.dof,), "q")
        m, d = self.pin_model, self.pin_data
        pin.forwardKinematics(m, d, q)
        pin.updateFramePlacements(m, d)
        rows = [d.oMi[i].translation.copy() for i in range(1, self.dof + 1)]
        rows.append(d.oMf[self.flange_frame_id].translation.copy())
        return np.array(rows)
