"""One collision trial of the campaign (catalogue #19, #20): a robot link driven into an ISO/TS 15066 body region.

**Impact** (#19, :func:`impact`): the iiwa14 starts at ``Q_START`` and the controller (the project default: DMP,
Cartesian impedance, avoidance of the workbench only: the body is *undetected*) tracks a straight minimum-jerk
line of the flange, horizontal and normal to the flange capsule, whose peak speed is the trial's speed ``v``
[m/s] at mid-path. The body region is a sphere (radius :data:`BODY_RADIUS`) of the region's effective mass
m_H at rest at mid-path, where the flange capsule's side reaches it at (about) the peak speed. It is held by a
soft spring (:data:`HOLD_FRACTION` of its stiffness: a free mass during the impact, as in the two-body model of
Annex A) and touches the robot through the region's tissue spring K (:mod:`pliant.sim.tissue`, frictionless:
:data:`OPTIONS`).

**Clamp** (#20, :func:`clamp`): the body region is a fixed pad (rigid backing: a fixture on the workbench) and
the flange capsule's tip comes down onto it at :data:`CLAMP_SPEED`, its reference line ending
:data:`CLAMP_OVERRUN` below the pad's surface, so the body is pressed between the robot and the fixture; the force
stops rising only because the DMP's time scaling halts the reference once ‖e_p‖ passes c_sig.

The trial records the body's normal force every tick [N], the robot's speed at the contact point along the contact
normal at the first contact tick and the robot's effective mass there, m_R = 1 / (u^T Λ^-1 u) with
Λ^-1 = J M^-1 J^T (J: translational Jacobian of the contact point, M: MuJoCo's joint-space inertia with
armature; Khatib's operational-space mass along u).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cache

import numpy as np

from pliant._types import FloatArray
from pliant.avoidance.params import AvoidanceParams
from pliant.body import iso15066
from pliant.body.iso15066 import BodyRegion
from pliant.control.controller import Controller
from pliant.control.params import ControllerParams
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP
from pliant.geometry.obstacles import Obstacles
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel
from pliant.sim.cell import SphereBody, build_cell
from pliant.sim.scene import PlantOptions

#: Radius of the body sphere [m] (the force model is the region's spring; the size only sets where it touches).
BODY_RADIUS = 0.05
#: Hold spring of an impact body as a fraction of its tissue stiffness [-]: its period is > 20x the impact's.
HOLD_FRACTION = 0.01
#: Approach speed of the clamp [m/s] (quasi-static: the transient is far under every limit).
CLAMP_SPEED = 0.1
#: Horizontal direction of the impact motion before it is made normal to the flange capsule.
IMPACT_DIRECTION = np.array([0.0, 1.0, 0.0])
#: The clamp's pad: height of its surface above the bench [m] (on a rigid fixture, out of the perceived bench's
#: 0.1 m influence even at the reference's end) and the radius of its (nearly flat) surface [m].
PAD_SURFACE, PAD_RADIUS = 0.3, 0.5
#: How far the clamp's reference line continues past the pad's surface [m] (> c_sig = 0.07 m).
CLAMP_OVERRUN = 0.15
#: The plant of the trials: the default tissue contact without friction. Annex A's model is the normal impact, and
#: friction lowers it (μ = 1: the chest's peak by 10-15 % at 0.2-0.5 m/s, the stuck contact couples the link's
#: tangential motion), so a frictionless trial is the conservative one (docs/decisions.md).
OPTIONS = PlantOptions(tissue_friction=0.0)
#: Relative tolerance of the link's speed at an impact against the trial's speed [-].
SPEED_TOLERANCE = 0.05
#: Control and physics period [s].
DT = 0.001
#: Simulated time after the nominal contact [s]: impact (the transient is over in < 50 ms), clamp (steady part).
AFTER_IMPACT, AFTER_CLAMP = 0.3, 1.5


@dataclass(frozen=True, slots=True)
class Scheme:
    """A controller of the campaign: the impedance gains (position, orientation) [N/m, Nm/rad] and dampers."""

    name: str
    stiffness_scale: float = 1.0

    def params(self) -> ControllerParams:
        """The project's default controller with the stiffness scaled and the damping by √scale (same ratio)."""
        base = ControllerParams()
        s = self.stiffness_scale
        return replace(base, stiffness=base.stiffness * s, damping=base.damping * np.sqrt(s))


#: The proposed scheme (the project defaults) and the stiff baseline (10x position and orientation stiffness).
PROPOSED, STIFF = Scheme("proposed"), Scheme("stiff", 10.0)


@dataclass
class Trial:
    """What one trial measured.

    Attributes:
        region, scheme, kind: The body region, controller name and ``"impact"`` / ``"clamp"``.
        speed: Commanded peak speed of the flange line [m/s].
        t, force: Time [s] and the body's normal force [N] per tick.
        v_contact: Robot speed at the contact point along the contact normal at the first contact tick [m/s].
        m_robot: Robot's effective mass at the contact point along the normal [kg] (nan: no contact).
        e_normal: Tracking error of the flange along the contact normal at the end [m] (the clamp's K e).
        stopped: The DMP's time scaling at the end, τ/τ0 [-].
    """

    region: BodyRegion
    scheme: str
    kind: str
    speed: float
    t: FloatArray
    force: FloatArray
    v_contact: float = float("nan")
    m_robot: float = float("nan")
    e_normal: float = float("nan")
    stopped: float = float("nan")

    @property
    def peak(self) -> float:
        """Largest normal force [N]."""
        return float(self.force.max())

    def annex_a(self) -> float:
        """The two-body transient estimate F = v_rel √(μ K) of ISO/TS 15066 Annex A [N] from the measured v_rel, m_R."""
        m_h = iso15066.effective_mass(self.region)
        mu = 1.0 / (1.0 / m_h + 1.0 / self.m_robot)
        return float(self.v_contact * np.sqrt(mu * iso15066.stiffness(self.region)))


@cache
def _robot() -> RobotModel:
    return RobotModel()


def _capsule(robot: RobotModel) -> tuple[FloatArray, FloatArray, float]:
    """(mid point [m], unit axis, radius [m]) of the flange capsule at ``Q_START``."""
    caps = robot.update(Q_START, np.zeros(robot.dof)).capsules
    a, b, r = caps.A[-1], caps.B[-1], float(caps.radius[-1])
    axis = (b - a) / np.linalg.norm(b - a)
    return 0.5 * (a + b), axis, r


def impact_geometry(speed: float) -> tuple[FloatArray, FloatArray, float]:
    """(motion direction u, body centre [m], path length L [m]) of an impact at peak speed ``speed`` [m/s].

    L = 0.1 m + 0.3 s · v (v capped at 1.5 m/s): the minimum-jerk line needs T = 1.875 L / v, so slow trials
    stay short and fast ones accelerate at most 5.77 L / T² ≈ 4 m/s².
    """
    mid, axis, r = _capsule(_robot())
    u = IMPACT_DIRECTION - axis * float(IMPACT_DIRECTION @ axis)  # normal to the capsule: it hits its side
    u /= np.linalg.norm(u)
    length = 0.1 + 0.3 * min(speed, 1.5)
    return u, mid + u * (0.5 * length + r + BODY_RADIUS), length


def _controller(scheme: Scheme, goal_offset: FloatArray, duration: float) -> tuple[Controller, RobotModel]:
    robot = _robot()
    kin = robot.update(Q_START, np.zeros(robot.dof))
    demo = min_jerk_demo(kin.p, kin.p + goal_offset, q0=kin.Q, q_goal=kin.Q, duration=duration, bump_offset=(0, 0, 0))
    ctrl = Controller(robot, VirtualDMP.learn(demo), scheme.params(), avoidance=AvoidanceParams(), dt=DT)
    return ctrl, robot


def impact(region: BodyRegion | str, speed: float, scheme: Scheme = PROPOSED, corrections: int = 2) -> Trial:
    """The flange capsule hits the body region with the link at ``speed`` [m/s] (module docstring).

    A compliant robot lags its reference (the proposed one reaches 0.67 m/s at the contact of a 1 m/s line), so
    the commanded peak speed is corrected up to ``corrections`` times by target / measured until the link's
    measured speed into the body is within :data:`SPEED_TOLERANCE` of ``speed``; :attr:`Trial.speed` is the
    commanded speed of the last run and :attr:`Trial.v_contact` the link's.
    """
    reg = BodyRegion.parse(region)
    k = iso15066.stiffness(reg)
    body = SphereBody("body", BODY_RADIUS, reg, detected=False, hold_stiffness=HOLD_FRACTION * k)
    command = speed
    for attempt in range(corrections + 1):
        u, centre, length = impact_geometry(command)
        duration = 1.875 * length / command
        trial = _run(reg, "impact", command, scheme, body, centre, u * length, duration, 0.5 * duration + AFTER_IMPACT)
        if not trial.v_contact > 0.0 or abs(trial.v_contact / speed - 1.0) <= SPEED_TOLERANCE or attempt == corrections:
            return trial
        command *= speed / trial.v_contact
    raise AssertionError("unreachable")


def clamp(region: BodyRegion | str, scheme: Scheme = PROPOSED, speed: float = CLAMP_SPEED) -> Trial:
    """The flange capsule's tip presses the body region onto the workbench (module docstring).

    The body is a fixed pad whose surface is :data:`PAD_SURFACE` above the bench (on a rigid fixture), a sphere of
    radius :data:`PAD_RADIUS` (nearly flat, so the contact does not push the tip sideways); the reference line ends
    :data:`CLAMP_OVERRUN` below the pad's surface, farther than c_sig: the force stops rising only if the DMP halts.
    """
    reg = BodyRegion.parse(region)
    mid, axis, r = _capsule(_robot())
    half = 0.5 * float(np.linalg.norm(_capsule_length()))
    tip = mid + (axis if axis[2] < 0 else -axis) * (half + r)  # the capsule's lowest point
    centre = np.array([tip[0], tip[1], PAD_SURFACE - PAD_RADIUS])
    gap = tip[2] - PAD_SURFACE
    travel = gap + CLAMP_OVERRUN
    duration = 1.875 * travel / speed
    t_touch = duration * _min_jerk_time(gap / travel)
    body = SphereBody("body", PAD_RADIUS, reg, detected=False, clamped=True)
    offset = np.array([0.0, 0.0, -travel])
    return _run(reg, "clamp", speed, scheme, body, centre, offset, duration, t_touch + AFTER_CLAMP)


def _capsule_length() -> FloatArray:
    caps = _robot().update(Q_START, np.zeros(_robot().dof)).capsules
    return np.asarray(caps.B[-1] - caps.A[-1])


def _min_jerk_time(s: float) -> float:
    """The phase t/T at which a minimum-jerk profile has covered the fraction ``s`` of its path."""
    grid = np.linspace(0.0, 1.0, 2001)
    return float(np.interp(s, 10 * grid**3 - 15 * grid**4 + 6 * grid**5, grid))


def _run(
    region: BodyRegion,
    kind: str,
    speed: float,
    scheme: Scheme,
    body: SphereBody,
    centre: FloatArray,
    offset: FloatArray,
    demo_duration: float,
    duration: float,
) -> Trial:
    ctrl, robot = _controller(scheme, offset, demo_duration)
    cell = build_cell([body], OPTIONS, robot=robot.description)
    plant = cell.make_plant(DT, Q_START)
    plant.set_mocap("body_anchor", centre)  # the first step's kinematics place the body
    tissue = cell.tissue
    assert tissue is not None  # the default body contact
    ctrl.reset(plant.read())
    seen = Obstacles.workbench()
    n = round(duration / DT)
    t, force = np.empty(n), np.empty(n)
    trial = Trial(region, scheme.name, kind, speed, t, force)
    out = None
    for i in range(n):
        state = plant.read()
        out = ctrl.step(state, seen)
        plant.send(out.tau_cmd)
        t[i], force[i] = state.t, tissue.forces[0]
        if np.isnan(trial.v_contact) and tissue.links[0] >= 0:
            trial.v_contact, trial.m_robot = plant.point_motion(tissue.points[0], tissue.normals[0], tissue.links[0])
    if out is not None:
        n_hat = tissue.normals[0] if tissue.links[0] >= 0 else offset / np.linalg.norm(offset)
        trial.e_normal = float(-out.e_p @ n_hat) if np.all(np.isfinite(n_hat)) else float("nan")
        trial.stopped = float(out.reference.time_scale / ctrl.dmp.tau0)
    return trial
