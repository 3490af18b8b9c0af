# S2 on the Franka FR3 (s2_elbow.yaml, docs/algorithm.md §8): a sphere passes the elbow while the robot holds its
# goal on fr3_reach.npz. It passes 0.175 m from the final elbow (fr3_link4 origin) along the elbow's self-motion
# direction, on the front (+x) side: 5 cm inside the nearest capsule, the elbow housing C4, if the robot did nothing.
# It moves at 0.1 m/s perpendicular to that direction from 8 s to 18 s (closest at 13 s), tilted 30 deg from straight
# down towards the forearm's side: straight down (the iiwa's choice) it would end on the shoulder housing C1, the
# FR3's elbow sitting right above the base; tilted, it stays >= 0.1 m from the capsules that are not the elbow's and
# waits 0.27 m from the arm during the reach (iiwa: 0.24 m). Then it leaves.
name: s2_elbow_fr3
description: A sphere moves past the FR3's elbow; the nullspace moves the elbow out of its way.
robot: fr3
duration: 22.0
start_q: null   # fr3.yaml's start_q
task:
  - demo: fr3_reach.npz
obstacles:
  - name: sphere
    radius: 0.10
    motion: {type: conveyor, position: [-0.0298, -0.2268, 1.1034], velocity: [0.0345, 0.0372, -0.0862],
             t_start: 8.0, t_stop: 18.0, park_after: 18.0, park_to: [2.0, -2.0, 1.0]}
checks:
  min_elbow_clearance: 0.03      # true distance of the elbow capsules (FR3: C2-C5, upper arm to forearm) [m]
  min_perceived_clearance: 0.03  # true distance of every capsule to the sphere and the workbench [m]
  max_flange_deviation: 0.03     # flange distance to the obstacle-free run while the sphere is in range [m]
  min_elbow_displacement: 0.1    # the elbow really moved away from its obstacle-free path [m]
  goal_tolerance: 0.01           # settled flange distance to the goal over the last settle_window [m]
video: {camera: auto, fps: 30}   # auto: a free camera fitted to the robot and the obstacles near it
