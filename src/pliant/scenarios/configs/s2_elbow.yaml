# Paper Sec. V-A, Figs. 3c-d, 6: a sphere passes the elbow while the robot holds its goal; the avoidance
# moves the elbow mostly in the nullspace. The sphere passes 0.175 m from the final elbow position along the
# elbow's self-motion direction (5 cm inside capsule C3 if the robot did nothing), moving at 0.1 m/s
# perpendicular to that direction (docs/algorithm.md §8, "S2p"), then leaves.
name: s2_elbow
description: A sphere moves past the elbow; the nullspace moves the elbow out of its way.
duration: 22.0
start_q: [0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0]
task:
  - demo: reach.npz
obstacles:
  - name: sphere
    radius: 0.10
    motion: {type: conveyor, position: [0.5075, -0.0775, 1.0865], velocity: [-0.0265, 0.0209, -0.0941],
             t_start: 8.0, t_stop: 18.0, park_after: 18.0, park_to: [2.0, -2.0, 1.0]}
checks:
  min_elbow_clearance: 0.03      # true distance of capsules C2-C4 (upper arm, forearm) [m]
  min_perceived_clearance: 0.03  # true distance of every capsule to the sphere and the workbench [m]
  max_flange_deviation: 0.03     # flange distance to the obstacle-free run while the sphere is in range [m]
  min_elbow_displacement: 0.1    # the elbow really moved away from its obstacle-free path [m]
  goal_tolerance: 0.01           # settled flange distance to the goal over the last settle_window [m]
video: {camera: auto, fps: 30}   # auto: a free camera fitted to the robot and the obstacles near it
