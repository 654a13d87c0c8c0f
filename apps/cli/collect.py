"""``place-by-touch collect``: tactile samples of simulated hand-overs (the paper's protocol)."""

from __future__ import annotations

import argparse
from pathlib import Path

from apps.cli.common import (
    UserError,
    add_batch_args,
    emit,
    finite_float,
    load_profiles,
    make_backend,
    out_file,
    positive_int,
    seed,
)


def add_parser(sub) -> None:
    c = sub.add_parser("collect", help="record tactile samples of simulated hand-overs (paper protocol, domain-randomised pads)",
                       description="Collect a dataset: per random placing pose, ten in-hand poses over 160 deg.")
    c.add_argument("--objects", default="cylinder,cuboid", help="comma-separated object names (default cylinder,cuboid)")
    c.add_argument("--objects-file", default=None, help="YAML object file (default: the built-in library)")
    c.add_argument("--samples", type=positive_int, default=1600, help="total samples, split evenly over the objects")
    c.add_argument("--seed", type=seed, default=0)
    c.add_argument("--no-randomise", action="store_true", help="use the sensor profile's calibrated values for every sample")
    c.add_argument("--vary-shapes", type=finite_float(0.0, 1.0), default=0.0, metavar="SHARE",
                   help="share (0..1) of the arm poses that hold a random-size variant of the primitive "
                        "(size, mass, friction, material; default 0: the objects as given)")
    add_batch_args(c, Path("out/dataset.npz"))
    c.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    from sim_harness.objects import SHAPES, ObjectFileError, load_objects
    from sim_harness.pad_model import PadModelError
    from sim_harness.scenario import ObjectDoesNotFitError, check_fits_gripper

    robot, sensor = load_profiles(a)
    try:
        lib = load_objects(a.objects_file)
    except ObjectFileError as exc:
        raise UserError(f"argument --objects-file: {exc}") from None
    names = [n.strip() for n in a.objects.split(",") if n.strip()]
    unknown = [n for n in names if n not in lib]
    if unknown or not names:
        raise UserError(f"argument --objects: unknown object(s) {unknown or a.objects!r}; known: {', '.join(sorted(lib))}")
    for n in names:
        try:
            check_fits_gripper(lib[n], robot)
        except ObjectDoesNotFitError as exc:
            raise UserError(f"argument --objects: {exc}") from None
        if a.vary_shapes > 0 and lib[n].shape not in SHAPES:
            raise UserError(f"argument --vary-shapes: object {n!r} is a {lib[n].shape}, not a cylinder or a box")
    out = out_file(a.out, suffix=".npz")
    backend = make_backend(a)
    from sim_harness.collect import collect

    try:
        ds = collect(names, a.samples, backend, a.seed, a.objects_file, not a.no_progress, a.robot, sensor, not a.no_randomise,
                     a.vary_shapes)
    except PadModelError as exc:
        raise UserError(f"argument --sensor: {exc}") from None
    path = ds.save(out)
    m = ds.meta
    emit({"samples": len(ds), "path": str(path), "wall_time_s": m["wall_time_s"], "grasp_failures": m["grasp_failures"],
          "lost_tasks": len(m["lost_tasks"]), "robot": m["robot"], "sensor": m["sensor"]["name"], "randomised": m["randomisation"] is not None,
          "vary_shapes": m["vary_shapes"]},
         a.json, f"wrote {len(ds)} samples to {path} in {m['wall_time_s']} s ({len(m['lost_tasks'])} task(s) lost)")
    return 0
