"""The paper's evaluation protocol in simulation (Sec. V-C/D): per object and method, 5 arm poses x
4 in-hand poses = 20 placing trials, each a full hand-over + PlaceByTouch episode judged by
physics. Trial parameters depend only on (seed, object, trial index), so every method meets the
same situations and the results do not depend on the backend or the number of workers. Trials run
on a backend (``sim_harness.backends``); the driver writes every output; a trial that crashes, or
whose worker dies, becomes a ``crash`` row with the reason, never a lost one.
"""

from __future__ import annotations

import csv
import json
import time
import traceback
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

FIELDS = [
    "object", "method", "trial", "arm_pose", "theta_deg", "axial", "lateral", "success", "angular_error",
    "estimate_status", "confidence", "error_probability", "failure_code", "failure_message", "tree_status", "strategy", "corrections", "contact_tilts", "contact_height",
    "correction_angle", "max_table_force", "stay_tilt", "final_tilt", "unsafe", "sim_time", "wall_time", "error",
]
N_POSES = 5
PER_POSE = 4


@dataclass(frozen=True)
class TrialSetup:
    """What every trial of one evaluation shares."""

    robot: str = "tiago"
    sensor: str | None = None
    objects_file: str | None = None
    perturb_estimate: float = 0.0  # rad about y_G, alternating in sign over trials
    placeable: bool = True  # hold every object so that it can be placed (False: the protocol before 2026-12-19)
    config: dict = field(default_factory=dict)  # PlaceByTouch options (e.g. verify_contact)


PROTRUSION = (0.005, 0.015)  # m: how far a moved trial's placing face reaches beyond the fingertips (drawn)


def trial_plan(spec, trial: int, seed: int, palm_clearance: float, fingers: tuple | None = None) -> dict:
    """Arm pose index and in-hand pose of one trial: the same for every method. With ``fingers``
    (``motion.description.finger_extent``) the object is held so that it can be placed at all:
    where the sampled pose would have the fingertips meet the table first, the object slides along
    its axis until its placing face reaches ``PROTRUSION`` (drawn in that range) beyond them, as a
    person handing it over for placing would hold it (docs/design.md 22)."""
    from sim_harness.scenario import (
        MAX_INHAND_ANGLE,
        ObjectDoesNotFitError,
        make_placeable,
        placing_protrusion,
        sample_in_hand,
    )

    rng = np.random.default_rng([seed, zlib.crc32(spec.name.encode()), trial])
    k = trial // N_POSES  # the k-th in-hand pose at this arm pose
    for attempt in range(40):  # an angle of this stratum at which the object fits in the hand
        lo, hi = (k % PER_POSE, k % PER_POSE + 1) if attempt < 20 else (0, PER_POSE)
        theta = -MAX_INHAND_ANGLE + 2 * MAX_INHAND_ANGLE * rng.uniform(lo, hi) / PER_POSE
        try:
            in_hand = sample_in_hand(spec, rng, theta, palm_clearance)
            if fingers is not None and placing_protrusion(spec, in_hand, fingers) < 0:
                in_hand = make_placeable(spec, in_hand, fingers, rng.uniform(*PROTRUSION))
            break
        except ObjectDoesNotFitError:
            continue
    else:
        raise ObjectDoesNotFitError(f"{spec.name} fits in the hand at no in-hand angle")
    return {"arm_pose": trial % N_POSES, "in_hand": in_hand, "episode_seed": int(rng.integers(2**31))}


def trial_fingers(profile) -> tuple | None:
    """The finger extent ``trial_plan`` keeps the object beyond (None: the robot's own gripper, unknown)."""
    from motion.description import finger_extent

    return None if profile.gripper_model is None else finger_extent(profile.gripper_model)


_CACHE: dict = {}  # per worker process: estimators by name (models load once per worker)


def run_trial(task: tuple) -> dict:
    """One trial; never raises (a crash becomes a row with its traceback)."""
    from place_skill.robot_profile import load_robot_profile
    from sim_harness.episode import run_episode
    from sim_harness.objects import load_objects
    from sim_harness.scenario import evaluation_arm_poses

    obj, method, trial, seed, setup = task
    row = dict.fromkeys(FIELDS)
    row.update(object=obj, method=method, trial=trial, success=False)
    t0 = time.perf_counter()
    try:
        profile = load_robot_profile(setup.robot)
        spec = load_objects(setup.objects_file)[obj]
        plan = trial_plan(spec, trial, seed, profile.gripper.palm_clearance,
                          trial_fingers(profile) if setup.placeable else None)
        ih = plan["in_hand"]
        row.update(arm_pose=plan["arm_pose"], theta_deg=round(float(np.degrees(ih.theta)), 3), axial=round(ih.axial, 5),
                   lateral=round(ih.lateral, 5))
        perturb = setup.perturb_estimate * (1 if trial % 2 else -1)
        res, harness = run_episode(
            None, spec, evaluation_arm_poses(profile)[plan["arm_pose"]], ih, estimator=method, seed=plan["episode_seed"],
            robot=setup.robot, sensor=setup.sensor, perturb_estimate=perturb, estimator_cache=_CACHE, **setup.config,
        )
        harness.world.close()
        row.update(
            success=res.success, angular_error=res.angular_error, **res.estimate_columns(), failure_code=res.failure_code,
            failure_message=res.failure_message, tree_status=res.tree_status, strategy=res.strategy,
            corrections=res.corrections, contact_tilts=json.dumps([round(t, 4) for t in res.contact_tilts]),
            contact_height=res.contact_height, correction_angle=res.correction_angle,
            max_table_force=round(res.max_table_force, 2),
            stay_tilt=None if res.stay_tilt is None else round(res.stay_tilt, 4),
            final_tilt=None if res.verdict is None else round(float(res.verdict["tilt"]), 4),
            unsafe="; ".join(res.unsafe), sim_time=round(res.sim_time, 3),
        )
    except Exception:
        row.update(failure_code="crash", error=traceback.format_exc())
    row["wall_time"] = round(time.perf_counter() - t0, 3)
    return row


def crash_row(task: tuple, reason: str) -> dict:
    obj, method, trial, _, _ = task
    row = dict.fromkeys(FIELDS)
    row.update(object=obj, method=method, trial=trial, success=False, failure_code="crash", error=reason)
    return row


def run_protocol(objects: list, methods: list[str], trials: int, backend, seed: int, setup: TrialSetup,
                 progress: bool = True) -> tuple[list[dict], float]:
    """Every (object, method, trial) on the backend; rows in protocol order, wall time (s)."""
    from tqdm import tqdm

    from sim_harness.backends import TaskFailure

    tasks = [(o.name, m, t, seed, setup) for o in objects for m in methods for t in range(trials)]
    t0 = time.perf_counter()
    rows = []
    bar = tqdm(total=len(tasks), desc="evaluate", unit="trial", disable=not progress)
    try:
        for i, r in backend.map_unordered(run_trial, tasks):
            rows.append(crash_row(tasks[i], r.reason) if isinstance(r, TaskFailure) else r)
            bar.update(1)
    finally:
        bar.close()
    order = {(o.name, m): i for i, (o, m) in enumerate((o, m) for o in objects for m in methods)}
    rows.sort(key=lambda r: (order[(r["object"], r["method"])], r["trial"]))
    return rows, time.perf_counter() - t0


def write_rows(rows: list[dict], path: Path) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
