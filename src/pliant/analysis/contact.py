"""Contact episodes, peak and steady forces against the ISO/TS 15066 limits of the body region.

Computed from a :class:`~pliant.sim.log.RunLog` only (channel ``contact_force`` and the meta
``contact_bodies`` / ``contact_regions``).

* **Contact episode**: contiguous ticks with a body's normal force above ``contact_threshold`` (1 N).
  **Peak** force is the maximum over the run (compared with the region's *transient* limit);
  **steady** force is the median over each episode after its first ``transient_window`` = 0.5 s (the
  transient phase of ISO/TS 15066 Fig. A.3), the largest such median over episodes (compared with the
  *quasi-static* limit); ``None`` when no episode outlasts the window.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pliant.analysis.log_access import FloatArray, _Result, channel
from pliant.body import iso15066
from pliant.errors import ConfigError
from pliant.sim.log import RunLog

#: Force above which a body counts as in contact [N].
CONTACT_THRESHOLD = 1.0
#: Length of the transient phase at the start of a contact episode [s] (ISO/TS 15066 Fig. A.3).
TRANSIENT_WINDOW = 0.5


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


def contact_episodes(on: NDArray[np.bool_]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """(start, end) tick indices of each run of True in ``on``; ``end`` is exclusive."""
    edges = np.diff(np.concatenate([[0], on.astype(np.int8), [0]]))
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)


def _steady_force(f: FloatArray, on: NDArray[np.bool_], t: FloatArray, window: float) -> float | None:
    """Largest per-episode median of ``f`` after the first ``window`` seconds of each contact episode."""
    starts, ends = contact_episodes(on)
    best = None
    for s, e in zip(starts, ends, strict=True):  # episodes, not ticks: a handful per run
        late = f[s:e][t[s:e] >= t[s] + window]
        if len(late):
            med = float(np.median(late))
            best = med if best is None else max(best, med)
    return best
