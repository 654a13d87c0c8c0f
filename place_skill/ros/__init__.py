"""ROS 2 (Jazzy, rclpy) adapter of the skill: RosRobot (the Robot protocol over standard topics),
message conversions and the PlaceByTouch action's interface package (``interfaces/``).

Only this package and the nodes in ``apps/`` import rclpy; the rest of place_skill does not.
"""
