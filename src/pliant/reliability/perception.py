"""Closed-loop catalogue measurements of perception faults: #15 latency x obstacle speed, #16 measurement noise.

Both run the paper's scenario 1 (three spheres crossing the reach, docs/scenarios.md) through ``run_config`` with
overrides; the clearance is the true one (MuJoCo capsule geometry against the true spheres). The obstacle rule is
the project default (the estimator predicts to the tick and inflates by its uncertainty, docs/algorithm.md §9).
Thresholds are the catalogue's (docs/safety.md §3).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pliant.body.flags import SafetyFlag
from pliant.reliability.measurement import Measurement
from pliant.reliability.reach import high_pass_rms
from pliant.robot.model import RobotModel
from pliant.scenarios.config import apply_overrides, config_path, load_yaml, validate
from pliant.scenarios.runner import run_config

#: s1's spheres leave at 7 s; every close approach of the nominal run happens before 2.5 s.
S1_DURATION = 7.5  # [s]
#: s1's sphere frequencies [Hz] and amplitude [m]: the fastest (sphere 1) peaks at 2 pi f a = 0.238 m/s.
S1_FREQUENCIES = (0.0757576, 0.05, 0.04)
S1_AMPLITUDE = 0.5
S1_SPEED = 2 * np.pi * S1_FREQUENCIES[0] * S1_AMPLITUDE
DT = 0.001
RATE_LIMIT = 1000.0  # [Nm/s], the SafetyParams default

#: #15 grid of the catalogue: latencies [s] and peak obstacle speeds [m/s].
LATENCIES = (0.0, 0.033, 0.1, 0.2, 0.3)
SPEEDS = (0.25, 0.5, 1.0, 1.6)
#: No contact is required at or below this speed and latency (the catalogue's "≤ 0.5 m/s with ≤ 100 ms").
CONTACT_FREE_SPEED, CONTACT_FREE_LATENCY = 0.5, 0.1
#: Slack on "clearance loss ≈ v L" [m]: the loss is held to v L + this (the estimator predicts most of it away).
LOSS_SLACK = 0.005

#: #16: noise levels [m] at 30 Hz; the jitter limits hold at 1 cm (A1-A4 < 2 Nm, A5-A7 < 0.5 Nm above 5 Hz).
SIGMAS = (0.005, 0.01, 0.02, 0.05)
JITTER_SIGMA = 0.01
JITTER_F_CUT = 5.0  # [Hz]
JITTER_LIMITS = (2.0, 0.5)  # [Nm] high-pass RMS on A1-A4, A5-A7
TOGGLES_PER_10S = 5  # fewer than this many DMP halt/resume toggles per 10 s


def _s1(overrides: list[str]) -> Any:
    data = apply_overrides(load_yaml(config_path("s1_three_spheres")), [f"duration={S1_DURATION}", *overrides])
    log, _ = run_config(validate(data))
    return log


def _stability(log: Any, robot: RobotModel) -> dict[str, float]:
    """Figures every run is held to: finite, within the rate limit, no fault, no MuJoCo warning, |dq| <= 0.9 limit."""
    tau = np.asarray(log["tau_cmd"])
    flags = np.asarray(log["flags"]).astype(np.int64)
    return {
        "nonfinite": float(np.count_nonzero(~np.isfinite(tau)) + np.count_nonzero(~np.isfinite(log["q"]))),
        "max_rate_step_Nm": float(np.abs(np.diff(tau, axis=0)).max()),
        "faults": float(np.count_nonzero(flags & SafetyFlag.FAULT)),
        "mujoco_warnings": float(sum(dict(log.meta["warnings"]).values()) if log.meta["warnings"] else 0),
        "max_dq_over_limit": float(np.max(np.abs(log["dq"]) / robot.velocity_limit)),
    }


_STABLE_LIMITS = {"nonfinite": 0.0, "max_rate_step_Nm": RATE_LIMIT * DT + 1e-9, "faults": 0.0, "mujoco_warnings": 0.0}


def _speed_overrides(speed: float) -> list[str]:
    """Scale the three spheres' frequencies so that the fastest peaks at ``speed`` [m/s] (same paths)."""
    k = speed / S1_SPEED
    return [f"obstacles.{i}.motion.frequency={f * k:.9g}" for i, f in enumerate(S1_FREQUENCIES)]


def min_clearance(latency: float, speed: float, robot: RobotModel) -> tuple[float, dict[str, float]]:
    """(min true clearance [m], stability figures) of s1 with the spheres at ``speed`` seen ``latency`` [s] late."""
    log = _s1([f"perception.latency={latency}", *_speed_overrides(speed)])
    return float(np.nanmin(log["true_clearance"])), _stability(log, robot)


def delay_campaign(
    robot: RobotModel, latencies: tuple[float, ...] = LATENCIES, speeds: tuple[float, ...] = SPEEDS
) -> list[Measurement]:
    """#15: one row per (speed, latency): stable; loss against the same speed at L = 0 within v L (+ 5 mm); no
    contact (clearance > 0) at <= 0.5 m/s with <= 100 ms. Latency 0 must be in ``latencies``."""
    rows = []
    for v in speeds:
        base = None
        for latency in sorted(latencies):
            clearance, values = min_clearance(latency, v, robot)
            base = clearance if base is None else base
            values = {"min_clearance_mm": 1e3 * clearance, "loss_mm": 1e3 * (base - clearance), **values}
            limits = {**_STABLE_LIMITS, "loss_mm": 1e3 * (v * latency + LOSS_SLACK)}
            if v <= CONTACT_FREE_SPEED and latency <= CONTACT_FREE_LATENCY:
                limits["min_clearance_mm"] = 0.0
            rows.append(
                Measurement(
                    15,
                    f"v = {v:g} m/s, L = {1e3 * latency:g} ms",
                    f"s1 spheres at peak {v:g} m/s, frames {1e3 * latency:g} ms late",
                    values,
                    limits,
                    lower_bounds=frozenset({"min_clearance_mm"}),
                    notes=""
                    if "min_clearance_mm" in limits
                    else "contact allowed here (catalogue); clearance reported",
                )
            )
    return rows


def _toggles(flags: np.ndarray) -> int:
    paused = (flags & SafetyFlag.DMP_PAUSED) != 0
    return int(np.count_nonzero(paused[1:] != paused[:-1]))


def noise_run(robot: RobotModel, sigma: float, seed: int = 16) -> Measurement:
    """#16: s1 at 30 Hz with 100 ms latency and Gaussian noise ``sigma`` [m] on the centres: torque jitter above
    5 Hz (limits at σ = 1 cm), DMP halt/resume toggles < 5 per 10 s, true clearance > 0 with the default inflation."""
    log = _s1(
        ["perception.rate=30", "perception.latency=0.1", f"perception.noise_std={sigma}", f"perception.seed={seed}"]
    )
    tau = np.asarray(log["tau_cmd"])
    hp = high_pass_rms(tau, DT, JITTER_F_CUT)
    flags = np.asarray(log["flags"]).astype(np.int64)
    duration = len(tau) * DT
    values = {
        "jitter_A1_A4_Nm": float(hp[:4].max()),
        "jitter_A5_A7_Nm": float(hp[4:].max()),
        "toggles_per_10s": 10.0 * _toggles(flags) / duration,
        "min_clearance_mm": 1e3 * float(np.nanmin(log["true_clearance"])),
        **_stability(log, robot),
    }
    limits = {**_STABLE_LIMITS, "toggles_per_10s": TOGGLES_PER_10S - 1e-9, "min_clearance_mm": 0.0}
    if sigma == JITTER_SIGMA:
        limits |= {"jitter_A1_A4_Nm": JITTER_LIMITS[0], "jitter_A5_A7_Nm": JITTER_LIMITS[1]}
    return Measurement(
        16, f"σ = {1e2 * sigma:g} cm", f"s1 at 30 Hz, 100 ms, Gaussian σ = {1e2 * sigma:g} cm on every centre", values,
        limits, lower_bounds=frozenset({"min_clearance_mm"}),
        notes="" if sigma == JITTER_SIGMA else "jitter limits are stated at σ = 1 cm; reported here",
    )  # fmt: skip


__all__ = ["LATENCIES", "SIGMAS", "SPEEDS", "delay_campaign", "min_clearance", "noise_run"]
