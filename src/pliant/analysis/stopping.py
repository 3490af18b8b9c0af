"""How fast the DMP's reference stops after an undetected contact (paper eq. 4, Fig. 8; docs/algorithm.md §3).

The sigmoid time scaling ``τ/τ0 = 1 + exp(a_sig (‖e_p‖ − c_sig))`` is a function of the tracking error
alone: it is 2 when ‖e_p‖ = c_sig and passes 10 and 100 once the error has grown by ``ln 9 / a_sig``
(22 mm at a_sig = 100 /m) and ``ln 99 / a_sig`` (46 mm) beyond c_sig. How long that takes is the time the
reference keeps moving into whatever pushes the robot: this module measures it from the log.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pliant.analysis.contact import CONTACT_THRESHOLD, contact_episodes
from pliant.analysis.log_access import _Result
from pliant.analysis.run_meta import dmp_timing, time_scale_ratio
from pliant.sim.log import RunLog


@dataclass(frozen=True)
class ReferenceStop(_Result):
    """Timeline of a contact that stops the reference [s].

    Attributes:
        t_contact: First tick with a contact force above the threshold.
        t_release: Last tick of the longest contact episode (the press).
        t_error: First tick at or after ``t_contact`` with ‖e_p‖ > c_sig (None: never).
        delay_10: Time from ``t_error`` until τ/τ0 first reaches 10 (None: never).
        delay_100: Time from ``t_error`` until τ/τ0 first reaches 100 (None: never).
        resume_delay: Time from ``t_release`` until τ/τ0 is back below 1.1 (None: never).
    """

    t_contact: float
    t_release: float
    t_error: float | None
    delay_10: float | None
    delay_100: float | None
    resume_delay: float | None


def reference_stop(log: RunLog, threshold: float = CONTACT_THRESHOLD) -> ReferenceStop | None:
    """The stop timeline of the first contact of any physical body (None: the robot was never touched).

    c_sig and τ0 come from ``log.meta["dmp_timing"]``.
    """
    f = log.channels.get("contact_force")
    if f is None or f.ndim < 2 or f.shape[1] == 0:
        return None
    on: NDArray[np.bool_] = np.asarray((np.nan_to_num(f) > threshold).any(axis=1))
    if not on.any():
        return None
    t = log["t"]
    starts, ends = contact_episodes(on)
    longest = int(np.argmax(ends - starts))
    first = int(starts[0])
    release = int(ends[longest] - 1)
    ratio = time_scale_ratio(log)
    err = np.linalg.norm(log["e_p"], axis=1)
    c_sig = dmp_timing(log).c_sig

    def first_after(mask: np.ndarray, k0: int) -> int | None:
        hits = np.flatnonzero(mask[k0:])
        return None if hits.size == 0 else int(hits[0] + k0)

    k_err = first_after(err > c_sig, first)
    delays: list[float | None] = []
    for level in (10.0, 100.0):
        k = None if k_err is None else first_after(ratio >= level, k_err)
        delays.append(None if k is None or k_err is None else float(t[k] - t[k_err]))
    k_resume = first_after(ratio < 1.1, release + 1) if release + 1 < len(t) else None
    return ReferenceStop(
        float(t[first]),
        float(t[release]),
        None if k_err is None else float(t[k_err]),
        delays[0],
        delays[1],
        None if k_resume is None else float(t[k_resume] - t[release]),
    )
