"""The moving-goal branch of the numba DMP step (``dmp._kernels.dmp_step`` with ``goal_p``, eq. 15) held against
an independent numpy reference on a randomized moving goal over many steps, to 1e-9.

The reference follows docs/algorithm.md §3.6 and §3.8: the eq.-1 rates of :func:`pliant.dmp.position.
position_derivatives` (the numpy reference) at the cached forcing, semi-implicit Euler, the exact phase update,
then the goal update (ġ given or the backward difference over dt, g̈ given or 0) and the reference ``y = g − e``,
``ẏ = ġ − ė``, ``ÿ = g̈ − ë`` with ``ë = −(ż + τ̇ ė)/τ``. The spatial scaling S that the kernel recomputes from the
new goal is read back from its configuration (S itself is tested in ``test_scaling.py``); τ is read from its state.
"""

from __future__ import annotations

import numpy as np

from pliant.dmp import VirtualDMP
from pliant.dmp import _kernels as K
from pliant.dmp.position import position_derivatives


def _forcing(x: float, mw: np.ndarray) -> np.ndarray:
    """Eq. 17, position part, unscaled: ``F_P(x) = x Σ ψ_i w_i / Σ ψ_i``."""
    psi = np.exp(-mw[:, 7] * (x - mw[:, 6]) ** 2)
    return x * (psi @ mw[:, :3]) / (psi.sum() + 1e-12)


def test_moving_goal_branch_equals_numpy_reference(dmp: VirtualDMP) -> None:
    rng = np.random.default_rng(2024)
    st, cfg, mw = dmp._st, dmp._cfg, dmp._mw
    az, bz, ax, ce, kv = cfg[K.AZ], cfg[K.BZ], cfg[K.AX], cfg[K.CE], cfg[K.KV]
    e, z, x, g = st[K.E : K.E + 3].copy(), st[K.Z : K.Z + 3].copy(), float(st[K.X]), st[K.G : K.G + 3].copy()
    dt, n_steps = 0.002, 1500
    g0 = g.copy()
    amp, freq, phase = rng.uniform(0.02, 0.15, 3), rng.uniform(0.2, 2.0, 3), rng.uniform(0, 2 * np.pi, 3)
    zero3 = np.zeros(3)
    worst = 0.0
    for k in range(n_steps):
        t = (k + 1) * dt
        g_new = g0 + amp * np.sin(freq * t + phase) + rng.normal(0.0, 1e-4, 3)  # a jittery conveyor
        # a third of the ticks give ġ and g̈, a third only ġ, a third neither (backward difference, g̈ = 0)
        mode = k % 3
        dg_in = amp * freq * np.cos(freq * t + phase) if mode < 2 else zero3
        ddg_in = -amp * freq**2 * np.sin(freq * t + phase) if mode == 0 else zero3
        v_obs = rng.normal(0.0, 0.05, 6)
        s_old = cfg[K.SP : K.SP + 9].reshape(3, 3).copy()
        ref = dmp.step(dt, zero3, zero3, v_obs, goal_p=g_new,
                       dgoal_p=dg_in if mode < 2 else None, ddgoal_p=ddg_in if mode == 0 else None)  # fmt: skip
        tau, taud = float(st[K.TAU]), float(st[K.TAUD])
        # -- the numpy reference of the same tick
        dz, _ = position_derivatives(e, z, _forcing(x, mw), s_old, zero3, v_obs[:3], tau, az, bz, ce, kv)
        z = z + dt * dz
        e = e - dt * (z + kv * v_obs[:3]) / tau
        x = x * np.exp(-ax * dt / tau)
        dg = dg_in if mode < 2 else (g_new - g) / dt
        ddg = ddg_in if mode == 0 else zero3
        g = g_new
        s_new = cfg[K.SP : K.SP + 9].reshape(3, 3)
        dz1, de1 = position_derivatives(e, z, _forcing(x, mw), s_new, zero3, v_obs[:3], tau, az, bz, ce, kv)
        dde = -(dz1 + taud * de1) / tau
        y, dy, ddy = g - e, dg - de1, ddg - dde
        for got, want in ((ref.y, y), (ref.dy, dy), (ref.ddy, ddy), (dmp.goal_p, g)):
            err = float(np.max(np.abs(np.asarray(got) - want)))
            worst = max(worst, err)
            assert err < 1e-9, f"step {k}: kernel {got} vs reference {want}"
    assert worst < 1e-9
    # the goal really moved and the reference followed it (the branch was exercised)
    assert np.ptp(g - g0) > 0.0 and np.linalg.norm(g - g0) > 1e-3
