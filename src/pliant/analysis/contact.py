"""Contact episodes, peak and steady forces against the ISO/TS 15066 limits of the body region.

Computed from a :class:`~pliant.sim.log.RunLog` only (channel ``contact_force`` and the meta
``contact_bodies`` / ``contact_regions``).

* **Contact episode** (:func:`force_episodes`): a body is in contact from the tick its normal force rises above
  ``f_on`` = :data:`CONTACT_THRESHOLD` (1 N) until it falls below ``f_off`` = :data:`RELEASE_THRESHOLD` (0.5 N)
  (hysteresis); episodes less than ``min_gap`` = :data:`MIN_GAP` (0.2 s) apart are one episode, so a
  chattering contact (a limb bouncing on a link) is one episode, not hundreds.
* **Peak** force: the maximum over the run (compared with the region's *transient* limit).
* **Steady** force of an episode: the median of the force over its *quasi-static part*, the ticks at least
  ``transient_window`` = 0.5 s after the episode starts (the transient phase of ISO/TS 15066 Fig. A.3) on which
  the body is touched (F ≥ f_off: the gaps of a chattering contact are not clamping); the body's steady force
  is the largest over its episodes (compared with the *quasi-static* limit); ``None`` when no episode outlasts
  the window.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pliant.analysis.log_access import FloatArray, _Result, channel
from pliant.body import iso15066
from pliant.errors import ConfigError
from pliant.sim.log import RunLog

#: Force above which a body counts as in contact [N] (the episode's on threshold).
CONTACT_THRESHOLD = 1.0
#: Force below which a contact episode ends [N] (the off threshold of the hysteresis).
RELEASE_THRESHOLD = 0.5
#: Episodes closer than this are one episode [s].
MIN_GAP = 0.2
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
    episodes: list[tuple[float, float]] | None = None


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
        spans = force_episodes(fb, t, threshold)
        steady = _steady_force(fb, spans, t, transient_window)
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
                [(float(t[s]), float(t[e - 1])) for s, e in spans],
            )
        )
    return out


def contact_episodes(on: NDArray[np.bool_]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """(start, end) tick indices of each run of True in ``on``; ``end`` is exclusive."""
    edges = np.diff(np.concatenate([[0], on.astype(np.int8), [0]]))
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)


def force_episodes(
    f: FloatArray,
    t: FloatArray,
    f_on: float = CONTACT_THRESHOLD,
    f_off: float = RELEASE_THRESHOLD,
    min_gap: float = MIN_GAP,
) -> list[tuple[int, int]]:
    """Contact episodes of a force series ``f`` (T,) [N] at times ``t`` (T,) [s] as (start, end) ticks, end exclusive.

    An episode starts where ``f > f_on`` and ends after the last tick with ``f >= f_off`` (hysteresis);
    episodes whose gap (from one's last tick to the next one's first) is shorter than ``min_gap`` [s] merge.
    """
    if not f_off <= f_on:
        raise ConfigError(f"f_off: expected <= f_on = {f_on} N, got {f_off}")
    spans: list[tuple[int, int]] = []
    high = np.flatnonzero(f > f_on)
    low = f < f_off
    k = 0
    while k < len(high):
        s = int(high[k])
        below = np.flatnonzero(low[s:])
        e = len(f) if below.size == 0 else s + int(below[0])  # first tick below f_off ends it
        if spans and t[s] - t[spans[-1][1] - 1] < min_gap:
            spans[-1] = (spans[-1][0], e)
        else:
            spans.append((s, e))
        k = int(np.searchsorted(high, e))
    return spans


def steady_force(f: FloatArray, t: FloatArray, window: float = TRANSIENT_WINDOW) -> float | None:
    """The steady force [N] of a force series ``f`` (T,) [N] at times ``t`` (T,) [s] by the module's rule
    (:func:`force_episodes`, then the largest median over an episode's quasi-static part); None: no episode
    outlasts ``window`` [s]."""
    return _steady_force(f, force_episodes(f, t), t, window)


def _steady_force(f: FloatArray, spans: list[tuple[int, int]], t: FloatArray, window: float) -> float | None:
    """Largest per-episode median of ``f`` over the touched ticks ``window`` [s] or more after the episode start."""
    best = None
    for s, e in spans:  # episodes, not ticks: a handful per run
        seg, ts = f[s:e], t[s:e]
        late = seg[(ts >= ts[0] + window) & (seg >= RELEASE_THRESHOLD)]
        if len(late):
            med = float(np.median(late))
            best = med if best is None else max(best, med)
    return best
