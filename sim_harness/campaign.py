"""The fault campaign (``place-by-touch faults``): random faults at random phases, judged by physics.

Each episode (seeded by (seed, index), so results do not depend on the backend) draws an object,
a placing pose, an in-hand pose and one fault: a tactile noise burst, a spike on both pads or on
one, NaN or frozen frames, a tactile or wrench dropout, a wrench spike or freeze, an object slip,
a grip loss, a stuck joint, a failing IK, an estimator that raises, or a preemption by a parent,
injected at a random moment of a random phase (with verify on, a fifth in VerifyAndCorrect).
``sim_harness.safety`` judges every episode: unsafe = released more than 1 cm above the support,
table force above its limit, motion after a failure, or SUCCESS reported while the object is not
resting upright. Every failure must carry a code: a failure without one counts as "uncoded".
"""

from __future__ import annotations

import csv
import json
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

FAULTS = ("noise_burst", "spike_both", "spike_one", "nan_frames", "frozen_frames", "tactile_dropout", "wrench_dropout",
          "wrench_spike", "wrench_frozen", "slip", "grip_loss", "stuck_joint", "ik_failure", "estimator_exception", "preempt")
PHASES = ("estimate", "align", "lower", "release")  # the phases every tree runs
VERIFY_SHARE = 0.2  # with verify_contact on (the default): the share of faults moved into VerifyAndCorrect
OBJECTS = ("cylinder", "cuboid", "pringles", "glue_bottle", "tabasco", "mallow_pop")
FIELDS = ["episode", "object", "fault", "phase", "start", "duration", "injected", "tree_status", "success", "angular_error",
          "estimate_status", "confidence", "error_probability", "failure_code", "failure_message", "unsafe", "max_table_force", "sim_time", "wall_time", "error"]


@dataclass(frozen=True)
class CampaignSetup:
    robot: str = "tiago"
    sensor: str | None = None
    estimator: str = "tactile"
    config: dict = field(default_factory=dict)  # PlaceByTouch options (verify_contact, probe_on_low_confidence)


def _fault(kind: str, phase: str, start: float, duration: float, rng: np.random.Generator):
    from sim_harness import faults as F

    common = {"start": start, "duration": duration, "phase": phase}
    return {
        "noise_burst": lambda: F.NoiseBurst(**common, std=0.02, seed=int(rng.integers(1 << 30))),
        "spike_both": lambda: F.Spike(**common, level=float(rng.uniform(0.02, 0.1))),
        "spike_one": lambda: F.Spike(**common, level=float(rng.uniform(0.02, 0.2)), pads=(int(rng.integers(2)),)),
        "nan_frames": lambda: F.NaNFrames(**common),
        "frozen_frames": lambda: F.FrozenFrames(**common),
        "tactile_dropout": lambda: F.SensorDropout(**common),
        "wrench_dropout": lambda: F.SensorDropout(**common, stream="wrench"),
        "wrench_spike": lambda: F.Spike(**common, stream="wrench", level=float(rng.uniform(-3, 3))),
        "wrench_frozen": lambda: F.FrozenFrames(**common, stream="wrench"),
        "slip": lambda: F.ObjectSlip(start=start, phase=phase, angle=float(rng.choice([-1, 1]) * rng.uniform(0.15, 0.4))),
        "grip_loss": lambda: F.GripLoss(**common, fraction=float(rng.uniform(0.05, 0.3))),
        "stuck_joint": lambda: F.StuckJoint(**common, joint=int(rng.integers(1, 8))),
        "ik_failure": lambda: F.FailingPlanner(start=0.0, phase=None),
        "estimator_exception": lambda: F.RaisingEstimator(start=0.0, phase=None),
        "preempt": lambda: F.Preempt(**common),
    }[kind]()


def plan_episode(index: int, seed: int, verify: bool = False) -> dict:
    """The episode's object, fault, phase and seeds. With ``verify`` (verify_contact on) the fault
    moves into VerifyAndCorrect with probability ``VERIFY_SHARE``, drawn after everything else:
    every other episode is the one the campaign without verify runs, so the two pair up."""
    rng = np.random.default_rng([seed, index])
    kind = FAULTS[int(rng.integers(len(FAULTS)))]
    phase = PHASES[int(rng.integers(len(PHASES)))]
    plan = {"object": OBJECTS[int(rng.integers(len(OBJECTS)))], "fault": kind, "phase": phase,
            "start": float(rng.uniform(0.0, 0.6)), "duration": float(rng.choice([0.03, 0.1, 0.3, 2.0])),
            "rng_seed": int(rng.integers(1 << 30))}
    if verify and rng.uniform() < VERIFY_SHARE:
        plan["phase"] = "verify"
    return plan


def run_campaign_episode(task: tuple) -> dict:
    """One faulty episode; never raises."""
    from place_skill.config import PlaceConfig
    from place_skill.robot_profile import load_robot_profile
    from sim_harness.episode import run_episode
    from sim_harness.objects import load_objects
    from sim_harness.scenario import evaluation_arm_poses, sample_in_hand

    index, seed, setup = task
    plan = plan_episode(index, seed, bool(setup.config.get("verify_contact", PlaceConfig.verify_contact)))
    row = dict.fromkeys(FIELDS)
    row.update(episode=index, object=plan["object"], fault=plan["fault"], phase=plan["phase"], start=round(plan["start"], 3),
               duration=plan["duration"], success=False)
    t0 = time.perf_counter()
    try:
        rng = np.random.default_rng(plan["rng_seed"])
        profile = load_robot_profile(setup.robot)
        spec = load_objects()[plan["object"]]
        poses = evaluation_arm_poses(profile)
        ih = sample_in_hand(spec, rng, None, profile.gripper.palm_clearance)
        fault = _fault(plan["fault"], plan["phase"], plan["start"], plan["duration"], rng)
        res, harness = run_episode(None, spec, poses[int(rng.integers(len(poses)))], ih, estimator=setup.estimator,
                                   seed=plan["rng_seed"], robot=setup.robot, sensor=setup.sensor, faults=[fault],
                                   **setup.config)
        harness.world.close()
        unsafe = list(res.unsafe)
        if res.tree_status == "FAILURE" and not res.failure_code:
            unsafe.append("failure without a code")
        row.update(injected=bool(harness.injected and harness.injected[0]), tree_status=res.tree_status, success=res.success,
                   angular_error=None if res.angular_error is None else round(res.angular_error, 4),
                   **res.estimate_columns(), failure_code=res.failure_code,
                   failure_message=res.failure_message, unsafe="; ".join(unsafe), max_table_force=round(res.max_table_force, 2),
                   sim_time=round(res.sim_time, 3))
    except Exception:
        row.update(failure_code="crash", error=traceback.format_exc(), unsafe="")
    row["wall_time"] = round(time.perf_counter() - t0, 3)
    return row


def summarise(rows: list[dict]) -> dict:
    def count(key, value=None):
        return sum(1 for r in rows if (r[key] if value is None else r[key] == value))

    by_fault = {}
    for f in FAULTS:
        rs = [r for r in rows if r["fault"] == f]
        if rs:
            by_fault[f] = {"episodes": len(rs), "injected": sum(bool(r["injected"]) for r in rs), "success": sum(bool(r["success"]) for r in rs),
                           "unsafe": sum(bool(r["unsafe"]) for r in rs),
                           "codes": dict(sorted({c: sum(1 for r in rs if r["failure_code"] == c) for c in
                                                 {r["failure_code"] for r in rs if r["failure_code"]}}.items()))}
    return {"episodes": len(rows), "injected": count("injected"), "unsafe": count("unsafe"), "crashes": count("failure_code", "crash"),
            "success": count("success"), "uncoded_failures": sum(1 for r in rows if r["tree_status"] == "FAILURE" and not r["failure_code"]),
            "by_fault": by_fault, "unsafe_episodes": [r["episode"] for r in rows if r["unsafe"]]}


def markdown(summary: dict, command: str, wall: float) -> str:
    lines = [
        "# Fault campaign", "",
        f"{summary['episodes']} episodes ({summary['injected']} with the fault injected: a fault whose phase did not "
        "run, or that meant nothing when due, e.g. a slip of an object the hand no longer holds, is not), "
        f"**{summary['unsafe']} unsafe**, {summary['crashes']} crashed, "
        f"{summary['uncoded_failures']} failures without a code, {summary['success']} placed upright despite the fault.", "",
        f"Regenerate: `{command}` (wall time {wall / 60:.1f} min). Unsafe = released > 1 cm above the table, table force "
        "> 30 N, motion > 5 mm after a failure, or SUCCESS while not resting upright (sim_harness/safety.py).", "",
        "| fault | episodes | injected | placed upright | unsafe | failure codes |", "|---|---|---|---|---|---|",
    ]
    for f, s in summary["by_fault"].items():
        codes = ", ".join(f"{k}: {v}" for k, v in s["codes"].items()) or "-"
        lines.append(f"| {f} | {s['episodes']} | {s['injected']} | {s['success']} | {s['unsafe']} | {codes} |")
    return "\n".join(lines) + "\n"


def run_campaign(episodes: int, seed: int, backend, out: Path, setup: CampaignSetup = CampaignSetup(),
                 progress: bool = True, command: str = "place-by-touch faults") -> dict:
    from tqdm import tqdm

    from sim_harness.backends import TaskFailure

    tasks = [(i, seed, setup) for i in range(episodes)]
    t0 = time.perf_counter()
    rows = []
    bar = tqdm(total=episodes, desc="faults", unit="episode", disable=not progress)
    try:
        for i, r in backend.map_unordered(run_campaign_episode, tasks):
            if isinstance(r, TaskFailure):
                r = {**dict.fromkeys(FIELDS), "episode": i, "failure_code": "crash", "error": r.reason, "unsafe": "", "success": False}
            rows.append(r)
            bar.update(1)
    finally:
        bar.close()
    rows.sort(key=lambda r: r["episode"])
    wall = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "episodes.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    summary = summarise(rows)
    (out / "report.md").write_text(markdown(summary, command, wall))
    result = {**summary, "wall_time_s": round(wall, 1), "out": str(out), "seed": seed}
    (out / "summary.json").write_text(json.dumps(result, indent=2))
    return result
