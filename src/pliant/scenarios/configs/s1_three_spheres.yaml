# Paper Sec. V-A, Figs. 3a-b, 4, 5: three spheres on sinusoids cross the path while the robot reaches.
# Sphere motions c(t) = P - a u cos(2 pi f t) (docs/algorithm.md §8, "S1 head-on"): each P is the
# nominal flange position at the crossing time. After 7 s the spheres leave the scene.
name: s1_three_spheres
description: Three moving spheres cross the reaching path; full-body avoidance bends the DMP.
duration: 16.0
start_q: [0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0]
task:
  - demo: reach.npz
obstacles:
  - name: sphere1
    radius: 0.10
    motion: {type: centered, center: [0.585, 0.091, 0.448], amplitude: 0.5, direction: [0, 0, -1],
             frequency: 0.0757576, park_after: 7.0, park_to: [2.0, -2.0, 1.0]}
  - name: sphere2
    radius: 0.09
    motion: {type: centered, center: [0.534, 0.223, 0.459], amplitude: 0.5, direction: [0, 0, 1],
             frequency: 0.05, park_after: 7.0, park_to: [2.0, -1.5, 1.0]}
  - name: sphere3
    radius: 0.08
    motion: {type: centered, center: [0.494, 0.328, 0.446], amplitude: 0.5, direction: [-1, 0, 0],
             frequency: 0.04, park_after: 7.0, park_to: [2.0, -1.0, 1.0]}
checks:
  min_perceived_clearance: 0.05   # true capsule distance to the spheres and the workbench [m], speeds <= 0.5 m/s
  goal_tolerance: 0.01            # max flange distance to the goal from the deadline to the end [m]
  goal_time_factor: 1.5           # deadline in nominal durations [-] (the spheres leave at 7 s)
video: {camera: auto, fps: 30}   # auto: a free camera fitted to the robot and the obstacles near it
