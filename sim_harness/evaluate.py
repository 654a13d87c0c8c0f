"""The paper's evaluation protocol in simulation (Sec. V-C/D): per object and method, 5 arm poses x
4 in-hand poses = 20 placing trials, each a full hand-over + PlaceByTouch episode judged by
physics. Trial parameters depend only on (seed, object, trial index), so every method meets the
same situations. Trials run in worker processes; a crashing trial is recorded with its traceback.
"""

from __future__ import annotations

import csv
import json
import multiprocessing as mp
import time
import traceback
import zlib
from pathlib import Path

import numpy as np

# the paper's real-robot figures: (success %, mean angular error, std) per object and method
PAPER = {
    "cylinder": {"mocap": (90, None, None), "tactile": (95, 0.06, 0.03), "tactile_ft": (90, 0.08, 0.04), "ft": (15, 0.38, 0.26), "pca": (90, 0.07, 0.02), "hough": (80, 0.09, 0.04)},
    "cuboid": {"mocap": (95, None, None), "tactile": (85, 0.17, 0.12), "tactile_ft": (75, 0.16, 0.19), "ft": (25, 0.39, 0.32), "pca": (10, 0.83, 0.42), "hough": (10, 0.76, 0.37)},
    "pringles": {"tactile": (90, 0.07, 0.03), "tactile_ft": (85, 0.13, 0.20), "pca": (90, 0.08, 0.06), "hough": (85, 0.11, 0.06)},
    "glue_bottle": {"tactile": (85, 0.08, 0.04), "tactile_ft": (80, 0.09, 0.04), "pca": (90, 0.07, 0.03), "hough": (80, 0.10, 0.03)},
    "tabasco": {"tactile": (85, 0.10, 0.13), "tactile_ft": (70, 0.16, 0.10), "pca": (15, 0.79, 0.61), "hough": (60, 0.20, 0.30)},
    "mallow_pop": {"tactile": (80, 0.16, 0.10), "tactile_ft": (70, 0.14, 0.10), "pca": (20, 0.70, 0.45), "hough": (50, 0.35, 0.37)},
    "cheez_it": {"tactile": (80, 0.10, 0.06), "tactile_ft": (85, 0.05, 0.06), "pca": (80, 0.09, 0.05), "hough": (70, 0.12, 0.08)},
    "shampoo": {"tactile": (85, 0.06, 0.03), "tactile_ft": (75, 0.10, 0.06), "pca": (75, 0.08, 0.0), "hough": (70, 0.16, 0.32)},
    "lipstick": {"tactile": (90, None, None), "tactile_ft": (80, None, None), "pca": (85, None, None), "hough": (80, None, None)},
}
PAPER_AVERAGE = {
    "train": {"mocap": (92.5, None, None), "tactile": (90, 0.11, 0.08), "tactile_ft": (87.5, 0.12, 0.08), "ft": (20, 0.38, 0.29), "pca": (50, 0.45, 0.22), "hough": (45, 0.42, 0.21)},
    "unseen": {"tactile": (85, 0.09, 0.07), "tactile_ft": (77, 0.12, 0.10), "pca": (65, 0.30, 0.24), "hough": (70, 0.17, 0.17)},
}
FIELDS = [
    "object", "method", "trial", "arm_pose", "theta_deg", "axial", "lateral", "success", "angular_error",
    "failure_code", "failure_message", "tree_status", "contact_height", "correction_angle", "sim_time", "wall_time", "error",
]
N_POSES = 5


def trial_plan(spec, trial: int, seed: int) -> dict:
    """Arm pose index and in-hand pose of one trial: the same for every method."""
    from sim_harness.scenario import MAX_INHAND_ANGLE, sample_in_hand

    rng = np.random.default_rng([seed, zlib.crc32(spec.name.encode()), trial])
    k = trial // N_POSES  # the k-th in-hand pose at this arm pose
    per_pose = 4
    for attempt in range(40):  # an angle of this stratum at which the object fits in the hand
        lo, hi = (k % per_pose, k % per_pose + 1) if attempt < 20 else (0, per_pose)
        theta = -MAX_INHAND_ANGLE + 2 * MAX_INHAND_ANGLE * rng.uniform(lo, hi) / per_pose
        try:
            in_hand = sample_in_hand(spec, rng, theta)
            break
        except ValueError:
            continue
    else:
        raise ValueError(f"{spec.name} fits in the hand at no in-hand angle")
    return {"arm_pose": trial % N_POSES, "in_hand": in_hand, "episode_seed": int(rng.integers(2**31))}


def run_trial(task: tuple) -> dict:
    """One trial; never raises (a crash becomes a row with its traceback)."""
    import py_trees

    from sim_harness.episode import run_episode
    from sim_harness.objects import load_objects
    from sim_harness.scenario import evaluation_arm_poses

    obj, method, trial, seed, objects_file = task
    row = {k: None for k in FIELDS}
    row.update(object=obj, method=method, trial=trial, success=False)
    t0 = time.perf_counter()
    try:
        spec = load_objects(objects_file)[obj]
        plan = trial_plan(spec, trial, seed)
        ih = plan["in_hand"]
        row.update(arm_pose=plan["arm_pose"], theta_deg=round(float(np.degrees(ih.theta)), 3), axial=round(ih.axial, 5), lateral=round(ih.lateral, 5))
        py_trees.blackboard.Blackboard.clear()
        res, harness = run_episode(None, spec, evaluation_arm_poses()[plan["arm_pose"]], ih, estimator=method, seed=plan["episode_seed"])
        harness.world.close()
        row.update(
            success=res.success, angular_error=res.angular_error, failure_code=res.failure_code,
            failure_message=res.failure_message, tree_status=res.tree_status, contact_height=res.contact_height,
            correction_angle=res.correction_angle, sim_time=round(res.sim_time, 3),
        )
    except Exception:
        row.update(failure_code="crash", error=traceback.format_exc())
    row["wall_time"] = round(time.perf_counter() - t0, 3)
    return row


def _stats(rows: list[dict]) -> dict:
    errs = [r["angular_error"] for r in rows if r["angular_error"] is not None]
    return {
        "trials": len(rows),
        "success_rate": float(np.mean([bool(r["success"]) for r in rows])) if rows else None,
        "mean_angular_error": float(np.mean(errs)) if errs else None,
        "std_angular_error": float(np.std(errs)) if errs else None,
        "crashes": sum(r["failure_code"] == "crash" for r in rows),
    }


def summarise(rows: list[dict]) -> dict:
    methods = list(dict.fromkeys(r["method"] for r in rows))
    objects = list(dict.fromkeys(r["object"] for r in rows))
    return {
        "methods": {m: _stats([r for r in rows if r["method"] == m]) for m in methods},
        "per_object": {o: {m: _stats([r for r in rows if r["object"] == o and r["method"] == m]) for m in methods} for o in objects},
    }


def _cell(s: dict | None) -> str:
    if not s or s.get("trials", 0) == 0:
        return "-"
    err = "-" if s["mean_angular_error"] is None else f"{s['mean_angular_error']:.2f} ± {s['std_angular_error']:.2f}"
    return f"{100 * s['success_rate']:.0f} % / {err}"


def _paper_cell(v) -> str:
    if v is None:
        return "-"
    suc, m, sd = v
    return f"{suc:g} % / " + ("-" if m is None else f"{m:.2f} ± {sd:.2f}")


def report_markdown(rows: list[dict], summary: dict, sets: dict[str, str], command: str, wall: float) -> str:
    methods = list(summary["methods"])
    out = [
        "# Placing results in simulation",
        "",
        "Each cell: success rate / angular error (rad, mean ± std over trials with an estimate) of "
        "the estimate against ground truth. Success is judged by physics: after release and retreat "
        "the object rests upright on the table. The paper's real-robot figures are in the *paper* rows.",
        "",
        f"Regenerate: `{command}` (wall time {wall / 60:.1f} min).",
    ]
    titles = {"train": "Table II: training objects", "unseen": "Table III: unseen household objects", "user": "User objects"}
    for group in ("train", "unseen", "user"):
        objs = [o for o in summary["per_object"] if sets.get(o) == group]
        if not objs:
            continue
        out += ["", f"## {titles[group]}", "", "| Method | | " + " | ".join(objs) + " | Average |", "|---|---|" + "---|" * (len(objs) + 1)]
        for m in methods:
            per = [summary["per_object"][o][m] for o in objs]
            avg_rows = [r for r in rows if r["method"] == m and r["object"] in objs]
            out.append(f"| {m} | ours | " + " | ".join(_cell(s) for s in per) + f" | {_cell(_stats(avg_rows))} |")
            if group != "user":
                paper = [PAPER.get(o, {}).get(m) for o in objs]
                if any(paper):
                    out.append("| | paper | " + " | ".join(_paper_cell(v) for v in paper) + f" | {_paper_cell(PAPER_AVERAGE[group].get(m))} |")
    codes: dict[str, dict[str, int]] = {}
    for r in rows:
        if not r["success"]:
            codes.setdefault(r["method"], {}).setdefault(str(r["failure_code"]), 0)
            codes[r["method"]][str(r["failure_code"])] += 1
    out += ["", "## Failures by code", "", "| Method | failures |", "|---|---|"]
    for m in methods:
        out.append(f"| {m} | " + (", ".join(f"{k}: {v}" for k, v in sorted(codes.get(m, {}).items())) or "none") + " |")
    return "\n".join(out) + "\n"


def plot(summary: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    objs = list(summary["per_object"])
    methods = list(summary["methods"])
    x = np.arange(len(objs))
    w = 0.8 / max(1, len(methods))
    fig, axes = plt.subplots(2, 1, figsize=(max(8, 1.2 * len(objs) + 2), 7), sharex=True)
    for i, m in enumerate(methods):
        s = [summary["per_object"][o][m] for o in objs]
        axes[0].bar(x + i * w, [100 * (v["success_rate"] or 0) for v in s], w, label=m)
        axes[1].bar(x + i * w, [v["mean_angular_error"] or 0 for v in s], w, yerr=[v["std_angular_error"] or 0 for v in s], capsize=2)
    axes[0].set_ylabel("success (%)")
    axes[1].set_ylabel("angular error (rad)")
    axes[1].set_xticks(x + 0.4 - w / 2, objs, rotation=30, ha="right")
    axes[0].legend(ncol=len(methods), fontsize=8)
    for ax in axes:
        ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def evaluate(objects: list, methods: list[str], trials: int = 20, workers: int = 1, seed: int = 0,
             out: str | Path = "out/eval", objects_file: str | None = None, progress: bool = True,
             command: str = "place-by-touch evaluate") -> dict:
    """Run the protocol; write trials.csv, report.md, results.png, summary.json into ``out``."""
    from tqdm import tqdm

    if trials < 1 or workers < 1:
        raise ValueError("trials and workers must be >= 1")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tasks = [(o.name, m, t, seed, objects_file) for o in objects for m in methods for t in range(trials)]
    t0 = time.perf_counter()
    rows = []
    bar = tqdm(total=len(tasks), desc="evaluate", unit="trial", disable=not progress)
    pool = mp.get_context("fork").Pool(workers, maxtasksperchild=50) if workers > 1 else None
    try:
        it = pool.imap_unordered(run_trial, tasks) if pool else map(run_trial, tasks)
        for r in it:
            rows.append(r)
            bar.update(1)
    finally:
        bar.close()
        if pool:
            pool.close()
            pool.join()
    order = {(o.name, m): i for i, (o, m) in enumerate((o, m) for o in objects for m in methods)}
    rows.sort(key=lambda r: (order[(r["object"], r["method"])], r["trial"]))
    wall = time.perf_counter() - t0
    with open(out / "trials.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    summary = summarise(rows)
    sets = {o.name: o.set for o in objects}
    (out / "report.md").write_text(report_markdown(rows, summary, sets, command, wall))
    plot(summary, out / "results.png")
    result = {**summary, "wall_time_s": round(wall, 1), "out": str(out), "trials_per_object_and_method": trials,
              "seed": seed, "objects": [o.name for o in objects]}
    (out / "summary.json").write_text(json.dumps(result, indent=2))
    return result
