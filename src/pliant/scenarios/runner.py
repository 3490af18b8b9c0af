"""Run a scenario: the closed loop plus perception, mocap obstacles, pushes, and the true-safety recordings."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from pliant._types import FloatArray
from pliant.geometry.distances import capsule_sphere_distance_unchecked, geom_capsule_endpoints
from pliant.geometry.obstacles import Obstacles
from pliant.scenarios.build import ScenarioSetup, build
from pliant.scenarios.config import ScenarioConfig
from pliant.sim.log import RunLog
from pliant.sim.loop import run_closed_loop
from pliant.sim.plant import MuJoCoPlant


@dataclass
class _Recorder:
    """Per-tick recordings that need the plant: true clearance, obstacle poses, contact forces, elbow."""

    setup: ScenarioSetup

    def __post_init__(self) -> None:
        m = self.setup.model
        caps = self.setup.robot.description.capsules
        self.cap_geoms = np.array([m.geom(f"capsule_{c.name}").id for c in caps], dtype=np.int64)
        self.cap_half = m.geom_size[self.cap_geoms, 1].copy()
        self.cap_radius = m.geom_size[self.cap_geoms, 0].copy()
        self.robot_geoms = set(self.cap_geoms.tolist())
        self.phys_geom = {pb.geom_id: i for i, pb in enumerate(self.setup.physical)}
        self.elbow_body = m.body("iiwa_link_4").id
        self.floor_geom = m.geom("workbench").id if "workbench" in [m.geom(i).name for i in range(m.ngeom)] else -1
        self.force6 = np.zeros(6)
        self.truth: Obstacles | None = None

    def capsules(self, d: mujoco.MjData) -> tuple[FloatArray, FloatArray]:
        """The robot's capsule endpoints as MuJoCo placed them (independent of the controller's model)."""
        A, B = np.empty((len(self.cap_geoms), 3)), np.empty((len(self.cap_geoms), 3))
        geom_capsule_endpoints(d.geom_xpos, d.geom_xmat, self.cap_geoms, self.cap_half, A, B)
        return A, B

    def __call__(self, k: int, plant: MuJoCoPlant, log: RunLog) -> None:
        d = plant.data
        truth = self.truth
        assert truth is not None
        centers = truth.sphere_centers.copy()
        for pb in self.setup.physical:
            centers[pb.slot] = d.xpos[pb.body_id]
        A, B = self.capsules(d)
        c = log.channels
        if centers.shape[0]:
            dist = capsule_sphere_distance_unchecked(A, B, self.cap_radius, centers, truth.sphere_radii)
            c["true_clearance"][k] = dist.min(axis=1)
            c["obstacle_clearance"][k] = dist.min(axis=0)
            c["obstacle_centers"][k] = centers
            c["obstacle_radii"][k] = truth.sphere_radii
        if truth.n_planes:  # the workbench z = 0: the lower endpoint minus the radius
            c["table_clearance"][k] = (np.minimum(A[:, 2], B[:, 2]) - self.cap_radius).min()
        c["elbow"][k] = d.xpos[self.elbow_body]
        # every robot contact: with a physical body (per body) or with the workbench
        forces = np.zeros(len(self.phys_geom))
        floor = 0.0
        for j in range(d.ncon):
            con = d.contact[j]
            g1, g2 = int(con.geom1), int(con.geom2)
            if not ({g1, g2} & self.robot_geoms):
                continue
            mujoco.mj_contactForce(plant.model, d, j, self.force6)
            body = self.phys_geom.get(g1, self.phys_geom.get(g2))
            if body is not None:
                forces[body] += abs(self.force6[0])
            elif self.floor_geom in (g1, g2):
                floor += abs(self.force6[0])
        c["contact_force"][k] = forces
        c["table_contact_force"][k] = floor


def run_config(config: ScenarioConfig, *, progress: bool = False) -> tuple[RunLog, ScenarioSetup]:
    """Build and run a validated scenario config; return the log and the setup (for videos and checks)."""
    setup = build(config)
    cfg = setup.config
    plant, scene, ctrl = setup.plant, setup.scene, setup.controller
    n_spheres = len(scene.sphere_names)
    n_phys = len(setup.physical)
    extra = {
        "true_clearance": (6,),
        "obstacle_clearance": (n_spheres,),
        "table_clearance": (),
        "obstacle_centers": (n_spheres, 3),
        "obstacle_radii": (n_spheres,),
        "elbow": (3,),
        "contact_force": (n_phys,),
        "table_contact_force": (),
        "push_force": (3,),
    }
    recorder = _Recorder(setup)
    mocap_ids = np.array([plant.mocap_index(n) for n in setup.mocap_names], dtype=int)
    chassis = plant.mocap_index("chassis") if cfg.conveyor is not None else -1
    pushes = [(p.start, p.end, np.array(p.force)) for p in cfg.pushes]
    zero3 = np.zeros(3)
    push_now = [zero3]

    def on_tick(t: float, p: MuJoCoPlant) -> Obstacles:
        truth = scene.truth(t)
        recorder.truth = truth
        if mocap_ids.size:
            p.data.mocap_pos[mocap_ids] = truth.sphere_centers
        if chassis >= 0:
            conv = cfg.conveyor
            assert conv is not None
            p.data.mocap_pos[chassis] = np.array(conv.start) + np.array(conv.velocity) * t
        force = zero3
        for start, end, f in pushes:
            if start <= t < end:
                force = force + f
        if force is not push_now[0]:
            p.push_flange(force)
            push_now[0] = force
        return scene.perceived(t, truth)

    def record(k: int, p: MuJoCoPlant, log: RunLog) -> None:
        recorder(k, p, log)
        log.channels["push_force"][k] = push_now[0]

    scene.reset()
    ctrl.reset(plant.read())
    log = run_closed_loop(
        ctrl,
        plant,
        cfg.duration,
        on_tick=on_tick,
        record=record,
        extra_channels=extra,
        progress=progress,
        desc=cfg.name,
    )
    log.config = cfg.model_dump(mode="json")
    log.meta.update(
        scenario=cfg.name,
        tau0=[float(dmp.tau0) for dmp in ctrl.dmps],
        nominal_duration=setup.nominal_duration,
        obstacle_names=list(scene.sphere_names),
        obstacle_detected=[bool(x) for x in scene.detected_spheres],
        contact_bodies=[pb.name for pb in setup.physical],
        contact_regions=[pb.region.value for pb in setup.physical],
        final_goal=_final_goal(setup, log),
    )
    log.static["demo_p"] = np.concatenate([d.position for d in setup.demos])
    return log, setup


def _final_goal(setup: ScenarioSetup, log: RunLog) -> list[float]:
    """The last movement's goal at the end of the run [m] (the moving goal's value then)."""
    ctrl = setup.controller
    g, _ = ctrl.movement_goal(len(ctrl.dmps) - 1, float(log["t"][-1]) if log.length else 0.0)
    if g is None:
        g = ctrl.dmps[-1].goal_p
    return [float(x) for x in g]
