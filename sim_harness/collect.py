"""Data collection with the paper's protocol: per arm pose, ten in-hand poses over 160 deg.

Each group (object, arm pose) is an independent task seeded from (seed, object, group), so the
samples do not depend on the number of workers or the backend. With ``randomise`` (the default)
every hand-over draws its own pad sensor around the profile's calibrated values (domain
randomisation; the ranges are the profile's ``randomisation`` section, each draw is kept in the
dataset's metadata). With ``vary_shapes`` = f > 0 a share f of the groups holds a variant of its
primitive instead (random size, mass, friction and material: ``sim_harness/shape_variation.py``),
also kept in the metadata. Every group gets a fresh pybullet world (docs/design.md 6): a world
kept across groups carried contact state from one group into the next, so the same seed gave
different samples with other workers, another scheduling or an earlier collection in the process.
"""

from __future__ import annotations

import time
from dataclasses import asdict

import numpy as np

PER_POSE = 10


def _group_seed(seed: int, obj_index: int, group: int) -> np.random.SeedSequence:
    return np.random.SeedSequence([seed, obj_index, group])


def collect_group(args: tuple) -> tuple[list[dict], int]:
    """Samples of one (object, arm pose) group, in a world of its own; returns (samples, failed
    grasp attempts)."""
    from sim_harness.objects import load_objects
    from sim_harness.pad_model import PadSensor, randomised_params
    from sim_harness.scenario import (
        GRASP_MARGIN,
        GraspError,
        HandOver,
        ObjectDoesNotFitError,
        perform_handover,
        protocol_angles,
        random_arm_pose,
        sample_in_hand,
    )
    from sim_harness.shape_variation import WIDTH_MARGIN, draw_variant
    from sim_harness.world import SimWorld

    obj_name, obj_index, group, n, seed, objects_file, robot, sensor, randomise, vary_shapes = args
    spec = load_objects(objects_file)[obj_name]
    with SimWorld(seed=0, robot=robot, sensor=sensor) as world:
        prof = world.sensors.pad.profile
        rng = np.random.default_rng(_group_seed(seed, obj_index, group))
        world.rng = np.random.default_rng(rng.integers(2**31))
        arm = random_arm_pose(world.profile, rng)
        clearance = world.profile.gripper.palm_clearance
        shape = None
        if vary_shapes > 0 and rng.uniform() < vary_shapes:
            spec, shape = draw_variant(spec, 2 * world.profile.gripper.open - GRASP_MARGIN - WIDTH_MARGIN, rng)
            shape = shape.as_dict()
        samples, failures = [], 0
        for k, theta in enumerate(protocol_angles(n, rng)):
            draw = None
            if randomise:
                params = randomised_params(prof, rng)
                world.sensors.use(PadSensor(prof, params, seed=int(rng.integers(2**31))))
                draw = params.as_dict()
            try:
                in_hand = sample_in_hand(spec, rng, theta, clearance)
            except ObjectDoesNotFitError:  # a variant too tall for this angle: no sample here
                failures += 1
                continue
            for attempt in range(3):
                ho = HandOver(spec, arm, in_hand if attempt == 0 else sample_in_hand(spec, rng, theta, clearance))
                world.sensors.pad.reseed_noise(int(rng.integers(2**31)))
                try:
                    perform_handover(world, ho)
                    break
                except GraspError:
                    failures += 1
            else:
                continue
            T = world.tcp_pose()
            R_WG = T[:3, :3]
            samples.append({
                "tactile": world.tactile(), "wrench": world.wrench(), "R_WG": R_WG,
                "R_GO": R_WG.T @ world.placing_frame_W(), "z_gt": world.placing_normal_W(), "q": world.arm_positions(),
                "arm_pose": obj_index * 100000 + group, "object": obj_name, **asdict(ho.in_hand),
                "_order": (obj_index, group, k), "_sensor": draw, "_shape": shape,
            })
        return samples, failures


def plan_tasks(objects: list[str], samples: int, seed: int, objects_file: str | None, robot: str, sensor: str,
               randomise: bool, vary_shapes: float = 0.0) -> list[tuple]:
    per_obj = [samples // len(objects) + (1 if i < samples % len(objects) else 0) for i in range(len(objects))]
    tasks = []
    for oi, (name, n) in enumerate(zip(objects, per_obj, strict=True)):
        for g in range(int(np.ceil(n / PER_POSE))):
            tasks.append((name, oi, g, min(PER_POSE, n - g * PER_POSE), seed, objects_file, robot, sensor, randomise,
                          vary_shapes))
    return tasks


def collect(
    objects: list[str], samples: int, backend=None, seed: int = 0, objects_file: str | None = None,
    progress: bool = True, robot: str = "tiago", sensor: str | None = None, randomise: bool = True,
    vary_shapes: float = 0.0,
):
    """Collect ``samples`` samples split evenly over ``objects``; a share ``vary_shapes`` (0..1) of
    the groups holds a random variant of its primitive. Returns a Dataset."""
    from importlib.metadata import version

    from tqdm import tqdm

    from estimators.sensor_profile import load_sensor_profile
    from place_skill.robot_profile import load_robot_profile
    from sim_harness.backends import LocalBackend, TaskFailure
    from sim_harness.dataset import FORMAT_VERSION, Dataset
    from sim_harness.pad_model import check_randomisation, parse_params
    from sim_harness.world import SimConfig

    if samples < 1:
        raise ValueError("samples must be >= 1")
    if not 0.0 <= vary_shapes <= 1.0:
        raise ValueError("vary_shapes must be a share in [0, 1]")
    rprof = load_robot_profile(robot)
    sensor = sensor or rprof.sensor_name
    sprof = load_sensor_profile(sensor)
    parse_params(sprof.model, sprof)
    check_randomisation(sprof)
    backend = backend or LocalBackend(1)
    tasks = plan_tasks(objects, samples, seed, objects_file, robot, sensor, randomise, vary_shapes)
    t0 = time.perf_counter()
    out: list[dict] = []
    failures, lost = 0, []
    bar = tqdm(total=samples, desc="collect", unit="sample", disable=not progress)
    try:
        for i, res in backend.map_unordered(collect_group, tasks):
            if isinstance(res, TaskFailure):
                lost.append({"task": i, "reason": res.reason})
                continue
            s, f = res
            out.extend(s)
            failures += f
            bar.update(len(s))
    finally:
        bar.close()
    out.sort(key=lambda s: s.pop("_order"))
    draws = [s.pop("_sensor") for s in out]
    shapes = [s.pop("_shape") for s in out]
    meta = {
        "format_version": FORMAT_VERSION, "package_version": version("place-by-touch"), "seed": seed,
        "objects": objects, "objects_file": objects_file, "samples_requested": samples, "grasp_failures": failures,
        "lost_tasks": lost, "protocol": f"{PER_POSE} in-hand poses over 160 deg per random placing arm pose",
        "robot": rprof.name, "sim": asdict(SimConfig()),
        "sensor": {**sprof.fingerprint(), "model": dict(sprof.model)},
        "randomisation": dict(sprof.randomisation) if randomise else None,
        "sensor_draws": draws if randomise else None,
        "vary_shapes": vary_shapes, "shape_draws": shapes if vary_shapes > 0 else None,
        "wall_time_s": round(time.perf_counter() - t0, 2),
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    return Dataset.from_samples(out, meta)
