"""Pure motion code for place-by-touch: corrective rotation, kinematics, IK, paths, TOPP-RA timing.

Depends on numpy, pinocchio and toppra only; knows nothing of py_trees, ROS or pybullet.
Frames: W world (z up), G the gripper TCP (see ``motion.description``).
"""

from motion.errors import (
    IKNotConvergedError,
    InfeasibleTargetError,
    LimitsViolatedError,
    MotionError,
    ParameterisationError,
)
from motion.rotation import angular_error, corrective_rotation, normal_error

__all__ = [
    "IKNotConvergedError",
    "InfeasibleTargetError",
    "LimitsViolatedError",
    "MotionError",
    "ParameterisationError",
    "angular_error",
    "corrective_rotation",
    "normal_error",
]
