# Paper Sec. V-B, Figs. 3e, 7, 8: a large static obstacle sits on the nominal path of a long reach (0.95 m),
# and an undetected human hand - a
# physical body with the ISO/TS 15066 hand model (0.6 kg on a 75 N/mm spring) - hits the robot, pushes it
# back against its motion, holds, and leaves. The sigmoid time scaling stops the DMP while it is pushed.
# Sphere influence 0.2 m instead of rho (docs/decisions.md): at rho any static obstacle within ~0.65 m of
# the base keeps pushing the shoulder capsule and the goal is missed by 10-14 cm.
name: s3_push
description: Static obstacle on the path plus an undetected human hand that pushes the compliant robot back.
duration: 18.0
start_q: [-0.8, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0]
task:
  - demo: long_reach.npz
avoidance: {influence: 0.2}
obstacles:
  - name: big_sphere
    radius: 0.12
    motion: {type: static, position: [0.396, 0.028, 0.45]}
  - name: hand
    radius: 0.05
    detected: false
    physical: true
    region: hand
    motion: {type: waypoints, times: [0.0, 7.0, 7.6, 8.2, 10.0, 11.0],
             points: [[0.30, 0.90, 0.54], [0.30, 0.62, 0.54], [0.30, 0.45, 0.54], [0.30, 0.33, 0.54],
                      [0.30, 0.33, 0.54], [0.30, 0.95, 0.84]]}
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
