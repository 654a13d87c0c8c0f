"""End-to-end latency in the ROS 2 skill node from a tactile message's arrival to the estimate on
the blackboard (tree ticked by the node's 100 Hz timer, as in production). A publisher node in the
same process streams joint states and both pads at 500 Hz; domain isolated, localhost only.

    .venv/bin/python bench/bench_ros_latency.py [runs]
"""

from __future__ import annotations

import os
import sys
import threading
import time

os.environ.setdefault("ROS_DOMAIN_ID", "93")
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

import numpy as np  # noqa: E402
import py_trees  # noqa: E402
import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import Image, JointState  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
from fakes import Q_PLACE, line_image  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from apps.ros_skill import PlaceSkillNode  # noqa: E402
from place_skill.robot_profile import load_robot_profile  # noqa: E402
from place_skill.ros.conversions import pad_to_image  # noqa: E402

ARM_JOINTS = load_robot_profile("tiago").joints


def main(runs: int = 30) -> None:
    rclpy.init()
    skill = PlaceSkillNode()  # in this process: its tick timer and the publisher share one executor
    skill.set_parameters([rclpy.parameter.Parameter("estimator", value="tactile")])
    pub_node = rclpy.create_node("latency_publisher")
    pj = pub_node.create_publisher(JointState, "/joint_states", qos_profile_sensor_data)
    pl = pub_node.create_publisher(Image, "/tactile/left/image", qos_profile_sensor_data)
    pr = pub_node.create_publisher(Image, "/tactile/right/image", qos_profile_sensor_data)
    img = line_image(0.4)

    def publish():
        stamp = pub_node.get_clock().now().to_msg()
        js = JointState(name=list(ARM_JOINTS), position=[float(v) for v in Q_PLACE])
        js.header.stamp = stamp
        pj.publish(js)
        pl.publish(pad_to_image(img[0], stamp, "l"))
        pr.publish(pad_to_image(img[1], stamp, "r"))

    pub_node.create_timer(0.002, publish)
    ex = SingleThreadedExecutor()
    ex.add_node(skill)
    ex.add_node(pub_node)
    th = threading.Thread(target=ex.spin, daemon=True)
    th.start()
    time.sleep(1.0)
    bb = py_trees.blackboard.Blackboard
    lat, failed = [], 0
    for _ in range(runs):
        skill._on_start(Trigger.Request(), Trigger.Response())
        t0 = time.time()
        res = None
        while time.time() - t0 < 5:
            res = bb.get("/place_by_touch/result") if bb.exists("/place_by_touch/result") else None
            res = res.to_dict() if res is not None else None
            if res and res.get("estimated_at") is not None:
                break
            time.sleep(0.0005)
        if not res or res.get("estimated_at") is None:
            failed += 1
        else:  # estimate written minus the arrival of the (older) pad image it was computed from
            lat.append(res["estimated_at"] - skill.robot.last_tactile_arrival)
        skill.cancel("bench: next run")
        time.sleep(0.05)
    lat = np.array(lat) * 1e3
    print(f"tactile arrival -> estimate on the blackboard over {runs} runs: median {np.median(lat):.2f} ms  "
          f"p95 {np.percentile(lat, 95):.2f} ms  max {lat.max():.2f} ms (tree at 100 Hz, sensors at 500 Hz); {failed} runs without an estimate")
    ex.shutdown()  # stop the spinning thread before the nodes and the context go (a callback
    th.join(timeout=5.0)  # still running at rclpy.shutdown printed a thread traceback, 1 run in ~5)
    pub_node.destroy_node()
    skill.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 30)
