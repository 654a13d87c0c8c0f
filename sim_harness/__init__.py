"""pybullet simulation of TIAGo with a Myrmex tactile gripper: tactile, F/T and mocap sensing,
objects, hand-over scenarios, the PybulletRobot, data collection and evaluation."""
