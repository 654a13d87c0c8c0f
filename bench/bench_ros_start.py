"""Start race under load: the simulator and the skill node (default parameters, use_sim_time) as
processes, plus a CPU burner; N times: hand-over, then a PlaceByTouch goal right away. Prints how
many runs got past the start (no sensor_dropout before the first motion), how many placed the
object upright (the simulator's judge), the failure codes, and the first goal's wall time and
alignment phase (robot clock: planning included) against the later ones'. Every hand-over has the
simulator's same seed, so the runs are the same episode: the first differs only by being first.

    .venv/bin/python bench/bench_ros_start.py [runs] [--no-load]
"""

from __future__ import annotations

import collections
import json
import multiprocessing as mp
import os
import statistics
import subprocess
import sys
import time

os.environ.setdefault("ROS_DOMAIN_ID", "94")
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

import rclpy  # noqa: E402
from place_by_touch_interfaces.action import PlaceByTouch  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

CLI = [sys.executable, "-m", "apps.cli", "ros"]


def burn(stop) -> None:
    x = 0
    while not stop.is_set():
        x = (x * 31 + 7) % 1_000_003


def call(node, name: str, timeout: float = 60.0):
    c = node.create_client(Trigger, name)
    assert c.wait_for_service(timeout_sec=timeout), name
    f = c.call_async(Trigger.Request())
    rclpy.spin_until_future_complete(node, f, timeout_sec=timeout)
    node.destroy_client(c)
    return f.result()


def main(runs: int, load: bool) -> None:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    sim = subprocess.Popen([*CLI, "sim", "--ros-args", "-p", "object:=cylinder"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    skill = subprocess.Popen([*CLI, "skill", "--ros-args", "-p", "use_sim_time:=true"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    stop = mp.Event()
    burner = mp.Process(target=burn, args=(stop,), daemon=True) if load else None
    rclpy.init()
    node = rclpy.create_node("bench_ros_start")
    try:
        client = ActionClient(node, PlaceByTouch, "/place_by_touch_skill/place")
        assert client.wait_for_server(timeout_sec=90)
        if burner is not None:
            burner.start()
        codes, started, upright, walls, aligns = collections.Counter(), 0, 0, [], []
        for k in range(runs):
            assert call(node, "/place_by_touch_sim/handover").success
            t_goal = time.perf_counter()
            f = client.send_goal_async(PlaceByTouch.Goal())
            rclpy.spin_until_future_complete(node, f, timeout_sec=20)
            res = f.result().get_result_async()
            rclpy.spin_until_future_complete(node, res, timeout_sec=120)
            r = res.result().result
            walls.append(time.perf_counter() - t_goal)
            full = json.loads(r.result_json or "{}")
            a = full.get("phase_times", {}).get("align")
            aligns.append(a[1] - a[0] if a else float("nan"))
            codes[r.failure_code or "success"] += 1
            early = r.failure_code in ("sensor_dropout", "sensor_invalid") and r.failed_phase == "estimate"
            started += not early
            v = json.loads(call(node, "/place_by_touch_sim/judge").message)
            upright += bool(r.success and v.get("upright") and v.get("on_table"))
            print(f"run {k}: {r.failure_code or 'success'} {r.failure_message[:90]}", file=sys.stderr, flush=True)
        print(f"{runs} runs{' with a CPU burner' if load else ''}: {started} started without a sensor failure, "
              f"{upright} placed upright (judged); outcomes {dict(codes)}")
        if runs > 1:
            print(f"first goal: {walls[0]:.2f} s wall, align {aligns[0]:.2f} s; later goals (median): "
                  f"{statistics.median(walls[1:]):.2f} s wall, align {statistics.median(aligns[1:]):.2f} s; "
                  f"first/later wall {walls[0] / statistics.median(walls[1:]):.2f}")
    finally:
        stop.set()
        node.destroy_node()
        rclpy.shutdown()
        for p in (skill, sim):
            p.send_signal(2)
        for p in (skill, sim):
            p.wait(timeout=20)


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    main(int(args[0]) if args else 20, "--no-load" not in sys.argv)
