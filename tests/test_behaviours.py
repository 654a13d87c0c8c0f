"""Behaviour tests with a fake robot, ticked by hand."""

from __future__ import annotations

import numpy as np
import py_trees
import pytest
from fakes import FakeRobot, line_image, tick_into_descent, tick_until_done
from py_trees.common import Status

from motion.errors import IKNotConvergedError
from place_skill.contact import ContactConfig, ContactDetector
from place_skill.executor import InlineExecutor
from trees import create_place_by_touch

NS = "/place_by_touch"
BB = py_trees.blackboard.Blackboard


def build(robot, **cfg):
    cfg.setdefault("estimator", "pca")
    root = create_place_by_touch(namespace=NS, **cfg)
    py_trees.trees.setup(root, robot=robot, executor=InlineExecutor())
    return root


def error():
    return BB.get(f"{NS}/error")


def result():
    return BB.get(f"{NS}/result")


def test_full_success_path():
    robot = FakeRobot(theta=0.5, contact_torso=0.22)
    root = build(robot)
    assert tick_until_done(root, robot) is Status.SUCCESS
    r = result()
    assert r["success"] and r["failure_code"] is None
    assert r["angular_error"] < 0.05
    assert r["contact_height"] is not None
    assert set(r["phase_times"]) == {"estimate", "align", "lower", "release"}
    assert len(robot.executed) == 4  # align, descent, unload, retreat
    unload = robot.executed[2]
    assert unload.positions[-1, 0] > unload.positions[0, 0]  # the unload moves up
    assert robot.opened_at is not None and robot.stops >= 2  # stopped at contact and once unloaded
    # after the alignment the estimated placing normal points up
    est = BB.get(f"{NS}/estimate")
    R_WG = robot.kinematics.tcp_pose(robot.q)[:3, :3]
    assert (R_WG @ est.z_p_G)[2] > np.cos(0.05)
    assert BB.get(f"{NS}/contact")["tcp_height"] < BB.get(f"{NS}/correction")["duration"] + 10


@pytest.mark.parametrize(
    "image, code",
    [
        (np.full((2, 16, 16), np.nan, np.float32), "invalid_input"),
        (np.zeros((2, 16, 16), np.float32), "no_contact"),
        (np.full((2, 16, 16), 0.3, np.float32), "low_confidence"),
        (line_image(0.3) * 3, "invalid_input"),
    ],
)
def test_estimation_failures_do_not_move_the_robot(image, code):
    robot = FakeRobot()
    robot.image = image
    root = build(robot)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error()["code"] == code and error()["phase"] == "estimate" and error()["message"]
    assert result()["failure_code"] == code and not result()["success"]
    assert robot.executed == []


def test_infeasible_alignment_fails_before_motion():
    robot = FakeRobot()
    R_WG = robot.kinematics.tcp_pose(robot.q)[:3, :3]
    robot.mocap_value = R_WG  # placing normal = +z_G: the object would end above the wrist
    root = build(robot, estimator="mocap")
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error()["code"] == "infeasible_alignment" and robot.executed == []


def test_ik_failure_is_reported(monkeypatch):
    import place_skill.behaviours as b

    def boom(*a, **k):
        raise IKNotConvergedError("no seed converged", 0.4)

    monkeypatch.setattr(b, "plan_alignment", boom)
    robot = FakeRobot()
    root = build(robot)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error()["code"] == "ik_failed" and "0.4" in error()["message"] and robot.executed == []


def test_no_table_contact_within_max_travel_stops():
    robot = FakeRobot(contact_torso=None)
    root = build(robot, max_travel=0.05)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error()["code"] == "no_table_contact" and error()["phase"] == "lower"
    assert robot.stops >= 1 and robot.opened_at is None  # never released the object


def test_timeout_fails_and_stops_the_motion():
    robot = FakeRobot(contact_torso=None)
    root = build(robot, lower_timeout=0.5, descent_speed=0.01)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error()["code"] == "timeout" and result()["failure_code"] == "timeout"
    assert robot.stops >= 1 and robot.traj is None


def test_preemption_mid_descent_stops_the_motion():
    robot = FakeRobot(contact_torso=None)
    root = build(robot)
    assert tick_into_descent(root, robot, 0.5)
    assert robot.state.value == "running"
    stops = robot.stops
    root.stop(Status.INVALID)
    assert robot.stops == stops + 1 and robot.state.value == "stopped"


def test_sensor_dropout_during_descent():
    robot = FakeRobot(contact_torso=None)
    root = build(robot)
    assert tick_into_descent(root, robot)
    robot.tactile_on = False
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error()["code"] == "sensor_dropout" and robot.stops >= 1


def test_estimator_parameter_switches_the_estimator():
    robot = FakeRobot(theta=0.5, contact_torso=0.22)
    root = build(robot, estimator="pca")
    BB.set(f"{NS}/estimator", "hough")
    assert tick_until_done(root, robot) is Status.SUCCESS
    assert BB.get(f"{NS}/estimate").estimator == "hough" and result()["estimator"] == "hough"


def test_unknown_estimator_fails_before_any_motion():
    with pytest.raises(ValueError, match="unknown estimator 'crystal_ball'"):
        create_place_by_touch(estimator="crystal_ball")
    robot = FakeRobot()
    root = build(robot)
    BB.set(f"{NS}/estimator", "crystal_ball")
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error()["code"] == "unknown_estimator" and "available" in error()["message"]
    assert robot.executed == []


def test_bad_parameter_on_the_blackboard_fails_the_phase():
    robot = FakeRobot(contact_torso=0.22)
    root = build(robot)
    BB.set(f"{NS}/descent_speed", 2.0)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error()["code"] == "bad_parameter" and "descent_speed" in error()["message"]


def test_namespace_remap_and_embedding():
    robot = FakeRobot(theta=0.2, contact_torso=0.22)
    sub = create_place_by_touch(name="Place", namespace="/task/place", estimator="pca")
    root = py_trees.composites.Sequence("Task", memory=True, children=[sub])
    py_trees.trees.setup(root, robot=robot, executor=InlineExecutor())
    assert tick_until_done(root, robot) is Status.SUCCESS
    assert BB.get("/task/place/result")["success"] and not BB.exists(f"{NS}/result")


def test_exceptions_never_escape_into_the_tree(monkeypatch):
    import place_skill.behaviours as b

    monkeypatch.setattr(b, "descent_plan", lambda *a, **k: 1 / 0)
    robot = FakeRobot()
    root = build(robot)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error()["code"] == "internal_error" and "ZeroDivisionError" in error()["message"]


def test_tree_builds_and_renders_without_robot_or_ros(tmp_path):
    from trees.render import render_tree

    root = create_place_by_touch()
    paths = render_tree(root, tmp_path, "pbt")
    assert any(p.endswith((".dot", ".png")) for p in paths.values())
    names = [n.name for n in root.iterate()]
    assert names.index("EstimatePlacingNormal") < names.index("AlignObject") < names.index("LowerUntilContact") < names.index("ReleaseAndRetract")
    assert root.memory


def test_contact_detector_no_false_contact_in_free_air_and_fires_on_contact():
    from sim_harness.tactile import SensorConfig, SensorModel

    sensor = SensorModel(SensorConfig(), seed=11)
    base = np.zeros((2, 16, 16))
    base[:, :, 6:10] = 0.15 * 1.5  # a band at 0.15 full scale
    det = ContactDetector(ContactConfig())
    for _ in range(20000):  # 20 s at 1 kHz of free-air descent
        assert not det.update(sensor.read(base))
    fired = [det.update(sensor.read(base * 1.3)) for _ in range(5)]
    assert any(fired)
    # a slow creep of the grasp (0.01 per second) is tracked, not reported
    det = ContactDetector(ContactConfig())
    creep = [det.update(sensor.read(base * (1 + 0.2 * k / 1000)), k * 0.01) for k in range(1000)]
    assert not any(creep)
    with pytest.raises(ValueError):
        ContactConfig(threshold=0)


def test_pressure_drop_during_descent_fails_as_slip_and_stops():
    robot = FakeRobot(contact_torso=None)
    root = build(robot)
    assert tick_into_descent(root, robot, 0.5)  # calibrated, descending
    robot.image = np.clip(line_image(robot.theta) * 0.3, 0, 1)  # the pads lose most of their load
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error()["code"] == "object_slipped" and error()["phase"] == "lower"
    assert robot.stops >= 1 and robot.opened_at is None
