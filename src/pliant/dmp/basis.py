"""Gaussian kernels, the forcing term (paper eq. 17) and its regression (docs/algorithm.md §3.1, §3.7).

The per-tick forcing evaluation lives in the numba step kernel (:mod:`pliant.dmp._kernels`); these numpy
functions are used for learning and as the reference implementation in tests.
"""

from __future__ import annotations

import numpy as np

from pliant._types import FloatArray
from pliant.errors import ConfigError

#: Added to ``Σψ`` in the normalisation of eq. 17 (docs/algorithm.md §3.1).
PSI_EPS = 1e-12
#: Added to the LWR denominator (docs/algorithm.md §3.7).
LWR_EPS = 1e-10
#: Fewest regression samples per kernel; sparser demonstrations are resampled (:func:`densify_target`).
SAMPLES_PER_KERNEL = 20


def kernel_centres(n_kernels: int, alpha_x: float) -> FloatArray:
    """Centres ``c_i = exp(−α_x (i−1)/(N−1))``: the phase at uniformly spaced times over [0, τ0]."""
    if n_kernels < 2:
        raise ConfigError(f"n_kernels: expected >= 2, got {n_kernels}")
    return np.exp(-alpha_x * np.arange(n_kernels) / (n_kernels - 1))


def kernel_widths(centres: FloatArray, sigma_h: float = 1.0) -> FloatArray:
    """Inverse widths ``h_i = 1/(σ_h (c_{i+1} − c_i))²`` with the last one copied (AUTH ``DMP_.cpp``)."""
    d = np.diff(centres)
    h = 1.0 / (sigma_h * d) ** 2
    return np.append(h, h[-1])


def basis(x: FloatArray, centres: FloatArray, widths: FloatArray) -> FloatArray:
    """Kernel activations ``ψ_i(x) = exp(−h_i (x − c_i)²)``; ``(K, N)`` for phases ``x`` of shape ``(K,)``."""
    xx = np.atleast_1d(np.asarray(x, dtype=np.float64))
    return np.exp(-widths * (xx[:, None] - centres) ** 2)


def forcing(x: FloatArray, weights: FloatArray, centres: FloatArray, widths: FloatArray) -> FloatArray:
    """Forcing term ``F(x) = x Σ w_i ψ_i / Σ ψ_i`` (eq. 17); ``(K, D)`` for weights ``(N, D)``."""
    xx = np.atleast_1d(np.asarray(x, dtype=np.float64))
    psi = basis(xx, centres, widths)
    return xx[:, None] * (psi @ weights) / (psi.sum(axis=1, keepdims=True) + PSI_EPS)


def lwr_weights(x: FloatArray, f_target: FloatArray, centres: FloatArray, widths: FloatArray) -> FloatArray:
    """Locally weighted regression ``w_i = Σ ψ_i x F / (Σ ψ_i x² + 1e-10)`` per dimension; ``(N, D)``."""
    psi = basis(x, centres, widths)
    num = psi.T @ (x[:, None] * f_target)
    den = psi.T @ (x * x) + LWR_EPS
    return num / den[:, None]


def ridge_weights(
    x: FloatArray, f_target: FloatArray, centres: FloatArray, widths: FloatArray, lam: float = 1e-8
) -> FloatArray:
    """Global ridge least squares on the normalised features ``x ψ_i/Σψ`` of eq. 17; ``(N, D)``.

    The default regression of :meth:`VirtualDMP.learn`, as in dfki-ric's movement_primitives: one fit of the
    whole forcing term, where LWR fits each weight alone to ``F/x`` and the overlapping normalised kernels then
    blur the sum (fit residual 25× larger on the same target, docs/decisions.md).
    ``lam`` is relative to the mean diagonal of the Gram matrix, so it does not depend on the sample count.
    """
    phi = basis(x, centres, widths)
    phi *= (x / (phi.sum(axis=1) + PSI_EPS))[:, None]
    gram = phi.T @ phi
    reg = lam * max(float(np.trace(gram)) / len(gram), 1e-300)
    return np.asarray(np.linalg.solve(gram + reg * np.eye(len(gram)), phi.T @ f_target), dtype=np.float64)


def densify_target(t: FloatArray, f_target: FloatArray, n_kernels: int) -> tuple[FloatArray, FloatArray]:
    """Resample a sparse target onto ``SAMPLES_PER_KERNEL × N`` uniform times by a cubic spline in time.

    With fewer samples than that (e.g. a 2 s demonstration at 10 Hz for 80 kernels), kernels between two samples
    are barely constrained: global least squares then swings their weights to interpolate the samples exactly
    (70 mm RMS between the samples of a 10 Hz demo, against 0.1 mm after resampling). Denser targets are returned
    unchanged.

    Args:
        t: Sample times (K,) [s], strictly increasing.
        f_target: Target forcing (K, D).
        n_kernels: Number N of kernels.

    Returns:
        ``(t, f_target)``, resampled when ``K < SAMPLES_PER_KERNEL × N``.
    """
    n = SAMPLES_PER_KERNEL * n_kernels
    if len(t) >= n:
        return t, f_target
    from scipy.interpolate import CubicSpline  # lazy: keeps scipy out of the start-up

    tt = np.linspace(float(t[0]), float(t[-1]), n)
    return tt, CubicSpline(t, f_target, axis=0)(tt)
