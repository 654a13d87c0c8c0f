"""The skill's own cost per tick in every phase of simulated episodes (not part of ``make bench``'s
budget rows: it explains them). ``bench_skill.py`` times the descent's tick against a fake robot;
here full episodes run in pybullet and every tick of a phase is timed, minus what the tick spent
inside the robot's calls (the simulator's reads: a tactile frame costs ~1-2 ms of ray casting that
a real robot's buffered message does not) and inside the executor (planning, which runs inline in
simulation and on a worker thread on a robot). What is left is what the tree and the behaviours
cost the tick thread. Budget (DESIGN.md): < 0.2 ms per tick.

    .venv/bin/python bench/bench_phase_ticks.py [--episodes 6] [--robot tiago|panda] [--json]   # ~40 s
"""

from __future__ import annotations

import argparse
import functools
import json
import time
from collections import defaultdict

import numpy as np
import py_trees

from place_skill.behaviours.base import PhaseBehaviour
from place_skill.executor import InlineExecutor
from place_skill.robot_profile import load_robot_profile
from sim_harness.episode import run_episode
from sim_harness.objects import load_objects
from sim_harness.robot import PybulletRobot
from sim_harness.scenario import InHandPose, evaluation_arm_poses

ROBOT_CALLS = ("now", "age", "joint_positions", "tactile", "wrench", "mocap", "execute", "motion_state", "stop",
               "open_gripper", "close_gripper", "set_grip_force", "loosen_grip", "gripper_is_open", "gripper_opening")
CASES = (("cylinder", 30), ("cuboid", -40), ("pringles", 60), ("glue_bottle", -20), ("mallow_pop", 10), ("cuboid", 20))


class _Clock:
    """Time spent outside the skill during the running tick (s)."""

    def __init__(self):
        self.outside, self.depth = 0.0, 0

    def wrap(self, fn):
        @functools.wraps(fn)
        def timed(*args, **kwargs):
            if self.depth:  # a robot call made from inside another one (or from planning): counted once
                return fn(*args, **kwargs)
            self.depth += 1
            t = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.outside += time.perf_counter() - t
                self.depth -= 1
        return timed


def measure(episodes: int, robot: str = "tiago") -> dict:
    clock, ticks, planning, phase = _Clock(), defaultdict(list), defaultdict(list), ["?"]
    saved = {(cls, n): cls.__dict__.get(n) for cls, n in
             [*((PybulletRobot, n) for n in ROBOT_CALLS), (InlineExecutor, "submit"), (PhaseBehaviour, "tick"),
              (py_trees.behaviour.Behaviour, "tick_once")]}
    for n in ROBOT_CALLS:
        setattr(PybulletRobot, n, clock.wrap(getattr(PybulletRobot, n)))
    submit, tick, tick_once = clock.wrap(InlineExecutor.submit), PhaseBehaviour.tick, py_trees.behaviour.Behaviour.tick_once

    def timed_submit(self, fn, /, *args, **kwargs):  # planning: inline here, a worker thread on a robot
        t = time.perf_counter()
        try:
            return submit(self, fn, *args, **kwargs)
        finally:
            planning[phase[0]].append(time.perf_counter() - t)

    def phase_tick(self):  # which phase the running tick reaches (the last one ticked)
        phase[0] = type(self).__name__
        yield from tick(self)

    def timed_tick_once(self):  # the subtree's tick (py_trees calls tick_once on the root only)
        clock.outside, t = 0.0, time.perf_counter()
        tick_once(self)
        ticks[phase[0]].append(time.perf_counter() - t - clock.outside)

    InlineExecutor.submit, PhaseBehaviour.tick, py_trees.behaviour.Behaviour.tick_once = timed_submit, phase_tick, timed_tick_once
    try:
        lib, poses = load_objects(), evaluation_arm_poses(load_robot_profile(robot))
        outcomes = []
        for i in range(episodes):
            name, theta = CASES[i % len(CASES)]
            res, h = run_episode(None, lib[name], poses[i % len(poses)], InHandPose(np.radians(theta)), seed=i, robot=robot)
            h.world.close()
            outcomes.append(f"{name} {theta:+d} deg: {'placed' if res.success else res.failure_code}")
    finally:
        for (cls, n), fn in saved.items():
            if fn is None:
                delattr(cls, n)
            else:
                setattr(cls, n, fn)
    rows = {}
    for name, ts in ticks.items():
        a = np.array(ts) * 1e3
        rows[name] = {"ticks": len(a), "median_ms": round(float(np.median(a)), 4), "p95_ms": round(float(np.percentile(a, 95)), 4),
                      "max_ms": round(float(a.max()), 3), "planning_calls": len(planning[name]),
                      "planning_median_ms": round(float(np.median(planning[name]) * 1e3), 2) if planning[name] else None}
    return {"episodes": outcomes, "phases": rows}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=6)
    ap.add_argument("--robot", default="tiago", help="robot profile (tiago, panda or a YAML file)")
    ap.add_argument("--json", action="store_true", help="one JSON object instead of the table")
    a = ap.parse_args(argv)
    if a.episodes < 1:
        ap.error("argument --episodes: must be >= 1")
    out = measure(a.episodes, a.robot)
    if a.json:
        print(json.dumps(out))
        return 0
    print("\n".join(out["episodes"]))
    print(f"{'phase':24s} {'ticks':>6s} {'median ms':>10s} {'p95 ms':>8s} {'max ms':>8s}  planning (inline, excluded)")
    for phase, r in out["phases"].items():
        plan = f"{r['planning_calls']} calls, median {r['planning_median_ms']} ms" if r["planning_calls"] else "-"
        print(f"{phase:24s} {r['ticks']:6d} {r['median_ms']:10.3f} {r['p95_ms']:8.3f} {r['max_ms']:8.2f}  {plan}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
