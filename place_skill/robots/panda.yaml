# Franka Emika Panda (example-robot-data's panda_description) with our parallel gripper and two
# Myrmex pads in place of the Franka hand. No lift joint: the descent is a Cartesian line of the arm.
name: panda
summary: Franka Emika Panda (7-DoF arm) with the Myrmex parallel gripper; Cartesian descent
description:
  example_robot_data: panda_description/urdf/panda.urdf
  remove_links: [panda_hand, panda_hand_tcp, panda_leftfinger, panda_rightfinger]
  gripper:
    model: myrmex_gripper
    attach_link: panda_link8
    xyz: [0, 0, 0]
    rpy: [0, 0, -0.7853981633974483]   # as the Franka hand sits on the flange
sensor: myrmex_16x16
models: panda                            # estimators/models/panda: trained on Panda hand-overs (make models ROBOT=panda)
planning:
  joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
  # Franka's limits are 15, 7.5, 10, 12.5, 15, 20, 20 rad/s^2: about a third of them
  acceleration: {panda_joint1: 5.0, panda_joint2: 2.5, panda_joint3: 3.3, panda_joint4: 4.0,
                 panda_joint5: 5.0, panda_joint6: 6.5, panda_joint7: 6.5}
  velocity_scale: 0.5
  tcp_frame: gripper_tcp_link
  wrist_frame: panda_link8               # the flange: where a wrist F/T sensor would sit
  max_descent_speed: 0.1
gripper:
  finger_joints: [gripper_left_finger_joint, gripper_right_finger_joint]
  pad_links: [gripper_left_finger_link, gripper_right_finger_link]
  palm_link: gripper_base_link
  ft_joint: gripper_ft_joint
  tcp_from_palm: 0.15
  palm_clearance: 0.114
  open: 0.045
  max_grip_force: 60
scenario:
  # a low table in front of the robot's base (its top 10 cm above the base plate)
  table: {centre: [0.55, 0.0], size: [0.6, 0.9], height: 0.10}
  nominal_seed: [0.0, 0.2, 0.0, -2.0, 0.0, 2.4, 0.785]
  evaluation_poses:
    - {position: [0.52, 0.00, 0.32], pitch_deg: 40, yaw_deg: -5, roll_deg: 0}
    - {position: [0.48, -0.10, 0.30], pitch_deg: 30, yaw_deg: -20, roll_deg: 8}
    - {position: [0.56, 0.08, 0.34], pitch_deg: 50, yaw_deg: 8, roll_deg: -8}
    - {position: [0.54, -0.04, 0.31], pitch_deg: 35, yaw_deg: -10, roll_deg: -5}
    - {position: [0.46, 0.05, 0.34], pitch_deg: 45, yaw_deg: 0, roll_deg: 10}
  random_poses: {x: [0.45, 0.58], y: [-0.12, 0.12], z: [0.29, 0.36], pitch_deg: [25, 55], yaw_deg: [-25, 15], roll_deg: [-15, 15]}
ros:
  joint_states: joint_states
  arm_command: arm_controller/joint_trajectory
  gripper_command: gripper_controller/joint_trajectory
