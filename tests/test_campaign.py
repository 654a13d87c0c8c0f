"""A CI-sized fault campaign: the first 30 episodes of the seed-0 campaign (the same episodes the
300-episode run in docs/safety.md starts with), judged by physics.

The full 300-episode campaign measured 1 unsafe outcome on 2026-12-18 (docs/safety.md: episode 90,
a tabasco tipping over in the plane of the pads after a bad estimate; 5 in earlier versions); this
test keeps the prefix at zero, so a regression in the safety checks shows here."""

from __future__ import annotations

import csv

import pytest

from sim_harness.backends import LocalBackend
from sim_harness.campaign import FAULTS, run_campaign

pytestmark = pytest.mark.slow


def test_a_ci_sized_fault_campaign_has_no_unsafe_outcome_and_codes_every_failure(tmp_path):
    res = run_campaign(30, 0, LocalBackend(2), tmp_path, progress=False)
    assert res["episodes"] == 30 and res["crashes"] == 0 and res["uncoded_failures"] == 0
    assert res["unsafe"] == 0, res["unsafe_episodes"]
    with open(tmp_path / "episodes.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 30 and {r["fault"] for r in rows} <= set(FAULTS)
    assert len({r["fault"] for r in rows}) >= 10  # the prefix exercises most fault classes
    for r in rows:
        if r["success"] == "True":
            assert r["tree_status"] == "SUCCESS", r
        elif r["tree_status"] == "INVALID":  # stopped by its parent
            assert r["failure_code"] == "preempted", r
        else:
            assert r["tree_status"] == "FAILURE" and r["failure_code"], r
        if r["failure_code"] == "low_confidence":  # the refused estimate is in the row, with its error
            assert r["estimate_status"] == "low_confidence" and r["angular_error"], r
    assert "unsafe" in (tmp_path / "report.md").read_text()


def test_a_behaviours_logged_traceback_goes_to_stderr_as_one_line_under_the_cli(monkeypatch, capsys):
    """Episode 12 of the seed-0 campaign injects an estimator exception: the behaviour logs it as a
    bug. Under the CLI's logging (``quiet_logging``) stdout stays free for the one JSON object and
    stderr gets one line naming the exception, no traceback."""
    import py_trees

    from apps.cli.common import quiet_logging
    from sim_harness.campaign import CampaignSetup, run_campaign_episode

    for name in ("logerror", "logfatal"):
        monkeypatch.setattr(py_trees.console, name, getattr(py_trees.console, name))
    monkeypatch.setattr(py_trees.logging, "level", py_trees.logging.level)
    quiet_logging()
    row = run_campaign_episode((12, 0, CampaignSetup()))
    assert row["fault"] == "estimator_exception" and row["failure_code"] == "internal_error", row
    out, err = capsys.readouterr()
    assert "[ERROR]" not in out and "Traceback" not in out + err
    errors = [line for line in err.splitlines() if line.startswith("[ERROR]")]
    assert errors and all("RuntimeError: injected estimator exception" in line for line in errors), err


def test_with_verify_a_fifth_of_the_faults_move_into_verify_and_the_rest_pair_up():
    from sim_harness.campaign import VERIFY_SHARE, plan_episode

    plain = [plan_episode(i, 0) for i in range(300)]
    verify = [plan_episode(i, 0, verify=True) for i in range(300)]
    assert all(p["phase"] != "verify" for p in plain)
    moved = [v for v in verify if v["phase"] == "verify"]
    assert abs(len(moved) / 300 - VERIFY_SHARE) < 0.07
    # everything but the phase is the episode the campaign without verify runs
    assert all({**p, "phase": None} == {**v, "phase": None} for p, v in zip(plain, verify, strict=True))
    assert sum(p != v for p, v in zip(plain, verify, strict=True)) == len(moved)
