"""Generate the demonstrations the paper scenarios use (written to src/pliant/scenarios/demos/).

The paper's demonstrations were kinesthetic and are not published; these are synthetic (minimum-jerk
position with a lateral bump, slerp minimum-jerk orientation, sampled at 1 kHz), defined from the
robot's flange pose at each scenario's start configuration so that S = I, as in the paper's simulations.

    python scripts/make_demos.py
"""

from __future__ import annotations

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


def main() -> None:
    robot = RobotModel()
    OUT.mkdir(parents=True, exist_ok=True)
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
    print(f"wrote {len(list(OUT.glob('*.npz')))} demonstrations to {OUT}")


if __name__ == "__main__":
    main()
