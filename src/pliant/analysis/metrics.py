"""Scalar results of a run, computed from its :class:`~pliant.sim.log.RunLog` only (no live objects).

Every metric returns a small frozen dataclass (``.to_dict()`` gives JSON-ready values) or ``None`` when
the log lacks the data it needs, so :func:`summary` works on any log: free motion, obstacles, contact.

Definitions (the ones that need a choice):

* **Clearance** is the logged *true* signed distance ``true_clearance`` (T, 6) of each capsule to every
  obstacle, perceived or not; the perceived minimum ``d_min`` is reported beside it.
* **Path deviation** of a path P from a reference polyline R is, per sample of P, the distance to the
  nearest point of R (not a time-aligned difference: time scaling τ/τ0 makes the runs drift in time).
* **Goal time** is the settling time: the first tick after which ``‖p − g‖ ≤ tol`` holds to the end.
* **Contact episode**: contiguous ticks with a body's normal force above ``contact_threshold`` (1 N).
  **Peak** force is the maximum over the run (compared with the region's *transient* limit);
  **steady** force is the median over each episode after its first ``transient_window`` = 0.5 s (the
  transient phase of ISO/TS 15066 Fig. A.3), the largest such median over episodes (compared with the
  *quasi-static* limit); ``None`` when no episode outlasts the window.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from pliant.analysis import iso15066
from pliant.control.safety import SafetyFlag
from pliant.errors import ConfigError
from pliant.sim.log import RunLog

FloatArray = NDArray[np.float64]

#: Force above which a body counts as in contact [N].
CONTACT_THRESHOLD = 1.0
#: Length of the transient phase at the start of a contact episode [s] (ISO/TS 15066 Fig. A.3).
TRANSIENT_WINDOW = 0.5


class _Result:
    """Mixin: JSON-ready dict (numpy scalars/arrays to Python, non-finite floats to None)."""

    def to_dict(self) -> dict[str, Any]:
        return {f.name: _jsonable(getattr(self, f.name)) for f in dataclasses.fields(self)}  # type: ignore[arg-type]


def _jsonable(v: Any) -> Any:
    if isinstance(v, _Result):
        return v.to_dict()
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple | np.ndarray):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


# -- helpers --------------------------------------------------------------------------------------
def channel(log: RunLog, name: str) -> FloatArray | None:
    """The channel ``name`` if it was logged and holds at least one finite value, else None."""
    x = log.channels.get(name)
    if x is None or x.size == 0 or not np.isfinite(x).any():
        return None
    return np.asarray(x, dtype=float)


def static(log: RunLog, name: str) -> FloatArray | None:
    """The static array ``name`` if present and non-empty, else None."""
    x = log.static.get(name)
    return None if x is None or np.size(x) == 0 else np.asarray(x, dtype=float)


def scenario_name(log: RunLog) -> str:
    """The scenario name from ``meta`` or ``config`` ("run" when neither has one)."""
    return str(log.meta.get("scenario") or log.config.get("scenario") or log.config.get("name") or "run")


def find_config(cfg: Any, key: str) -> Any:
    """The first value stored under ``key`` anywhere in a nested config (depth-first), or None."""
    if isinstance(cfg, dict):
        if key in cfg:
            return cfg[key]
        for v in cfg.values():
            found = find_config(v, key)
            if found is not None:
                return found
    return None


def tau0(log: RunLog) -> float | FloatArray:
    """Nominal time scaling τ0 [s]: ``meta["tau0"]``, else the config's ``tau0``, else min τ of the run.

    A task of several movements stores one τ0 per DMP; then the result is per tick (T,), picked by the
    logged ``dmp_index``.
    """
    value = log.meta.get("tau0", find_config(log.config, "tau0"))
    if value is None:
        ts = channel(log, "time_scale")
        if ts is None:
            raise ConfigError("tau0: expected meta['tau0'] or a logged 'time_scale' channel")
        value = float(np.nanmin(ts))
    if isinstance(value, list | tuple | np.ndarray):
        per_dmp = np.asarray(value, dtype=float)
        if per_dmp.size == 1:
            return float(per_dmp[0])
        idx = channel(log, "dmp_index")
        if idx is None:
            return float(per_dmp[0])
        return per_dmp[np.clip(np.nan_to_num(idx).astype(int), 0, per_dmp.size - 1)]
    return float(value)


def c_sig(log: RunLog) -> float:
    """Sigmoid centre c_sig [m] (eq. 4) from the config, else the Table I default."""
    from pliant.dmp.params import DMPParams

    value = find_config(log.config, "c_sig")
    return float(value) if value is not None else DMPParams().c_sig


def path_distance(points: FloatArray, path: FloatArray, k: int = 4) -> FloatArray:
    """Distance of each point (M, 3) to the polyline ``path`` (K, 3) [m].

    Exact point-to-segment distances over the segments adjacent to the ``k`` nearest vertices (k-d tree):
    never below the true distance, and equal to it unless the closest segment has none of the k nearest
    vertices as an endpoint.
    """
    path = np.asarray(path, dtype=float)
    pts = np.asarray(points, dtype=float)
    if len(path) == 1:
        return np.linalg.norm(pts - path[0], axis=1)
    k = min(k, len(path))
    _, idx = cKDTree(path).query(pts, k=k)
    idx = np.asarray(idx).reshape(len(pts), k)
    seg = np.concatenate([np.clip(idx - 1, 0, len(path) - 2), np.clip(idx, 0, len(path) - 2)], axis=1)
    a, b = path[seg], path[seg + 1]  # (M, 2k, 3)
    ab = b - a
    t = np.einsum("mkj,mkj->mk", pts[:, None] - a, ab) / np.maximum(np.einsum("mkj,mkj->mk", ab, ab), 1e-300)
    closest = a + np.clip(t, 0.0, 1.0)[..., None] * ab
    return np.linalg.norm(pts[:, None] - closest, axis=2).min(axis=1)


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
    """τ/τ0 in the time ``window`` [s] (inclusive) and/or where ``mask`` (T,) holds; None if no tick."""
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
    r = (ts / tau0(log))[sel]
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    return TimeScaling(float(r.max()), float(np.median(r)), float(t[sel][np.argmax(r)]), float((r > 2).sum() * dt))


@dataclass(frozen=True)
class ContactForce(_Result):
    """Contact of one body: peak and steady force [N] vs its ISO/TS 15066 region limits [N] (ratios)."""

    body: str
    region: str
    peak: float
    t_peak: float
    steady: float | None
    contact_time: float
    quasi_static_limit: float
    transient_limit: float | None
    peak_ratio: float | None
    steady_ratio: float | None
    within_limits: bool


def contact_forces(
    log: RunLog, threshold: float = CONTACT_THRESHOLD, transient_window: float = TRANSIENT_WINDOW
) -> list[ContactForce] | None:
    """Per body of ``contact_force`` (T, B): peak, steady (see module doc) and ratios to its region limits.

    ``meta["contact_regions"]`` names each body's region; with no transient limit (skull, face) any
    contact fails. Raises ConfigError when the regions are missing or do not match B.
    """
    f = channel(log, "contact_force")
    if f is None:
        return None
    f = np.nan_to_num(f.reshape(len(f), -1))
    bodies = list(log.meta.get("contact_bodies") or [f"body{i}" for i in range(f.shape[1])])
    regions = list(log.meta.get("contact_regions") or [])
    if len(regions) != f.shape[1] or len(bodies) != f.shape[1]:
        raise ConfigError(
            f"contact_force has {f.shape[1]} bodies: expected as many meta 'contact_bodies' and "
            f"'contact_regions', got {len(bodies)} and {len(regions)}"
        )
    t = log["t"]
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    out = []
    for b, (body, region) in enumerate(zip(bodies, regions, strict=True)):
        qs, tr = iso15066.limits(region)
        fb = f[:, b]
        on = fb > threshold
        steady = _steady_force(fb, on, t, transient_window)
        k = int(np.argmax(fb))
        peak = float(fb[k])
        peak_ratio = peak / tr if tr is not None else None
        steady_ratio = steady / qs if steady is not None else None
        ok = (peak_ratio is None and not on.any()) or (peak_ratio is not None and peak_ratio <= 1.0)
        ok = ok and (steady_ratio is None or steady_ratio <= 1.0)
        out.append(
            ContactForce(
                str(body),
                iso15066.BodyRegion.parse(region).value,
                peak,
                float(t[k]),
                steady,
                float(on.sum() * dt),
                qs,
                tr,
                peak_ratio,
                steady_ratio,
                bool(ok),
            )
        )
    return out


def _steady_force(f: FloatArray, on: NDArray[np.bool_], t: FloatArray, window: float) -> float | None:
    """Largest per-episode median of ``f`` after the first ``window`` seconds of each contact episode."""
    edges = np.diff(np.concatenate([[0], on.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    best = None
    for s, e in zip(starts, ends, strict=True):  # episodes, not ticks: a handful per run
        late = f[s:e][t[s:e] >= t[s] + window]
        if len(late):
            med = float(np.median(late))
            best = med if best is None else max(best, med)
    return best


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
    """Joint-limit margins from ``q`` and ``tau_cmd`` against the shipped URDF's limits (joint 1-based)."""
    from pliant.robot.description import RobotDescription

    q = channel(log, "q")
    if q is None:
        return None
    d = RobotDescription.load()
    margin = np.minimum(q - d.position_lower, d.position_upper - q)
    per = np.nanmin(margin, axis=0)
    j = int(np.argmin(per))
    k = int(np.nanargmin(margin[:, j]))
    tau = channel(log, "tau_cmd")
    ratio = np.nanmax(np.abs(tau), axis=0) / d.effort_limit if tau is not None else np.full(d.dof, np.nan)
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
