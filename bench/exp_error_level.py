"""What would a lower refusal level of the error head trade? (an experiment, not part of ``make bench``)

Runs the placing evaluation's trials of one estimator (the protocol of ``place-by-touch evaluate``)
with every network estimate's ``error_probability`` logged, then replays the first estimate's
refusal offline for levels t = 0.05 ... 0.5: a trial whose first estimate (one window: its whole
and both halves) exceeds t would have ended ``low_confidence`` with the object held. Exact for
that estimate; later re-estimates (the slip checks) would be refused more often too, which leaves
those checks undecided: not simulated. Prints, per seed and level, the placements, the training /
unseen success and the unsafe outcomes. docs/design.md, "Measured and not adopted".

    .venv/bin/python bench/exp_error_level.py --seeds 1,0 --workers 2 --out out/error_level.jsonl   # ~21 min
    .venv/bin/python bench/exp_error_level.py --report out/error_level.jsonl
"""

from __future__ import annotations

import argparse
import inspect
import json
import multiprocessing as mp

LEVELS = (0.5, 0.45, 0.4, 0.35, 0.3, 0.25, 0.2, 0.15, 0.1, 0.05)
_LOG: list[tuple[str, bool, str, float | None]] = []


def _caller() -> str:
    """Class name of the behaviour that asked for the estimate."""
    f = inspect.currentframe()
    while f is not None:
        s = f.f_locals.get("self")
        if s is not None and type(s).__module__.startswith("place_skill.behaviours"):
            return type(s).__name__
        f = f.f_back
    return "?"


def _init() -> None:
    """Worker start: wrap the network estimator so that every estimate is logged."""
    from estimators.learned import NetworkEstimator

    inner = NetworkEstimator._estimate

    def logged(self, obs):
        e = inner(self, obs)
        _LOG.append((_caller(), self.error_head is not None, e.status.value, e.extras.get("error_probability")))
        return e

    NetworkEstimator._estimate = logged


def _run(task: tuple) -> dict:
    from sim_harness.evaluation.protocol import run_trial

    _LOG.clear()
    row = run_trial(task)
    keep = ("object", "trial", "success", "failure_code", "unsafe", "angular_error", "wall_time")
    return {"seed": task[3], **{k: row[k] for k in keep}, "log": list(_LOG)}


def first_probability(row: dict) -> float | None:
    """Largest error probability of the first estimate's window (its whole and halves)."""
    p = [v for who, head, _, v in row["log"] if who == "EstimatePlacingNormal" and head and v is not None]
    return max(p) if p else None


def report(rows: list[dict]) -> None:
    from sim_harness.objects import load_objects

    train = {o.name for o in load_objects().values() if o.set == "train"}
    for seed in sorted({r["seed"] for r in rows}):
        rs = [r for r in rows if r["seed"] == seed]
        print(f"seed {seed}: {len(rs)} trials")
        for t in LEVELS:
            placed, total, unsafe, refused = {"train": 0, "unseen": 0}, {"train": 0, "unseen": 0}, 0, 0
            for r in rs:
                s = "train" if r["object"] in train else "unseen"
                total[s] += 1
                p = first_probability(r)
                if p is not None and p > t:
                    refused += 1
                    continue
                placed[s] += bool(r["success"])
                unsafe += bool(r["unsafe"])
            share = {k: 100 * placed[k] / max(total[k], 1) for k in placed}
            print(f"  t={t:.2f}: placed {sum(placed.values()):3d} (training {share['train']:5.1f} %, unseen "
                  f"{share['unseen']:5.1f} %), unsafe {unsafe:2d}, first estimate above t {refused:3d}")
        worst = sorted((round(first_probability(r) or 0.0, 3), r["object"], r["trial"]) for r in rs if r["unsafe"])
        print("  unsafe trials (p, object, trial):", worst)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--estimator", default="tactile")
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="out/error_level.jsonl")
    ap.add_argument("--report", help="only print the table of an earlier run's file")
    a = ap.parse_args()
    if a.report:
        with open(a.report) as f:
            report([json.loads(line) for line in f])
        return
    from sim_harness.evaluation.protocol import TrialSetup
    from sim_harness.objects import load_objects

    names = list(load_objects())
    tasks = [(o, a.estimator, t, int(s), TrialSetup()) for s in a.seeds.split(",") for o in names for t in range(a.trials)]
    rows = []
    with mp.get_context("spawn").Pool(a.workers, initializer=_init) as pool, open(a.out, "w") as f:
        for r in pool.imap_unordered(_run, tasks):
            rows.append(r)
            f.write(json.dumps(r) + "\n")
            f.flush()
    report(rows)


if __name__ == "__main__":
    main()
