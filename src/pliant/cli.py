"""Command line: ``pliant info | list | run | figures | bench``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import numpy as np


def _cmd_info(args: argparse.Namespace) -> int:
    """Load the iiwa14 in Pinocchio and MuJoCo and print its kinematics at a nominal pose."""
    import mujoco

    from pliant.robot.description import Q_START
    from pliant.robot.model import RobotModel
    from pliant.sim.scene import FLANGE_SITE, build_robot_model

    q = np.asarray(args.q if args.q is not None else Q_START, dtype=float)
    robot = RobotModel()
    kin = robot.update(q, np.zeros(robot.dof))
    m = build_robot_model()
    d = mujoco.MjData(m)
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    M = np.zeros((robot.dof, robot.dof))
    mujoco.mj_fullM(m, d, M)
    p_mj = d.site_xpos[m.site(FLANGE_SITE).id]
    np.set_printoptions(precision=4, suppress=True)
    print(
        f"robot        : {robot.description.urdf_path.name} ({robot.dof} joints, armature {robot.armature[0]} kg m^2)"
    )
    print(f"q [rad]      : {q}")
    print(f"flange p [m] : {kin.p}   (MuJoCo {p_mj}, |diff| {np.linalg.norm(kin.p - p_mj):.1e})")
    print(f"flange Q     : {kin.Q}  [w, x, y, z]")
    print(f"g(q) [Nm]    : {kin.g}   (MuJoCo |diff| {np.abs(kin.g - d.qfrc_bias).max():.1e})")
    print(f"diag M       : {np.diag(kin.M)}   (MuJoCo |diff| {np.abs(kin.M - M).max():.1e})")
    print(f"sigma_min(J) : {np.linalg.svd(kin.J, compute_uv=False)[-1]:.4f}")
    print("capsules     :")
    for i, spec in enumerate(robot.description.capsules):
        a, b = kin.capsules.A[i], kin.capsules.B[i]
        print(f"  {spec.name} {spec.link:12s} r={spec.radius:.3f} w={spec.weight:g}  A={a}  B={b}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pliant", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    info = sub.add_parser("info", help="load the robot in Pinocchio and MuJoCo and print its kinematics")
    info.add_argument("--q", type=float, nargs=7, default=None, help="joint configuration [rad]")
    info.set_defaults(func=_cmd_info)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
