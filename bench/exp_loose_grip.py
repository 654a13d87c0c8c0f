"""How well does the release's loose-grip test separate? (an experiment, not part of ``make bench``)

Runs placing trials with the loose grip held for ``--frames`` frames (the decision stays the
skill's: ``release.LOOSE_FRAMES`` frames against ``drop_fraction``) and records, per release that
reached the test, the wrist's load in every frame against the test's reference and, from pybullet,
whether the fingers touched the table when it started (robot-table contact force). ``--reference
settled`` makes the simulated robot say ``stops_late``, so the reference is the load once G stood
still (the ROS path of docs/design.md 24) instead of the stop frame's. Trials: the tactile method
on trials 0..9 of all nine objects (grasps that can be placed), and mocap on trials 0..19 of
lipstick and tabasco held anywhere (``--any-grasp``: the fingers-first grasps). Prints, for rules
"the smallest loss over frames i..j", the lowest loss (in units of the object's weight W) of the
releases whose fingers touched the table and the highest of the others. docs/design.md 24.

    .venv/bin/python bench/exp_loose_grip.py --reference stop --out out/loose_stop.jsonl        # ~9 min, 2 workers
    .venv/bin/python bench/exp_loose_grip.py --reference settled --out out/loose_settled.jsonl
    .venv/bin/python bench/exp_loose_grip.py --report out/loose_stop.jsonl
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp

FINGERS_ON_TABLE = 0.05  # N of robot-table contact force at the test's start: the fingertips stand on the table
RULES = ((0, 2), (0, 3), (0, 4), (2, 6))  # frame ranges [i, j) of "the smallest loss over frames i..j-1"
_SETUP: dict = {}


def _init(reference: str, frames: int, out: str) -> None:
    """Worker start: hold the loose grip for ``frames`` frames and log each release's loads."""
    import sim_harness.robot as sim_robot
    from place_skill.behaviours import release
    from sim_harness.safety import _normal_force

    _SETUP.update(out=out, key=None)
    if reference == "settled":
        sim_robot.PybulletRobot.stops_late = True
    decide = release.LOOSE_FRAMES
    loosen, judge = release.ReleaseAndRetract._loosen, release.ReleaseAndRetract._loose_test

    def logged_loosen(self):
        started = loosen(self)
        if started:
            w = self.robot.world
            self._log = dict(key=_SETUP["key"], ref=self._open_force, W=self.weight,
                             object_table=_normal_force(w, w.object, w.table), robot_table=_normal_force(w, w.robot, w.table))
        return started

    def loose_test(self, f):
        self._loose_loads.append(f)
        if len(self._loose_loads) < frames:
            return release.Status.RUNNING
        with open(_SETUP["out"], "a") as fh:
            fh.write(json.dumps(dict(self._log, loads=list(self._loose_loads))) + "\n")
        loads, self._loose_loads = self._loose_loads, self._loose_loads[: decide - 1]
        return judge(self, loads[decide - 1])  # the skill's own rule on its first LOOSE_FRAMES frames

    release.ReleaseAndRetract._loosen = logged_loosen
    release.ReleaseAndRetract._loose_test = loose_test


def _run(task: tuple) -> None:
    from sim_harness.evaluation.protocol import run_trial

    _SETUP["key"] = [task[0], task[1], task[2], task[4].placeable]
    run_trial(task)


def report(rows: list[dict]) -> None:
    touch = [r for r in rows if r["robot_table"] > FINGERS_ON_TABLE]
    rest = [r for r in rows if r["robot_table"] <= FINGERS_ON_TABLE]
    print(f"{len(rows)} releases reached the loose-grip test: fingers on the table in {len(touch)}, not in {len(rest)}")

    def losses(r: dict) -> list[float]:
        return [(r["ref"] - x) / r["W"] for x in r["loads"]]

    for i, j in RULES:
        if j > min(len(r["loads"]) for r in rows):
            continue
        lo = min(min(losses(r)[i:j]) for r in touch) if touch else float("nan")
        hi = max(min(losses(r)[i:j]) for r in rest) if rest else float("nan")
        print(f"  smallest loss over frames {i + 1}-{j}: fingers on the table >= {lo:.2f} W, others <= {hi:.2f} W")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", choices=("stop", "settled"), default="stop")
    ap.add_argument("--frames", type=int, default=6)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="out/loose_grip.jsonl")
    ap.add_argument("--report", help="only print the table of an earlier run's file")
    a = ap.parse_args()
    if not a.report:
        from sim_harness.evaluation.protocol import TrialSetup
        from sim_harness.objects import load_objects

        open(a.out, "w").close()
        tasks = [(o, "tactile", t, 0, TrialSetup()) for o in load_objects() for t in range(10)]
        tasks += [(o, "mocap", t, 0, TrialSetup(placeable=False)) for o in ("lipstick", "tabasco") for t in range(20)]
        with mp.get_context("spawn").Pool(a.workers, initializer=_init, initargs=(a.reference, a.frames, a.out)) as pool:
            pool.map(_run, tasks, chunksize=1)
    with open(a.report or a.out) as f:
        report([json.loads(line) for line in f])


if __name__ == "__main__":
    main()
