"""Spatial scaling ``S`` of the forcing term (paper eq. 1, ref. [22]; docs/algorithm.md §3.4).

Kinds: ``none`` (S = I), ``diag`` (classic Ijspeert ``diag(g − y0) diag(g_d − y0_d)⁻¹``), and
``S = s_g R_g`` with ``R_g n_d = n`` where ``R_g`` is either the minimal rotation (``rot-min``) or the
rotation about the axis closest to the workbench normal (``rot-wb``, default; AUTH ``TrajScale_Rot_wb``).
Unlike the AUTH code, anti-parallel directions get a rotation by π, not the identity.

The core is a numba kernel so that the moving-goal DMP (eq. 15) can recompute S per tick.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from pliant._types import FloatArray
from pliant._validate import as_array
from pliant.dmp.params import SCALING_KINDS
from pliant.errors import ConfigError

SCALE_NONE, SCALE_DIAG, SCALE_ROT_WB, SCALE_ROT_MIN = 0, 1, 2, 3
SCALING_CODES = {"none": SCALE_NONE, "diag": SCALE_DIAG, "rot-wb": SCALE_ROT_WB, "rot-min": SCALE_ROT_MIN}

#: Status bits returned by the kernel.
DEGENERATE_DEMO = 1  # ‖g_d − y0_d‖ < 1e-6: S = I
DEGENERATE_NEW = 2  # ‖g − y0‖ < 1e-6: S = I
DEGENERATE_AXIS = 4  # diag: an axis of the demo span is < 1e-6, that axis keeps scale 1
WB_FALLBACK = 8  # rot-wb: the workbench axis was degenerate, rot-min used (informational)

_SPAN_EPS = 1e-6


@njit(cache=True)
def _rodrigues(k: FloatArray, th: float, out: FloatArray) -> None:
    s, c = math.sin(th), 1.0 - math.cos(th)
    kx, ky, kz = k[0], k[1], k[2]
    out[0, 0] = 1.0 - c * (ky * ky + kz * kz)
    out[0, 1] = -s * kz + c * kx * ky
    out[0, 2] = s * ky + c * kx * kz
    out[1, 0] = s * kz + c * kx * ky
    out[1, 1] = 1.0 - c * (kx * kx + kz * kz)
    out[1, 2] = -s * kx + c * ky * kz
    out[2, 0] = -s * ky + c * kx * kz
    out[2, 1] = s * kx + c * ky * kz
    out[2, 2] = 1.0 - c * (kx * kx + ky * ky)


@njit(cache=True)
def _perp_unit(v: FloatArray, pref: FloatArray) -> FloatArray:
    """Unit vector ⊥ v, as close to ``pref`` as possible; any ⊥ vector if ``pref ∥ v``."""
    k = pref - (pref @ v) * v
    nk = math.sqrt(k @ k)
    if nk < 1e-6:  # below, k has lost most digits to cancellation
        # Cross with the basis axis least aligned with v.
        i = np.argmin(np.abs(v))
        ax = np.zeros(3)
        ax[i] = 1.0
        k = np.cross(v, ax)
        nk = math.sqrt(k @ k)
    k = k / nk
    k = k - (k @ v) * v  # one more Gram-Schmidt step: exactly perpendicular to rounding
    return k / math.sqrt(k @ k)


@njit(cache=True)
def rotation_between_nb(n_d: FloatArray, n: FloatArray, method: int, n_wb: FloatArray, out: FloatArray) -> int:
    """Rotation ``R`` with ``R n_d = n`` for unit vectors (``method`` 2 = rot-wb, 3 = rot-min) into ``out``."""
    dot = n_d[0] * n[0] + n_d[1] * n[1] + n_d[2] * n[2]
    cr = np.cross(n_d, n)
    sk = math.sqrt(cr @ cr)
    if sk < 1e-12 and dot > 0.0:
        out[:, :] = np.eye(3)
        return 0
    status = 0
    if method == SCALE_ROT_WB:
        # Every axis k ⊥ p = (n − n_d)/‖n − n_d‖ maps n_d to n; take the one closest to n_wb.
        p = n - n_d
        p = p / math.sqrt(p @ p)
        k = n_wb - (p @ n_wb) * p
        nk = math.sqrt(k @ k)
        if nk >= 1e-6:  # below, k loses digits to cancellation: fall back to rot-min
            k = k / nk
            a = n_d - (k @ n_d) * k
            b = n - (k @ n) * k
            # n_d (almost) along k: rotating about k barely moves it and the angle is ill-conditioned
            if math.sqrt(a @ a) >= 1e-6:
                _rodrigues(k, math.atan2(k @ np.cross(a, b), a @ b), out)
                return 0
        status = WB_FALLBACK
    if sk < 1e-12:
        # Anti-parallel: π about the axis ⊥ n_d closest to the workbench normal (AUTH returns I here).
        _rodrigues(_perp_unit(n_d, n_wb), math.pi, out)
    else:
        _rodrigues(cr / sk, math.atan2(sk, dot), out)
    return status


@njit(cache=True)
def scaling_matrix_nb(
    y0_d: FloatArray, g_d: FloatArray, y0: FloatArray, g: FloatArray, kind: int, n_wb: FloatArray, out: FloatArray
) -> int:
    """Spatial scaling matrix ``S`` (3×3) into ``out``; returns the status bits (0 = regular)."""
    out[:, :] = np.eye(3)
    if kind == SCALE_NONE:
        return 0
    dd = g_d - y0_d
    dn = g - y0
    if kind == SCALE_DIAG:
        status = 0
        for i in range(3):
            if abs(dd[i]) < _SPAN_EPS:
                status |= DEGENERATE_AXIS
            else:
                out[i, i] = dn[i] / dd[i]
        return status
    nd_norm = math.sqrt(dd @ dd)
    nn_norm = math.sqrt(dn @ dn)
    status = 0
    if nd_norm < _SPAN_EPS:
        status |= DEGENERATE_DEMO
    if nn_norm < _SPAN_EPS:
        status |= DEGENERATE_NEW
    if status:
        return status
    status = rotation_between_nb(dd / nd_norm, dn / nn_norm, kind, n_wb, out)
    out *= nn_norm / nd_norm
    return status


def rotation_between(n_d: ArrayLike, n: ArrayLike, method: str = "rot-wb", n_wb: ArrayLike = (0, 0, 1)) -> FloatArray:
    """Rotation matrix ``R`` with ``R n_d = n`` (inputs are normalised), ``rot-wb`` or ``rot-min``."""
    if method not in ("rot-wb", "rot-min"):
        raise ConfigError(f"method: expected 'rot-wb' or 'rot-min', got {method!r}")
    a = as_array(n_d, (3,), "n_d")
    b = as_array(n, (3,), "n")
    w = as_array(n_wb, (3,), "n_wb")
    for name, v in (("n_d", a), ("n", b), ("n_wb", w)):
        if np.linalg.norm(v) < 1e-12:
            raise ConfigError(f"{name}: expected a non-zero vector, got {v}")
    out = np.empty((3, 3))
    rotation_between_nb(a / np.linalg.norm(a), b / np.linalg.norm(b), SCALING_CODES[method], w / np.linalg.norm(w), out)
    return out


def spatial_scaling(
    y0_d: ArrayLike,
    g_d: ArrayLike,
    y0: ArrayLike,
    g: ArrayLike,
    kind: str = "rot-wb",
    n_wb: ArrayLike = (0.0, 0.0, 1.0),
    *,
    warn: bool = True,
    what: str = "position",
) -> FloatArray:
    """Scaling matrix ``S(g − y0)`` of eq. 1 (3×3); degenerate spans give ``S = I`` with a warning.

    Args:
        y0_d, g_d: Demonstrated start and goal (3,) [m, or rad for orientation error vectors].
        y0, g: New start and goal (3,).
        kind: One of ``none``, ``diag``, ``rot-wb``, ``rot-min``.
        n_wb: Workbench normal for ``rot-wb``.
        warn: Issue a ``UserWarning`` for degenerate spans.
        what: Name used in the warning text.
    """
    if kind not in SCALING_KINDS:
        raise ConfigError(f"kind: expected one of {SCALING_KINDS}, got {kind!r}")
    w = as_array(n_wb, (3,), "n_wb")
    out = np.empty((3, 3))
    status = scaling_matrix_nb(
        as_array(y0_d, (3,), "y0_d"),
        as_array(g_d, (3,), "g_d"),
        as_array(y0, (3,), "y0"),
        as_array(g, (3,), "g"),
        SCALING_CODES[kind],
        w / max(float(np.linalg.norm(w)), 1e-300),
        out,
    )
    if warn:
        warn_status(status, what)
    return out


def warn_status(status: int, what: str) -> None:
    """Turn kernel status bits into ``UserWarning`` messages."""
    if status & (DEGENERATE_DEMO | DEGENERATE_NEW):
        side = "demonstrated" if status & DEGENERATE_DEMO else "new"
        warnings.warn(
            f"{what} spatial scaling: the {side} start and goal coincide (span < 1e-6), using S = I",
            UserWarning,
            stacklevel=3,
        )
    if status & DEGENERATE_AXIS:
        warnings.warn(
            f"{what} diag scaling: a demonstrated axis span is < 1e-6, that axis keeps scale 1",
            UserWarning,
            stacklevel=3,
        )
