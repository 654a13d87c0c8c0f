"""ROS 2 (Jazzy, rclpy) adapter: RosRobot over standard topics and the skill node.

Only this package and ``sim_harness.ros_sim_node`` import rclpy; the rest of place_skill does not.
"""
