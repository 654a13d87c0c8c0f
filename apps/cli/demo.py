"""``place-by-touch demo``: one simulated hand-over + PlaceByTouch episode with pictures."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from apps.cli.common import (
    UserError,
    add_robot_args,
    add_skill_args,
    emit,
    finite_float,
    load_profiles,
    out_dir,
    quiet_logging,
    say,
    seed,
    skill_config,
)


def add_parser(sub) -> None:
    d = sub.add_parser("demo", help="one simulated hand-over + PlaceByTouch episode (storyboard, pad images, tree)",
                       description="Hand an object over to the simulated robot and place it by touch.")
    d.add_argument("--object", default="cylinder", help="object name (see --objects-file; default cylinder)")
    d.add_argument("--objects-file", default=None, help="YAML object file (default: the built-in library)")
    d.add_argument("--estimator", default="tactile", help="tactile, tactile_ft, ft, pca, hough, mocap or a plugin")
    d.add_argument("--seed", type=seed, default=0)
    d.add_argument("--theta", type=finite_float(-80, 80), default=None, help="in-hand angle in deg, -80..80 (default: from the seed)")
    d.add_argument("--arm-pose", type=int, default=None, help="placing pose index (default: seed modulo the number of poses)")
    add_skill_args(d)
    add_robot_args(d)
    d.add_argument("--out", type=Path, default=Path("out/demo"))
    d.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    d.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    import estimators
    from sim_harness.objects import ObjectFileError, load_objects
    from sim_harness.scenario import ObjectDoesNotFitError, check_fits_gripper

    quiet_logging()
    robot, sensor = load_profiles(a)
    if not estimators.is_available(a.estimator):
        raise UserError(f"argument --estimator: unknown estimator {a.estimator!r}; available: {', '.join(estimators.available())}")
    try:
        lib = load_objects(a.objects_file)
    except ObjectFileError as exc:
        raise UserError(f"argument --objects-file: {exc}") from None
    if a.object not in lib:
        raise UserError(f"argument --object: unknown object {a.object!r}; known: {', '.join(sorted(lib))}")
    n = len(robot.scenario.evaluation_poses)
    if a.arm_pose is not None and not 0 <= a.arm_pose < n:
        raise UserError(f"argument --arm-pose: must be in 0..{n - 1} for robot {robot.name!r}, got {a.arm_pose}")
    try:
        check_fits_gripper(lib[a.object], robot)
    except ObjectDoesNotFitError as exc:
        raise UserError(f"argument --object: {exc}") from None
    out = out_dir(a.out)
    from sim_harness.demo import run_demo

    try:
        d = run_demo(a.object, a.estimator, a.seed, out, a.objects_file, a.theta, a.arm_pose, say(a), robot=a.robot,
                     sensor=sensor, **skill_config(a))
    except ObjectDoesNotFitError as exc:
        raise UserError(f"argument --theta: {exc}") from None
    (out / "result.json").write_text(json.dumps(d, indent=2, default=float))
    emit(d, a.json, f"pictures: {', '.join(d['files'].values())}")
    return 0
