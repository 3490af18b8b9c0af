# S4 on the Franka FR3 (s4_assembly.yaml, docs/algorithm.md §8): the same cell and task brought within the FR3's
# reach. The stack and the belt are 0.54 m and 0.48 m from the base axis (iiwa: 0.65 m, 0.55 m) and 5 cm lower, the
# FR3's shoulder being 0.33 m up (iiwa: 0.36 m) and its arm 0.1 m shorter; the worker stands 7 cm closer and reaches
# to the same point relative to the belt (7 cm closer, 5 cm lower). The chassis starts 3 cm further along the belt
# than the iiwa's: with the iiwa's start the first slot is 0.29 m from the worker's hand at the placement, his
# perceived forearm spheres stay inside the 0.2 m influence of the FR3's bulkier wrist (C5 0.095 m, C7 0.1 m; iiwa
# C6 0.07 m), and the first board settled 11.4 mm off. Wrist (hand_r) undetected and physical, as in Fig. 9d.
name: s4_assembly_fr3
description: Two boards placed by the FR3 on a chassis on a moving conveyor, beside a human worker covered by spheres.
robot: fr3
duration: 27.0
start_q: [-0.8, -0.4, 0.0, -2.3, 0.0, 1.9, 0.785]
task:
  - demo: fr3_s4_to_stack.npz
    goal: {point: [0.30, -0.45, 0.25]}
  - demo: fr3_s4_place.npz
    goal: {conveyor_slot: 0}
  - demo: fr3_s4_back.npz
    goal: {point: [0.30, -0.45, 0.25]}
  - demo: fr3_s4_place.npz
    goal: {conveyor_slot: 1}
avoidance: {influence: 0.2}   # as in s3: at rho the worker's arm beside the belt offsets every goal
conveyor:
  start: [0.48, -0.22, 0.17]
  velocity: [0.0, 0.02, 0.0]
  slots: [[0.0, 0.06, 0.08], [0.0, -0.06, 0.08]]
  size: [0.30, 0.40, 0.04]
human:
  start: [1.33, -0.90]
  work_position: [0.88, -0.30]
  reach_target: [0.49, -0.32, 1.14]   # worker frame: the bench top is 0.75 m above the floor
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
