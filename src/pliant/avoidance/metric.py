"""The harmonic-mean distance metric m of paper eqs. (11)-(13), with the index fix of docs/algorithm.md §6.3.

``H_j = W_j / Σ_i (w_i / d_ij)`` is the weighted harmonic mean over the capsules ``i`` that pair with
obstacle ``j`` (``W_j = Σ_i w_i``), and ``m = N / Σ_j 1 / H_j`` the plain harmonic mean over N obstacle
slots. Distances are saturated at ``d_max`` (a far pair adds nothing, ``H = d_max`` for an absent slot)
and floored at ``d_min`` with a straight-through gradient (docs/algorithm.md §6.2). Gradient (§6.4):
``∂m/∂d_ij = m² w_i / (N W_j d_ij²)``, zero for a saturated pair.

:func:`harmonic_metric` is the vectorised reference on a distance table; :func:`pair_term` is the
per-pair piece the fused kernel accumulates in one pass, using ``m = ρ / (1 + ρ S' / N)`` with
``S' = Σ (w_i/W_j)(1/d̃_ij - 1/ρ)``, which is exactly ρ when every pair is saturated.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant._validate import as_array
from pliant.errors import ConfigError, ShapeError


def harmonic_metric(
    distances: ArrayLike,
    weights: ArrayLike,
    *,
    pairs: ArrayLike | None = None,
    n_slots: int = 0,
    d_max: float = math.inf,
    d_min: float = 0.0,
) -> tuple[float, FloatArray]:
    """Metric m and ∂m/∂d of eqs. (11)-(13) for a table of distances (reference implementation).

    With the defaults (no saturation, ``d_min = 0``) this is the literal metric, except that a negative
    distance (penetration) counts as 0: the plain harmonic mean of mixed-sign distances can be positive
    (e.g. ``d = (-1, 0.5)`` with equal weights gives 2), which would break "m > 0 iff every d > 0".

    Args:
        distances: d_ij [m], shape (C, N), capsules by obstacles.
        weights: Capsule weights w_i, shape (C,).
        pairs: Which (i, j) pairs exist, bool (C, N) (default: all); an obstacle column needs one.
        n_slots: Fixed slot count; N = max(n_slots, number of obstacles). Absent slots count H = d_max.
        d_max: Saturation distance [m] (``inf``: none).
        d_min: Floor [m] (0: negative distances count as contact, m = 0).

    Returns:
        ``(m, dm_dd)`` with ``dm_dd`` of shape (C, N) (zero off-pair and for saturated pairs). A zero
        distance without a floor gives ``m = 0`` and a zero gradient (the limit is not unique).

    Raises:
        ShapeError: shapes disagree or an obstacle column has no pair.
        ConfigError: ``d_min >= d_max``.
    """
    d = as_array(distances, (None, None), "distances")
    w = as_array(weights, (d.shape[0],), "weights")
    mask = np.ones(d.shape, bool) if pairs is None else np.asarray(pairs, bool)
    if mask.shape != d.shape:
        raise ShapeError(f"pairs: expected shape {d.shape}, got {mask.shape}")
    if d_min >= d_max:
        raise ConfigError(f"harmonic_metric: expected d_min < d_max, got {d_min} >= {d_max}")
    n_obs = d.shape[1]
    n = max(int(n_slots), n_obs)
    if n == 0:
        return (d_max if math.isfinite(d_max) else math.inf), np.zeros(d.shape)
    w_col = (w[:, None] * mask).sum(axis=0)
    if np.any(w_col <= 0.0):
        raise ShapeError("pairs: expected every obstacle column to pair with a positively weighted capsule")
    dt = np.maximum(np.minimum(d, d_max), d_min)
    wf = np.where(mask, w[:, None] / w_col[None, :], 0.0)
    if np.any(mask & (dt <= 0.0)):
        return 0.0, np.zeros(d.shape)  # contact without a floor: m = 0 (eq. 11), gradient not unique
    # Sums of reciprocals, scaled by the smallest distance so that 1/d cannot overflow for tiny (even
    # subnormal) distances: sum_ij wf_ij / d_ij = (1/d_lo) sum_ij wf_ij (d_lo / d_ij), every ratio <= 1.
    d_lo = float(np.min(np.where(mask, dt, np.inf)))
    scaled = float(np.where(mask, wf * (d_lo / np.where(mask, dt, 1.0)), 0.0).sum())
    if n > n_obs:
        scaled += (n - n_obs) * (d_lo / d_max)
    # a (weighted) harmonic mean lies between the smallest and the largest value; rounding may step outside
    m = min(max(d_lo * (n / scaled), d_lo), d_max)
    # (m / d)^2 instead of m^2 / d^2: m / d_ij <= N W / w_i stays bounded where d^2 underflows
    ratio = np.where(mask, m / np.where(mask, dt, 1.0), 0.0)
    grad = np.where(mask & (d < d_max), ratio * ratio * wf / n, 0.0)
    return m, grad


@njit(cache=True)
def pair_term(dp, rho, d_min, soft, beta):  # pragma: no cover - jitted
    """One pair's contribution ``(1/d̃ - 1/ρ, (∂d̃/∂d') / d̃²)`` for a scaled distance d' [m].

    Hard saturation: a pair with ``d' >= ρ`` gives ``(0, 0)``. Soft: ``d̄ = ρ - softplus(-β(d' - ρ))/β``
    with gain ``σ(β(ρ - d'))``. The floor ``d̃ = max(d̄, d_min)`` keeps the gain (straight-through).
    """
    if soft:
        x = beta * (dp - rho)
        dbar = rho - (math.log1p(math.exp(-abs(x))) + max(-x, 0.0)) / beta
        gain = 1.0 / (1.0 + math.exp(min(x, 700.0)))
    else:
        if dp >= rho:
            return 0.0, 0.0
        dbar = dp
        gain = 1.0
    dt = dbar if dbar > d_min else d_min
    return 1.0 / dt - 1.0 / rho, gain / (dt * dt)
