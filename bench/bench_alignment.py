"""Planning one alignment (feasibility + 20-seed IK + kept-in-place path + TOPP-RA) for random
feasible corrective rotations of 0-80 deg from the five evaluation placing poses: median and p95
time, success rate, and the TCP drift of both path kinds. Budget (DESIGN.md): < 50 ms median.
The planner runs with the skill's options (on an arm without a lift joint it prefers postures from
which the descent reaches ``PlaceConfig.descent_reach``); the share of goals that reach that far is
printed with and without that preference.

    .venv/bin/python bench/bench_alignment.py [N] [--robot tiago|panda|FILE]
"""

from __future__ import annotations

import sys
import time

import numpy as np

from motion.alignment import AlignmentOptions, check_object_below_wrist, plan_alignment, tcp_drift
from motion.descent import DOWN, line_reach
from motion.errors import InfeasibleTargetError, MotionError
from motion.rotation import Z, axis_angle, corrective_rotation
from sim_harness.scenario import evaluation_arm_poses


def feasible_targets(model, poses, n: int, seed: int = 0):
    """n (q, z_p^G) pairs: random 0-80 deg corrections that pass the below-the-wrist check, cycling
    over the placing poses; also returns how many random draws were infeasible."""
    rng = np.random.default_rng(seed)
    out, infeasible = [], 0
    while len(out) < n:
        q = poses[len(out) % len(poses)]
        R_WG = model.tcp_pose(q)[:3, :3]
        zp = axis_angle(rng.normal(size=3), np.radians(rng.uniform(0, 80))) @ (R_WG.T @ Z)
        try:
            check_object_below_wrist(R_WG @ corrective_rotation(zp, R_WG))
        except InfeasibleTargetError:
            infeasible += 1
            continue
        out.append((q, zp))
    return out, infeasible


def main(n: int = 100, robot: str = "tiago") -> None:
    from place_skill.config import PlaceConfig
    from place_skill.robot_profile import load_robot_profile

    profile = load_robot_profile(robot)
    model = profile.kinematics()
    poses = [np.array(p.q) for p in evaluation_arm_poses(profile)]
    print(f"robot {profile.name}")
    targets, infeasible = feasible_targets(model, poses, n)
    cfg = PlaceConfig()
    reach = min(cfg.descent_reach, cfg.max_travel)
    skill = AlignmentOptions(descent_reach=reach)
    times, ok, drift = [], 0, {"kept_in_place": [], "joint_line": []}
    reached = {"preferred": 0, "not checked": 0}
    for q, zp in targets:
        t = time.perf_counter()
        try:
            plan = plan_alignment(model, q, zp, skill)
            times.append(time.perf_counter() - t)
            ok += 1
            if model.lift_index is None:
                reached["preferred"] += line_reach(model, plan.q_goal, DOWN, reach) >= reach - 1e-9
                plain = plan_alignment(model, q, zp)
                reached["not checked"] += line_reach(model, plain.q_goal, DOWN, reach) >= reach - 1e-9
            drift["kept_in_place"].append(tcp_drift(model, plan.trajectory))
            line = plan_alignment(model, q, zp, AlignmentOptions(path="joint_line"))
            drift["joint_line"].append(tcp_drift(model, line.trajectory))
        except MotionError:
            times.append(time.perf_counter() - t)
    t = np.array(times) * 1e3
    print(f"alignment planning over {n} feasible targets ({infeasible} infeasible ones rejected before IK)")
    print(f"  time: median {np.median(t):.1f} ms  p95 {np.percentile(t, 95):.1f} ms")
    print(f"  success: {ok}/{n} = {100 * ok / n:.0f} %")
    if model.lift_index is None:
        print(f"  goals whose straight descent reaches {reach:.2f} m: {reached['preferred']}/{ok} with the reach preference,"
              f" {reached['not checked']}/{ok} without")
    for k, v in drift.items():
        v = np.array(v) * 1e3
        print(f"  TCP drift, {k:13s}: median {np.median(v):.1f} mm  p95 {np.percentile(v, 95):.1f} mm  max {v.max():.1f} mm")
    # the same targets with the torso locked and no yaw freedom (closer to the paper's formulation)
    locked = AlignmentOptions(lock_lift=True, yaw_fallbacks=())
    ok_locked = 0
    for q, zp in targets:
        try:
            plan_alignment(model, q, zp, locked)
            ok_locked += 1
        except MotionError:
            pass
    print(f"  success with the lift joint locked and no yaw freedom: {ok_locked}/{n} = {100 * ok_locked / n:.0f} %")


if __name__ == "__main__":
    args = sys.argv[1:]
    robot = args[args.index("--robot") + 1] if "--robot" in args else "tiago"
    rest = [a for a in args if not a.startswith("--") and a != robot]
    main(int(rest[0]) if rest else 100, robot)
