# KUKA LBR iiwa 14 R820: pliant's robot description (docs/robots.md). Kinematics, inertias and limits: iiwa14.urdf.
name: iiwa14
urdf: iiwa14.urdf
base_frame: iiwa_link_0
flange_frame: iiwa_link_ee
elbow_link: iiwa_link_4
# Rotor inertia [kg m^2] in plant and model: an assumption of the order of reflected motor inertias, not an iiwa
# datum (docs/algorithm.md §2.3); without it the paper's orientation damping is unstable on joint 7 at a 1-3 ms cycle.
armature: 0.1
# Away from singularities, with a genuine elbow self-motion (docs/algorithm.md §2.5) [rad].
start_q: [0.0, 0.6, 0.0, -1.4, 0.0, 1.0, 0.0]
# The capsule cover (paper Sec. III-C; docs/algorithm.md §2.4, the "enclosing" radii): A at the link frame's origin.
capsules:
  - {name: C1, link: iiwa_link_2, a: [0, 0, 0], b: [0, 0.2045, 0], radius: 0.135, weight: 1}
  - {name: C2, link: iiwa_link_3, a: [0, 0, 0], b: [0, 0, 0.2155], radius: 0.12, weight: 1}
  - {name: C3, link: iiwa_link_4, a: [0, 0, 0], b: [0, 0.1845, 0], radius: 0.125, weight: 2}
  - {name: C4, link: iiwa_link_5, a: [0, 0, 0], b: [0, 0, 0.2155], radius: 0.11, weight: 2}
  - {name: C5, link: iiwa_link_6, a: [0, 0, 0], b: [0, 0.081, 0], radius: 0.115, weight: 2}
  - {name: C6, link: iiwa_link_7, a: [0, 0, 0], b: [0, 0, 0.045], radius: 0.07, weight: 2}
# Forearm and wrist against the shoulder (docs/algorithm.md §6.7).
self_collision_pairs: [[C1, C5], [C1, C6], [C2, C5], [C2, C6]]
# Drawn link bodies, link 0 to link 7 [m] (slimmer than the capsule cover).
visual_radii: [0.11, 0.085, 0.085, 0.075, 0.075, 0.065, 0.065, 0.05]
