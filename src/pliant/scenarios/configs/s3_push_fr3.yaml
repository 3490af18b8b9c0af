# S3 on the Franka FR3 (s3_push.yaml, docs/algorithm.md §8): fr3_long_reach.npz (0.81 m in 10 s; the flange turns
# 30 deg about z) from the FR3's start_q turned by -0.8 rad about the base. On the FR3 the upper arm and elbow stand
# right above the base, so a sphere on a straight chord in front of it would stay inside the influence zone of the
# shoulder and the forearm at the goal (measured: the goal missed by 2.3 cm). The path therefore bows 0.22 m outwards
# (and 8 cm up) at mid-time, and the static sphere sits on it, 3.8 cm below the nominal flange position at 4.75 s
# (the iiwa's: at 5 s), where it is 0.206 m from every capsule at the goal and 0.18 m at the start. The undetected,
# physical hand keeps the iiwa's timing and y waypoints (the FR3's nominal flange y is within 6 mm of the iiwa's
# from 7 to 8.2 s); its x is the FR3 flange's at 7.3 s and its z 0.10 m above that flange, as on the iiwa, so it
# meets the wrist above the flange, pushes it back against its motion, holds, and leaves.
name: s3_push_fr3
description: Static obstacle on the FR3's path plus an undetected human hand that pushes the compliant robot back.
robot: fr3
duration: 18.0
start_q: [-0.8, -0.4, 0.0, -2.3, 0.0, 1.9, 0.785]
task:
  - demo: fr3_long_reach.npz
avoidance: {influence: 0.2}
obstacles:
  - name: big_sphere
    radius: 0.12
    motion: {type: static, position: [0.519, 0.058, 0.520]}
  - name: hand
    radius: 0.05
    detected: false
    physical: true
    region: hand
    motion: {type: waypoints, times: [0.0, 7.0, 7.6, 8.2, 10.0, 11.0],
             points: [[0.337, 0.90, 0.655], [0.337, 0.62, 0.655], [0.337, 0.45, 0.655], [0.337, 0.33, 0.655],
                      [0.337, 0.33, 0.655], [0.337, 0.95, 0.955]]}
checks:
  # eq. 4: tau/tau0 = 1 + exp(a_sig (|e_p| - c_sig)) passes 10 / 100 once |e_p| is ln 9 / a_sig = 22 mm and
  # ln 99 / a_sig = 46 mm past c_sig; the hand pushes the flange back at >= 0.15 m/s: 0.15 s and 0.31 s
  max_delay_to_ratio_10: 0.15       # |e_p| > c_sig until tau/tau0 >= 10 [s]
  max_delay_to_ratio_100: 0.31      # |e_p| > c_sig until tau/tau0 >= 100 [s]
  max_resume_delay: 0.5             # release until tau/tau0 < 1.1 [s]
  min_contact_time: 1.0             # the hand really pressed [s]
  min_perceived_clearance: 0.03     # true distance to the static sphere and the workbench [m]
  goal_tolerance: 0.01              # settled flange distance to the goal over the last settle_window [m]
video: {camera: auto, fps: 30}   # auto: a free camera fitted to the robot and the obstacles near it
