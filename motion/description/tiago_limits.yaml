# Joint limits used for planning. Position and velocity limits come from the URDF;
# the URDF has no acceleration limits, so these are ours (conservative for a held object:
# ~1/3 of what TIAGo's controllers allow). Units: m/s^2 for the torso, rad/s^2 for the arm.
acceleration:
  torso_lift_joint: 0.2
  arm_1_joint: 1.5
  arm_2_joint: 1.5
  arm_3_joint: 2.0
  arm_4_joint: 2.0
  arm_5_joint: 3.0
  arm_6_joint: 3.0
  arm_7_joint: 3.0
# Fraction of the URDF velocity limit the planner may use while an object is held.
velocity_scale: 0.5
