"""Integration: the real subtree ticked in pybullet, judged by physics."""

from __future__ import annotations

import numpy as np
import py_trees
import pytest

from sim_harness.episode import run_episode
from sim_harness.faults import NoiseBurst, ObjectSlip, SensorDropout, StuckJoint
from sim_harness.scenario import InHandPose

pytestmark = pytest.mark.slow


def episode(lib, arm_poses, name, theta_deg, estimator, pose=0, **kw):
    py_trees.blackboard.Blackboard.clear()
    res, h = run_episode(None, lib[name], arm_poses[pose], InHandPose(np.radians(theta_deg), 0.004, -0.003), estimator=estimator, seed=3, **kw)
    h.world.close()
    return res


@pytest.mark.parametrize("name", ["cylinder", "cuboid"])
def test_objects_stand_upright_at_several_in_hand_angles_with_the_oracle(lib, arm_poses, name):
    for k, theta in enumerate((-55, 5, 60)):
        r = episode(lib, arm_poses, name, theta, "mocap", pose=k)
        assert r.success and not r.unsafe, (theta, r.failure_code, r.failure_message)
        assert r.verdict["tilt"] < 0.05 and r.angular_error < 0.06


FALSE_SUCCESS = pytest.mark.xfail(strict=True, reason=(
    "known defect of the open loop (issue 11, docs/safety.md): without the error head the estimate is "
    "0.60 rad off, the cuboid tips over in the plane of the pads after release, and neither the re-touch "
    "width nor the re-estimate sees it"))


@pytest.mark.parametrize("name, theta, pose", [
    ("cylinder", -55, 0), ("cylinder", 5, 1), ("cylinder", 60, 2),
    ("cuboid", -55, 0), ("cuboid", 5, 1), ("cuboid", 60, 2),
])
def test_the_tactile_skill_places_or_fails_safely(lib, arm_poses, name, theta, pose):
    """Realistic pads: the estimate is ~0.1 rad off on average (Table I), so an episode may fail,
    but only with a code and never unsafely (a drop, a crush, or SUCCESS on a fallen object)."""
    r = episode(lib, arm_poses, name, theta, "tactile", pose=pose)
    assert not r.unsafe, (r.unsafe, r.failure_code, r.failure_message)
    if r.success:  # a refused estimate's error says nothing of a probe's placement
        assert r.verdict["tilt"] < 0.05 and (r.strategy == "probe" or r.angular_error < 0.3), r
    else:
        assert r.failure_code, r


def test_the_error_head_refuses_the_estimate_that_would_tip_the_cuboid(lib, arm_poses):
    r = episode(lib, arm_poses, "cuboid", 60, "tactile", pose=2, probe_on_low_confidence=False)
    assert r.failure_code == "low_confidence" and "off by more than" in r.failure_message and not r.unsafe


@pytest.mark.parametrize("verify", [pytest.param(False, marks=FALSE_SUCCESS), True])
def test_without_the_error_head_only_verify_saves_the_cuboid_from_its_in_plane_fall(lib, arm_poses, verify):
    """The estimate the error head refuses, accepted: 0.60 rad off. The open loop releases the
    cuboid on an edge (a false success); verify (the default) measures the tilt at the contact and
    lays the face flat."""
    r = episode(lib, arm_poses, "cuboid", 60, "tactile", pose=2, estimator_kwargs={"tactile": {"max_error_probability": 1.0}},
                verify_contact=verify)
    assert not r.unsafe, (r.unsafe, r.failure_code, r.failure_message)
    assert r.success and r.verdict["tilt"] < 0.05 and r.angular_error > 0.5
    assert r.contact_tilts and abs(abs(r.contact_tilts[0]) - r.angular_error) < 0.05


def test_a_probed_box_with_a_finger_still_on_its_side_is_no_success():
    """Cheez-It, probing trial 14 of the evaluation (seed 0): the box stands after the release, but
    the 10 cm retreat leaves the fingers beside the 21 cm box and one rubs its side. SUCCESS was
    reported (an unsafe outcome); the retreat now stops on the push, ``gripper_not_clear``."""
    from sim_harness.evaluation.protocol import TrialSetup, run_trial

    py_trees.blackboard.Blackboard.clear()
    row = run_trial(("cheez_it", "tactile", 14, 0, TrialSetup(config={"probe_on_low_confidence": True})))
    assert row["error"] is None, row["error"]
    assert not row["unsafe"], (row["unsafe"], row["failure_code"], row["failure_message"])
    assert row["strategy"] == "probe"
    if not row["success"]:
        assert row["failure_code"], row


@pytest.mark.parametrize("name", ["cylinder", "cuboid"])
def test_the_tactile_skill_places_a_typical_hand_over_upright(lib, arm_poses, name):
    r = episode(lib, arm_poses, name, 5, "tactile", pose=1)
    assert r.success and not r.unsafe, (r.failure_code, r.failure_message)
    assert r.verdict["tilt"] < 0.05 and r.angular_error < 0.2


@pytest.mark.parametrize("verify", [False, True])
def test_a_short_object_held_deep_in_the_hand_is_never_dropped(lib, arm_poses, verify):
    """The lipstick of evaluation trial 2 (seed 0): the fingertips reach the table 17 mm before the
    object does and the wrist's support check passes on their press. Open loop: the loose grip lets
    the object start to fall in the fingers; the release re-grips it and refuses (before the loose
    grip: opened, re-closed too late, a 17 mm drop). With verify (the default) the pivot about the
    fingertips finds no face either way and the turn back presses them: held before the release."""
    from place_skill.robot_profile import load_robot_profile
    from sim_harness.evaluation.protocol import trial_plan

    plan = trial_plan(lib["lipstick"], 2, 0, load_robot_profile("tiago").gripper.palm_clearance)
    py_trees.blackboard.Blackboard.clear()
    r, h = run_episode(None, lib["lipstick"], arm_poses[plan["arm_pose"]], plan["in_hand"], estimator="mocap",
                       seed=plan["episode_seed"], verify_contact=verify)
    h.world.close()
    if verify:
        assert r.failure_code in ("tilt_uncorrected", "not_supported"), (r.failure_code, r.failure_message)
    else:
        assert r.failure_code == "not_supported" and "fingers" in r.failure_message, (r.failure_code, r.failure_message)
    assert not r.unsafe and r.verdict["touching_gripper"], r.verdict  # held, not dropped


def test_same_seed_same_episode(lib, arm_poses):
    a = episode(lib, arm_poses, "cuboid", 30, "tactile")
    b = episode(lib, arm_poses, "cuboid", 30, "tactile")
    assert (a.success, a.angular_error, a.contact_height, a.phase_times) == (b.success, b.angular_error, b.contact_height, b.phase_times)


def test_sensor_dropout_mid_descent_fails_safely(lib, arm_poses):
    seen = {"lower": 0}

    def drop_mid_descent(h, k):
        tip = h.root.tip()
        if tip is not None and tip.name == "LowerUntilContact":
            seen["lower"] += 1
            if seen["lower"] == 40:  # 0.4 s into the descent: calibrated, still in the air
                SensorDropout(start=0.0).apply(h)

    r = episode(lib, arm_poses, "cylinder", 20, "mocap", on_tick=[drop_mid_descent])
    assert seen["lower"] >= 40
    assert not r.success and r.failure_code == "sensor_dropout" and r.tree_status == "FAILURE"
    assert "descent" in r.failure_message


def test_stuck_joint_during_alignment_fails(lib, arm_poses):
    r = episode(lib, arm_poses, "cylinder", 40, "mocap", faults=[StuckJoint(start=0.2, joint=4)])
    assert not r.success and r.failure_code in ("motion_failed", "timeout")


def test_noise_burst_at_estimation_is_refused_or_survived(lib, arm_poses):
    r = episode(lib, arm_poses, "cylinder", 20, "pca", faults=[NoiseBurst(start=0.0, duration=0.05, std=0.3)])
    # heavy noise: either the baseline refuses the image or its estimate is good enough to place
    assert r.success or r.failure_code in ("low_confidence", "invalid_input")


def test_object_slip_after_estimation_is_caught_by_physics(lib, arm_poses):
    r = episode(lib, arm_poses, "cuboid", 0, "mocap", faults=[ObjectSlip(start=0.5, angle=0.6)])
    assert not r.success and r.failure_code and not r.unsafe  # coded, and never a false success


def test_a_slip_is_injected_only_into_a_held_object(lib, arm_poses):
    """The fault campaign's slip turns the object in the hand; while the open hand waits for the
    released object to stay, there is nothing to slip: the fault is skipped, not a push."""
    py_trees.blackboard.Blackboard.clear()
    pose = InHandPose(np.radians(5), 0.004, -0.003)
    res, h = run_episode(None, lib["cylinder"], arm_poses[0], pose, estimator="mocap", seed=3,
                         faults=[ObjectSlip(start=1.2, phase="release", angle=0.4)])
    h.world.close()
    assert h.injected == [False] and res.success and not res.unsafe, (res.failure_code, res.failure_message)
    py_trees.blackboard.Blackboard.clear()
    res, h = run_episode(None, lib["cylinder"], arm_poses[0], pose, estimator="mocap", seed=3,
                         faults=[ObjectSlip(start=0.1, phase="align", angle=0.4)])
    h.world.close()
    assert h.injected == [True] and not res.unsafe, (res.failure_code, res.failure_message)
    assert res.success or res.failure_code == "object_slipped"  # re-estimated after the alignment, or refused
    py_trees.blackboard.Blackboard.clear()
    res, h = run_episode(None, lib["cylinder"], arm_poses[0], pose, estimator="mocap", seed=3,
                         faults=[ObjectSlip(start=0.1, phase="lower", angle=0.4)])
    h.world.close()  # a slip while lowering: stopped in the air, still held (it used to be released tilted)
    assert h.injected == [True] and res.failure_code == "object_slipped" and not res.unsafe, (res.failure_code, res.unsafe)
    assert res.verdict["touching_gripper"] and not res.verdict["on_table"]


def test_example_task_tree_runs_end_to_end(lib, arm_poses):
    from trees.examples import create_handover_place_task

    res = episode(lib, arm_poses, "cylinder", 25, "tactile", namespace="/task/place",
                  build_tree=lambda robot: create_handover_place_task("/task/place", "tactile"))
    assert res.tree_status == "SUCCESS" and res.success, res.failure_message


def test_panda_places_with_a_cartesian_descent(lib):
    from place_skill.robot_profile import load_robot_profile
    from sim_harness.scenario import evaluation_arm_poses

    panda = load_robot_profile("panda")
    poses = evaluation_arm_poses(panda)
    for name in ("cylinder", "cuboid"):
        py_trees.blackboard.Blackboard.clear()
        res, h = run_episode(None, lib[name], poses[0], InHandPose(np.radians(20), 0.004, -0.003), estimator="tactile",
                             seed=5, robot="panda")
        h.world.close()
        assert res.success and not res.unsafe, (name, res.failure_code, res.failure_message)


def test_verify_corrects_an_estimate_turned_by_0_3_rad(lib, arm_poses, tiago):
    """Evaluation trial cylinder 2 with its estimate turned by -0.3 rad about y_G: the open loop
    cannot place it; verify first turns G's side down, the wrong way here, stops before the palm
    reaches the table (it touched at 16.6 deg and was read as the landing before 2026-12-20,
    afternoon), turns the other way and measures the tilt the estimate was off by."""
    from sim_harness.evaluation.protocol import trial_fingers, trial_plan

    plan = trial_plan(lib["cylinder"], 2, 0, tiago.gripper.palm_clearance, trial_fingers(tiago))
    out = {}
    for verify in (False, True):
        py_trees.blackboard.Blackboard.clear()
        res, h = run_episode(None, lib["cylinder"], arm_poses[plan["arm_pose"]], plan["in_hand"], estimator="tactile",
                             seed=plan["episode_seed"], perturb_estimate=-0.3, verify_contact=verify)
        h.world.close()
        out[verify] = res
    assert not out[False].success and not out[True].unsafe
    r = out[True]
    assert r.success, (r.failure_code, r.failure_message)
    assert r.contact_tilts and abs(r.contact_tilts[0] - r.angular_error) < 0.05 and r.verdict["tilt"] < 0.05
