"""ROS 2 end to end: the simulator node and the skill node as separate processes, on an isolated
domain with localhost-only discovery, driven from this test's own node."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

rclpy = pytest.importorskip("rclpy")
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]
DOMAIN = str(40 + os.getpid() % 150)
SKILL = "/place_by_touch_skill"
SIM = "/place_by_touch_sim"


@pytest.fixture(scope="module")
def ros_env():
    env = dict(os.environ, ROS_DOMAIN_ID=DOMAIN, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    os.environ.update(ROS_DOMAIN_ID=DOMAIN, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    cli = [sys.executable, "-m", "place_skill.cli", "ros"]
    sim = subprocess.Popen([*cli, "sim", "-p", "object:=cylinder", "-p", "seed:=2", "-p", "theta_deg:=35.0"], env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    skill = subprocess.Popen([*cli, "skill", "-p", "topics.ground_truth:=/sim/placing_frame_truth"], env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    rclpy.init()
    node = rclpy.create_node("place_by_touch_test")
    results: list[dict] = []
    qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(String, f"{SKILL}/result", lambda m: results.append(json.loads(m.data)), qos)
    for srv in (f"{SKILL}/start", f"{SIM}/handover"):  # both nodes up, then let the streams flow
        c = node.create_client(Trigger, srv)
        assert c.wait_for_service(timeout_sec=60), f"{srv} never came up"
        node.destroy_client(c)
    t0 = time.time()
    while time.time() - t0 < 1.5:
        rclpy.spin_once(node, timeout_sec=0.1)
    yield node, results, (sim, skill)
    node.destroy_node()
    rclpy.shutdown()
    for p in (skill, sim):
        p.send_signal(signal.SIGINT)
    for p in (skill, sim):
        try:
            p.wait(timeout=15)
        except subprocess.TimeoutExpired:
            p.kill()
    for p in (skill, sim):
        assert p.returncode == 0, p.stdout.read()


def call(node, srv_type, name, request, timeout=20.0):
    client = node.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=timeout), f"{name} not available"
    fut = client.call_async(request)
    rclpy.spin_until_future_complete(node, fut, timeout_sec=timeout)
    node.destroy_client(client)
    assert fut.done(), f"{name} did not answer"
    return fut.result()


def set_param(node, name, value):
    p = Parameter(name=name)
    if isinstance(value, str):
        p.value = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
    else:
        p.value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(value))
    return call(node, SetParameters, f"{SKILL}/set_parameters", SetParameters.Request(parameters=[p])).results[0]


def handover(node):
    """New hand-over in the simulator, then let the sensor streams resume (the service blocks the
    simulator for ~0.6 s, longer than the skill's 0.1 s staleness limit)."""
    assert call(node, Trigger, f"{SIM}/handover", Trigger.Request()).success
    t0 = time.time()
    while time.time() - t0 < 1.0:
        rclpy.spin_once(node, timeout_sec=0.1)


def run_once(node, results, during=None, timeout=90.0) -> dict:
    n0 = len(results)
    r = call(node, Trigger, f"{SKILL}/start", Trigger.Request())
    assert r.success, r.message
    busy = call(node, Trigger, f"{SKILL}/start", Trigger.Request())
    assert not busy.success and "busy" in busy.message, f"not busy: the run already ended: {results[n0:]}"
    t0 = time.time()
    while len(results) <= n0 and time.time() - t0 < timeout:
        rclpy.spin_once(node, timeout_sec=0.2)
        if during is not None and during(time.time() - t0):
            during = None
    assert len(results) > n0, "no result published"
    return results[-1]


def test_place_end_to_end_then_with_another_estimator(ros_env):
    node, results, _ = ros_env
    res = run_once(node, results)
    assert res["tree_status"] == "SUCCESS" and res["success"], res
    assert res["angular_error"] is not None and res["angular_error"] < 0.1
    verdict = call(node, Trigger, f"{SIM}/judge", Trigger.Request())
    assert verdict.success, verdict.message
    # change the estimator at run time and place a new hand-over
    assert set_param(node, "estimator", "pca").successful
    handover(node)
    res = run_once(node, results)
    assert res["estimator"] == "pca" and res["success"], res
    assert call(node, Trigger, f"{SIM}/judge", Trigger.Request()).success


def test_bad_parameters_are_refused(ros_env):
    node, _, _ = ros_env
    r = set_param(node, "estimator", "crystal_ball")
    assert not r.successful and "unknown estimator" in r.reason
    r = set_param(node, "descent_speed", 3.0)
    assert not r.successful


def test_sensor_stream_lost_mid_run_fails_safely(ros_env):
    node, results, _ = ros_env
    assert set_param(node, "estimator", "tactile").successful
    handover(node)

    def drop(elapsed):
        if elapsed > 3.0:  # the alignment is under way
            call(node, SetBool, f"{SIM}/drop_tactile", SetBool.Request(data=True))
            return True
        return False

    res = run_once(node, results, during=drop)
    call(node, SetBool, f"{SIM}/drop_tactile", SetBool.Request(data=False))
    assert res["tree_status"] == "FAILURE" and res["failure_code"] == "sensor_dropout", res
    assert "tactile" in res["failure_message"]
