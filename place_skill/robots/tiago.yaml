# PAL TIAGo (example-robot-data's tiago_no_hand) with our parallel gripper and two Myrmex pads,
# the robot of the paper. The default profile.
name: tiago
summary: TIAGo (torso + 7-DoF arm) with the Myrmex parallel gripper; descent by the torso
description:
  example_robot_data: tiago_description/robots/tiago_no_hand.urdf
  gripper:
    model: myrmex_gripper
    attach_link: wrist_ft_tool_link
    xyz: [0, 0, 0]
    rpy: [0, 1.5707963267948966, 0]     # arm_tool_link's +x is TIAGo's approach axis
sensor: myrmex_16x16
planning:
  joints: [torso_lift_joint, arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint, arm_5_joint, arm_6_joint, arm_7_joint]
  # the URDF has no acceleration limits: about a third of what TIAGo's controllers allow (m/s^2, rad/s^2)
  acceleration: {torso_lift_joint: 0.2, arm_1_joint: 1.5, arm_2_joint: 1.5, arm_3_joint: 2.0,
                 arm_4_joint: 2.0, arm_5_joint: 3.0, arm_6_joint: 3.0, arm_7_joint: 3.0}
  velocity_scale: 0.5                    # fraction of the URDF velocity limits while an object is held
  lift_joint: torso_lift_joint
  tcp_frame: gripper_tcp_link
  wrist_frame: wrist_ft_link
  max_descent_speed: 0.07                # the torso's URDF velocity limit (m/s)
gripper:
  finger_joints: [gripper_left_finger_joint, gripper_right_finger_joint]
  pad_links: [gripper_left_finger_link, gripper_right_finger_link]
  palm_link: gripper_base_link
  ft_joint: gripper_ft_joint
  tcp_from_palm: 0.15
  palm_clearance: 0.114                  # palm face 0.12 m from G (30 mm palm), 6 mm margin
  open: 0.045
  max_grip_force: 60
scenario:
  table: {centre: [0.75, -0.15], size: [0.7, 1.0], height: 0.76}
  nominal_seed: [0.30, 0.35, 0.55, -1.40, 2.10, -0.50, -0.70, -0.20]
  evaluation_poses:
    - {position: [0.62, -0.15, 0.97], pitch_deg: 40, yaw_deg: -5, roll_deg: 0}
    - {position: [0.58, -0.24, 0.95], pitch_deg: 30, yaw_deg: -20, roll_deg: 8}
    - {position: [0.66, -0.06, 0.99], pitch_deg: 50, yaw_deg: 8, roll_deg: -8}
    - {position: [0.64, -0.12, 0.96], pitch_deg: 35, yaw_deg: -10, roll_deg: -5}
    - {position: [0.56, -0.20, 0.99], pitch_deg: 45, yaw_deg: 0, roll_deg: 10}
  random_poses: {x: [0.55, 0.68], y: [-0.28, 0.0], z: [0.93, 1.0], pitch_deg: [25, 55], yaw_deg: [-25, 15], roll_deg: [-15, 15]}
ros:
  joint_states: joint_states
  arm_command: arm_torso_controller/joint_trajectory
  gripper_command: gripper_controller/joint_trajectory
