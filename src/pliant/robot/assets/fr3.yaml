# Franka Research 3: pliant's robot description (docs/robots.md). Kinematics, inertias and limits: fr3.urdf.
name: fr3
urdf: fr3.urdf
base_frame: fr3_link0
flange_frame: fr3_link8
elbow_link: fr3_link4
# Rotor inertia [kg m^2] in plant and model: the MuJoCo Menagerie fr3v2 default (franka_fr3_v2/fr3v2.xml), the
# value franka-sim's idle hold needs. Of the order of Franka's reflected inertias (0.21-0.61 kg m^2, Drake's README).
armature: 0.195
# Flange 0.50 m above the base, 0.43 m in front, pointing down; >= 0.74 rad inside every limit, sigma_min(J) = 0.22,
# null vector mainly q1/q3 with a genuine elbow swivel (the J4 origin moves 0.084 m per unit null motion) [rad].
start_q: [0.0, -0.4, 0.0, -2.3, 0.0, 1.9, 0.785]
# The capsule cover (paper Sec. III-C), link-local endpoints [m]. Each encloses franka_description's own
# self-collision capsules of its link (safety_distance 0) with >= 5 mm to spare, rounded up to 5 mm, and the
# segments between consecutive joint origins (tests/robot/test_fr3.py). Weights: 1 at the shoulder, 2 elsewhere.
capsules:
  # No capsule on link 1: it only spins about its own axis, so a capsule there is fixed in the world and would lower
  # the avoidance metric without any way to move it away (the paper's rule, as for the iiwa14, algorithm.md §2.7).
  # shoulder housing on the joint-2 axis
  - {name: C1, link: fr3_link2, a: [0, 0, -0.06], b: [0, 0, 0.06], radius: 0.065, weight: 1}
  # upper arm, J2 -> J3 (also holds link 3's lower part, which turns about this axis)
  - {name: C2, link: fr3_link2, frames: [fr3_link2, fr3_link3], radius: 0.065, weight: 1}
  # elbow offset, J3 -> J4
  - {name: C3, link: fr3_link3, frames: [fr3_link3, fr3_link4], radius: 0.065, weight: 2}
  # elbow housing on the joint-4 axis
  - {name: C4, link: fr3_link4, a: [0, 0, -0.06], b: [0, 0, 0.06], radius: 0.065, weight: 2}
  # forearm up to the wrist centre J5 = J6; its axis 2 cm towards the forearm's back strut
  - {name: C5, link: fr3_link5, a: [0, 0.02, -0.33], b: [0, 0.02, 0], radius: 0.095, weight: 2}
  # wrist housing on the joint-6 axis
  - {name: C6, link: fr3_link6, a: [0, 0, -0.07], b: [0, 0, 0.01], radius: 0.055, weight: 2}
  # link 7 and the flange, on the joint-7 axis (encloses the connector boss at 45 deg; extended by tool_length)
  - {name: C7, link: fr3_link7, a: [0, 0, -0.06], b: [0, 0, 0.107], radius: 0.1, weight: 2}
# Wrist and flange against the shoulder housing and the upper arm (docs/algorithm.md §6.7). Neighbours share a joint
# (d ~ 0) and upper arm vs forearm is bounded by the joint-4 limit: not paired.
self_collision_pairs: [[C1, C6], [C1, C7], [C2, C6], [C2, C7]]
# Drawn link bodies, link 0 to link 7 [m] (slimmer than the capsule cover).
visual_radii: [0.09, 0.06, 0.06, 0.06, 0.06, 0.06, 0.05, 0.045]
