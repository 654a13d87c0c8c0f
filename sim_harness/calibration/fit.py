"""Fitting the pad model to the real recordings: a seeded random search over its geometric and
electronic parameters (and the PLA edge term), re-rendering the same simulated grasps each time.

Loss: for each statistic of :mod:`~sim_harness.calibration.statistics`, the squared distance of the
simulated median from the real median in units of the real 10th-90th percentile band. With
``paper_targets`` the search also pulls the PCA baseline's mean error towards the paper's
real-robot figures (cuboid >= 0.55 rad, cylinder <= 0.08 rad; Table II): those are measurements of
the same sensor too, and the only ones about cylinders; the report says when they were used.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from estimators.linefit import PCAEstimator
from estimators.sensor_profile import SensorProfile
from estimators.types import Observation
from motion.rotation import normal_error
from sim_harness.calibration.compare import Grasp, render, statistics_of
from sim_harness.calibration.statistics import STATISTICS
from sim_harness.materials import Material, material
from sim_harness.pad_model import PadModelParams, parse_params

PAPER_PCA = {"cuboid": 0.55, "cylinder": 0.08}  # rad: bounds from the paper's 0.83 and 0.07 (Table II)


@dataclass
class FitResult:
    params: PadModelParams
    material: Material
    loss: float
    summary: dict
    noise_floor: float
    pca_error: dict[str, float]
    evaluations: int
    wall_time_s: float


def pca_error(grasps: Sequence[Grasp], images: Sequence[np.ndarray], profile: SensorProfile) -> float:
    """Mean angular error (rad) of the authors' PCA (threshold 0.05) on rendered grasps; pi/2 when
    it gives no axis at all."""
    pca = PCAEstimator(threshold=0.05, layout=profile.layout)
    errs = []
    for g, im in zip(grasps, images, strict=True):
        e = pca.estimate(Observation(im, g.R_WG, layout=profile.layout))
        errs.append(np.pi / 2 if e.R_GO is None else normal_error(g.R_WG, e.z_p_G, g.z_gt))
    return float(np.mean(errs))


def loss(real: dict, sim: dict) -> float:
    total = 0.0
    for k in STATISTICS:
        r, s = real["summary"][k], sim["summary"][k]["median"]
        width = max(r["p90"] - r["p10"], 1e-3)
        total += ((s - r["median"]) / width) ** 2 if np.isfinite(s) else 10.0
    return total


def _perturb(p: PadModelParams, mat: Material, rng: np.random.Generator, scale: float, fresh: bool):
    if fresh:
        mis = tuple(tuple(rng.uniform(-4, 4, 2)) for _ in range(2))
        return replace(
            p, misalignment_deg=mis, misalignment_random_deg=float(rng.uniform(0, 2)),
            taxel_stiffness=float(10 ** rng.uniform(3.5, 5.5)), half_scale_force=float(10 ** rng.uniform(-1.5, 0.5)),
            pad_gain=tuple(float(v) for v in (rng.uniform(0.2, 1.0), rng.uniform(0.5, 1.2))),
            crosstalk_sigma=float(rng.uniform(0, 0.7)),
        ), Material(mat.name, float(rng.uniform(0, 4)), float(rng.uniform(0.001, 0.005)))
    mis = tuple(tuple(float(a + scale * rng.normal(0, 0.7)) for a in pad) for pad in p.misalignment_deg)
    return replace(
        p, misalignment_deg=mis, misalignment_random_deg=float(abs(p.misalignment_random_deg + scale * rng.normal(0, 0.3))),
        taxel_stiffness=float(p.taxel_stiffness * 10 ** (scale * rng.normal(0, 0.15))),
        half_scale_force=float(p.half_scale_force * 10 ** (scale * rng.normal(0, 0.15))),
        pad_gain=tuple(float(np.clip(g + scale * rng.normal(0, 0.08), 0.05, 1.5)) for g in p.pad_gain),
        crosstalk_sigma=float(abs(p.crosstalk_sigma + scale * rng.normal(0, 0.1))),
    ), Material(mat.name, float(abs(mat.edge_gain + scale * rng.normal(0, 0.5))),
                float(np.clip(mat.edge_length + scale * rng.normal(0, 0.0005), 0.0005, 0.01)))


def fit(
    real: dict, profile: SensorProfile, grasps: dict[str, Sequence[Grasp]], iterations: int = 300, seed: int = 0,
    paper_targets: bool = True, on_improve: Callable[[int, FitResult], None] | None = None,
) -> FitResult:
    """Random search (first a global phase, then local steps around the best). ``grasps`` holds
    'cuboid' (required) and, for the paper targets, 'cylinder' grasps."""
    rng = np.random.default_rng(seed)
    base = parse_params(profile.model, profile)
    mat = material("pla")
    best: FitResult | None = None
    t0 = time.perf_counter()
    for it in range(iterations):
        fresh = best is None or (it < iterations // 7 and rng.random() < 0.7)
        scale = 1.0 if it < iterations // 2 else 0.5
        p, m = _perturb(base if best is None else best.params, mat if best is None else best.material, rng, scale, fresh)
        imgs, still = render(grasps["cuboid"], profile, p, seed=seed, material=m)
        sim = statistics_of(imgs, still, profile)
        total = loss(real, sim)
        errors = {"cuboid": pca_error(grasps["cuboid"], imgs, profile)}
        if paper_targets and "cylinder" in grasps:
            cyl, _ = render(grasps["cylinder"], profile, p, seed=seed, material=m)
            errors["cylinder"] = pca_error(grasps["cylinder"], cyl, profile)
            total += 4 * max(0.0, errors["cylinder"] - PAPER_PCA["cylinder"]) / 0.05
            total += 2 * max(0.0, PAPER_PCA["cuboid"] - errors["cuboid"]) / 0.1
        if best is None or total < best.loss:
            best = FitResult(p, m, total, sim["summary"], sim["noise_floor"], errors, it + 1, time.perf_counter() - t0)
            if on_improve is not None:
                on_improve(it, best)
    best.evaluations, best.wall_time_s = iterations, time.perf_counter() - t0
    return best


def as_yaml(result: FitResult) -> str:
    """The fitted values as YAML lines for the profile's ``model`` section and materials.yaml."""
    p, m = result.params, result.material
    (la, lb), (ra, rb) = p.misalignment_deg
    return "\n".join([
        f"  misalignment_deg: {{left: [{la:.2f}, {lb:.2f}], right: [{ra:.2f}, {rb:.2f}]}}",
        f"  misalignment_random_deg: {p.misalignment_random_deg:.2f}",
        f"  taxel_stiffness: {p.taxel_stiffness:.0f}",
        f"  half_scale_force: {p.half_scale_force:.3f}",
        f"  pad_gain: {{left: {p.pad_gain[0]:.3f}, right: {p.pad_gain[1]:.3f}}}",
        f"  crosstalk_sigma: {p.crosstalk_sigma:.3f}",
        f"# materials.yaml, pla: edge_gain {m.edge_gain:.2f}, edge_length {m.edge_length:.5f}",
    ]) + "\n"
