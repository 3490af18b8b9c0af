"""The shipped scenarios through a realistic sensor (issue 10): 30 Hz, 100 ms ± 10 ms late, 1 cm noise; 2 cm noise
smoothed by the estimator on S4; a one-frame 30 cm skeleton-tracker outlier in S1.

Every run goes the normal scenario route (``registry.run`` with ``--set``-style overrides of the shipped config)
with the controller's default obstacle estimator.
"""

from __future__ import annotations

import numpy as np
import pytest

from pliant.body.flags import SafetyFlag
from pliant.scenarios import registry

pytestmark = pytest.mark.slow

#: A camera at 30 Hz, 100 ms late with 10 ms jitter (std), 1 cm noise per coordinate.
REALISTIC = (
    "perception.rate=30",
    "perception.latency=0.1",
    "perception.latency_jitter=0.01",
    "perception.noise_std=0.01",
)
#: S4's RMS tick-to-tick change of q_dot_obs with 2 cm noise at 1 kHz without the estimator (issue 10) [rad/s].
DQ_OBS_JITTER_BEFORE = 0.0458
#: S1's one-frame outlier: at the time sphere1 is nearest the arm in the default run (true clearance 0.142 m to
#: its nearest capsule at t = 1.668 s), it jumps 30 cm towards that capsule's nearest axis point: the perceived
#: sphere then overlaps the arm (by ~0.16 m) for one frame.
OUTLIER_T = 1.668
OUTLIER_D = (-0.1892, -0.1694, -0.1597)


def _passed(result) -> None:
    failed = [k for k, ok in result.report["passed"].items() if not ok]
    assert not failed, f"failed checks {failed}: {result.report}"


@pytest.fixture(scope="module")
def s1_realistic():
    """S1 through the realistic sensor (also the reference of the outlier test)."""
    return registry.run("s1_three_spheres", REALISTIC, figures=False)


def _checks_and_goal(name, result) -> None:
    r = result.report
    print(f"{name}: final goal error {r['final_goal_error_m']:.4f} m, true clearance {r['min_true_clearance_m']:.4f} m")
    _passed(result)
    assert r["final_goal_error_m"] < 0.01  # the checks' goal tolerance


def test_s1_keeps_its_checks_and_reaches_the_goal_with_a_realistic_sensor(s1_realistic):
    _checks_and_goal("s1_three_spheres", s1_realistic)


def test_s3_keeps_its_checks_and_reaches_the_goal_with_a_realistic_sensor():
    _checks_and_goal("s3_push", registry.run("s3_push", REALISTIC, figures=False))


def test_s2_keeps_its_checks_with_a_realistic_sensor():
    """Every S2 check but ``flange_mostly_still``, which S2 misses with a perfect sensor too (its strict xfail in
    test_s2_elbow.py: the default k_v = τ0 moves the flange 0.35 m); that one is asserted no worse than there."""
    result = registry.run("s2_elbow", REALISTIC, figures=False)
    r = result.report
    failed = [k for k, ok in r["passed"].items() if not ok and k != "flange_mostly_still"]
    assert not failed, f"failed checks {failed}: {r}"
    assert r["flange_deviation_max_m"] < 0.354 * 1.1  # the perfect sensor's 0.354 m, within 10 %


def test_s4_keeps_its_checks_with_a_realistic_sensor():
    result = registry.run("s4_assembly", REALISTIC, figures=False)
    r = result.report
    print(f"s4: final goal error {r['final_goal_error_m']:.4f} m, true clearance {r['min_true_clearance_m']:.4f} m")
    _passed(result)


def test_s4_estimator_smooths_two_centimetre_noise_five_fold():
    result = registry.run("s4_assembly", ["perception.noise_std=0.02"], figures=False)
    dq = result.log["dq_obs"]
    step = np.linalg.norm(np.diff(dq, axis=0), axis=1)
    rms = float(np.sqrt(np.mean(step[np.isfinite(step)] ** 2)))
    print(f"S4, 2 cm noise: RMS |d q_dot_obs| per tick {rms:.5f} rad/s (without the estimator {DQ_OBS_JITTER_BEFORE})")
    assert rms <= DQ_OBS_JITTER_BEFORE / 5


def test_s1_one_frame_outlier_gives_no_torque_step_and_no_pause(s1_realistic):
    event = f"perception.outlier_events=[[{OUTLIER_T}, sphere1, [{OUTLIER_D[0]}, {OUTLIER_D[1]}, {OUTLIER_D[2]}]]]"
    result = registry.run("s1_three_spheres", [*REALISTIC, event], figures=False)  # the outlier is held 33 ms
    log, setup = result.log, result.setup
    assert setup.scene.perception.outlier_events_applied == 1  # the outlier was really in a frame
    limit = setup.controller.safety.params.torque_rate_limit * setup.controller.dt
    tau_step = np.abs(np.diff(log["tau_cmd"], axis=0)).max()
    paused = (log["flags"].astype(np.int64) & int(SafetyFlag.DMP_PAUSED)) != 0
    # What the outlier did to the avoidance: q_dot_obs against the same run without it (measured 0.033 rad/s with
    # the estimator's gate, 0.56 rad/s without the estimator, whose age rule hands the outlier on).
    moved = float(np.nanmax(np.linalg.norm(log["dq_obs"] - s1_realistic.log["dq_obs"], axis=1)))
    print(
        f"S1 outlier: largest torque step {tau_step:.4f} Nm/tick (limit {limit:.4f}), paused {paused.sum()} ticks, "
        f"q_dot_obs moved by {moved:.4f} rad/s"
    )
    assert tau_step <= limit + 1e-9
    assert not paused.any()
    assert moved <= 0.1
    _passed(result)
