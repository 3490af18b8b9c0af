# ISO/TS 15066:2016 "Robots and robotic devices - Collaborative robots", Annex A (informative):
#   Table A.2  biomechanical limits (quasi-static force and pressure; transient = 2 x quasi-static),
#   Table A.3  body model (effective spring constant K and effective mass m_H per body region).
# The values are those of docs/safety.md section 1.1, which match the tables as
# reproduced verbatim in a public ROS 2 safety controller citing Pupa et al., RA-L 2021 (arXiv 2103.01818).
# Pressure data: University of Mainz pain-onset study (100 adults, 1.4 x 1.4 cm probe, 75th percentile);
# force data: literature review (AIS 1). No transient contact is permitted for skull/forehead and face.
# These are thresholds for simulation reports, not a certified safety function.
#
# Units: forces [N]; pressures [N/cm^2] as tabulated (the Python API converts to Pa);
# stiffness [N/m] (Table A.3 gives N/mm: value x 1000); effective mass [kg].
# transient_force_N: null means "transient contact not permitted".
# Pressures per specific area: [quasi-static, transient]; "D"/"ND" = dominant / non-dominant hand.
source: "ISO/TS 15066:2016 Annex A, Tables A.2 and A.3 (see docs/safety.md section 1)"
regions:
  skull_forehead:
    quasi_static_force_N: 130
    transient_force_N: null
    pressures_N_per_cm2:
      middle_of_forehead: [130, null]
      temple: [110, null]
    stiffness_N_per_m: 150000
    effective_mass_kg: 4.4
  face:
    quasi_static_force_N: 65
    transient_force_N: null
    pressures_N_per_cm2:
      masticatory_muscle: [110, null]
    stiffness_N_per_m: 75000
    effective_mass_kg: 4.4
  neck:
    quasi_static_force_N: 150
    transient_force_N: 300
    pressures_N_per_cm2:
      neck_muscle: [140, 280]
      seventh_neck_muscle: [210, 420]
    stiffness_N_per_m: 50000
    effective_mass_kg: 1.2
  back_shoulders:
    quasi_static_force_N: 210
    transient_force_N: 420
    pressures_N_per_cm2:
      shoulder_joint: [160, 320]
      fifth_lumbar_vertebra: [210, 420]
    stiffness_N_per_m: 35000
    effective_mass_kg: 40.0
  chest:
    quasi_static_force_N: 140
    transient_force_N: 280
    pressures_N_per_cm2:
      sternum: [120, 240]
      pectoral_muscle: [170, 340]
    stiffness_N_per_m: 25000
    effective_mass_kg: 40.0
  abdomen:
    quasi_static_force_N: 110
    transient_force_N: 220
    pressures_N_per_cm2:
      abdominal_muscle: [140, 280]
    stiffness_N_per_m: 10000
    effective_mass_kg: 40.0
  pelvis:
    quasi_static_force_N: 180
    transient_force_N: 360
    pressures_N_per_cm2:
      pelvic_bone: [210, 420]
    stiffness_N_per_m: 25000
    effective_mass_kg: 40.0
  upper_arm:
    quasi_static_force_N: 150
    transient_force_N: 300
    pressures_N_per_cm2:
      deltoid_muscle: [190, 380]
      humerus: [220, 440]
    stiffness_N_per_m: 30000
    effective_mass_kg: 3.0
  lower_arm:
    quasi_static_force_N: 160
    transient_force_N: 320
    pressures_N_per_cm2:
      radial_bone: [190, 380]
      forearm_muscle: [180, 360]
      arm_nerve: [180, 360]
    stiffness_N_per_m: 40000
    effective_mass_kg: 2.0
  hand:
    quasi_static_force_N: 140
    transient_force_N: 280
    pressures_N_per_cm2:
      forefinger_pad_D: [300, 600]
      forefinger_pad_ND: [270, 540]
      forefinger_end_joint_D: [280, 560]
      forefinger_end_joint_ND: [220, 440]
      thenar_eminence: [200, 400]
      palm: [260, 520]
      back_of_hand_D: [200, 400]
      back_of_hand_ND: [190, 380]
    stiffness_N_per_m: 75000
    effective_mass_kg: 0.6
  thigh:
    quasi_static_force_N: 220
    transient_force_N: 440
    pressures_N_per_cm2:
      thigh_muscle: [250, 500]
      kneecap: [220, 440]
    stiffness_N_per_m: 50000
    effective_mass_kg: 75.0
  lower_leg:
    quasi_static_force_N: 130
    transient_force_N: 260
    pressures_N_per_cm2:
      middle_of_shin: [220, 440]
      calf_muscle: [210, 420]
    stiffness_N_per_m: 60000
    effective_mass_kg: 75.0
