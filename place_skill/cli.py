"""``place-by-touch`` command line: collect, train, tables, demo, evaluate, render.

The CLI is the composition root: it alone may import ``sim_harness`` (lazily, per command).
Progress and logs go to stderr; ``--json`` prints exactly one JSON object on stdout.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path


def _emit(obj: dict, as_json: bool, human: str) -> None:
    if as_json:
        print(json.dumps(obj))
    else:
        print(human)


def cmd_collect(a: argparse.Namespace) -> int:
    from sim_harness.collect import collect
    from sim_harness.objects import ObjectFileError, load_objects

    try:
        lib = load_objects(a.objects_file)
    except ObjectFileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    names = [n.strip() for n in a.objects.split(",") if n.strip()]
    unknown = [n for n in names if n not in lib]
    if unknown or not names:
        print(f"error: unknown object(s) {unknown}; known: {sorted(lib)}", file=sys.stderr)
        return 2
    ds = collect(names, a.samples, a.workers, a.seed, a.objects_file, progress=not a.no_progress)
    path = ds.save(a.out)
    _emit(
        {"samples": len(ds), "path": str(path), "wall_time_s": ds.meta["wall_time_s"],
         "grasp_failures": ds.meta["grasp_failures"]},
        a.json,
        f"wrote {len(ds)} samples to {path} in {ds.meta['wall_time_s']} s",
    )
    return 0


def _plot_losses(res, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    h = res.history
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(h["train"], lw=0.6, alpha=0.6, label="train (batch)")
    ax.plot(h["test"], lw=0.6, alpha=0.6, label="held-out (after each batch)")
    ax.plot(h["test_running_mean"], lw=1.5, label=f"held-out, mean of last {res.config.window}")
    ax.axhline(res.best_test_loss, color="k", ls="--", lw=0.8, label=f"best running mean {res.best_test_loss:.4f} rad")
    ax.set_yscale("log")
    ax.set_xlabel("batch")
    ax.set_ylabel("angular loss (rad)")
    ax.set_title(f"{res.config.variant}: {res.config.epochs} epochs")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def train_variants(data_path: Path, variants: list[str], epochs: int, seed: int, out: Path, augment: bool, progress: bool) -> dict:
    """Train each variant on one dataset; write <variant>.pt, _metrics.json and _loss.png to out."""
    from tqdm import tqdm

    from estimators.model_io import save_model
    from estimators.train import TrainConfig, result_meta, train
    from sim_harness.dataset import load_dataset

    ds = load_dataset(data_path)
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    for v in variants:
        bar = tqdm(desc=f"train {v}", unit="batch", disable=not progress)

        def on_batch(step, total, loss, bar=bar):
            bar.total = total
            bar.update(1)
            bar.set_postfix(loss=f"{loss:.3f}")

        res = train(ds.arrays, TrainConfig(variant=v, epochs=epochs, seed=seed, augment=augment), on_batch)
        bar.close()
        meta = result_meta(res, ds.meta, str(data_path))
        save_model(res.net, out / f"{v}.pt", meta)
        (out / f"{v}_metrics.json").write_text(json.dumps(meta["metrics"], indent=2))
        _plot_losses(res, out / f"{v}_loss.png")
        results[v] = meta["metrics"]
    return results


def table1_markdown(results: dict, command: str) -> str:
    paper = {"tactile": 0.03, "ft": 0.43, "tactile_ft": 0.05}
    cols = [v for v in ("tactile", "ft", "tactile_ft") if v in results]
    names = {"tactile": "Tactile", "ft": "F/T", "tactile_ft": "Tactile + F/T"}
    lines = [
        "| | " + " | ".join(names[c] for c in cols) + " |",
        "|---|" + "---|" * len(cols),
        "| Test loss (rad), ours (simulation) | "
        + " | ".join(f"{results[c]['best_test_loss_running_mean']:.3f}" for c in cols) + " |",
        "| Test loss (rad), paper (real robot) | " + " | ".join(f"{paper[c]:.2f}" for c in cols) + " |",
        "| Test loss of the kept weights, whole held-out set | "
        + " | ".join(f"{results[c]['test_loss_of_kept_weights']:.3f}" for c in cols) + " |",
        "| Training time (s, 2 CPU cores) | " + " | ".join(f"{results[c]['wall_time_s']:.0f}" for c in cols) + " |",
    ]
    return (
        "# Table I: held-out test loss by input modality\n\n"
        "Lowest running mean of the held-out loss over 10 consecutive batches, as in the paper.\n"
        "Like the paper, this figure selects the checkpoint on the held-out split, so it is optimistic;\n"
        "the placing evaluation (docs/results.md) runs on fresh simulated episodes.\n\n"
        + "\n".join(lines)
        + f"\n\nRegenerate with:\n\n    {command}\n"
    )


def cmd_train(a: argparse.Namespace) -> int:
    from estimators.network import VARIANTS
    from sim_harness.dataset import DatasetError

    variants = list(VARIANTS) if a.variant == "all" else [a.variant]
    try:
        results = train_variants(a.data, variants, a.epochs, a.seed, a.out, a.augment, not a.no_progress)
    except DatasetError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if a.table:
        a.table.parent.mkdir(parents=True, exist_ok=True)
        a.table.write_text(table1_markdown(results, "make models"))
    _emit({"variants": results, "out": str(a.out)}, a.json, json.dumps(results, indent=2))
    return 0


def cmd_demo(a: argparse.Namespace) -> int:
    import estimators
    from sim_harness.demo import run_demo
    from sim_harness.objects import ObjectFileError

    if a.estimator not in estimators.available():
        print(f"error: unknown estimator {a.estimator!r}; available: {', '.join(estimators.available())}", file=sys.stderr)
        return 2
    say = (lambda m: print(m, file=sys.stderr)) if a.json else print
    try:
        d = run_demo(a.object, a.estimator, a.seed, a.out, a.objects_file, a.theta, a.arm_pose, say)
    except (KeyError, ObjectFileError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    (Path(a.out) / "result.json").write_text(json.dumps(d, indent=2, default=float))
    if a.json:
        print(json.dumps(d, default=float))
    else:
        print(f"pictures: {', '.join(d['files'].values())}")
    return 0


def cmd_evaluate(a: argparse.Namespace) -> int:
    import estimators
    from sim_harness.evaluate import evaluate
    from sim_harness.objects import ObjectFileError, select_objects

    methods = [m.strip() for m in a.methods.split(",") if m.strip()]
    unknown = [m for m in methods if m not in estimators.available()]
    if unknown or not methods:
        print(f"error: unknown method(s) {unknown}; available: {', '.join(estimators.available())}", file=sys.stderr)
        return 2
    try:
        objects = select_objects(a.objects)
    except ObjectFileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    command = " ".join(["place-by-touch", "evaluate", "--objects", a.objects, "--methods", a.methods,
                        "--trials", str(a.trials), "--workers", str(a.workers), "--seed", str(a.seed), "--out", str(a.out)])
    res = evaluate(objects, methods, a.trials, a.workers, a.seed, a.out,
                   a.objects if a.objects.endswith((".yaml", ".yml")) else None, not a.no_progress, command)
    lines = [f"{m:11s} success {100 * s['success_rate']:5.1f} %  mean angular error "
             + ("-" if s["mean_angular_error"] is None else f"{s['mean_angular_error']:.3f} rad")
             for m, s in res["methods"].items()]
    _emit(res, a.json, "\n".join(lines) + f"\nwrote {a.out}/report.md, trials.csv, results.png in {res['wall_time_s']} s")
    return 0


def cmd_ros(a: argparse.Namespace) -> int:
    ros_args = ["--ros-args", *a.ros_args] if a.ros_args else None
    if a.which == "skill":
        from place_skill.ros.skill_node import main as skill_main

        return skill_main(ros_args)
    from sim_harness.ros_sim_node import main as sim_main

    return sim_main(ros_args)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="place-by-touch", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)

    c = sub.add_parser("collect", help="record tactile samples in simulation (paper protocol)")
    c.add_argument("--objects", default="cylinder,cuboid", help="comma-separated object names")
    c.add_argument("--objects-file", default=None, help="YAML object file (default: built-in library)")
    c.add_argument("--samples", type=int, default=1600, help="total samples, split evenly over objects")
    c.add_argument("--workers", type=int, default=2)
    c.add_argument("--seed", type=int, default=0)
    c.add_argument("--out", type=Path, default=Path("out/dataset.npz"))
    c.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    c.add_argument("--no-progress", action="store_true")
    c.set_defaults(func=cmd_collect)

    t = sub.add_parser("train", help="train the network (paper protocol)")
    t.add_argument("--data", type=Path, required=True, help="dataset file from 'collect'")
    t.add_argument("--variant", choices=["tactile", "tactile_ft", "ft", "all"], default="tactile")
    t.add_argument("--epochs", type=int, default=40)
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--out", type=Path, default=Path("out/models"))
    t.add_argument("--augment", action="store_true", help="sensor-nuisance augmentation")
    t.add_argument("--table", type=Path, default=None, help="also write Table I (Markdown) here")
    t.add_argument("--json", action="store_true")
    t.add_argument("--no-progress", action="store_true")
    t.set_defaults(func=cmd_train)

    d = sub.add_parser("demo", help="one simulated hand-over + PlaceByTouch episode")
    d.add_argument("--object", default="cylinder")
    d.add_argument("--objects-file", default=None, help="YAML object file (default: built-in library)")
    d.add_argument("--estimator", default="tactile")
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--theta", type=float, default=None, help="in-hand angle (deg); default: random from the seed")
    d.add_argument("--arm-pose", type=int, default=None, choices=range(5), help="placing pose index; default seed % 5")
    d.add_argument("--out", type=Path, default=Path("out/demo"))
    d.add_argument("--json", action="store_true")
    d.set_defaults(func=cmd_demo)

    e = sub.add_parser("evaluate", help="the paper's placing protocol in simulation (Tables II, III)")
    e.add_argument("--objects", default="train", help="train | unseen | all | a comma list | FILE.yaml")
    e.add_argument("--methods", default="mocap,tactile,tactile_ft,ft,pca,hough")
    e.add_argument("--trials", type=int, default=20, help="per object and method (5 arm poses x 4 in-hand poses)")
    e.add_argument("--workers", type=int, default=2)
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--out", type=Path, default=Path("out/eval"))
    e.add_argument("--json", action="store_true")
    e.add_argument("--no-progress", action="store_true")
    e.set_defaults(func=cmd_evaluate)

    r = sub.add_parser("ros", help="ROS 2 nodes: the skill, or the simulator as a robot")
    r.add_argument("which", choices=["skill", "sim"])
    r.add_argument("ros_args", nargs=argparse.REMAINDER, help="after --ros-args: -p name:=value, -r from:=to")
    r.set_defaults(func=cmd_ros)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
