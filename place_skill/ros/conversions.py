"""Conversions between ROS 2 messages and the numpy types of the skill."""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Pose, WrenchStamped
from sensor_msgs.msg import Image
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from motion.trajectory import JointTrajectory as Trajectory


def image_to_pad(msg: Image, rows: int, columns: int) -> np.ndarray:
    """32FC1 ``rows`` x ``columns`` Image -> (rows, columns) float32. Raises ValueError (with the
    reason) on another encoding, size or row step."""
    if msg.encoding != "32FC1":
        raise ValueError(f"pad image encoding must be 32FC1, got {msg.encoding!r}")
    if (msg.height, msg.width) != (rows, columns):
        raise ValueError(f"pad image must be {rows}x{columns} (the sensor profile's layout), got {msg.height}x{msg.width}")
    if msg.step != 4 * columns:
        raise ValueError(f"pad image row step must be {4 * columns} bytes, got {msg.step}")
    a = np.frombuffer(bytes(msg.data), dtype="<f4" if not msg.is_bigendian else ">f4")
    if a.size != rows * columns:
        raise ValueError(f"pad image has {a.size} values, expected {rows * columns}")
    return a.reshape(rows, columns).astype(np.float32)


def pad_to_image(pad: np.ndarray, stamp, frame_id: str) -> Image:
    pad = np.ascontiguousarray(pad, dtype="<f4")
    msg = Image()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height, msg.width = (int(n) for n in pad.shape)
    msg.encoding = "32FC1"
    msg.is_bigendian = 0
    msg.step = 4 * int(pad.shape[1])
    msg.data = pad.tobytes()
    return msg


def wrench_to_array(msg: WrenchStamped) -> np.ndarray:
    f, t = msg.wrench.force, msg.wrench.torque
    return np.array([f.x, f.y, f.z, t.x, t.y, t.z], dtype=float)


def quat_to_R(x: float, y: float, z: float, w: float) -> np.ndarray:
    n = np.sqrt(x * x + y * y + z * z + w * w)
    if not np.isfinite(n) or n < 1e-9:
        raise ValueError("invalid quaternion")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def pose_to_R(pose: Pose) -> np.ndarray:
    q = pose.orientation
    return quat_to_R(q.x, q.y, q.z, q.w)


def _duration(t: float) -> Duration:
    s = int(np.floor(t))
    return Duration(sec=s, nanosec=int(round((t - s) * 1e9)) % 1_000_000_000)


def trajectory_to_msg(traj: Trajectory, rate: float = 50.0) -> JointTrajectory:
    """Down-sample a 1 kHz trajectory to ``rate`` Hz points (positions, velocities, accelerations)."""
    msg = JointTrajectory()
    msg.joint_names = list(traj.joint_names)
    n = len(traj.times)
    stride = max(1, int(round(1.0 / (rate * max(traj.times[1] - traj.times[0], 1e-9))))) if n > 1 else 1
    idx = list(range(0, n, stride))
    if idx[-1] != n - 1:
        idx.append(n - 1)
    for i in idx:
        pt = JointTrajectoryPoint()
        pt.positions = [float(v) for v in traj.positions[i]]
        pt.velocities = [float(v) for v in traj.velocities[i]]
        pt.accelerations = [float(v) for v in traj.accelerations[i]]
        pt.time_from_start = _duration(float(traj.times[i]) if n > 1 else 0.05)
        msg.points.append(pt)
    return msg


def msg_to_trajectory(msg: JointTrajectory, joint_names, q_now: np.ndarray, dt: float = 0.001) -> Trajectory:
    """A received JointTrajectory as a sampled trajectory over ``joint_names`` starting at q_now
    (joints the message does not name keep their current value). Linear between points."""
    names = list(joint_names)
    index = {n: i for i, n in enumerate(msg.joint_names)}
    t = [0.0]
    q = [np.asarray(q_now, dtype=float)]
    for pt in msg.points:
        if len(pt.positions) != len(msg.joint_names):
            raise ValueError("trajectory point has the wrong number of positions")
        qq = q[0].copy()
        for j, n in enumerate(names):
            if n in index:
                qq[j] = pt.positions[index[n]]
        tt = pt.time_from_start.sec + pt.time_from_start.nanosec * 1e-9
        if tt <= t[-1]:
            tt = t[-1] + dt
        t.append(tt)
        q.append(qq)
    t, q = np.array(t), np.array(q)
    ts = np.arange(0.0, t[-1] + dt / 2, dt)
    pos = np.stack([np.interp(ts, t, q[:, j]) for j in range(len(names))], axis=1)
    vel = np.gradient(pos, dt, axis=0) if len(ts) > 1 else np.zeros_like(pos)
    return Trajectory(tuple(names), ts, pos, vel, np.zeros_like(pos))
