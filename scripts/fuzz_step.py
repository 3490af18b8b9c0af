"""Adversarial fuzzing of ``Controller.step`` (issue 9: no exception, finite torques, effort and rate limits).

    python scripts/fuzz_step.py --ticks 1000000 [--seed N]     # the documented long run (progress bar)

Every tick feeds the controller a random measured state (mostly plausible; otherwise NaN/inf/huge values,
wrong shapes or types, ``None``, repeated or backward time stamps, implausible joint values), a random
obstacle argument (``None``, the previous object, random spheres/capsules/planes including NaN rows,
negative radii, zero normals, coordinates up to 1e308, bad time stamps, or not an ``Obstacles`` at all) and
a moving-goal callable that sometimes raises or returns garbage. Episodes end with ``Controller.reset`` at
a sound state (an operator action) after a random number of ticks, alternating between a ``pd_gravity``
controller with the moving goal and an ``ideal``-mode controller with the demonstrated goal, and (two episodes in
five) a controller built from fuzzed set-up inputs: random ``ControllerParams``, ``SafetyParams``,
``AvoidanceParams``, ``DMPParams`` and ``dt`` (plausible, extreme or invalid values), DMP weights scaled by up to
1e300 or holding NaN/inf, and fixed goals with bad entries. Building it must either raise a ``PliantError`` (the
input is refused, counted in ``rejected_setups``) or give a controller whose ticks pass the checks below; any other
exception is a violation.

Checked on every tick (a violation stops the run and reports the seed and the tick):

- ``step`` raises nothing;
- ``tau_cmd`` is a finite (7,) vector with ``|tau_cmd,k| <= f * effort_limit,k`` (``torque_limit_fraction`` f);
- ``|tau_cmd,k - tau_prev,k| <= torque_rate_limit * dt`` per joint against the previous tick's command (the
  rate the safety layer enforces: 1000 Nm/s, i.e. 1 Nm per 1 ms tick, on every path including the hold and the
  repeat of a missed cycle); the first command after a reset is exempt (the layer does not rate limit it).

The module is also imported by ``tests/reliability/test_fuzz_step.py`` (10^4 ticks in CI).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np

from pliant.avoidance.params import AvoidanceParams
from pliant.cli import int_at_least
from pliant.control.controller import Controller
from pliant.control.params import ControllerParams, SafetyParams
from pliant.control.state import RobotState
from pliant.dmp.params import DMPParams
from pliant.dmp.synthetic import min_jerk_demo
from pliant.dmp.virtual import VirtualDMP
from pliant.errors import PliantError
from pliant.geometry.obstacles import Obstacles
from pliant.robot.description import Q_START
from pliant.robot.model import RobotModel

DT = 0.001
#: Round-off allowed on the limits [Nm] (the layer clips exactly).
EPS = 1e-9
_HUGE = (1e3 + 1.0, 1e150, 1e200, 1e308, -1e308)
_BAD = (math.nan, math.inf, -math.inf)
#: The unvalidated constructor, to make observations with arrays of the wrong rank.
_TRUSTED: Any = Obstacles.trusted


@dataclass
class FuzzReport:
    """What a run saw: ticks, the first violation (``""`` if none) and counts of what happened."""

    seed: int
    ticks: int = 0
    violation: str = ""
    faults: int = 0
    holds: int = 0
    rejected: int = 0
    resets: int = 0
    flags_seen: int = 0
    setups: int = 0
    rejected_setups: int = 0
    max_rate_step: float = 0.0  # [Nm per tick], of the two default controllers
    max_rate_ratio: float = 0.0  # largest step / the controller's own allowed step, over all controllers
    notes: list[str] = field(default_factory=list)


class _Goal:
    """A moving goal whose next answer the fuzzer chooses: sound, raising, NaN, or garbage."""

    def __init__(self, g0: np.ndarray) -> None:
        self.g0 = g0
        self.mode = "ok"

    def __call__(self, t: float) -> Any:
        m = self.mode
        if m == "ok":
            return self.g0 + 0.02 * np.array([math.sin(t), math.cos(t), 0.0]), np.array([0.02, 0.0, 0.0])
        if m == "raise":
            raise RuntimeError("conveyor encoder offline")
        if m == "nan":
            return np.array([math.nan, 0.0, 0.0]), np.zeros(3)
        if m == "huge":
            return np.array([1e308, 0.0, 0.0]), np.zeros(3)
        if m == "shape":
            return np.zeros(2), np.zeros(3)
        if m == "none":
            return None
        return "garbage"


def _build(robot: RobotModel) -> tuple[list[Controller], _Goal]:
    kin = robot.update(Q_START, np.zeros(7))
    demo = min_jerk_demo(kin.p, kin.p + np.array([-0.17, 0.45, -0.015]), q0=kin.Q, q_goal=kin.Q, duration=2.0)
    goal = _Goal(kin.p + np.array([-0.17, 0.45, -0.015]))
    pd = Controller(robot, VirtualDMP.learn(demo), avoidance=AvoidanceParams(), dt=DT, goals=[goal])
    ideal = Controller(
        robot, VirtualDMP.learn(demo), ControllerParams(mode="ideal"), avoidance=AvoidanceParams(), dt=DT
    )
    return [pd, ideal], goal


def _pick(rng: np.random.Generator, good: Any, bad: tuple[Any, ...], p_bad: float = 0.25) -> Any:
    """``good`` (a value or a zero-argument draw), or one of ``bad`` with probability ``p_bad``."""
    if rng.random() < p_bad:
        return bad[int(rng.integers(0, len(bad)))]
    return good() if callable(good) else good


def _random_setup(rng: np.random.Generator, robot: RobotModel, demo_dmp: VirtualDMP, goal: _Goal) -> Controller:
    """A controller from fuzzed set-up inputs (params, DMP weights, goals, dt); raises what the constructors raise."""
    u = rng.uniform
    p_bad = (0.0, 0.03, 0.1)[int(rng.integers(0, 3))]  # all sound, or a few bad fields, or many

    def pick(good: Any, bad: tuple[Any, ...], p: float | None = None) -> Any:
        return _pick(rng, good, bad, p_bad if p is None else p)

    gains = np.array([200.0, 200, 200, 100, 100, 100])
    cp = ControllerParams(
        stiffness=pick(lambda: gains * u(0.1, 5.0), (gains * 0, -gains, gains * math.nan, gains[:3], gains * 1e6)),
        damping=pick(lambda: np.array([35.0, 35, 35, 20, 20, 20]) * u(0.2, 3.0), (np.zeros(6), -np.ones(6))),
        mode=pick(lambda: ("pd_gravity", "ideal")[int(rng.integers(0, 2))], ("bogus", "")),
        nullspace_damping=pick(lambda: u(0.0, 50.0), (-1.0, math.nan, math.inf, 1e12)),
        singular_damping=pick(lambda: 10 ** u(-6, -1), (0.0, -1e-3, math.nan)),
        joint_limit_margin=pick(lambda: u(0.0, 0.3), (-0.1, 5.0, math.nan)),
        velocity_limit_onset=pick(lambda: u(0.0, 0.95), (1.0, -0.1, math.nan)),
        use_nullspace=bool(rng.random() < 0.8),
        use_avoidance=bool(rng.random() < 0.9),
    )
    sp = SafetyParams(
        torque_limit_fraction=pick(lambda: u(0.05, 1.0), (0.0, -1.0, 1.5, math.nan)),
        torque_rate_limit=pick(lambda: 10 ** u(1, 4), (0.0, -1.0, math.inf, math.nan)),
        obstacle_speed_bound=pick(lambda: u(0.0, 5.0), (-1.0, math.nan, 1e9)),
        stale_timeout=pick(lambda: u(0.01, 2.0), (0.0, -1.0, math.inf)),
        max_missed_cycles=pick(lambda: int(rng.integers(1, 50)), (0, -3, 2.5)),
        hold_damping=pick(lambda: u(0.0, 20.0), (-1.0, math.nan)),
    )
    ap = AvoidanceParams(
        kappa=pick(lambda: u(0.5, 30.0), (0.0, -8.0, math.nan, 1e9)),
        rho=pick(lambda: u(0.05, 1.0), (0.0, -0.38, math.inf)),
        d_min=pick(lambda: 10 ** u(-6, -2), (0.0, -1e-3, math.nan)),
        law=pick(lambda: ("B'", "A", "L")[int(rng.integers(0, 3))], ("B", "x")),
        velocity_fraction=pick(lambda: u(0.0, 1.0), (-0.5, 2.0, math.nan)),
        saturation=pick(lambda: ("hard", "soft")[int(rng.integers(0, 2))], ("none",)),
    )
    dp = DMPParams(
        alpha_z=pick(lambda: u(5.0, 60.0), (0.0, -30.0, math.nan)),
        c_sig=pick(lambda: u(0.01, 0.3), (0.0, -0.07, math.inf)),
        a_sig=pick(lambda: u(10.0, 500.0), (0.0, -100.0, math.nan)),
    )
    dp = dataclasses.replace(dp, beta_z=dp.alpha_z / 4.0)  # critically damped as in Table I
    wp, wq = demo_dmp.weights
    scale = (1.0, 1.0, 10.0, 1e3, 1e6, 1e300)[int(rng.integers(0, 6))]
    wp, wq = wp * scale, wq * scale
    if rng.random() < 0.1:
        (wp if rng.random() < 0.5 else wq)[int(rng.integers(0, len(wp))), int(rng.integers(0, 3))] = math.nan
    y0, g, q0, qg = demo_dmp.demo_endpoints
    dmp = VirtualDMP(wp, wq, dp, demo_dmp.tau0, y0, g, q0, qg)
    fixed = pick(None, (g + np.array([0.05, 0.0, 0.0]), np.array([math.nan, 0, 0]), np.array([1e308, 0, 0]),
                              np.zeros(2), goal), p=0.3)  # fmt: skip
    dt = pick(DT, (0.0005, 0.003, 0.0, -0.001, 0.02, math.nan), p=0.15 if p_bad else 0.0)
    return Controller(robot, dmp, cp, avoidance=ap, safety=sp, dt=dt, goals=[fixed])


def _vec(rng: np.random.Generator, n: int, scale: float) -> np.ndarray:
    return rng.normal(0.0, scale, n)


def _random_state(rng: np.random.Generator, t: float, lo: np.ndarray, hi: np.ndarray, p_bad: float) -> tuple[Any, bool]:
    """(state argument, advances time); a plausible state with probability ``1 - p_bad``."""
    q = np.clip(Q_START + _vec(rng, 7, 0.1), lo + 0.01, hi - 0.01)
    dq = _vec(rng, 7, 0.2)
    if rng.random() >= p_bad:
        return RobotState(t, q, dq), True
    kind = int(rng.integers(0, 16))
    j = int(rng.integers(0, 7))
    if kind == 0:
        return None, False
    if kind in (1, 2):
        arr = q if kind == 1 else dq
        arr[j] = _BAD[int(rng.integers(0, 3))]
        return RobotState(t, q, dq), True
    if kind == 3:
        (q if rng.random() < 0.5 else dq)[j] = _HUGE[int(rng.integers(0, len(_HUGE)))]
        return RobotState(t, q, dq), True
    if kind == 4:
        q[j] = hi[j] + rng.uniform(0.3, 3.0)  # implausible: beyond the limit + margin
        return RobotState(t, q, dq), True
    if kind == 5:
        return RobotState(t, q[: int(rng.integers(0, 7))], dq), True
    if kind == 6:
        return RobotState(t, q[:, None], dq), True
    if kind == 7:
        return RobotState(t, list(q), [float(v) for v in dq]), True  # type: ignore[arg-type]
    if kind == 8:
        return RobotState(t - rng.uniform(0.0, 0.05), q, dq), False  # backwards (or repeated) time
    if kind == 9:
        return RobotState(_BAD[int(rng.integers(0, 3))], q, dq), False
    if kind == 10:
        return RobotState("t", q, dq), False  # type: ignore[arg-type]
    if kind == 11:
        return (t, q, dq), True
    if kind == 12:
        return SimpleNamespace(t=t, q=list(q), dq=list(dq)), True
    if kind == 13:
        return object(), False
    if kind == 14:
        return RobotState(t, np.array(["x"] * 7), dq), True  # type: ignore[arg-type]
    return RobotState(t, q.astype(np.float32), dq.astype(np.int64)), True  # type: ignore[arg-type]


def _maybe(rng: np.random.Generator, arr: np.ndarray, p: float) -> np.ndarray:
    """``arr`` with a few entries replaced by NaN/inf/huge values, with probability ``p``."""
    if arr.size and rng.random() < p:
        flat = arr.reshape(-1)
        k = int(rng.integers(0, flat.size))
        flat[k] = (*_BAD, *_HUGE)[int(rng.integers(0, 8))]
    return arr


def _random_obstacles(rng: np.random.Generator, t: float, p: np.ndarray, last: Any) -> Any:
    r = rng.random()
    if r < 0.35:
        return None
    if r < 0.45:
        return last
    if r < 0.55:
        garbage: tuple[Any, ...] = (
            {"sphere_centers": [p]}, [p], "spheres", 3, math.nan, p, object(),
            _TRUSTED(*([np.zeros(3)] * 9), None),
            _TRUSTED(*([np.zeros((2, 3))] * 9), None),
        )  # fmt: skip
        return garbage[int(rng.integers(0, len(garbage)))]
    ns, npl, nk = int(rng.integers(0, 5)), int(rng.integers(0, 3)), int(rng.integers(0, 4))
    bad = 0.15
    centers = _maybe(rng, p + rng.normal(0.0, 0.4, (ns, 3)), bad)
    radii = _maybe(rng, rng.uniform(-0.05, 0.25, ns), bad)
    vel = _maybe(rng, rng.normal(0.0, 0.5, (ns, 3)), bad)
    pts = _maybe(rng, rng.normal(0.0, 0.3, (npl, 3)), bad)
    normals = _maybe(rng, rng.normal(0.0, 1.0, (npl, 3)) * (rng.random((npl, 1)) > 0.1), bad)
    infl = _maybe(rng, rng.choice([math.nan, 0.1, 0.3, -0.1], npl), bad)
    ca = _maybe(rng, p + rng.normal(0.0, 0.4, (nk, 3)), bad)
    cb = _maybe(rng, ca + rng.normal(0.0, 0.3, (nk, 3)), bad)
    cr = _maybe(rng, rng.uniform(-0.02, 0.15, nk), bad)
    stamps: tuple[Any, ...] = (None, None, t, t - rng.uniform(0.0, 1.0), t + 5.0, math.nan, math.inf, "t", 1j, True)
    stamp = stamps[int(rng.integers(0, len(stamps)))]
    return Obstacles(
        sphere_centers=centers, sphere_radii=radii, sphere_velocities=vel, plane_points=pts,
        plane_normals=normals, plane_influence=infl, capsule_A=ca, capsule_B=cb, capsule_radii=cr,
        timestamp=stamp,
    )  # fmt: skip


def _describe(x: Any) -> str:
    text = repr(x)
    return text if len(text) < 600 else text[:600] + "..."


def fuzz(ticks: int, seed: int, progress: bool = False, robot: RobotModel | None = None) -> FuzzReport:
    """Run ``ticks`` adversarial ticks; returns at the first violation (``report.violation``)."""
    rng = np.random.default_rng(seed)
    robot = robot or RobotModel()
    ctrls, goal = _build(robot)
    lo, hi = robot.position_limits
    report = FuzzReport(seed)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=ticks, unit="tick", mininterval=0.5)
    t = 0.0
    ctrl = ctrls[0]
    prev: np.ndarray | None = None
    left = 0
    last_obs: Any = None
    tau_max = ctrl.safety.tau_max
    p_bad = p_goal = 0.0
    for k in range(ticks):
        if left <= 0:  # a new episode: an operator reset at a sound state, with its own rates of bad input
            ctrl = ctrls[int(rng.integers(0, len(ctrls)))]
            if rng.random() < 0.4:  # a controller from fuzzed set-up inputs, or a refusal
                report.setups += 1
                try:
                    ctrl = _random_setup(rng, robot, ctrls[1].dmp, goal)
                    ctrl.reset(RobotState(t + DT, Q_START.copy(), np.zeros(7)))
                except PliantError:
                    report.rejected_setups += 1
                    ctrl = ctrls[int(rng.integers(0, len(ctrls)))]
                except Exception as exc:  # the property under test: bad set-up input is a PliantError
                    report.violation = f"set-up raised {type(exc).__name__}: {exc} (seed={seed} tick={k})"
                    break
            tau_max, max_step = ctrl.safety.tau_max, ctrl.safety.max_step
            p_bad, p_goal = (0.0, 0.001, 0.01, 0.2)[int(rng.integers(0, 4))], (0.0, 0.005)[int(rng.integers(0, 2))]
            goal.mode = "ok"
            t += DT
            ctrl.reset(RobotState(t, Q_START.copy(), np.zeros(7)))
            report.resets += 1
            prev, left = None, int(rng.geometric(1.0 / 400.0))
        left -= 1
        if goal.mode == "ok" and rng.random() < p_goal:
            goal.mode = ("raise", "nan", "huge", "shape", "none", "str")[int(rng.integers(0, 6))]
        t += DT
        state, advances = _random_state(rng, t, lo, hi, p_bad)
        if not advances:
            t -= DT  # the next sound state may reuse this slot: time stamps stay increasing
        obstacles = _random_obstacles(rng, t, ctrl.dmp.reference.y, last_obs)
        last_obs = obstacles if obstacles is not None else last_obs
        where = f"seed={seed} tick={k}: state={_describe(state)} obstacles={_describe(obstacles)} goal={goal.mode}"
        try:
            out = ctrl.step(state, obstacles)
        except Exception as exc:  # the property under test: nothing escapes
            report.violation = f"{type(exc).__name__}: {exc} ({where})"
            break
        tau = np.asarray(out.tau_cmd)
        if tau.shape != (7,) or not np.all(np.isfinite(tau)):
            report.violation = f"non-finite or malformed tau_cmd {tau} ({where})"
            break
        if np.any(np.abs(tau) > tau_max + EPS):
            report.violation = f"effort limit exceeded: {tau} > {tau_max} ({where})"
            break
        if prev is not None:
            step = float(np.abs(tau - prev).max())
            report.max_rate_ratio = max(report.max_rate_ratio, step / max_step)
            if ctrl in ctrls:  # the default SafetyParams: 1 Nm per tick
                report.max_rate_step = max(report.max_rate_step, step)
            if step > max_step + EPS:
                report.violation = f"rate limit exceeded: {step} Nm > {max_step} Nm per tick ({where})"
                break
        prev = tau.copy()
        report.ticks += 1
        report.flags_seen |= out.flags
        report.faults += bool(out.faulted)
        report.holds += bool(np.isnan(out.p[0]))
        if out.faulted and left > 30:
            left = int(rng.integers(1, 30))  # a while in the hold, then the operator resets
        report.rejected = max(report.rejected, out.obstacles_rejected)
        if bar is not None and (k + 1) % 1000 == 0:
            bar.update(1000)
    if bar is not None:
        bar.close()
    return report


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ticks", type=int_at_least(1), default=1_000_000, help="ticks to fuzz, >= 1 (default 10^6)")
    ap.add_argument("--seed", type=int_at_least(0), default=None, help="an integer >= 0; random when omitted (printed)")
    args = ap.parse_args(argv)
    seed = args.seed if args.seed is not None else int(np.random.SeedSequence().generate_state(1)[0])
    print(f"fuzzing Controller.step: {args.ticks} ticks, seed {seed}")
    rep = fuzz(args.ticks, seed, progress=True)
    print(
        f"{rep.ticks} ticks, {rep.resets} episodes ({rep.setups} fuzzed set-ups, {rep.rejected_setups} refused), "
        f"{rep.faults} faulted ticks, {rep.holds} holds, "
        f"largest per-tick change {rep.max_rate_step:.6f} Nm, flags seen {rep.flags_seen:#x}"
    )
    if rep.violation:
        print(f"VIOLATION: {rep.violation}", file=sys.stderr)
        return 1
    print("0 exceptions, 0 non-finite torques, 0 effort or rate-limit violations")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
