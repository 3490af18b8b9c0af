"""The MuJoCo plant as a :class:`~pliant.control.state.RobotInterface` (physics steps under zero-order hold)."""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from pliant._records import slot_constructor
from pliant._types import FloatArray
from pliant.control.state import RobotState
from pliant.errors import ConfigError
from pliant.sim.scene import FLANGE_SITE
from pliant.sim.tissue import TissueContact


class MuJoCoPlant:
    """Steps MuJoCo for one control period each time a torque is sent.

    Args:
        model: A model from :class:`~pliant.sim.scene.SceneBuilder`.
        control_dt: Control period [s]; an integer multiple of the physics step.
        joint_names: The robot's joints in chain order (their qpos/qvel addresses are looked up).
    """

    def __init__(self, model: mujoco.MjModel, control_dt: float, joint_names: tuple[str, ...]) -> None:
        ratio = control_dt / model.opt.timestep
        if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise ConfigError(
                f"control_dt: expected an integer multiple of the physics step {model.opt.timestep} s, got {control_dt}"
            )
        self.model = model
        self.data = mujoco.MjData(model)
        self.substeps = round(ratio)
        self.control_dt = float(control_dt)
        self.qadr = np.array([model.joint(n).qposadr[0] for n in joint_names])
        self.vadr = np.array([model.joint(n).dofadr[0] for n in joint_names])
        # the robot's joints come first in a SceneBuilder model: slices are cheaper than index arrays
        n_j = len(joint_names)
        self._q_index: slice | np.ndarray = slice(0, n_j) if np.array_equal(self.qadr, np.arange(n_j)) else self.qadr
        self._v_index: slice | np.ndarray = slice(0, n_j) if np.array_equal(self.vadr, np.arange(n_j)) else self.vadr
        self.n = len(joint_names)
        # Views of MuJoCo's arrays, made once (each ``data.qpos`` access makes a new array object): the robot's
        # qpos and qvel when its joints come first, and its motor commands.
        qi, vi = self._q_index, self._v_index
        self._views = (
            (self.data.qpos[qi], self.data.qvel[vi]) if isinstance(qi, slice) and isinstance(vi, slice) else None
        )
        self._ctrl = self.data.ctrl[: self.n]
        #: ``data.mocap_pos`` (nmocap, 3) [m] as one view made here (the ground truth moves the obstacles through it).
        self.mocap_pos: FloatArray = self.data.mocap_pos
        self._flange_site = model.site(FLANGE_SITE).id
        self._flange_body = int(model.site_bodyid[self._flange_site])
        self._force = np.zeros(3)
        self._pushing = False
        self._given: object = None  # the last force passed to push_flange if read-only (skipped when passed again)
        self._jac = np.zeros((3, model.nv))
        #: The tissue contact of the scene's body regions (:mod:`pliant.sim.tissue`), set by ``SimCell.make_plant``:
        #: its forces are recomputed before every physics step.
        self.tissue: TissueContact | None = None
        self._mocap = {
            model.body(i).name: int(model.body_mocapid[i]) for i in range(model.nbody) if model.body_mocapid[i] >= 0
        }

    def reset(self, q: ArrayLike, dq: ArrayLike | None = None) -> None:
        """Put the robot at ``q`` [rad] with velocity ``dq`` [rad/s] at t = 0."""
        mujoco.mj_resetData(self.model, self.data)
        if self.tissue is not None:
            self.tissue.reset()
        self.data.qpos[self.qadr] = np.asarray(q, dtype=float)
        if dq is not None:
            self.data.qvel[self.vadr] = np.asarray(dq, dtype=float)
        mujoco.mj_forward(self.model, self.data)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def read(self) -> RobotState:
        d = self.data
        if self._views is not None:  # the robot's joints first: copies of the views made once
            q, dq = self._views
            return _make_state(float(d.time), q.copy(), dq.copy(), None)
        return _make_state(float(d.time), d.qpos[self._q_index].copy(), d.qvel[self._v_index].copy(), None)

    def send(self, tau: FloatArray) -> None:
        """Apply ``tau`` [Nm] for one control period (zero-order hold) and step the physics."""
        d = self.data
        self._ctrl[:] = tau
        if self._pushing:
            mujoco.mj_jacSite(self.model, d, self._jac, None, self._flange_site)
            d.qfrc_applied[:] = self._jac.T @ self._force
        if self.tissue is None:
            mujoco.mj_step(self.model, d, nstep=self.substeps)
            return
        for _ in range(self.substeps):  # step1: positions and velocities; the tissue force; step2: integrate
            mujoco.mj_step1(self.model, d)
            self.tissue.apply(d)
            mujoco.mj_step2(self.model, d)

    def push_flange(self, force: ArrayLike) -> None:
        """An external force [N] (world frame) at the flange point, held until changed (zeros: release)."""
        if force is self._given:  # the same read-only array as last time (the loop's "no push"): unchanged
            return
        f = np.asarray(force, dtype=float)
        frozen = isinstance(force, np.ndarray) and force.base is None and not force.flags.writeable
        self._given = force if frozen else None
        if np.array_equal(f, self._force):
            return
        self._force = f.copy()
        self._pushing = bool(self._force.any())
        if not self._pushing:
            self.data.qfrc_applied[:] = 0.0

    def set_mocap(self, name: str, pos: ArrayLike, quat: ArrayLike | None = None) -> None:
        """Move a mocap body (an obstacle, or a compliant body's anchor) to ``pos`` [m] / ``quat`` [w, x, y, z]."""
        i = self._mocap[name]
        self.data.mocap_pos[i] = pos
        if quat is not None:
            self.data.mocap_quat[i] = quat

    def mocap_index(self, name: str) -> int:
        return self._mocap[name]

    def flange_position(self) -> FloatArray:
        """The flange point in the world [m] at the current state (after :meth:`reset` or a step), a copy."""
        return self.data.site_xpos[self._flange_site].copy()

    def bias_torque(self) -> FloatArray:
        """MuJoCo's bias force of the robot's joints (gravity + Coriolis, without damping) [Nm], a copy."""
        return self.data.qfrc_bias[self.vadr].copy()

    def mass_matrix(self) -> FloatArray:
        """The robot's joint-space inertia matrix (n, n) [kg m^2] (rotor armature included) at the current state."""
        full = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, self.data, full)
        return full[np.ix_(self.vadr, self.vadr)]

    def point_motion(self, point: ArrayLike, direction: ArrayLike, body: int) -> tuple[float, float]:
        """(speed [m/s], effective mass [kg]) of the robot's material point ``point`` [m] of MuJoCo body ``body``
        along the unit ``direction``: u^T J q̇ and m_R = 1 / (u^T J M^-1 J^T u) (Khatib's operational-space mass;
        J the point's translational Jacobian, M the joint-space inertia with armature), at the current state."""
        m, d = self.model, self.data
        u = np.asarray(direction, dtype=float)
        jac = np.zeros((3, m.nv))
        mujoco.mj_jac(m, d, jac, None, np.asarray(point, dtype=float), int(body))
        ju = (u @ jac)[None, :]
        minv_ju = np.zeros((1, m.nv))
        mujoco.mj_solveM(m, d, minv_ju, ju)  # the body's own dofs are zero columns of J: robot only
        speed = float(ju[0, self.vadr] @ d.qvel[self.vadr])
        return speed, float(1.0 / (ju[0] @ minv_ju[0]))

    def warnings(self) -> dict[str, int]:
        """MuJoCo's warning counters that are non-zero (bad qpos/qvel/qacc, contact overflow, ...)."""
        out = {}
        for i in range(int(mujoco.mjtWarning.mjNWARNING)):
            count = int(self.data.warning[i].number)
            if count:
                out[mujoco.mjtWarning(i).name] = count
        return out


#: ``RobotState(t, q, dq, tau_ext)`` through its slots (one per tick: ~0.4 us less than the dataclass __init__).
_make_state = slot_constructor(RobotState)
