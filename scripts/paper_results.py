"""Run every paper scenario (and the variants the issues ask about) and print the results table (markdown).

python scripts/paper_results.py > docs/results.md
"""

from __future__ import annotations

import math
import sys
import time

from pliant.scenarios import registry

SPEED = {v: v / (2.0 * math.pi * 0.5) for v in (0.5, 1.0)}  # sinusoid frequency for a peak speed v [m/s]


def _speed(v: float) -> list[str]:
    return [f"obstacles.{i}.motion.frequency={SPEED[v]}" for i in range(3)]


#: A camera or skeleton tracker: 30 Hz, 100 ms late with 10 ms jitter (std), 1 cm noise per coordinate.
REALISTIC = [
    "perception.rate=30",
    "perception.latency=0.1",
    "perception.latency_jitter=0.01",
    "perception.noise_std=0.01",
]

VARIANTS: list[tuple[str, str, list[str]]] = [
    ("S1, paper speeds (peak 0.24 m/s)", "s1_three_spheres", []),
    ("S1, spheres at 0.5 m/s", "s1_three_spheres", _speed(0.5)),
    (
        "S1, spheres at 1.0 m/s (report only)",
        "s1_three_spheres",
        _speed(1.0),
    ),
    ("S2, default k_v = tau0", "s2_elbow", []),
    ("S2, printed k_v = 1", "s2_elbow", ["dmp.k_v=1.0"]),
    ("S3, push by an undetected hand", "s3_push", []),
    ("S4, assembly cell", "s4_assembly", []),
    # issue 10: the perception a real cell delivers, and the options measured against the defaults
    ("S1, realistic sensor (30 Hz, 100 ± 10 ms, 1 cm)", "s1_three_spheres", REALISTIC),
    (
        "S1, 100 ms latency, the old age rule",
        "s1_three_spheres",
        ["perception.latency=0.1", "safety.obstacle_inflation=age"],
    ),
    (
        "S1, spheres at 1.0 m/s, velocity-aware barrier",
        "s1_three_spheres",
        [*_speed(1.0), "avoidance.velocity_aware=true"],
    ),
    ("S2, nullspace-first split", "s2_elbow", ["controller.obstacle_split=nullspace_first"]),
    ("S3, realistic sensor", "s3_push", REALISTIC),
    ("S4, realistic sensor", "s4_assembly", REALISTIC),
    # issue 11: the four scenarios on the Franka FR3 (configs/*_fr3.yaml)
    ("S1 on the FR3", "s1_three_spheres_fr3", []),
    ("S2 on the FR3, default k_v = tau0", "s2_elbow_fr3", []),
    ("S2 on the FR3, printed k_v = 1", "s2_elbow_fr3", ["dmp.k_v=1.0"]),
    ("S3 on the FR3", "s3_push_fr3", []),
    ("S4 on the FR3", "s4_assembly_fr3", []),
]


def _fmt(value: object, unit: str = "", scale: float = 1.0) -> str:
    if value is None:
        return "–"
    if isinstance(value, float):
        return f"{value * scale:.3g}{unit}"
    return str(value)


def main() -> None:
    cols = ["run", "min true clearance", "to perceived obstacles", "settled goal error", "numbers", "checks"]
    print("| " + " | ".join(cols) + " |")
    print("|---|---|---|---|---|---|")
    for title, name, overrides in VARIANTS:
        t0 = time.perf_counter()
        r = registry.run(name, overrides, figures=False).report
        extra = []
        if "goal_error_at_deadline_m" in r:
            extra.append(f"settled goal error at 1.5 T {_fmt(r['goal_error_at_deadline_m'], ' mm', 1e3)}")
        if "elbow_clearance_m" in r:
            extra.append(f"elbow clearance {_fmt(r['elbow_clearance_m'], ' m')}")
            extra.append(f"elbow moved {_fmt(r.get('elbow_displacement_max_m'), ' m')}")
            extra.append(f"flange deviated {_fmt(r.get('flange_deviation_max_m'), ' m')} while avoiding")
        stop = r.get("stop")
        if isinstance(stop, dict):
            late = None if stop["t_error"] is None else stop["t_error"] - stop["t_contact"]
            extra.append(
                f"‖e_p‖ > c_sig {_fmt(late, ' s')} "
                f"after contact; τ/τ0 reached 10 after {_fmt(stop['delay_10'], ' s')}, "
                f"100 after {_fmt(stop['delay_100'], ' s')}; resumed {_fmt(stop['resume_delay'], ' s')} after release"
            )
            extra.append(f"static-sphere clearance {_fmt(r['big_sphere_clearance_m'], ' m')}")
        if "placement_errors_m" in r:
            errs = ", ".join(_fmt(e, " mm", 1e3) for e in r["placement_errors_m"])
            extra.append(f"placement errors {errs}")
        for body, c in r["contact"].items():
            extra.append(
                f"{body}: peak {c['peak_N']:.0f} N (limit {c['transient_limit_N']:.0f}), "
                f"steady {c['steady_N']:.0f} N (limit {c['quasi_static_limit_N']:.0f})"
            )
        extra.append(f"min joint-limit margin {min(r['min_joint_limit_margin_rad']):.2f} rad")
        failed = [k for k, ok in r["passed"].items() if not ok]
        checks = ", ".join(f"{k} ✗" for k in failed) if failed else "all ✓"
        print(
            f"| {title} | {_fmt(r['min_true_clearance_m'], ' m')} | {_fmt(r['perceived_clearance_m'], ' m')} | "
            f"{_fmt(r['final_goal_error_m'], ' mm', 1e3)} | "
            f"{'; '.join(extra)} | {checks} |",
            flush=True,
        )
        print(f"{title}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
