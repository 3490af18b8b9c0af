"""Scalar results of a run, computed from its :class:`~pliant.sim.log.RunLog` only (no live objects).

Every metric returns a small frozen dataclass (``.to_dict()`` gives JSON-ready values) or ``None`` when
the log lacks the data it needs, so :func:`summary` works on any log: free motion, obstacles, contact.
The log accessors live in :mod:`pliant.analysis.log_access` and the contact forces in
:mod:`pliant.analysis.contact`; both are re-exported here. Robot limits and τ0 are the log's own
(:mod:`pliant.analysis.run_meta`), never the shipped robot's or Table I's.

Definitions (the ones that need a choice):

* **Clearance** is the logged *true* signed distance ``true_clearance`` (T, 6) of each capsule to every
  obstacle, perceived or not; the perceived minimum ``d_min`` is reported beside it.
* **Path deviation** of a path P from a reference polyline R is, per sample of P, the distance to the
  nearest point of R (not a time-aligned difference: time scaling τ/τ0 makes the runs drift in time).
* **Goal time** is the settling time: the first tick after which ``‖p − g‖ ≤ tol`` holds to the end.
* **Contact**: peak and steady force per body, see :mod:`pliant.analysis.contact`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

# Re-exported (``name as name``) so that ``pliant.analysis.metrics.<name>`` keeps working.
from pliant.analysis.contact import CONTACT_THRESHOLD as CONTACT_THRESHOLD
from pliant.analysis.contact import TRANSIENT_WINDOW as TRANSIENT_WINDOW
from pliant.analysis.contact import ContactForce as ContactForce
from pliant.analysis.contact import _steady_force as _steady_force
from pliant.analysis.contact import contact_forces as contact_forces
from pliant.analysis.log_access import FloatArray as FloatArray
from pliant.analysis.log_access import _jsonable as _jsonable
from pliant.analysis.log_access import _Result as _Result
from pliant.analysis.log_access import c_sig as c_sig
from pliant.analysis.log_access import channel as channel
from pliant.analysis.log_access import find_config as find_config
from pliant.analysis.log_access import path_distance as path_distance
from pliant.analysis.log_access import scenario_name as scenario_name
from pliant.analysis.log_access import static as static
from pliant.analysis.log_access import tau0 as tau0
from pliant.analysis.run_meta import robot_limits, time_scale_ratio
from pliant.body.flags import SafetyFlag
from pliant.sim.log import RunLog


def _rms(x: FloatArray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


# -- metrics --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Clearance(_Result):
    """Minimum true clearance [m] overall and per capsule, with the times [s] it occurred."""

    min: float
    t_min: float
    capsule: str
    per_capsule: dict[str, float]
    t_per_capsule: dict[str, float]
    collided: bool


def clearance(log: RunLog, name: str = "true_clearance") -> Clearance | None:
    """Minimum of ``log[name]`` (T, 6) over time, per capsule C1..C6 and overall (None: not logged)."""
    d = channel(log, name)
    if d is None:
        return None
    t = log["t"]
    d = np.where(np.isfinite(d), d, np.inf)
    k = np.argmin(d, axis=0)
    names = [f"C{i + 1}" for i in range(d.shape[1])]
    per = {n: float(d[k[i], i]) for i, n in enumerate(names)}
    tper = {n: float(t[k[i]]) for i, n in enumerate(names)}
    j = int(np.argmin(d.min(axis=0)))
    return Clearance(per[names[j]], tper[names[j]], names[j], per, tper, bool(per[names[j]] <= 0.0))


@dataclass(frozen=True)
class GoalReach(_Result):
    """Final flange distance to the goal [m] and the settling time within ``tol`` [s] (None: never)."""

    final_error: float
    tol: float
    t_reach: float | None


def goal_position(log: RunLog) -> FloatArray | None:
    """The goal [m]: last finite logged ``goal``, else ``static["goal"]``, else the demo's end point."""
    g = channel(log, "goal")
    if g is not None:
        return g[np.isfinite(g).all(axis=1)][-1]
    for key in ("goal", "demo_p"):
        s = static(log, key)
        if s is not None:
            return s.reshape(-1, 3)[-1]
    return None


def goal_reach(log: RunLog, tol: float = 0.01) -> GoalReach | None:
    """Goal error at the end and the first time after which ``‖p − g‖ ≤ tol`` [m] holds to the end."""
    g = goal_position(log)
    p = channel(log, "p")
    if g is None or p is None:
        return None
    err = np.linalg.norm(p - g, axis=1)
    outside = np.flatnonzero(~(err <= tol))
    if len(outside) == 0:
        t_reach: float | None = float(log["t"][0])
    elif outside[-1] == len(err) - 1:
        t_reach = None
    else:
        t_reach = float(log["t"][outside[-1] + 1])
    return GoalReach(float(err[-1]), float(tol), t_reach)


@dataclass(frozen=True)
class Tracking(_Result):
    """Tracking error ‖e_p‖ = ‖p − y‖ (RMS, max) and executed-path distance to the demo (RMS, max) [m]."""

    rms_e_p: float
    max_e_p: float
    rms_to_demo: float | None
    max_to_demo: float | None


def tracking(log: RunLog) -> Tracking | None:
    """RMS / max of ‖e_p‖ and of the flange path's nearest-point distance to ``static["demo_p"]``."""
    e = channel(log, "e_p")
    if e is None:
        return None
    n = np.linalg.norm(e, axis=1)
    demo, p = static(log, "demo_p"), channel(log, "p")
    rms_d = max_d = None
    if demo is not None and p is not None:
        dist = path_distance(p, demo)
        rms_d, max_d = _rms(dist), float(dist.max())
    return Tracking(_rms(n), float(n.max()), rms_d, max_d)


@dataclass(frozen=True)
class TimeScaling(_Result):
    """τ/τ0 over the selected ticks: max, median, time of the max [s], seconds spent above 2 τ0."""

    max_ratio: float
    median_ratio: float
    t_max: float
    time_above_2: float


def time_scaling(
    log: RunLog, window: tuple[float, float] | None = None, mask: ArrayLike | None = None
) -> TimeScaling | None:
    """τ/τ0 in the time ``window`` [s] (inclusive) and/or where ``mask`` (T,) holds; None if no tick.

    τ0 per movement comes from ``meta["dmp_timing"]`` (ConfigError when the log lacks it).
    """
    ts = channel(log, "time_scale")
    if ts is None:
        return None
    t = log["t"]
    sel = np.isfinite(ts)
    if window is not None:
        sel &= (t >= window[0]) & (t <= window[1])
    if mask is not None:
        sel &= np.asarray(mask, dtype=bool)
    if not sel.any():
        return None
    r = time_scale_ratio(log)[sel]
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    return TimeScaling(float(r.max()), float(np.median(r)), float(t[sel][np.argmax(r)]), float((r > 2).sum() * dt))


@dataclass(frozen=True)
class PathDeviation(_Result):
    """Nearest-point deviation of a path from a reference path [m]: max, RMS, and its time [s]."""

    max: float
    rms: float
    t_max: float


def path_deviation(log: RunLog, name: str = "p", reference: str = "reference_free_p") -> PathDeviation | None:
    """Deviation of channel ``name`` (T, 3) from ``static[reference]`` (T', 3), e.g. flange vs obstacle-free run."""
    p, ref = channel(log, name), static(log, reference)
    if p is None or ref is None:
        return None
    ok = np.isfinite(p).all(axis=1)
    d = path_distance(p[ok], ref)
    return PathDeviation(float(d.max()), _rms(d), float(log["t"][ok][np.argmax(d)]))


@dataclass(frozen=True)
class ElbowMotion(_Result):
    """Elbow (J4 origin) motion [m]: largest distance from its start point; deviation from a reference path."""

    max_from_start: float
    deviation_from_reference: PathDeviation | None


def elbow_motion(log: RunLog) -> ElbowMotion | None:
    """From channel ``elbow`` (T, 3); the reference is ``static["reference_free_elbow"]`` when logged."""
    e = channel(log, "elbow")
    if e is None:
        return None
    e = e[np.isfinite(e).all(axis=1)]
    return ElbowMotion(
        float(np.linalg.norm(e - e[0], axis=1).max()), path_deviation(log, "elbow", "reference_free_elbow")
    )


@dataclass(frozen=True)
class JointMargins(_Result):
    """Smallest distance to a position limit [rad] (joint, time [s]) and largest |τ_cmd|/τ_max per joint."""

    min_position_margin: float
    joint: int
    t_min: float
    position_margin: list[float]
    torque_ratio: list[float]


def joint_margins(log: RunLog) -> JointMargins | None:
    """Joint-limit margins from ``q`` and ``tau_cmd`` against the log's ``meta["robot_limits"]`` (joint 1-based).

    A negative margin means the joint passed its limit. None when ``q`` was not logged; ConfigError when
    the log does not store the robot's limits.
    """
    q = channel(log, "q")
    if q is None:
        return None
    lim = robot_limits(log)
    margin = np.minimum(q - lim.q_lower, lim.q_upper - q)
    per = np.nanmin(margin, axis=0)
    j = int(np.argmin(per))
    k = int(np.nanargmin(margin[:, j]))
    tau = channel(log, "tau_cmd")
    ratio = np.nanmax(np.abs(tau), axis=0) / lim.tau_max if tau is not None else np.full(len(per), np.nan)
    return JointMargins(float(per[j]), j + 1, float(log["t"][k]), per.tolist(), ratio.tolist())


def flag_counts(log: RunLog) -> dict[str, int] | None:
    """Number of ticks with any safety flag (``"any"``) and with each :class:`SafetyFlag` bit set."""
    f = channel(log, "flags")
    if f is None:
        return None
    bits = np.nan_to_num(f).astype(np.int64)
    out = {"any": int((bits != 0).sum())}
    for flag in SafetyFlag:
        if flag.value:
            out[str(flag.name)] = int(((bits & flag.value) != 0).sum())
    return out


def summary(log: RunLog, goal_tol: float = 0.01) -> dict[str, Any]:
    """Every metric the log has data for, JSON-ready (metrics without data are left out).

    Keys: scenario, duration [s], ticks, clearance, perceived_min_distance [m], min_metric [m], goal,
    tracking, time_scaling, time_scaling_in_contact (ticks with any contact force above 1 N), contact
    (list per body), flange_deviation, elbow, joints, flags.
    """
    d_min = channel(log, "d_min")
    m = channel(log, "m")
    t = log["t"]
    results: dict[str, Any] = {
        "scenario": scenario_name(log),
        "duration": float(t[-1] - t[0]) if len(t) else 0.0,
        "ticks": int(log.length),
        "clearance": clearance(log),
        "perceived_min_distance": None if d_min is None else float(np.nanmin(d_min)),
        "min_metric": None if m is None else float(np.nanmin(m)),
        "goal": goal_reach(log, goal_tol),
        "tracking": tracking(log),
        "time_scaling": time_scaling(log),
        "contact": contact_forces(log),
        "flange_deviation": path_deviation(log),
        "elbow": elbow_motion(log),
        "joints": joint_margins(log),
        "flags": flag_counts(log),
    }
    f = channel(log, "contact_force")
    if f is not None:  # does the DMP's time stop while something touches the robot (paper Fig. 8)?
        results["time_scaling_in_contact"] = time_scaling(
            log, mask=np.asarray(np.nan_to_num(f) > CONTACT_THRESHOLD).any(axis=1)
        )
    return {k: _jsonable(v) for k, v in results.items() if v is not None}
