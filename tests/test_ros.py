"""ROS 2 end to end: the simulator node and the skill node as separate processes (the skill on the
simulator's /clock), on an isolated domain with localhost-only discovery, driven from this test's
own node through the PlaceByTouch action, the Trigger services and the CLI client."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

rclpy = pytest.importorskip("rclpy")
interfaces = pytest.importorskip("place_by_touch_interfaces.action", reason="run `make interfaces`")
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from sensor_msgs.msg import Image, JointState  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402

from place_skill.errors import FailureCode  # noqa: E402

PlaceByTouch = interfaces.PlaceByTouch
pytestmark = [pytest.mark.ros, pytest.mark.slow]
DOMAIN = str(40 + os.getpid() % 150)
SKILL, SIM = "/place_by_touch_skill", "/place_by_touch_sim"
CLI = [sys.executable, "-m", "apps.cli", "ros"]
ENV = dict(os.environ, ROS_DOMAIN_ID=DOMAIN, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")


# Over ROS on this 2-core machine, with up to two simulators and two skills running, the contact
# stop lags by tens of ms of sim time: at the default 3 cm/s that pressed the table with 16-22 N
# (excessive_force, a safe stop) in some runs. The ROS tests descend at half the speed; the
# latency itself is measured in bench/bench_ros_latency.py.
SLOW_DESCENT = "descent_speed:=0.015"
STILL = 2e-5  # m: the torso counts as still within this of where it came to rest
HELD_BACK = 1e-4  # m: how far the torso may spring back up after a hold at its own position
SETTLE = 0.05  # s of sim time for the held torso to come to rest


def start(kind: str, *params: str, ns: str = "") -> subprocess.Popen:
    """A node; in namespace ``ns`` it gets its own clock topic (one simulated clock per robot)."""
    args = [*CLI, kind, "--ros-args", *[x for p in params for x in ("-p", p)]]
    if ns:
        args += ["-r", f"__ns:={ns}", "-r", f"/clock:={ns}/clock"]
    return subprocess.Popen(args, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def stop(*procs: subprocess.Popen, sig=signal.SIGINT) -> list[int]:
    for p in procs:
        if p.poll() is None:
            p.send_signal(sig)
    codes = []
    for p in procs:
        try:
            codes.append(p.wait(timeout=15))
        except subprocess.TimeoutExpired:  # show where it hangs (the node dumps its stacks on SIGUSR1)
            p.send_signal(signal.SIGUSR1)
            time.sleep(2.0)
            p.kill()
            out, _ = p.communicate()
            print(f"node {p.args[4:5]} did not exit within 15 s of {sig!r}; its output:\n{out}", file=sys.stderr)
            codes.append(-9)
    return codes


def wait_for(node, srv: str, timeout: float = 90.0) -> None:
    c = node.create_client(Trigger, srv)
    ok = c.wait_for_service(timeout_sec=timeout)
    node.destroy_client(c)
    assert ok, f"{srv} never came up"


def spin_for(node, seconds: float) -> None:
    t0 = time.time()
    while time.time() - t0 < seconds:
        rclpy.spin_once(node, timeout_sec=0.05)


@pytest.fixture(scope="module")
def ros_env():
    os.environ.update(ROS_DOMAIN_ID=DOMAIN, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    sim = start("sim", "object:=cylinder", "seed:=2", "theta_deg:=35.0")
    skill = start("skill", "use_sim_time:=true", SLOW_DESCENT)
    rclpy.init()
    node = rclpy.create_node("place_by_touch_test")
    wait_for(node, f"{SKILL}/start")
    wait_for(node, f"{SIM}/handover")
    client = ActionClient(node, PlaceByTouch, f"{SKILL}/place")
    assert client.wait_for_server(timeout_sec=30)
    yield node, client, (sim, skill)
    client.destroy()
    node.destroy_node()
    rclpy.shutdown()
    codes = stop(skill, sim)
    assert codes == [0, 0], (skill.stdout.read(), sim.stdout.read())


def call(node, srv_type, name, request, timeout=30.0):
    client = node.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=timeout), f"{name} not available"
    fut = client.call_async(request)
    rclpy.spin_until_future_complete(node, fut, timeout_sec=timeout)
    node.destroy_client(client)
    assert fut.done(), f"{name} did not answer"
    return fut.result()


def handover(node, ns: str = "") -> None:
    assert call(node, Trigger, f"{ns}{SIM}/handover", Trigger.Request()).success


def judge(node, ns: str = "") -> dict:
    return json.loads(call(node, Trigger, f"{ns}{SIM}/judge", Trigger.Request()).message)


def send_goal(node, client, goal, on_feedback=None, during=None, timeout=120.0):
    """(status, result, feedbacks). ``during(handle, feedback)`` runs on every feedback."""
    feedbacks = []

    def fb(msg):
        feedbacks.append(msg.feedback)
        if during is not None:
            during(handle_box[0], msg.feedback)

    handle_box = [None]
    fut = client.send_goal_async(goal, feedback_callback=fb)
    rclpy.spin_until_future_complete(node, fut, timeout_sec=20)
    handle = fut.result()
    assert handle is not None and handle.accepted
    handle_box[0] = handle
    res = handle.get_result_async()
    rclpy.spin_until_future_complete(node, res, timeout_sec=timeout)
    assert res.done(), "no result"
    return res.result().status, res.result().result, feedbacks


def double(name, value):
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))


def test_action_goal_feedback_in_every_phase_and_result(ros_env):
    node, client, _ = ros_env
    # Under the realistic pads a run can end in a safe, coded refusal (e.g. sensor_invalid for a
    # contact the pads do not confirm: 16 of 180 oracle trials in docs/results.md). This test is
    # about the interface, so such a run is answered ABORTED with its code and tried once more.
    for _ in range(2):
        handover(node)
        status, r, fbs = send_goal(node, client, PlaceByTouch.Goal())
        if r.success:
            break
        assert status == 6 and r.failure_code in {c.value for c in FailureCode}, (status, r.failure_code, r.failure_message)
    assert status == 4 and r.success, (r.failure_code, r.failure_message)  # SUCCEEDED
    phases = [f.phase for f in fbs]
    for p in ("estimate", "align", "lower", "release"):
        assert p in phases, phases
    assert phases.index("align") < phases.index("lower") < phases.index("release")
    assert any(f.estimated and 0 < f.confidence <= 1 for f in fbs)
    assert any(f.touched and f.contact_height > 0.5 for f in fbs)
    assert abs((r.placing_normal.x ** 2 + r.placing_normal.y ** 2 + r.placing_normal.z ** 2) - 1) < 1e-6
    assert set(r.phase_names) >= {"estimate", "align", "lower", "release"} and all(d >= 0 for d in r.phase_durations)
    for code in FailureCode:  # the action names every failure code the skill can report
        assert getattr(r, f"FAILURE_{code.name}") == code.value, code
    v = judge(node)
    assert v["upright"] and v["on_table"] and not v["touching_gripper"]
    assert v["max_table_force"] > 0.5, v  # the judge saw the table carry the ~1 N cylinder (8-30 N peaks measured)
    handover(node)
    assert judge(node)["max_table_force"] == 0.0  # a new hand-over, held in the air: the record starts afresh


def test_a_bad_goal_is_aborted_with_the_parameter_named_and_nothing_moves(ros_env):
    node, client, _ = ros_env
    status, r, _ = send_goal(node, client, PlaceByTouch.Goal(parameters=[double("descent_speed", 5.0)]))
    assert status == 6 and not r.success and r.failure_code == "bad_parameter" and "descent_speed" in r.failure_message
    status, r, _ = send_goal(node, client, PlaceByTouch.Goal(estimator="telepathy"))
    assert status == 6 and "unknown estimator" in r.failure_message
    status, r, _ = send_goal(node, client, PlaceByTouch.Goal(parameters=[double("force_limit", 3.0)]))
    assert status == 6 and "cannot be set per goal" in r.failure_message


def test_cancel_mid_descent_answers_canceled_and_stops_the_arm(ros_env):
    node, client, _ = ros_env
    handover(node)
    seen = {"q": [], "cancel_t": None, "cancel_sim": None}

    def on_joints(m):
        seen["q"].append((time.time(), m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, m.position[0]))

    node_sub = node.create_subscription(JointState, "joint_states", on_joints, qos_profile_sensor_data)
    box = {}

    def during(handle, fb):
        if fb.phase != "lower" or "cancel" in box:
            return
        box.setdefault("z0", seen["q"][-1][2])
        if box["z0"] - seen["q"][-1][2] > 0.003:  # descending for a while
            box["cancel"] = handle.cancel_goal_async()
            seen["cancel_t"], seen["cancel_sim"] = time.time(), seen["q"][-1][1]

    status, r, _ = send_goal(node, client, PlaceByTouch.Goal(), during=during)
    spin_for(node, 1.0)
    node.destroy_subscription(node_sub)
    assert status == 5 and r.failure_code == "preempted", (status, r.failure_code, r.failure_message)  # CANCELED
    after = [z for t, _, z in seen["q"] if t > seen["cancel_t"] + 0.3]
    assert after and max(after) - min(after) < 1e-3  # the torso stands still after the cancel
    # ... and stopped descending within 50 ms of simulated time of the cancel request (the joint
    # states' stamps, 10 ms apart). The stop is an empty trajectory (RosRobot.stop): the simulated
    # controller holds where it is when the command arrives, so the torso neither goes on down nor
    # moves back up to an older joint state (the one-point hold at the skill's newest state, which
    # lagged by up to four states on the loaded CI host, moved it back 1.2 mm: 2026-12-21).
    t_c = seen["cancel_sim"]
    states = [(ts, z) for _, ts, z in seen["q"]]
    z_c = next(z for ts, z in reversed(states) if ts <= t_c)  # the last state seen at the request
    before = [(ts, z) for ts, z in states if t_c - 0.2 <= ts <= t_c]
    speed = abs(before[-1][1] - before[0][1]) / (before[-1][0] - before[0][0])
    assert speed > 0.005  # was descending (m/s)
    lowest = min(z for ts, z in states if ts >= t_c)
    stopped_at = min(ts for ts, z in states if ts >= t_c and z <= lowest + STILL)  # no lower after this
    final = states[-1][1]
    last_moving = max(ts for ts, z in states if abs(z - final) > STILL)
    still_at = min(ts for ts, _z in states if ts > last_moving)  # first joint state at rest
    print(f"cancel: the torso stopped descending {1000 * (stopped_at - t_c):.0f} ms and was at rest "
          f"{1000 * (still_at - t_c):.0f} ms of sim time after the request (moved back {1000 * (final - lowest):.3f} mm)")
    assert stopped_at - t_c < 0.05, stopped_at - t_c
    assert final <= z_c + STILL, (final - z_c, speed)  # no higher than at the request
    assert final - lowest < HELD_BACK, final - lowest  # held where it stopped, not moved back up
    assert still_at - t_c < 0.05 + SETTLE, still_at - t_c
    assert not judge(node)["on_table"]  # cancelled in the air: still held


def test_trigger_services_start_busy_and_cancel(ros_env):
    node, _, _ = ros_env
    handover(node)
    assert call(node, Trigger, f"{SKILL}/start", Trigger.Request()).success
    busy = call(node, Trigger, f"{SKILL}/start", Trigger.Request())
    assert not busy.success and "busy" in busy.message
    assert call(node, Trigger, f"{SKILL}/cancel", Trigger.Request()).success
    assert not call(node, Trigger, f"{SKILL}/cancel", Trigger.Request()).success  # nothing left to cancel


def test_rejected_pad_images_are_named_on_diagnostics(ros_env):
    node, _, _ = ros_env
    assert call(node, SetBool, f"{SIM}/drop_tactile", SetBool.Request(data=True)).success
    diags = []
    sub = node.create_subscription(DiagnosticArray, "diagnostics", lambda m: diags.extend(m.status), 10)
    pub = node.create_publisher(Image, "tactile/left/image", qos_profile_sensor_data)
    bad = Image(height=8, width=8, encoding="32FC1", step=32, data=bytes(256))
    t0 = time.time()
    while time.time() - t0 < 3.0:
        pub.publish(bad)
        spin_for(node, 0.05)
    node.destroy_subscription(sub)
    node.destroy_publisher(pub)
    assert call(node, SetBool, f"{SIM}/drop_tactile", SetBool.Request(data=False)).success
    msgs = [d.message for d in diags if d.name.startswith("place_by_touch_skill")]
    assert any("pad image rejected" in m and "16x16" in m for m in msgs), msgs
    ages = {kv.key: kv.value for d in diags for kv in d.values}
    assert "age.joints" in ages


def test_the_skill_runs_on_the_simulators_clock(ros_env):
    node, _, _ = ros_env
    stamps = []
    sub = node.create_subscription(DiagnosticArray, "diagnostics", lambda m: stamps.append(m.header.stamp.sec), 10)
    spin_for(node, 2.5)
    node.destroy_subscription(sub)
    assert stamps and max(stamps) < 10_000  # sim seconds since start, not the wall clock's 1.7e9


def test_cli_client_places_and_calls_the_simulator(ros_env):
    node, _, _ = ros_env
    r = subprocess.run([*CLI, "sim-call", "handover", "--json"], env=ENV, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and json.loads(r.stdout)["success"], r.stderr
    r = subprocess.run([*CLI, "place", "--estimator", "mocap", "--json"], env=ENV, capture_output=True, text=True, timeout=180)
    out = json.loads(r.stdout)  # one object; exit 0 only for a success (a coded refusal is exit 1)
    if out["success"]:
        assert r.returncode == 0 and out["status"] == "succeeded", (r.stdout, r.stderr)
    else:  # a safe, coded refusal of the realistic pads (see the action test): reported as such
        assert r.returncode == 1 and out["status"] == "aborted" and out["failure_code"] in {c.value for c in FailureCode}, r.stdout
    assert "phase lower" in r.stderr
    r = subprocess.run([*CLI, "place", "--namespace", "/nobody", "--timeout", "3", "--json"], env=ENV,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and json.loads(r.stdout)["error"]["code"] == "unreachable"


def test_sigterm_mid_motion_with_stale_joints_sends_a_hold_and_exits_0(ros_env):
    """A skill on the wall clock next to a frozen simulator (SIGSTOP: every stream goes stale)."""
    node, _, _ = ros_env
    ns = "/frozen"
    sim = start("sim", "object:=cylinder", "seed:=4", "publish_clock:=false", ns=ns)
    skill = start("skill", "estimator:=mocap", ns=ns)
    try:
        wait_for(node, f"{ns}{SKILL}/start")
        wait_for(node, f"{ns}{SIM}/handover")
        holds = []
        sub = node.create_subscription(JointTrajectory, f"{ns}/arm_torso_controller/joint_trajectory",
                                       lambda m: holds.append((time.time(), len(m.points))), 10)
        spin_for(node, 1.5)
        assert call(node, Trigger, f"{ns}{SKILL}/start", Trigger.Request()).success
        t0 = time.time()
        while not holds and time.time() - t0 < 30:  # the alignment's trajectory: the arm is moving
            spin_for(node, 0.05)
        assert holds, "no trajectory was commanded"
        sim.send_signal(signal.SIGSTOP)
        spin_for(node, 0.5)  # joint states now stale
        t_term = time.time()
        skill.send_signal(signal.SIGTERM)
        code = skill.wait(timeout=15)
        spin_for(node, 0.5)
        node.destroy_subscription(sub)
        assert code == 0, skill.stdout.read()
        # a hold (a trajectory without points) after the motion began: from the signal, or (on a
        # loaded machine) from the dropout check that stopped the arm first when a stream arrived late
        t_motion = holds[0][0]
        assert any(t > t_motion and n == 0 for t, n in holds), (t_term, holds)
    finally:
        sim.send_signal(signal.SIGCONT)
        stop(skill, sim)


def test_two_namespaced_robots_do_not_see_each_other(ros_env):
    """Also: robot2's pads publish at half the tree's rate, and with tick_on_new_pads no tick reads
    a pad image twice."""
    node, _, _ = ros_env
    ns = "/robot2"
    sim = start("sim", "object:=cuboid", "seed:=1", "publish_rate:=50.0", ns=ns)
    skill = start("skill", "estimator:=mocap", "use_sim_time:=true", SLOW_DESCENT, "tree_rate:=100.0", "tick_on_new_pads:=true", ns=ns)
    diags = []
    sub = node.create_subscription(DiagnosticArray, f"{ns}/diagnostics", lambda m: diags.extend(m.status), 10)
    try:
        wait_for(node, f"{ns}{SKILL}/start")
        wait_for(node, f"{ns}{SIM}/handover")
        topics = dict(node.get_topic_names_and_types())
        for t in ("joint_states", "tactile/left/image", "wrist_ft", "arm_torso_controller/joint_trajectory", "diagnostics", "clock"):
            assert f"{ns}/{t}" in topics, t
        handover(node)  # the default robot gets a fresh object; robot2 places its own
        before = judge(node)
        client = ActionClient(node, PlaceByTouch, f"{ns}{SKILL}/place")
        assert client.wait_for_server(timeout_sec=30)
        status, r, _ = send_goal(node, client, PlaceByTouch.Goal())
        client.destroy()
        if r.success:
            assert status == 4 and judge(node, ns)["upright"] and judge(node, ns)["on_table"]
        else:  # a safe, coded refusal (see the action test); the isolation below is what counts
            assert status == 6 and r.failure_code in {c.value for c in FailureCode}, (r.failure_code, r.failure_message)
        after = judge(node)
        assert not after["on_table"] and abs(after["height_error"] - before["height_error"]) < 1e-3  # untouched
        spin_for(node, 2.5)  # a diagnostics message after the run (1 s of sim time)
        ticks = [{kv.key: kv.value for kv in d.values} for d in diags if d.name.startswith("place_by_touch_skill")]
        last = [t for t in ticks if "ticks" in t][-1]
        # without pacing ~11 % of the ticks re-read; with it only a tick after FRAME_WAIT without a new
        # pair may (a loaded host delays a pad message by that much now and then: 1 of 753 in CI)
        ticks, repeated, waited = (int(last[k]) for k in ("ticks", "ticks.repeated_pads", "ticks.after_wait"))
        assert ticks > 100 and repeated <= waited and repeated <= 0.02 * ticks, last
    finally:
        node.destroy_subscription(sub)
        assert stop(skill, sim) == [0, 0]


def test_a_skill_started_while_another_process_loads_the_cpu_places_without_a_sensor_failure(ros_env):
    """The start race: under a CPU burner on the other core, a freshly started simulator and skill
    (default parameters) come up and run a goal whose streams never fail. The 20-start version
    is bench/bench_ros_start.py."""
    node, _, _ = ros_env
    ns = "/robot3"
    burner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    sim = start("sim", "object:=cylinder", "seed:=4", "theta_deg:=20.0", ns=ns)
    skill = start("skill", "use_sim_time:=true", ns=ns)
    try:
        wait_for(node, f"{ns}{SKILL}/start")
        wait_for(node, f"{ns}{SIM}/handover")
        client = ActionClient(node, PlaceByTouch, f"{ns}{SKILL}/place")
        assert client.wait_for_server(timeout_sec=30)
        status, r, fbs = send_goal(node, client, PlaceByTouch.Goal())
        client.destroy()
        assert r.failure_code not in ("sensor_dropout", "sensor_invalid"), r.failure_message
        assert "lower" in [f.phase for f in fbs]  # it got as far as lowering
        assert (status == 4 and r.success) or (status == 6 and r.failure_code in {c.value for c in FailureCode})
    finally:
        burner.kill()
        burner.wait()
        assert stop(skill, sim) == [0, 0]
