# S1 on the Franka FR3 (s1_three_spheres.yaml, docs/algorithm.md §8): the same three spheres, speeds and
# crossing times (3.3, 5.0, 6.3 s); each centre P is the FR3's nominal flange position at its crossing time on
# fr3_reach.npz (the iiwa's reach displacement from the FR3's start flange pose). After 7 s the spheres leave.
name: s1_three_spheres_fr3
description: Three moving spheres cross the FR3's reaching path; full-body avoidance bends the DMP.
robot: fr3
duration: 16.0
start_q: null   # fr3.yaml's start_q
task:
  - demo: fr3_reach.npz
obstacles:
  - name: sphere1
    radius: 0.10
    motion: {type: centered, center: [0.396, 0.092, 0.535], amplitude: 0.5, direction: [0, 0, -1],
             frequency: 0.0757576, park_after: 7.0, park_to: [2.0, -2.0, 1.0]}
  - name: sphere2
    radius: 0.09
    motion: {type: centered, center: [0.346, 0.225, 0.546], amplitude: 0.5, direction: [0, 0, 1],
             frequency: 0.05, park_after: 7.0, park_to: [2.0, -1.5, 1.0]}
  - name: sphere3
    radius: 0.08
    motion: {type: centered, center: [0.306, 0.330, 0.533], amplitude: 0.5, direction: [-1, 0, 0],
             frequency: 0.04, park_after: 7.0, park_to: [2.0, -1.0, 1.0]}
checks:
  min_perceived_clearance: 0.05   # true capsule distance to the spheres and the workbench [m], speeds <= 0.5 m/s
  goal_tolerance: 0.01            # max flange distance to the goal from the deadline to the end [m]
  goal_time_factor: 1.5           # deadline in nominal durations [-] (the spheres leave at 7 s)
video: {camera: auto, fps: 30}   # auto: a free camera fitted to the robot and the obstacles near it
