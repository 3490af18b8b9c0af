"""The human body's contact with the robot: the ISO/TS 15066 tissue spring at the contact, not MuJoCo's soft contact.

ISO/TS 15066 Annex A models a body region as its effective mass m_H behind a spring of its effective stiffness
K (Table A.3) *between* the robot and that mass: a transient contact stores ``½ μ v_rel² = F²/(2K)``. MuJoCo's
own contact between a robot capsule and a body sphere would add a second compliance set by ``solref`` /
``solimp``, the time step and the masses of the two sides (with the defaults the hand sank 15-22 mm into the arm
while its 75 N/mm spring moved 2 mm, docs/decisions.md). So a physical body's sphere has no MuJoCo contact with
the robot; :class:`TissueContact` adds, before every physics step, the normal force of a Kelvin-Voigt spring of
the region at every overlap of the sphere with a robot capsule:

    F_n = max(0, K δ + c δ̇),   c = 2 ζ √(K m_H),

with δ [m] the overlap of sphere and capsule along their common normal, δ̇ its rate (finite difference over the
step, so the kinematic motion of a body's mocap anchor counts) and ζ = ``PlantOptions.tissue_damping_ratio``.
The force acts at the overlap's mid point, on the body's centre of mass and, opposite, on the capsule's link
(both through ``xfrc_applied``: a force and its moment about the link's centre of mass). Tangentially, Coulomb
friction ``|F_t| <= μ F_n`` (μ = ``PlantOptions.tissue_friction``, 1 as MuJoCo's default contact) opposes the slip
of the body along the link; below the bound it sticks (:meth:`TissueContact._friction`). The force is explicit:
stable while ``√(K/m) dt`` ≪ 2 with m the reduced mass of body and link (the hand, the stiffest region per mass:
0.39 at dt = 1 ms). It is not converged at the default 1 ms step for the stiff, light regions: S3's hand peak reads
128.5 N at 1 ms, 98.7 N at 0.5 ms and 97.5 N at 0.25 ms (a hand driven into the wrist: 407 / 268 / 248 N), so at
1 ms the reported peak is ~30 % high, on the safe side (docs/decisions.md). A sphere that starts overlapping a
link gets the full spring force at once (a ~20 kN kick for a hand placed inside the flange): place bodies clear of
the robot at t = 0.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from pliant._types import FloatArray
from pliant.sim._kernels import tissue_clear

#: A gap below which :meth:`TissueContact.apply` runs its full contact model [m] (above it, nothing touches).
_CLEAR_MARGIN = 1e-6


@dataclass(frozen=True, slots=True)
class TissueBody:
    """One body region seen by :class:`TissueContact`.

    Attributes:
        body_id: MuJoCo body that carries the sphere (its mass is the region's m_H; a mocap body: clamped).
        geom_id: Its sphere geom.
        stiffness: Tissue spring K [N/m] (ISO/TS 15066 Table A.3).
        damping: Tissue damper c [Ns/m].
    """

    body_id: int
    geom_id: int
    stiffness: float
    damping: float


class TissueContact:
    """Normal contact forces between robot capsules and body spheres through the region's tissue spring.

    Args:
        model: The compiled scene.
        capsule_geoms: MuJoCo ids of the robot's capsule geoms.
        bodies: The body regions, in the order of :attr:`forces`.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        capsule_geoms: Sequence[int],
        bodies: Sequence[TissueBody],
        friction: float = 1.0,
    ) -> None:
        self.model = model
        self.bodies = tuple(bodies)
        self.friction = float(friction)
        # 1/m of each body's sphere [1/kg] (0: a clamped body, fixed to its mocap anchor)
        self._inv_mass = np.array(
            [1.0 / model.body_mass[b.body_id] if model.body_dofnum[b.body_id] > 0 else 0.0 for b in self.bodies]
        )
        self._vel = np.zeros(6)
        self._jac = np.zeros((3, model.nv))
        self._minv_jt = np.zeros((1, model.nv))
        self._cap = np.asarray(capsule_geoms, dtype=np.intp)
        self._cap_body = model.geom_bodyid[self._cap].copy()
        self._half = model.geom_size[self._cap, 1].copy()
        self._rc = model.geom_size[self._cap, 0].copy()
        self._rs = np.array([model.geom_size[b.geom_id, 0] for b in self.bodies])
        self._prev = np.full((len(self.bodies), len(self._cap)), np.nan)  # overlap of the last step [m]
        self.dt = float(model.opt.timestep)
        #: Normal force on each body [N] of the last physics step.
        self.forces = np.zeros(len(self.bodies))
        #: Per body, its strongest contact of the last step: point [m], normal (capsule to body) and the robot
        #: body of the capsule (-1: no contact); what the robot's effective mass at the contact is computed for.
        self.points = np.full((len(self.bodies), 3), np.nan)
        self.normals = np.full((len(self.bodies), 3), np.nan)
        self.links = np.full(len(self.bodies), -1, dtype=np.intp)
        self._sphere_geoms = np.array([b.geom_id for b in self.bodies], dtype=np.intp)
        self._body_ids = np.array([b.body_id for b in self.bodies], dtype=np.intp)
        self._data: mujoco.MjData | None = None
        self._views: tuple[FloatArray, FloatArray, FloatArray] = ()  # type: ignore[assignment]

    def reset(self) -> None:
        """Forget the overlaps of the previous step (call after a state reset)."""
        self._prev[:] = np.nan
        self.forces[:] = 0.0
        self.points[:] = np.nan
        self.normals[:] = np.nan
        self.links[:] = -1

    def apply(self, data: mujoco.MjData) -> FloatArray:
        """Write this step's tissue forces into ``data.xfrc_applied`` (positions current); return :attr:`forces`."""
        if data is not self._data:  # views of this data's arrays, made once (each attribute access makes one)
            self._data = data
            self._views = (data.geom_xpos, data.geom_xmat, data.xfrc_applied)
        xpos, xmat, xfrc = self._views
        if tissue_clear(
            xpos, xmat, self._cap, self._half, self._rc, self._sphere_geoms, self._rs, self._prev, _CLEAR_MARGIN,
            xfrc, self._cap_body, self._body_ids, self.forces, self.links,
        ):  # fmt: skip
            return self.forces  # every sphere clear of every capsule: one compiled call, the same outcome
        data.xfrc_applied[self._cap_body] = 0.0
        for b in self.bodies:
            data.xfrc_applied[b.body_id] = 0.0
        self.forces[:] = 0.0
        self.links[:] = -1
        if not self.bodies:
            return self.forces
        axis = data.geom_xmat[self._cap][:, [2, 5, 8]]  # each capsule's z axis
        mid = data.geom_xpos[self._cap]
        A, B = mid - axis * self._half[:, None], mid + axis * self._half[:, None]
        AB = B - A
        for i, body in enumerate(self.bodies):
            c = data.geom_xpos[body.geom_id]
            s = np.clip(np.einsum("ij,ij->i", c - A, AB) / np.einsum("ij,ij->i", AB, AB), 0.0, 1.0)
            q = A + s[:, None] * AB
            vec = c - q
            dist = np.linalg.norm(vec, axis=1)
            overlap = self._rs[i] + self._rc - dist
            hit = overlap > 0.0
            prev = self._prev[i]
            rate = np.where(np.isfinite(prev), (overlap - prev) / self.dt, 0.0)
            self._prev[i] = np.where(hit, overlap, np.nan)
            strongest = 0.0
            for k in np.flatnonzero(hit):
                force = max(0.0, body.stiffness * overlap[k] + body.damping * rate[k])
                if force == 0.0 or dist[k] < 1e-12:
                    continue
                n = vec[k] / dist[k]  # from the capsule axis to the sphere centre
                point = q[k] + n * (self._rc[k] - 0.5 * overlap[k])
                link = self._cap_body[k]
                f = force * n + self._friction(data, i, body.body_id, link, point, n, force)
                data.xfrc_applied[body.body_id, :3] += f
                data.xfrc_applied[link, :3] -= f
                data.xfrc_applied[link, 3:] -= np.cross(point - data.xipos[link], f)
                self.forces[i] += force
                if force > strongest:
                    strongest = force
                    self.points[i], self.normals[i], self.links[i] = point, n, link
        return self.forces

    def _friction(
        self, data: mujoco.MjData, i: int, body_id: int, link: int, point: FloatArray, n: FloatArray, normal: float
    ) -> FloatArray:
        """Coulomb friction on the body [N] against the tangential slip of the contact, |F_t| <= μ F_n.

        Below the sliding bound the force is what halves the slip in one step (μ_t v_t / (2 dt), μ_t the reduced
        mass of body and robot along the slip), so the explicit force never reverses the slip: it sticks.
        """
        if self.friction == 0.0:
            return np.zeros(3)
        m, v = self.model, self._vel
        mujoco.mj_objectVelocity(m, data, mujoco.mjtObj.mjOBJ_BODY, link, v, 0)  # [angular, linear] at xpos
        v_robot = v[3:] + np.cross(v[:3], point - data.xpos[link])
        mujoco.mj_objectVelocity(m, data, mujoco.mjtObj.mjOBJ_BODY, body_id, v, 0)
        slip = v[3:] - v_robot
        slip -= n * float(slip @ n)
        speed = float(np.linalg.norm(slip))
        if speed < 1e-9:
            return np.zeros(3)
        t = slip / speed
        mujoco.mj_jac(m, data, self._jac, None, point, link)
        mujoco.mj_solveM(m, data, self._minv_jt, (t @ self._jac)[None, :])
        inv_mu = self._inv_mass[i] + float(self._minv_jt[0] @ (t @ self._jac))  # 1/m_body + t^T J M^-1 J^T t
        return -t * min(self.friction * normal, 0.5 * speed / (self.dt * inv_mu))
