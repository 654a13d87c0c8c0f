"""``place-by-touch evaluate``: the paper's placing protocol in simulation (Tables II and III)."""

from __future__ import annotations

import argparse
from pathlib import Path

from apps.cli.common import (
    UserError,
    add_batch_args,
    add_skill_args,
    emit,
    finite_float,
    load_profiles,
    make_backend,
    out_dir,
    positive_int,
    quiet_logging,
    seed,
    skill_config,
    skill_flags,
)


def add_parser(sub) -> None:
    e = sub.add_parser("evaluate", help="the paper's placing protocol in simulation (Tables II, III)",
                       description="Per object and method, 5 arm poses x 4 in-hand poses of full episodes, judged by physics.")
    e.add_argument("--objects", default="train", help="train | unseen | all | a comma list | FILE.yaml")
    e.add_argument("--methods", default="mocap,tactile,tactile_ft,ft,pca,hough", help="comma list of estimators")
    e.add_argument("--trials", type=positive_int, default=20, help="per object and method (default 20)")
    e.add_argument("--seed", type=seed, default=0)
    e.add_argument("--perturb", type=finite_float(0, 1.5), default=0.0, help="turn every estimate by +-this many rad about y_G")
    add_skill_args(e)
    e.add_argument("--any-grasp", action="store_true",
                   help="keep in-hand poses whose fingertips meet the table before the object (default: the object "
                        "slides to 5-15 mm beyond them; docs/design.md 22)")
    add_batch_args(e, Path("out/eval"))
    e.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    import estimators
    from sim_harness.objects import ObjectFileError, select_objects
    from sim_harness.scenario import ObjectDoesNotFitError, check_fits_gripper

    quiet_logging()
    robot, sensor = load_profiles(a)
    methods = [m.strip() for m in a.methods.split(",") if m.strip()]
    unknown = [m for m in methods if not estimators.is_available(m)]
    if unknown or not methods:
        raise UserError(f"argument --methods: unknown method(s) {unknown or a.methods!r}; available: {', '.join(estimators.available())}")
    try:
        objects = select_objects(a.objects)
    except ObjectFileError as exc:
        raise UserError(f"argument --objects: {exc}") from None
    for o in objects:
        try:
            check_fits_gripper(o, robot)
        except ObjectDoesNotFitError as exc:
            raise UserError(f"argument --objects: {exc}") from None
    out = out_dir(a.out)
    from sim_harness.evaluation.protocol import TrialSetup
    from sim_harness.evaluation.run import evaluate

    command = " ".join(["place-by-touch", "evaluate", "--objects", a.objects, "--methods", a.methods, "--trials", str(a.trials),
                        "--seed", str(a.seed), "--robot", a.robot] + (["--sensor", sensor] if sensor else [])
                       + (["--perturb", str(a.perturb)] if a.perturb else []) + skill_flags(a)
                       + (["--any-grasp"] if a.any_grasp else []) + ["--out", str(a.out)])
    config = skill_config(a)
    setup = TrialSetup(a.robot, sensor, a.objects if a.objects.endswith((".yaml", ".yml")) else None, a.perturb,
                       not a.any_grasp, config)
    res = evaluate(objects, methods, a.trials, make_backend(a), a.seed, out, setup, not a.no_progress, command)
    lines = [f"{m:11s} success {100 * s['success_rate']:5.1f} %  mean angular error "
             + ("-" if s["mean_angular_error"] is None else f"{s['mean_angular_error']:.3f} rad") + f"  unsafe {s['unsafe']}"
             for m, s in res["methods"].items()]
    emit(res, a.json, "\n".join(lines) + f"\nwrote {out}/report.md, trials.csv, results.png in {res['wall_time_s']} s")
    return 0
