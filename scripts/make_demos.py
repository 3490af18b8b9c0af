"""Generate the demonstrations the paper scenarios use (written to src/pliant/scenarios/demos/).

The paper's demonstrations were kinesthetic and are not published; these are synthetic (minimum-jerk
position with a lateral bump, slerp minimum-jerk orientation, sampled at 1 kHz), defined from the
robot's flange pose at each scenario's start configuration so that S = I, as in the paper's simulations.

    python scripts/make_demos.py [--robot iiwa14|fr3]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from pliant.dmp.synthetic import min_jerk_demo
from pliant.geometry.quaternion import quat_exp, quat_mul
from pliant.robot.model import RobotModel

OUT = Path(__file__).resolve().parents[1] / "src" / "pliant" / "scenarios" / "demos"

#: q_start of S1/S2 (docs/algorithm.md §2.5: sigma_min(J) = 0.21, genuine elbow self-motion)
Q_REACH = np.array([0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0])
#: q_start of S3 and S4 (the same arm posture turned by -0.8 rad about the base)
Q_LONG = np.array([-0.8, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0])
#: The FR3's start_q (fr3.yaml: flange 0.43 m in front, 0.50 m up, pointing down) and, for S3/S4, the same
#: posture turned by -0.8 rad about the base, as on the iiwa
Q_FR3 = np.array([0.0, -0.4, 0.0, -2.3, 0.0, 1.9, 0.785])
Q_FR3_LONG = np.array([-0.8, -0.4, 0.0, -2.3, 0.0, 1.9, 0.785])

#: FR3 S1/S2 reach: the iiwa's displacement [m]
FR3_REACH = (-0.17, 0.45, -0.015)
#: FR3 S3 goal and the path's displacement at mid-time (outwards, up) [m]
FR3_LONG_GOAL = (0.30, 0.50, 0.45)
FR3_LONG_BUMP = (0.22, 0.0, 0.08)
#: FR3 S4 board stack and the point above the belt the place movement was demonstrated to [m]
FR3_STACK = (0.30, -0.45, 0.25)
FR3_ABOVE_BELT = (0.48, 0.10, 0.25)


def main(argv: list[str] | None = None) -> None:
    """Write the demonstrations of the chosen robots (all by default) to OUT."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--robot",
        choices=("iiwa14", "fr3"),
        action="append",
        help="only this robot's demonstrations (repeatable; default: all). The shipped files are committed: "
        "regenerating another robot's changes them in the last bit with another Pinocchio build",
    )
    robots = parser.parse_args(argv).robot or ["iiwa14", "fr3"]
    OUT.mkdir(parents=True, exist_ok=True)
    if "iiwa14" in robots:
        iiwa_demos(RobotModel())
    if "fr3" in robots:
        fr3 = RobotModel("fr3")
        fr3_reach(fr3)
        fr3_long_reach(fr3)
        fr3_s4(fr3)
    print(f"wrote the {', '.join(robots)} demonstrations to {OUT}")


def iiwa_demos(robot: RobotModel) -> None:
    """The iiwa14's demonstrations of the paper's four scenarios."""
    kin = robot.update(Q_REACH, np.zeros(7))
    p0, Q0 = kin.p, kin.Q
    # S1, S2: the feasibility study's reach, 0.48 m in 10 s with a 5 cm bump
    reach = min_jerk_demo(p0, p0 + np.array([-0.17, 0.45, -0.015]), q0=Q0, q_goal=Q0, duration=10.0)
    reach.to_npz(OUT / "reach.npz")
    # S3: a long reach (0.93 m) so that the static obstacle can sit on the path and still be out of
    # the influence zone at the goal (docs/algorithm.md §8.4); the flange also turns 30 deg about the world z axis
    kin = robot.update(Q_LONG, np.zeros(7))
    p0, Q0 = kin.p, kin.Q
    goal = np.array([0.36, 0.50, 0.40])
    Qg = quat_mul(quat_exp(0.5 * np.radians(30.0) * np.array([0.0, 0.0, 1.0])), Q0)
    min_jerk_demo(p0, goal, q0=Q0, q_goal=Qg, duration=10.0, bump_offset=(0.0, 0.0, 0.08)).to_npz(
        OUT / "long_reach.npz"
    )
    # S4: pick-and-place movements between a board stack and the conveyor (4 s each); the place
    # movements are retargeted to the moving chassis by the moving-goal DMP (eq. 15)
    stack = np.array([0.35, -0.55, 0.30])
    above_belt = np.array([0.55, 0.10, 0.30])
    moves = {
        "s4_to_stack": (p0, stack),
        "s4_place": (stack, above_belt),
        "s4_back": (above_belt, stack),
    }
    for name, (a, b) in moves.items():
        min_jerk_demo(a, b, q0=Q0, q_goal=Q0, duration=4.0, bump_offset=(0.0, 0.0, 0.10)).to_npz(OUT / f"{name}.npz")


def fr3_reach(robot: RobotModel) -> None:
    """FR3 S1/S2: the iiwa's reach (0.48 m in 10 s, 5 cm bump) from the FR3's start flange pose."""
    kin = robot.update(Q_FR3, np.zeros(7))
    p0, Q0 = kin.p, kin.Q
    goal = p0 + np.array(FR3_REACH)
    min_jerk_demo(p0, goal, q0=Q0, q_goal=Q0, duration=10.0).to_npz(OUT / "fr3_reach.npz")


def fr3_long_reach(robot: RobotModel) -> None:
    """FR3 S3: a long reach (0.81 m) across the front of the base; the flange turns 30 deg about z.

    It bows 0.22 m outwards (and 8 cm up) at mid-time, so that the static sphere on it is out of the influence zone
    of the FR3's upper arm and forearm at the goal (they stand above the base; docs/algorithm.md §8).
    """
    kin = robot.update(Q_FR3_LONG, np.zeros(7))
    p0, Q0 = kin.p, kin.Q
    Qg = quat_mul(quat_exp(0.5 * np.radians(30.0) * np.array([0.0, 0.0, 1.0])), Q0)
    min_jerk_demo(p0, np.array(FR3_LONG_GOAL), q0=Q0, q_goal=Qg, duration=10.0, bump_offset=FR3_LONG_BUMP).to_npz(
        OUT / "fr3_long_reach.npz"
    )


def fr3_s4(robot: RobotModel) -> None:
    """FR3 S4: the pick-and-place movements (4 s each, 10 cm bump) between a stack and the belt within its reach."""
    kin = robot.update(Q_FR3_LONG, np.zeros(7))
    p0, Q0 = kin.p, kin.Q
    stack, above_belt = np.array(FR3_STACK), np.array(FR3_ABOVE_BELT)
    moves = {
        "fr3_s4_to_stack": (p0, stack),
        "fr3_s4_place": (stack, above_belt),
        "fr3_s4_back": (above_belt, stack),
    }
    for name, (a, b) in moves.items():
        min_jerk_demo(a, b, q0=Q0, q_goal=Q0, duration=4.0, bump_offset=(0.0, 0.0, 0.10)).to_npz(OUT / f"{name}.npz")


if __name__ == "__main__":
    main()
