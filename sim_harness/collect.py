"""Data collection with the paper's protocol: per arm pose, ten in-hand poses over 160 deg.

Each group (object, arm pose) is an independent task seeded from (seed, object, group), so the
samples do not depend on the number of workers. Worker processes each own a pybullet world.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from dataclasses import asdict

import numpy as np

PER_POSE = 10
_WORLD = None


def _world(seed: int):
    global _WORLD
    if _WORLD is None:
        from sim_harness.world import SimWorld

        _WORLD = SimWorld(seed=seed)
    return _WORLD


def _group_seed(seed: int, obj_index: int, group: int) -> np.random.SeedSequence:
    return np.random.SeedSequence([seed, obj_index, group])


def collect_group(args: tuple) -> tuple[list[dict], int]:
    """Samples of one (object, arm pose) group; returns (samples, failed grasp attempts)."""
    from sim_harness.objects import load_objects
    from sim_harness.scenario import (
        GraspError,
        HandOver,
        perform_handover,
        protocol_angles,
        random_arm_pose,
        sample_in_hand,
    )

    obj_name, obj_index, group, n, seed, objects_file = args
    spec = load_objects(objects_file)[obj_name]
    world = _world(seed)
    rng = np.random.default_rng(_group_seed(seed, obj_index, group))
    arm = random_arm_pose(rng)
    samples, failures = [], 0
    for k, theta in enumerate(protocol_angles(n, rng)):
        for _attempt in range(3):
            ho = HandOver(spec, arm, sample_in_hand(spec, rng, theta))
            world.sensor.reseed_noise(int(rng.integers(2**31)))
            try:
                perform_handover(world, ho)
                break
            except GraspError:
                failures += 1
        else:
            continue
        T = world.tcp_pose()
        R_WG = T[:3, :3]
        ih = asdict(ho.in_hand)
        samples.append(
            {
                "tactile": world.tactile(),
                "wrench": world.wrench(),
                "R_WG": R_WG,
                "R_GO": R_WG.T @ world.placing_frame_W(),
                "z_gt": world.placing_normal_W(),
                "q": world.arm_positions(),
                "arm_pose": obj_index * 100000 + group,
                "object": obj_name,
                **ih,
                "_order": (obj_index, group, k),
            }
        )
    return samples, failures


def collect(
    objects: list[str],
    samples: int,
    workers: int = 1,
    seed: int = 0,
    objects_file: str | None = None,
    progress: bool = True,
):
    """Collect ``samples`` samples split evenly over ``objects``. Returns a Dataset."""
    from tqdm import tqdm

    from sim_harness.dataset import FORMAT_VERSION, Dataset
    from sim_harness.tactile import SensorConfig
    from sim_harness.world import SimConfig

    if samples < 1:
        raise ValueError("--samples must be >= 1")
    if workers < 1:
        raise ValueError("--workers must be >= 1")
    per_obj = [samples // len(objects) + (1 if i < samples % len(objects) else 0) for i in range(len(objects))]
    tasks = []
    for oi, (name, n) in enumerate(zip(objects, per_obj, strict=True)):
        for g in range(int(np.ceil(n / PER_POSE))):
            tasks.append((name, oi, g, min(PER_POSE, n - g * PER_POSE), seed, objects_file))
    t0 = time.perf_counter()
    out: list[dict] = []
    failures = 0
    bar = tqdm(total=samples, desc="collect", unit="sample", disable=not progress)
    if workers == 1:
        it = map(collect_group, tasks)
        pool = None
    else:
        pool = mp.get_context("fork").Pool(workers)
        it = pool.imap_unordered(collect_group, tasks)
    try:
        for s, f in it:
            out.extend(s)
            failures += f
            bar.update(len(s))
    finally:
        bar.close()
        if pool is not None:
            pool.close()
            pool.join()
    out.sort(key=lambda s: s.pop("_order"))
    from importlib.metadata import version

    meta = {
        "format_version": FORMAT_VERSION,
        "package_version": version("place-by-touch"),
        "seed": seed,
        "objects": objects,
        "objects_file": objects_file,
        "samples_requested": samples,
        "grasp_failures": failures,
        "protocol": f"{PER_POSE} in-hand poses over 160 deg per random placing arm pose",
        "sim": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(SimConfig()).items()},
        "sensor": asdict(SensorConfig()),
        "wall_time_s": round(time.perf_counter() - t0, 2),
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    return Dataset.from_samples(out, meta)
