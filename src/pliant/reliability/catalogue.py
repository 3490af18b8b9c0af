"""The 27 items of the reliability catalogue (docs/safety.md §3) and how the report measures each.

Two ways, chosen per item and stated in RELIABILITY.md: a measurement function of this package (the same one the
tests of tests/reliability/test_catalogue_*.py assert), or, for an item the existing tests hold fully, a pytest run
of those tests whose outcome (passed / failed / strict xfail) is the row. Known gaps are the measured rows that a
strict xfail test documents (:data:`KNOWN_GAPS`): the report marks them "known gap" with the xfail's reason.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from pliant.reliability.measurement import Measurement
from pliant.robot.model import RobotModel


@dataclass(frozen=True)
class Item:
    """One catalogue item: its number, name, requirement (short), tests that hold it, and its measurement."""

    number: int
    name: str
    requirement: str
    tests: tuple[str, ...] = ()
    measure: Callable[[RobotModel, bool], list[Measurement]] | None = None


def _motion7(robot: RobotModel, quick: bool) -> list[Measurement]:
    from pliant.reliability import motion

    offsets = (0.0, 1e-3, -1e-2) if quick else motion.SINGULAR_OFFSETS
    return [*(motion.singular_hold(robot, o) for o in offsets), motion.singular_pass(robot)]


def _motion11(robot: RobotModel, quick: bool) -> list[Measurement]:
    from pliant.reliability import motion

    table = motion.limit_case_table(robot)
    return [motion.joint_limits(robot, name, *table[name]) for name in motion.LIMIT_CASES]


def _motion21(robot: RobotModel, quick: bool) -> list[Measurement]:
    from pliant.reliability import motion

    return [motion.push_release(robot)]


def _motion22(robot: RobotModel, quick: bool) -> list[Measurement]:
    from pliant.reliability import motion

    return [motion.model_mismatch(robot, name, opt, scale) for name, (opt, scale) in motion.MISMATCH_CASES.items()]


def _motion23(robot: RobotModel, quick: bool) -> list[Measurement]:
    from pliant.reliability import motion

    return motion.cycle_jitter(robot)


def _delay15(robot: RobotModel, quick: bool) -> list[Measurement]:
    from pliant.reliability import perception

    if quick:
        return perception.delay_campaign(robot, (0.0, 0.1, 0.3), (0.5, 1.6))
    return perception.delay_campaign(robot)


def _noise16(robot: RobotModel, quick: bool) -> list[Measurement]:
    from pliant.reliability import perception

    sigmas = (0.01, 0.05) if quick else perception.SIGMAS
    return [perception.noise_run(robot, s) for s in sigmas]


def _latch24(robot: RobotModel, quick: bool) -> list[Measurement]:
    from pliant.reliability import timing

    return [timing.missed_cycle_latch(robot)]


def _timing25(robot: RobotModel, quick: bool) -> list[Measurement]:
    from pliant.reliability import timing

    return [*timing.tick_budget(robot, ticks=1000 if quick else 3000), timing.allocation_growth(robot)]


def _golden26(robot: RobotModel, quick: bool) -> list[Measurement]:
    from pliant.reliability import golden

    return [golden.compare(s) for s in golden.SCENARIOS]


_R = "tests/reliability/"
ITEMS: tuple[Item, ...] = (
    Item(1, "Finite outputs under NaN/Inf", "NaN/±inf/1e308 in any input never reach the torque; bad rows dropped and "
         "counted; a bad state holds within one cycle; nothing escapes the step; fuzz >= 10^4 ticks",
         (f"{_R}test_finite_outputs.py", f"{_R}test_malformed_input.py", f"{_R}test_fuzz_step.py")),
    Item(2, "Degenerate geometry", "exact distances, finite gradients, unit fallback normal, bounded dm/dq",
         ("tests/geometry/test_distances.py", f"{_R}test_geometry_edge_cases.py")),
    Item(3, "Obstacle spawned inside the robot", "no NaN, bounded q̇_obs, torque and rate limits, clear within 1 s",
         (f"{_R}test_spawn_and_teleport.py",)),
    Item(4, "Far field, no obstacles", "N = 0, 10 m, 1e6 m: q̇_obs = 0, the obstacle-free run",
         (f"{_R}test_geometry_edge_cases.py",)),
    Item(5, "Gradient correctness", "analytic = central differences (rel. error < 1e-5)",
         ("tests/avoidance/test_gradients.py", "tests/avoidance/test_metric.py")),
    Item(6, "Nullspace identities", "‖J Zᵀ‖ < 1e-9, ‖J M⁻¹ τ_n‖ < 1e-9", ("tests/control/test_nullspace.py",)),
    Item(7, "Singular configurations", "J2/J4/J6 at 0, ±1e-6, ±1e-3, ±1e-2 rad held 5 s: q̇ RMS < 0.01 rad/s, "
         "peak > 2 Hz < 0.5 Nm; a DMP through the region", (f"{_R}test_catalogue_motion.py",), _motion7),
    Item(8, "Orientation edge cases", "Q vs -Q: 1e-9 Nm; no 2π jump at 180° (< 1 Nm)",
         (f"{_R}test_orientation.py",)),
    Item(9, "DMP core", "reproduction < 1 mm; goal by 1.5 τ0; τ finite at 10 m; g = y0 rejected",
         ("tests/dmp/test_virtual.py", "tests/dmp/test_unseen_demo.py", "tests/dmp/test_phase.py")),
    Item(10, "Torque saturation and rate limit", "|τ| <= τ_max, |Δτ| <= 1000 Nm/s dt, a teleport rate limited",
         ("tests/control/test_safety.py", f"{_R}test_spawn_and_teleport.py")),
    Item(11, "Joint position and velocity limits", "q >= 2° inside the limits, |q̇| <= 0.9 x the limit",
         (f"{_R}test_catalogue_motion.py",), _motion11),
    Item(12, "Paper scenario 1", "clearance above the margin, goal within 1 cm by 1.5 τ0",
         ("tests/scenarios/test_s1_three_spheres.py",)),
    Item(13, "Paper scenario 2", "elbow clearance > 0, flange deviation bound", ("tests/scenarios/test_s2_elbow.py",)),
    Item(14, "Paper scenario 3", "the DMP stops after ‖e_p‖ passes c_sig; hand forces within ISO/TS 15066",
         ("tests/scenarios/test_s3_push.py",)),
    Item(15, "Perception delay", "0-300 ms x 0.25-1.6 m/s stable; loss ≈ v L; no contact at <= 0.5 m/s, <= 100 ms",
         (f"{_R}test_catalogue_perception.py", f"{_R}test_perception_faults.py"), _delay15),
    Item(16, "Measurement noise", "σ = 1 cm at 30 Hz: τ jitter > 5 Hz < 2 / 0.5 Nm; < 5 toggles per 10 s; "
         "clearance > 0",
         (f"{_R}test_catalogue_perception.py",), _noise16),
    Item(17, "Dropouts and blackouts", "coasting with inflation, pause past 0.5 s, rate limit on return",
         (f"{_R}test_perception_faults.py",)),
    Item(18, "Teleporting obstacle", "as #10, q̇_obs bounded, flange speed <= 0.5 m/s",
         (f"{_R}test_spawn_and_teleport.py",)),
    Item(19, "Human stand-in campaign", "every Table A.3 region, 0.1-1 m/s: peak forces vs ISO/TS 15066"),
    Item(20, "Quasi-static clamp", "steady force ≈ K e, <= 140 N for e <= 0.7 m, the DMP halted"),
    Item(21, "External push (Fig. 8)", "30 N, 2 s: 0.15 m ± 20 %, the DMP pauses; overshoot < 2 cm, <= 0.5 m/s",
         (f"{_R}test_catalogue_motion.py",), _motion21),
    Item(22, "Model mismatch", "+2 kg, ±10 % masses, 0.5-2 Nm Coulomb: goal within 1 cm by 2 T",
         ("tests/control/test_model_mismatch.py",), _motion22),
    Item(23, "Cycle time and jitter", "dt 1/3/5 ms, ±0.5 ms, 1 miss per 100: path within 2 mm of the 3 ms run",
         (f"{_R}test_catalogue_motion.py",), _motion23),
    Item(24, "Driver fault injection", "faults latched, no extrapolation beyond a cycle, explicit reset; the "
         "20-miss latch", ("tests/control/test_safety.py", f"{_R}test_catalogue_timing.py"), _latch24),
    Item(25, "Many obstacles and timing budget", "N <= 50: median, p99 < 1 ms; linear scaling; no allocation growth",
         (f"{_R}test_catalogue_timing.py",), _timing25),
    Item(26, "Determinism and golden logs", "same seed identical; golden S1/S2 logs to 1e-6",
         (f"{_R}test_catalogue_golden.py", "tests/scenarios/test_smoke.py"), _golden26),
    Item(27, "Soak", "1 h: no NaN, no MuJoCo warning, RSS < 1 MB/h, p99.9 < 3 ms, success >= 99.5 %",
         (f"{_R}test_soak.py",)),
)  # fmt: skip

#: Measured rows that fail by a documented strict xfail: (item, case) -> the reason in short.
KNOWN_GAPS: dict[tuple[int, str], str] = {
    (22, "link masses +10 %"): "nullspace cannot hold 10 % missing gravity (strict xfail, test_model_mismatch.py)",
    (22, "payload 2 kg"): "the 98 mm sag exceeds c_sig: the DMP slows ~20x (strict xfail, test_model_mismatch.py)",
}


def item(number: int) -> Item:
    """The catalogue item ``number`` (1..27)."""
    return ITEMS[number - 1]


__all__ = ["ITEMS", "KNOWN_GAPS", "Item", "item"]
