"""What does a coarser physics step buy, and what does it cost? (an experiment, not part of ``make bench``)

Runs the evaluation's tactile trials (``sim_harness.evaluation.protocol.trial_plan``: same arm poses,
in-hand poses and episode seeds as ``place-by-touch evaluate --seed 0``) once per physics time step
(``SimConfig.time_step``), interleaved trial by trial in one process so the host's drift hits every
step alike, and prints per step: placed, unsafe, CPU seconds (``time.process_time``) and simulated
seconds, how many trials' outcome (success, failure code) differ from the first step's, and the
CPU time of the alignment IK calls that failed with the lift locked (the planner tries the lift
locked at every yaw before freeing it: what a test that skips them could save at most).
Issue #15's throughput goal asks for identical outcomes; this measures how far the one large lever
left (physics steps are ~42 % of a trial) is from that. docs/benchmarks.md.

    .venv/bin/python bench/exp_physics_rate.py --time-steps 0.001,0.002 --trials 4    # ~6 min
"""

from __future__ import annotations

import argparse
import time

from motion import ik
from place_skill.robot_profile import load_robot_profile
from sim_harness.episode import run_episode
from sim_harness.evaluation.protocol import trial_fingers, trial_plan
from sim_harness.objects import load_objects
from sim_harness.scenario import evaluation_arm_poses
from sim_harness.world import SimConfig, SimWorld

_ESTIMATORS: dict = {}  # models load once per process, as in the evaluation's workers
_SOLVE_MULTI_SEED = ik.solve_multi_seed
_LOCKED_FAILED = [0.0]  # CPU s of the alignment IK calls with the lift locked that did not converge


def _timed_ik(model, q_current, R_target, p_target, seeds, options=ik.IKOptions()):
    """ik.solve_multi_seed, counting the lift-locked calls that fail."""
    c0 = time.process_time()
    try:
        return _SOLVE_MULTI_SEED(model, q_current, R_target, p_target, seeds, options)
    except ik.IKNotConvergedError:
        if model.lift_index is not None and model.lift_index in options.locked:
            _LOCKED_FAILED[0] += time.process_time() - c0
        raise


def run(obj: str, trial: int, time_step: float, robot: str) -> dict:
    profile = load_robot_profile(robot)
    spec = load_objects()[obj]
    plan = trial_plan(spec, trial, 0, profile.gripper.palm_clearance, trial_fingers(profile))
    c0, ik0 = time.process_time(), _LOCKED_FAILED[0]
    world = SimWorld(SimConfig(time_step=time_step), seed=plan["episode_seed"], robot=robot)
    try:
        res, _ = run_episode(world, spec, evaluation_arm_poses(profile)[plan["arm_pose"]], plan["in_hand"],
                             estimator="tactile", seed=plan["episode_seed"], robot=robot, estimator_cache=_ESTIMATORS)
    finally:
        world.close()
    return dict(outcome=(bool(res.success), res.failure_code), unsafe=bool(res.unsafe),
                cpu=time.process_time() - c0, sim=res.sim_time, locked_failed=_LOCKED_FAILED[0] - ik0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--time-steps", default="0.001,0.002", help="physics steps to compare, s (the first is the reference)")
    ap.add_argument("--objects", default="all", help="comma-separated object names, or 'all'")
    ap.add_argument("--trials", type=int, default=4, help="trials 0..N-1 of each object")
    ap.add_argument("--robot", default="tiago")
    a = ap.parse_args()
    ik.solve_multi_seed = _timed_ik  # the planner calls it through the module
    steps = [float(s) for s in a.time_steps.split(",")]
    objects = list(load_objects()) if a.objects == "all" else a.objects.split(",")
    rows: dict[float, list[dict]] = {s: [] for s in steps}
    for obj in objects:
        for trial in range(a.trials):
            for s in steps:
                rows[s].append(run(obj, trial, s, a.robot))
    ref = [r["outcome"] for r in rows[steps[0]]]
    print(f"{len(ref)} trials ({a.robot}, tactile, seed 0)")
    print("time step  placed  unsafe  CPU s  CPU s/trial  sim s  outcomes changed  trials per CPU-s vs first"
          "  lift-locked IK failed, CPU s")
    cpu0 = sum(r["cpu"] for r in rows[steps[0]])
    for s in steps:
        rs = rows[s]
        cpu = sum(r["cpu"] for r in rs)
        changed = sum(r["outcome"] != o for r, o in zip(rs, ref, strict=True))
        print(f"{s * 1e3:6.1f} ms  {sum(r['outcome'][0] for r in rs):6d}  {sum(r['unsafe'] for r in rs):6d}  {cpu:5.1f}"
              f"  {cpu / len(rs):11.2f}  {sum(r['sim'] for r in rs):5.1f}  {changed:16d}  {cpu0 / cpu:25.2f}x"
              f"  {sum(r['locked_failed'] for r in rs):.2f}")


if __name__ == "__main__":
    main()
