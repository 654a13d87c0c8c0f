<!--
  Parallel-jaw gripper of ours with two tactile pads. motion.description.assemble_urdf attaches it to
  a robot link: {parent}, {xyz} and {rpy} are filled in from the robot profile's description.gripper.
  Frames (all gripper links share the axes of the TCP frame G):
    z_G: approach, out of the palm towards the fingertips
    y_G: closing direction, from the right pad towards the left pad
    x_G = y_G x z_G
  gripper_ft_joint is the wrist force/torque sensor joint (zero travel).
  Each finger joint value q (m) is the distance from G's y=0 plane to that pad's contact surface,
  so the opening between the pads is q_left + q_right.
  Pads: 80 x 80 mm finger faces; the taxel grid on them is the sensor profile's (estimators/sensors).
-->
<link name="gripper_base_link">
  <inertial><origin xyz="0 0 0.015"/><mass value="0.30"/>
    <inertia ixx="4e-4" ixy="0" ixz="0" iyy="4e-4" iyz="0" izz="4e-4"/></inertial>
  <visual><origin xyz="0 0 0.015"/><geometry><box size="0.09 0.13 0.03"/></geometry>
    <material name="gripper_grey"><color rgba="0.35 0.35 0.38 1"/></material></visual>
  <collision><origin xyz="0 0 0.015"/><geometry><box size="0.09 0.13 0.03"/></geometry></collision>
</link>
<!-- The wrist F/T joint is a revolute joint with zero travel (held by a stiff motor in simulation)
     rather than a fixed one, so that pybullet keeps it when it merges fixed links for speed. -->
<joint name="gripper_ft_joint" type="revolute">
  <parent link="{parent}"/><child link="gripper_base_link"/>
  <origin rpy="{rpy}" xyz="{xyz}"/>
  <axis xyz="0 0 1"/>
  <limit lower="0.0" upper="0.0" effort="1000" velocity="0.0"/>
</joint>
<link name="gripper_left_finger_link">
  <inertial><origin xyz="0 0.004 0"/><mass value="0.05"/>
    <inertia ixx="3e-5" ixy="0" ixz="0" iyy="3e-5" iyz="0" izz="3e-5"/></inertial>
  <visual><origin xyz="0 0.004 0"/><geometry><box size="0.08 0.008 0.08"/></geometry>
    <material name="myrmex_red"><color rgba="0.75 0.15 0.12 1"/></material></visual>
  <visual><origin xyz="0 0.012 -0.065"/><geometry><box size="0.03 0.008 0.13"/></geometry>
    <material name="gripper_grey"/></visual>
  <collision><origin xyz="0 0.004 0"/><geometry><box size="0.08 0.008 0.08"/></geometry></collision>
</link>
<joint name="gripper_left_finger_joint" type="prismatic">
  <parent link="gripper_base_link"/><child link="gripper_left_finger_link"/>
  <origin xyz="0 0 0.15"/><axis xyz="0 1 0"/>
  <limit lower="0.0" upper="0.05" effort="60" velocity="0.1"/>
</joint>
<link name="gripper_right_finger_link">
  <inertial><origin xyz="0 -0.004 0"/><mass value="0.05"/>
    <inertia ixx="3e-5" ixy="0" ixz="0" iyy="3e-5" iyz="0" izz="3e-5"/></inertial>
  <visual><origin xyz="0 -0.004 0"/><geometry><box size="0.08 0.008 0.08"/></geometry>
    <material name="myrmex_red"/></visual>
  <visual><origin xyz="0 -0.012 -0.065"/><geometry><box size="0.03 0.008 0.13"/></geometry>
    <material name="gripper_grey"/></visual>
  <collision><origin xyz="0 -0.004 0"/><geometry><box size="0.08 0.008 0.08"/></geometry></collision>
</link>
<joint name="gripper_right_finger_joint" type="prismatic">
  <parent link="gripper_base_link"/><child link="gripper_right_finger_link"/>
  <origin xyz="0 0 0.15"/><axis xyz="0 -1 0"/>
  <limit lower="0.0" upper="0.05" effort="60" velocity="0.1"/>
</joint>
<link name="gripper_tcp_link">
  <inertial><mass value="0.001"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>
</link>
<joint name="gripper_tcp_joint" type="fixed">
  <parent link="gripper_base_link"/><child link="gripper_tcp_link"/>
  <origin xyz="0 0 0.15"/>
</joint>
