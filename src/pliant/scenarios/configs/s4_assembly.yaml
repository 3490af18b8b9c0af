# Paper Sec. V-C, Fig. 9: an industrial cell. A chassis rides a conveyor (the moving goal of eq. 15); the
# robot runs a sequence of DMPs that takes two boards from a stack and places them on the moving chassis.
# A human worker across the conveyor, covered by 17 spheres, reaches over the robot's transfer path. Its
# right-hand (wrist) sphere is deactivated in the perception, as in the paper, and is a physical body with
# the ISO/TS 15066 hand model, so the robot touches the worker compliantly and the force is measured.
name: s4_assembly
description: Two boards placed on a chassis on a moving conveyor, beside a human worker covered by spheres.
duration: 27.0
start_q: [-0.8, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0]
task:
  - demo: s4_to_stack.npz
    goal: {point: [0.35, -0.55, 0.30]}
  - demo: s4_place.npz
    goal: {conveyor_slot: 0}
  - demo: s4_back.npz
    goal: {point: [0.35, -0.55, 0.30]}
  - demo: s4_place.npz
    goal: {conveyor_slot: 1}
avoidance: {influence: 0.2}   # as in s3: at rho the worker's arm beside the belt offsets every goal
conveyor:
  start: [0.55, -0.25, 0.22]
  velocity: [0.0, 0.02, 0.0]
  slots: [[0.0, 0.06, 0.08], [0.0, -0.06, 0.08]]
  size: [0.30, 0.40, 0.04]
human:
  start: [1.40, -0.90]
  work_position: [0.95, -0.30]
  reach_target: [0.56, -0.32, 1.19]   # worker frame: the bench top is 0.75 m above the floor
  floor: -0.75
  arm: right
  t_enter: 0.0
  undetected: [hand_r]
  physical: [hand_r]
checks:
  place_tolerance: 0.01            # max flange distance to the slot over the last settle_window of a place [m]
  settle_window: 0.5               # [s]
  min_perceived_clearance: 0.03    # true distance to the perceived spheres of the worker and the workbench [m]
video: {camera: auto, fps: 30}   # auto: a free camera fitted to the robot and the obstacles near it
