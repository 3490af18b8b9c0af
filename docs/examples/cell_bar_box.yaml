# A user cell (not one of the paper's four scenarios): the reaching movement of S1 under a capsule bar that
# comes down across the arm, beside a box fixture on the bench. Run it with
#   pliant run docs/examples/cell_bar_box.yaml
# Every obstacle shape is an obstacle row of the avoidance, a body in the MuJoCo scene, and a column of the
# true-clearance recorder (obstacle_clearance); see docs/scenarios.md for every key.
name: cell_bar_box
description: A bar comes down across the arm while it reaches; a box fixture stands beside the path.
duration: 12.0                       # the reach takes 10 s [s]
start_q: [0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0]
task:
  - demo: reach.npz
obstacles:
  - name: bar                        # a 0.8 m bar of radius 3 cm, across the arm (along y)
    shape: capsule
    radius: 0.03
    length: 0.8
    axis: [0, 1, 0]
    # its centre comes down from z = 1.07 m to 0.77 m at t = 2.5 s (without avoidance it cuts into the
    # forearm by 1.5 cm), back up by 5 s, then it leaves
    motion: {type: centered, center: [0.45, 0.05, 0.92], amplitude: 0.15, direction: [0, 0, -1],
             frequency: 0.2, park_after: 5.0, park_to: [2.0, -2.0, 1.5], park_duration: 1.0}
  - name: fixture                    # a 25 x 20 x 30 cm box on the bench, turned 0.3 rad about z
    shape: box
    size: [0.25, 0.20, 0.30]
    rpy: [0.0, 0.0, 0.3]
    motion: {type: static, position: [0.55, -0.25, 0.15]}
checks:
  min_perceived_clearance: 0.03      # true capsule distance to the bar, the fixture and the workbench [m]
  goal_tolerance: 0.01               # settled flange distance to the goal [m]
video: {camera: overview, fps: 30}
