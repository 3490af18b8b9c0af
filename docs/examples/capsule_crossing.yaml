# A user cell (not one of the paper's four scenarios): after the reach of S1 the robot holds its goal, and a
# forearm-like bar comes down across its upper arm at a constant 0.3 m/s, stops where it would cut 10 cm into the
# resting arm (capsule C2, 60 % of the way from the shoulder to the elbow), stays 1 s and leaves. The bar moves along
# the elbow's self-motion direction, so the arm can get out of its way in the nullspace. Run it with
#   pliant run docs/examples/capsule_crossing.yaml
# and compare with the distance-only barrier B' (docs/algorithm.md §6.5):
#   pliant run docs/examples/capsule_crossing.yaml --set avoidance.velocity_aware=false
name: capsule_crossing
description: A forearm-like bar comes down across the upper arm at 0.3 m/s while the robot holds its goal.
duration: 20.0                       # the reach takes 10 s; the bar comes at 11 s, leaves at 13.7 s; settling [s]
start_q: [0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0]
task:
  - demo: reach.npz
avoidance: {velocity_aware: true}    # the velocity-aware barrier (docs/algorithm.md §6.9)
perception: {velocities: true}       # the sensor hands over the bar's true velocity (a tracker that measures it)
obstacles:
  - name: bar                        # radius 4 cm, 35 cm long, across the upper arm
    shape: capsule
    radius: 0.04
    length: 0.35
    axis: [0.0067, -0.9659, 0.2589]
    # from 0.5 m above its lowest point, at 0.3 m/s along the elbow's self-motion direction (0.537, -0.215, -0.816)
    motion: {type: conveyor, position: [-0.0191, 0.1690, 0.9894], velocity: [0.1611, -0.0645, -0.2447],
             t_start: 11.0, t_stop: 12.667, park_after: 13.667, park_to: [2.0, -2.0, 1.5]}
checks:
  min_perceived_clearance: 0.03      # true capsule distance to the bar and the workbench [m]
  goal_tolerance: 0.01               # settled flange distance to the goal [m]
video: {camera: auto, fps: 30}
