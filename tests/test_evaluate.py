"""The evaluation protocol: outputs, determinism, crash handling, user object files."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys

import pytest

from sim_harness.backends import LocalBackend
from sim_harness.evaluation.protocol import FIELDS, trial_plan
from sim_harness.evaluation.run import evaluate
from sim_harness.objects import select_objects

CLEARANCE = 0.114  # TIAGo's palm clearance (place_skill/robots/tiago.yaml)

pytestmark = pytest.mark.slow


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_two_trial_evaluation_writes_csv_and_report_and_is_deterministic(tmp_path, lib):
    objs = select_objects("cuboid")
    a = evaluate(objs, ["mocap", "pca"], trials=2, backend=LocalBackend(1), seed=5, out=tmp_path / "a", progress=False)
    rows = _rows(tmp_path / "a" / "trials.csv")
    assert list(rows[0]) == FIELDS and len(rows) == 4
    assert {r["method"] for r in rows} == {"mocap", "pca"}
    for r in rows:  # the judge's tilt for every judged trial; a success passed the re-touch's re-estimate
        assert r["final_tilt"] == "" or 0.0 <= float(r["final_tilt"]) <= math.pi
        if r["success"] == "True":
            assert float(r["final_tilt"]) < 0.15 and 0.0 <= float(r["stay_tilt"]) <= 0.7
    # every method met the same situations
    for t in ("0", "1"):
        same = [(r["arm_pose"], r["theta_deg"], r["axial"]) for r in rows if r["trial"] == t]
        assert len(set(same)) == 1
    report = (tmp_path / "a" / "report.md").read_text()
    assert "Table II" in report and "| mocap | ours |" in report and "paper" in report
    assert (tmp_path / "a" / "results.png").stat().st_size > 1000
    assert set(a["methods"]) == {"mocap", "pca"} and 0 <= a["methods"]["mocap"]["success_rate"] <= 1
    evaluate(objs, ["mocap", "pca"], trials=2, backend=LocalBackend(2), seed=5, out=tmp_path / "b", progress=False)
    strip = lambda rs: [{k: v for k, v in r.items() if k != "wall_time"} for r in rs]  # noqa: E731
    assert strip(rows) == strip(_rows(tmp_path / "b" / "trials.csv"))


def test_trial_plans_depend_on_seed_object_and_index_only(lib):
    a = trial_plan(lib["cylinder"], 3, 0, CLEARANCE)
    assert a == trial_plan(lib["cylinder"], 3, 0, CLEARANCE)
    assert a != trial_plan(lib["cylinder"], 3, 1, CLEARANCE)
    assert [trial_plan(lib["cylinder"], t, 0, CLEARANCE)["arm_pose"] for t in range(10)] == [0, 1, 2, 3, 4] * 2


def test_trials_hold_the_object_so_that_it_can_be_placed(lib):
    """The gripper's 80 mm fingers reach below a short object's face at most in-hand angles; a
    trial then slides the object towards the fingertips until its face reaches 5-15 mm beyond
    them. Trials whose object already reached beyond the fingers are unchanged."""
    from motion.description import finger_extent
    from sim_harness.scenario import placing_protrusion

    fingers = finger_extent()
    assert fingers == pytest.approx((-0.04, 0.04, -0.04, 0.04, 0.008))  # myrmex_gripper.xml's finger boxes
    moved = 0
    for name in ("cylinder", "tabasco", "lipstick"):
        for t in range(20):
            old, new = trial_plan(lib[name], t, 0, CLEARANCE), trial_plan(lib[name], t, 0, CLEARANCE, fingers)
            before = placing_protrusion(lib[name], old["in_hand"], fingers)
            after = placing_protrusion(lib[name], new["in_hand"], fingers)
            if before >= 0:
                assert new == old
            else:
                moved += 1
                assert 0.005 - 1e-6 <= after <= 0.015 + 1e-6 and new["in_hand"].axial < old["in_hand"].axial
                assert new["in_hand"].theta == old["in_hand"].theta and new["arm_pose"] == old["arm_pose"]
    assert moved >= 20  # the lipstick (8 cm) meets the table with its fingertips first in 19 of 20 sampled poses


def test_any_grasp_keeps_the_sampled_in_hand_poses(lib, monkeypatch):
    """``TrialSetup(placeable=False)`` (``evaluate --any-grasp``) runs the protocol of before."""
    import sim_harness.episode as ep
    from sim_harness.evaluation.protocol import TrialSetup, run_trial

    def stop(*a, **k):
        raise RuntimeError("stop before the episode")

    monkeypatch.setattr(ep, "run_episode", stop)
    old = trial_plan(lib["lipstick"], 2, 0, CLEARANCE)["in_hand"].axial
    rows = {p: run_trial(("lipstick", "mocap", 2, 0, TrialSetup(placeable=p))) for p in (True, False)}
    assert rows[False]["axial"] == round(old, 5) and rows[True]["axial"] < rows[False]["axial"] - 0.01
    assert all(r["failure_code"] == "crash" for r in rows.values())


def test_placing_protrusion_of_a_lipstick(lib):
    import numpy as np

    from motion.description import finger_extent
    from sim_harness.scenario import (
        InHandPose,
        ObjectDoesNotFitError,
        make_placeable,
        placing_protrusion,
    )

    fingers, stick = finger_extent(), lib["lipstick"]
    assert placing_protrusion(stick, InHandPose(0.0), fingers) == pytest.approx(0.0, abs=1e-9)  # 40 mm half-height = 40 mm fingers
    tilted = InHandPose(np.radians(45))  # the fingers' corner reaches 40 * sqrt(2) mm
    assert placing_protrusion(stick, tilted, fingers) == pytest.approx(0.04 - 0.04 * np.sqrt(2), abs=1e-6)
    assert placing_protrusion(stick, make_placeable(stick, tilted, fingers, 0.01), fingers) == pytest.approx(0.01, abs=1e-6)
    assert make_placeable(stick, InHandPose(0.0, axial=-0.02), fingers, 0.01) == InHandPose(0.0, axial=-0.02)
    with pytest.raises(ObjectDoesNotFitError, match="beyond the fingertips"):
        make_placeable(stick, tilted, fingers, 0.06)  # its centre would leave the fingers


def test_a_crashing_trial_is_recorded_and_the_run_continues(tmp_path, monkeypatch):
    import sim_harness.episode as ep

    real = ep.run_episode
    calls = {"n": 0}

    def flaky(*a, **k):
        calls["n"] += 1
        if calls["n"] == 1:
            raise RuntimeError("simulated crash")
        return real(*a, **k)

    monkeypatch.setattr(ep, "run_episode", flaky)
    res = evaluate(select_objects("cylinder"), ["mocap"], trials=2, backend=LocalBackend(1), seed=1, out=tmp_path, progress=False)
    rows = _rows(tmp_path / "trials.csv")
    assert rows[0]["failure_code"] == "crash" and "simulated crash" in rows[0]["error"]
    assert rows[1]["failure_code"] != "crash" and rows[1]["tree_status"]
    assert res["methods"]["mocap"]["crashes"] == 1


def test_user_objects_file_and_bad_file(tmp_path):
    good = tmp_path / "mine.yaml"
    good.write_text("objects: [{name: jar, shape: cylinder, radius: 0.03, height: 0.12, mass: 0.15, friction: 0.9}]")
    r = subprocess.run(
        [sys.executable, "-m", "apps.cli", "evaluate", "--objects", str(good), "--methods", "mocap",
         "--trials", "1", "--workers", "1", "--out", str(tmp_path / "e"), "--json", "--no-progress"],
        capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert list(out["per_object"]) == ["jar"] and "User objects" in (tmp_path / "e" / "report.md").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text("objects: [{name: jar, shape: cone, mass: 1, friction: 1}]")
    r = subprocess.run(
        [sys.executable, "-m", "apps.cli", "evaluate", "--objects", str(bad), "--methods", "mocap", "--trials", "1"],
        capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 2 and "field 'shape' must be one of" in r.stderr
    r = subprocess.run(
        [sys.executable, "-m", "apps.cli", "evaluate", "--objects", "train", "--methods", "mocap,telepathy"],
        capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 2 and "unknown method" in r.stderr


def test_a_row_records_what_the_estimator_said_about_its_estimate(lib):
    """estimate_status, confidence and error_probability come from the run's first estimate: a
    refusal by the error head shows a probability above its level, an accepted one below it."""
    from estimators.error_head import MAX_ERROR_PROBABILITY
    from sim_harness.evaluation.protocol import TrialSetup, run_trial

    refused = run_trial(("cuboid", "tactile", 15, 0, TrialSetup()))  # seed 0, trial 15: refused (docs/results.md), then probed
    assert refused["estimate_status"] == "low_confidence" and refused["strategy"] == "probe"
    assert refused["error_probability"] > MAX_ERROR_PROBABILITY and refused["angular_error"] is not None
    accepted = run_trial(("cuboid", "tactile", 0, 0, TrialSetup()))
    assert accepted["estimate_status"] == "ok" and accepted["error_probability"] <= MAX_ERROR_PROBABILITY
    assert 0.0 <= accepted["confidence"] <= 1.0
    mocap = run_trial(("cuboid", "mocap", 0, 0, TrialSetup()))
    assert mocap["estimate_status"] == "ok" and mocap["error_probability"] is None


def test_the_plots_error_bars_never_reach_below_zero_rad():
    from sim_harness.evaluation.plot import error_bars

    bars = error_bars([0.10, 0.50, 0.0], [0.30, 0.20, 0.0])
    assert bars.shape == (2, 3)
    assert bars[0].tolist() == pytest.approx([0.10, 0.20, 0.0]) and bars[1].tolist() == pytest.approx([0.30, 0.20, 0.0])
