"""Closed-loop catalogue measurements of the motion itself: #7 singular configurations, #11 joint limits, #21 the
push of the paper's Fig. 8, #22 model mismatch, #23 cycle time and jitter (docs/safety.md §3).

The thresholds are the catalogue's (docs/safety.md §3); each function returns
:class:`~pliant.reliability.measurement.Measurement` rows whose ``limits`` are those thresholds.
"""

from __future__ import annotations

import numpy as np

from pliant.body.flags import SafetyFlag
from pliant.control.fake_driver import FaultInjectingDriver
from pliant.control.params import ControllerParams
from pliant.dmp.synthetic import min_jerk_demo
from pliant.reliability.measurement import Measurement
from pliant.reliability.reach import (
    GOAL_OFFSET,
    REACH_DURATION,
    amplitude_spectrum_peak,
    build,
    pose,
    pose_demo,
    reach_demo,
    run,
    workbench_hook,
)
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel
from pliant.sim.scene import PlantOptions

# -- #7 singular configurations ------------------------------------------------------------------------------------
#: Offsets of J2, J4 and J6 from their singular value 0 [rad] (the catalogue's {0, ±1e-6, ±1e-3, ±1e-2}).
SINGULAR_OFFSETS = (0.0, 1e-6, -1e-6, 1e-3, -1e-3, 1e-2, -1e-2)
HOLD_S = 5.0  # [s]
SETTLE_S = 0.5  # a 10 µm demonstration of 0.5 s brings the reference to rest before the hold window [s]
#: The hold's demonstration (g = y0 is rejected, #9): 10 µm along x, a direction the stretched arm can move in
#: (vertical and y are the singular directions there; a goal along them needs an unbounded joint motion).
HOLD_STEP = np.array([1e-5, 0.0, 0.0])  # [m]
JOINT_VEL_RMS_MAX = 0.01  # [rad/s]
SPECTRAL_PEAK_MAX = 0.5  # torque amplitude above 2 Hz [Nm]
SPECTRAL_F_MIN = 2.0  # [Hz]
#: The pass-through: J6 from +PASS_J6 to -PASS_J6 through the wrist singularity (J5 and J7 aligned at J6 = 0).
PASS_J6 = 0.25  # [rad]
PASS_DURATION = 3.0  # [s]
PASS_REGION = 0.05  # the run must come this close to J6 = 0 to count as through the region [rad]
GOAL_TOL = 0.01  # [m]


def _limits_ok(trace, robot: RobotModel) -> dict[str, float]:
    return {
        "max_tau_over_limit": float(np.max(np.abs(trace.tau) / robot.effort_limit)),
        "nonfinite": float(np.count_nonzero(~np.isfinite(trace.tau))),
        "faults": float(np.count_nonzero(trace.flags & SafetyFlag.FAULT)),
    }


def singular_hold(robot: RobotModel, offset: float) -> Measurement:
    """Hold the stretched arm (J2 = J4 = J6 = ``offset`` [rad]) for 5 s: bounded joint velocity, no oscillation."""
    q = Q_START.copy()
    q[[1, 3, 5]] = offset
    p0, Q0 = pose(robot, q)
    demo = min_jerk_demo(p0, p0 + HOLD_STEP, q0=Q0, q_goal=Q0, duration=SETTLE_S, bump_offset=(0, 0, 0))
    loop = build(robot, demo, q0=q)
    trace = run(loop, SETTLE_S + HOLD_S, workbench_hook())
    window = trace.t >= SETTLE_S
    dt = loop.plant.control_dt
    values = {
        "joint_vel_rms_rad_s": float(np.sqrt(np.mean(trace.dq[window] ** 2, axis=0)).max()),
        "tau_peak_above_2Hz_Nm": amplitude_spectrum_peak(trace.tau[window], dt, SPECTRAL_F_MIN),
        **_limits_ok(trace, robot),
        "mujoco_warnings": float(sum(trace.warnings.values())),
    }
    return Measurement(
        7, f"hold at J2 = J4 = J6 = {offset:g} rad", f"stretched arm, {HOLD_S:g} s hold", values,
        {"joint_vel_rms_rad_s": JOINT_VEL_RMS_MAX, "tau_peak_above_2Hz_Nm": SPECTRAL_PEAK_MAX,
         "max_tau_over_limit": 1.0, "nonfinite": 0.0, "faults": 0.0, "mujoco_warnings": 0.0},
    )  # fmt: skip


def singular_pass(robot: RobotModel) -> Measurement:
    """A DMP between the poses at J6 = +0.25 and -0.25 rad: it crosses the wrist singularity and arrives."""
    qa, qb = Q_START.copy(), Q_START.copy()
    qa[5], qb[5] = PASS_J6, -PASS_J6
    demo = pose_demo(robot, qa, qb, PASS_DURATION)
    loop = build(robot, demo, q0=qa)
    trace = run(loop, PASS_DURATION + 1.5, workbench_hook())
    goal = pose(robot, qb)[0]
    values = {
        "min_abs_J6_rad": float(np.abs(trace.q[:, 5]).min()),
        "goal_error_m": float(np.linalg.norm(trace.p[-1] - goal)),
        "max_dq_over_limit": float(np.max(np.abs(trace.dq) / robot.velocity_limit)),
        **_limits_ok(trace, robot),
    }
    return Measurement(
        7, "DMP through J6 = 0", f"J6 {PASS_J6:+g} -> {-PASS_J6:+g} rad in {PASS_DURATION:g} s", values,
        {"min_abs_J6_rad": PASS_REGION, "goal_error_m": GOAL_TOL, "max_dq_over_limit": 0.9, "max_tau_over_limit": 1.0,
         "nonfinite": 0.0, "faults": 0.0},
    )  # fmt: skip


# -- #11 joint limits ------------------------------------------------------------------------------------------------
INNER_MARGIN = np.deg2rad(2.0)  # the catalogue's 2° inside each position limit [rad]
VEL_FRACTION = 0.9  # |q̇| <= 0.9 x the velocity limit


def limit_cases(robot: RobotModel, n_random: int = 2, seed: int = 11) -> dict[str, np.ndarray]:
    """Goal configurations: the reach goal pushed 1 m outside the workspace, and random ones near the limits.

    The random goals put J1..J7 within 2..10° of a random side of their limit (the catalogue's "random goals near
    ±170/120/175°") with a fixed seed; the goal handed to the DMP is the flange pose there.
    """
    rng = np.random.default_rng(seed)
    lo, hi = robot.position_limits
    out = {}
    for i in range(n_random):
        side = rng.choice([-1.0, 1.0], robot.dof)
        back = np.deg2rad(rng.uniform(2.0, 10.0, robot.dof))
        q = np.where(side > 0, hi - back, lo + back)
        # J4 near its stop bends the elbow; the others only at a few joints, so the pose stays reachable
        keep = rng.random(robot.dof) < 0.4
        keep[3] = True
        out[f"near-limits-{i}"] = np.where(keep, q, Q_START)
    return out


def joint_limits(
    robot: RobotModel,
    case: str,
    q_goal: np.ndarray | None,
    duration: float = 4.0,
    params: ControllerParams | None = None,
) -> Measurement:
    """Reach a goal outside the workspace (``q_goal`` None: 1 m beyond the flange along x in ``duration`` [s]) or the
    flange pose at ``q_goal``: joints stay >= 2° inside their limits and below 0.9 x their velocity limits."""
    if q_goal is None:
        p0, Q0 = pose(robot, Q_START)
        demo = min_jerk_demo(p0, p0 + np.array([1.0, 0.0, 0.0]), q0=Q0, q_goal=Q0, duration=duration)
        injected = f"goal 1 m beyond the flange (outside the workspace) in {duration:g} s"
    else:
        demo = pose_demo(robot, Q_START, q_goal, duration, bump=False)
        injected = "goal at the flange pose of q = [" + ", ".join(f"{np.rad2deg(v):.0f}°" for v in q_goal) + "]"
        injected += f" in {duration:g} s"
    loop = build(robot, demo, params=params)
    trace = run(loop, duration + 1.0, workbench_hook())
    lo, hi = robot.position_limits
    margin = np.minimum(trace.q - lo, hi - trace.q).min(axis=0)
    values = {
        "min_margin_deg": float(np.rad2deg(margin.min())),
        "joint_at_min": float(np.argmin(margin) + 1),
        "max_dq_over_limit": float(np.max(np.abs(trace.dq) / robot.velocity_limit)),
        **_limits_ok(trace, robot),
    }
    return Measurement(
        11, case, injected, values,
        {"min_margin_deg": float(np.rad2deg(INNER_MARGIN)), "max_dq_over_limit": VEL_FRACTION, "nonfinite": 0.0},
        lower_bounds=frozenset({"min_margin_deg"}),
    )  # fmt: skip


def limit_case_table(robot: RobotModel) -> dict[str, tuple[np.ndarray | None, float]]:
    """The #11 cases, name -> (goal configuration [rad] or None for the reach outside the workspace, duration [s]):
    the goal outside the workspace at the reach's pace (10 s) and at 4 s, and two random goals near the limits."""
    near = limit_cases(robot)
    return {"outside, 10 s": (None, 10.0), "outside, 4 s": (None, 4.0), **{k: (q, 4.0) for k, q in near.items()}}


LIMIT_CASES = ("outside, 10 s", "outside, 4 s", "near-limits-0", "near-limits-1")


# -- #21 push -------------------------------------------------------------------------------------------------------
PUSH_N = 30.0  # [N]
PUSH_START, PUSH_END = 4.0, 6.0  # [s]
K_P = 200.0  # translational stiffness of Table I [N/m]
OVERSHOOT_MAX = 0.02  # [m]
SPEED_MAX = 0.5  # [m/s]


def push_release(robot: RobotModel, after: float = 2.0) -> Measurement:
    """30 N for 2 s at the flange during the reach (paper Fig. 8): displacement F/K ± 20 %, the DMP pauses, and after
    release the flange overshoots the reference by < 2 cm and moves at <= 0.5 m/s."""
    loop = build(robot, reach_demo(robot))
    force = np.array([0.0, -PUSH_N, 0.0])
    u = force / PUSH_N

    bench = workbench_hook()

    def hook(t, plant):
        plant.push_flange(force if PUSH_START <= t < PUSH_END else np.zeros(3))
        return bench(t, plant)

    trace = run(loop, PUSH_END + after, hook)
    end = np.searchsorted(trace.t, PUSH_END) - 1
    post = trace.t >= PUSH_END
    displacement = float(trace.e_p[end] @ u)
    values = {
        "displacement_m": displacement,
        "displacement_rel_error": abs(displacement - PUSH_N / K_P) / (PUSH_N / K_P),
        "slow_at_release": float(trace.slow[end]),
        "overshoot_m": float(max(0.0, -(trace.e_p[post] @ u).min())),
        "speed_after_release_m_s": float(trace.flange_speed()[post[1:]].max()),
        **_limits_ok(trace, robot),
    }
    return Measurement(
        21, "30 N push, 2 s", f"{PUSH_N:g} N along -y at the flange, t = {PUSH_START:g}-{PUSH_END:g} s of the reach",
        values,
        {"displacement_rel_error": 0.2, "slow_at_release": 10.0, "overshoot_m": OVERSHOOT_MAX,
         "speed_after_release_m_s": SPEED_MAX, "nonfinite": 0.0},
        lower_bounds=frozenset({"slow_at_release"}),
    )  # fmt: skip


# -- #22 model mismatch ----------------------------------------------------------------------------------------------
SETTLE_WINDOW = 0.5  # [s]


def model_mismatch(robot: RobotModel, case: str, options: PlantOptions, mass_scale: float = 1.0) -> Measurement:
    """The reach with a plant the controller does not know: goal error (max over the last 0.5 s before 2 T) < 1 cm."""
    demo = reach_demo(robot)
    loop = build(robot, demo, plant=options)
    model = loop.plant.model
    links = [i for i in range(model.nbody) if model.body(i).name in set(robot.description.link_names[1:])]
    model.body_mass[links] *= mass_scale
    model.body_inertia[links] *= mass_scale
    trace = run(loop, 2.0 * REACH_DURATION, workbench_hook())
    window = trace.t >= 2.0 * REACH_DURATION - SETTLE_WINDOW
    goal = pose(robot, Q_START)[0] + GOAL_OFFSET
    values = {"goal_error_mm": 1e3 * float(np.linalg.norm(trace.p[window] - goal, axis=1).max())}
    return Measurement(22, case, case, values, {"goal_error_mm": 10.0})


MISMATCH_CASES = {
    "Coulomb 0.5 Nm": (PlantOptions(joint_friction=0.5), 1.0),
    "Coulomb 2 Nm": (PlantOptions(joint_friction=2.0), 1.0),
    "link masses -10 %": (PlantOptions(), 0.9),
    "link masses +10 %": (PlantOptions(), 1.1),
    "payload 2 kg": (PlantOptions(payload_mass=2.0), 1.0),
}

# -- #23 cycle time and jitter ---------------------------------------------------------------------------------------
PHYSICS_DT = 0.0005  # [s]: fine enough to jitter a cycle by ±0.5 ms
PATH_TOL = 0.002  # [m]


def cycle_run(robot: RobotModel, dt: float, jitter: float = 0.0, miss_every: int = 0, seed: int = 23):
    """The reach at control period ``dt`` [s], each cycle's length drawn uniformly in dt ± ``jitter`` [s] (in physics
    steps of 0.5 ms), and one lost packet every ``miss_every`` cycles (0: none). Returns the trace."""
    loop = build(robot, reach_demo(robot), control_dt=dt, plant=PlantOptions(timestep=PHYSICS_DT))
    plant = loop.plant
    base = plant.substeps
    spread = round(jitter / PHYSICS_DT)
    rng = np.random.default_rng(seed)
    faults = {k: "lost" for k in range(miss_every // 2, 10**7, miss_every)} if miss_every else {}
    driver = FaultInjectingDriver(plant, faults)

    def read(p):
        p.substeps = base + (int(rng.integers(-spread, spread + 1)) if spread else 0)
        return driver.read()

    return run(loop, REACH_DURATION + 1.0, workbench_hook(), read)


def path_deviation(trace, reference) -> float:
    """Largest distance of ``trace``'s flange path from ``reference``'s at the same times [m]."""
    t = trace.t[(trace.t >= reference.t[0]) & (trace.t <= reference.t[-1])]
    ref = np.column_stack([np.interp(t, reference.t, reference.p[:, i]) for i in range(3)])
    mine = np.column_stack([np.interp(t, trace.t, trace.p[:, i]) for i in range(3)])
    return float(np.linalg.norm(mine - ref, axis=1).max())


CYCLE_CASES = {
    "dt = 1 ms": (0.001, 0.0, 0),
    "dt = 1 ms, ±0.5 ms jitter, 1 miss/100": (0.001, 0.0005, 100),
    "dt = 5 ms": (0.005, 0.0, 0),
    "dt = 3 ms, ±0.5 ms jitter, 1 miss/100": (0.003, 0.0005, 100),
    "dt = 5 ms, ±0.5 ms jitter, 1 miss/100": (0.005, 0.0005, 100),
}


def cycle_jitter(robot: RobotModel, cases: dict[str, tuple[float, float, int]] | None = None) -> list[Measurement]:
    """#23: every case's flange path within 2 mm of the 3 ms run's, finite, unfaulted."""
    reference = cycle_run(robot, 0.003)
    out = []
    for name, (dt, jitter, miss) in (cases or CYCLE_CASES).items():
        trace = cycle_run(robot, dt, jitter, miss)
        values = {
            "max_path_dev_mm": 1e3 * path_deviation(trace, reference),
            "max_dq_over_limit": float(np.max(np.abs(trace.dq) / robot.velocity_limit)),
            **_limits_ok(trace, robot),
            "mujoco_warnings": float(sum(trace.warnings.values())),
        }
        injected = f"control period {dt * 1e3:g} ms" + (f", ±{jitter * 1e3:g} ms jitter" if jitter else "")
        injected += f", a lost packet every {miss} cycles" if miss else ""
        limits = {"max_path_dev_mm": 1e3 * PATH_TOL, "max_dq_over_limit": 0.9, "nonfinite": 0.0, "faults": 0.0}
        out.append(Measurement(23, name, injected, values, {**limits, "mujoco_warnings": 0.0}))
    return out


__all__ = [
    "CYCLE_CASES",
    "LIMIT_CASES",
    "MISMATCH_CASES",
    "SINGULAR_OFFSETS",
    "cycle_jitter",
    "cycle_run",
    "joint_limits",
    "limit_case_table",
    "limit_cases",
    "model_mismatch",
    "path_deviation",
    "push_release",
    "singular_hold",
    "singular_pass",
]
