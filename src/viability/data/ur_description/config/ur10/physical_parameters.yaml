# Reconstruction for viability's tests, not the original file: the masses [kg], centres of
# mass [m] and DH offsets [m] of config/ur10/physical_parameters.yaml and
# default_kinematics.yaml in Universal_Robots_ROS2_Description, merged into one file.
dh_parameters:
  d1: 0.1273
  a2: -0.612
  a3: -0.5723
  d4: 0.163941
  d5: 0.1157
  d6: 0.0922
mass:
  base_mass: 4.0
  shoulder_mass: 7.778
  upper_arm_mass: 12.93
  forearm_mass: 3.87
  wrist_1_mass: 1.96
  wrist_2_mass: 1.96
  wrist_3_mass: 0.202
center_of_mass:
  shoulder_cog: [0.0, 0.0, 0.0]
  upper_arm_cog: [0.306, 0.0, 0.175]
  forearm_cog: [0.28615, 0.0, 0.049]
  wrist_1_cog: [0.0, 0.0, 0.0]
  wrist_2_cog: [0.0, 0.0, 0.0]
  wrist_3_cog: [0.0, 0.0, -0.0229]
links:
  shoulder_radius: 0.075
  upper_arm_radius: 0.075
  forearm_radius: 0.075
  wrist_radius: 0.075
