"""Tick overhead of the PlaceByTouch subtree (fake robot whose calls cost ~nothing, so the time is
the tree's and the behaviours' own) and the real-time factor of simulated episodes.
Budgets (DESIGN.md): < 0.2 ms per tick; >= 5x real time.

    .venv/bin/python bench/bench_skill.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import py_trees

sys.path.insert(0, str(Path(__file__).parent.parent / "tests"))

from fakes import FakeRobot, tick_into_descent  # noqa: E402

from place_skill.executor import InlineExecutor  # noqa: E402
from sim_harness.episode import run_episode  # noqa: E402
from sim_harness.objects import load_objects  # noqa: E402
from sim_harness.scenario import InHandPose, evaluation_arm_poses  # noqa: E402
from trees import create_place_by_touch  # noqa: E402


class CheapRobot(FakeRobot):
    """Pre-computed tactile frames and wrenches (two each, alternating: identical frames would be a
    frozen stream), so a tick measures the tree, not the fake's image and wrench synthesis (a real
    robot's or the simulator's reading is a buffered message). The descent keeps the hand's
    orientation, so the free-air wrench in G does not change."""

    def __init__(self):
        super().__init__(contact_height=None)
        self._imgs, self._k = (super().tactile(), super().tactile()), 0
        self._wrenches = None

    def tactile(self):
        self._k ^= 1
        return self._imgs[self._k]

    def wrench(self):
        if self._wrenches is None:  # made on first use, at the placing pose
            return super().wrench()
        return self._wrenches[self._k]

    def freeze_wrench(self) -> None:
        """From now on, alternate two wrenches read at the current pose."""
        self._wrenches = (super().wrench(), super().wrench())


def tick_overhead() -> None:
    robot = CheapRobot()
    root = create_place_by_touch(estimator="pca", lower_timeout=600.0)
    py_trees.trees.setup(root, robot=robot, executor=InlineExecutor())
    assert tick_into_descent(root, robot)  # through estimate + align into the descent
    for _ in range(1000):  # until the descent phase itself runs
        if root.tip() is not None and root.tip().name == "LowerUntilContact":
            break
        root.tick_once()
        robot.advance(0.01)
    assert root.status.name == "RUNNING" and root.tip().name == "LowerUntilContact", root.tip().name
    robot.freeze_wrench()
    ts = []
    for _ in range(2000):
        t = time.perf_counter()
        root.tick_once()
        ts.append(time.perf_counter() - t)
        robot.t += 0.0001
    assert root.status.name == "RUNNING" and root.tip().name == "LowerUntilContact", "the descent ended while timed"
    print(f"subtree tick during the descent (contact detector running): median {np.median(ts) * 1e3:.3f} ms  "
          f"p95 {np.percentile(ts, 95) * 1e3:.3f} ms")


def real_time_factor() -> None:
    from place_skill.robot_profile import load_robot_profile

    lib = load_objects()
    poses = evaluation_arm_poses(load_robot_profile("tiago"))
    runs = (("cylinder", "tactile", 30), ("cylinder", "tactile", 30), ("cuboid", "tactile", -40), ("pringles", "pca", 60))
    for i, (name, est, theta) in enumerate(runs):
        py_trees.blackboard.Blackboard.clear()
        res, h = run_episode(None, lib[name], poses[1], InHandPose(np.radians(theta)), estimator=est, seed=1)
        h.world.close()
        first = " (first: includes loading the models and imports)" if i == 0 else ""
        print(f"episode {name:9s} {est:8s}: success={res.success}  sim {res.sim_time:.1f} s in {res.wall_time:.2f} s wall "
              f"-> {res.sim_time / res.wall_time:.1f}x real time{first}")


if __name__ == "__main__":
    tick_overhead()
    real_time_factor()
