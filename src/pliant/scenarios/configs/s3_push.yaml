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
  min_time_scale_in_contact: 10.0   # tau / tau0 while the hand presses (after the first 0.3 s of contact)
  contact_settle_s: 0.3             # [s] from first contact until e_p has built up past c_sig
  goal_tolerance: 0.01              # [m]
video: {camera: overview, fps: 30}
