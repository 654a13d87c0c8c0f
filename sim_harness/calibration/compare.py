"""Real vs simulated statistics side by side: a table (Markdown + JSON) and one PNG of histograms.

Simulated images come from hand-overs of the same object (``grasp_snapshots``: physics once, the
contact geometry kept), rendered by the pad model of a sensor profile (``render``), so that the
fit (:mod:`sim_harness.calibration.fit`) can re-render the same grasps under other parameters.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from estimators.sensor_profile import SensorProfile
from sim_harness.calibration.real_data import load_hold, load_recordings
from sim_harness.calibration.statistics import STATISTICS, noise_floor, pair_statistics, summarise
from sim_harness.pad_contact import ContactSnapshot
from sim_harness.pad_model import PadModelParams, PadSensor

NOISE_FRAMES = 20


@dataclass(frozen=True)
class Grasp:
    """One simulated hand-over: its contact snapshot, R^W_G and the ground-truth placing normal in W."""

    snapshot: ContactSnapshot
    R_WG: np.ndarray
    z_gt: np.ndarray


def grasp_snapshots(object_name: str, n: int, seed: int = 0, robot: str | None = None, world=None) -> list[Grasp]:
    """``n`` hand-overs of the object at random placing and in-hand poses (physics once)."""
    from sim_harness.objects import load_objects
    from sim_harness.scenario import (
        GraspError,
        HandOver,
        perform_handover,
        random_arm_pose,
        sample_in_hand,
    )
    from sim_harness.world import SimWorld

    spec = load_objects()[object_name]
    own = world is None
    world = world or SimWorld(seed=seed, robot=robot)
    rng = np.random.default_rng(seed)
    out: list[Grasp] = []
    try:
        clearance = world.profile.gripper.palm_clearance
        while len(out) < n:
            arm = random_arm_pose(world.profile, rng)
            try:
                perform_handover(world, HandOver(spec, arm, sample_in_hand(spec, rng, None, clearance)))
            except GraspError:
                continue
            out.append(Grasp(world.sensors.snapshot(), world.tcp_pose()[:3, :3], world.placing_normal_W()))
    finally:
        if own:
            world.close()
    return out


def render(grasps: Sequence[Grasp], profile: SensorProfile, params: PadModelParams | None = None,
           seed: int = 0, material=None) -> tuple[list[np.ndarray], np.ndarray]:
    """(one image per grasp, NOISE_FRAMES re-reads of the first) under the profile's pad model;
    ``material`` replaces the object's (the fit varies it)."""
    sensor = PadSensor(profile, params, seed=seed)
    rng = np.random.default_rng(seed + 1)
    snaps = [g.snapshot if material is None else replace(g.snapshot, material=material) for g in grasps]
    images = []
    for s in snaps:
        sensor.new_grasp(rng)
        images.append(sensor.read(s))
    still = np.stack([sensor.read(snaps[0]) for _ in range(NOISE_FRAMES)])
    return images, still


def statistics_of(images: Sequence[np.ndarray], still: np.ndarray, profile: SensorProfile) -> dict:
    rows = [pair_statistics(im, profile.layout) for im in images]
    return {"rows": rows, "summary": summarise(rows), "noise_floor": noise_floor(still)}


def real_statistics(folder: str | Path, profile: SensorProfile) -> dict:
    recs = load_recordings(folder, profile)
    images = [r.image() for r in recs]
    out = statistics_of(images, load_hold(folder), profile)
    out["recordings"] = [r.name for r in recs]
    return out


def inside_band(real: dict, sim: dict) -> dict[str, bool]:
    """Per statistic: is the simulated median inside the real 10th-90th percentile band? The noise
    floor counts as inside within a factor of 2 of the real one."""
    out = {k: bool(real["summary"][k]["p10"] <= sim["summary"][k]["median"] <= real["summary"][k]["p90"]) for k in STATISTICS}
    out["noise_floor"] = bool(0.5 <= sim["noise_floor"] / max(real["noise_floor"], 1e-12) <= 2.0)
    return out


# eight statistics of the issue: per-pad ones count when both pads are inside
GROUPS = {
    "lit taxels per pad": ("lit_left", "lit_right"), "peak": ("peak_left", "peak_right"),
    "summed reading": ("sum_left", "sum_right"), "right/left ratio": ("ratio",), "left/right IoU": ("iou",),
    "angle between pad axes": ("axis_deg",), "Hough no-line rate": ("hough_no_line",), "noise floor": ("noise_floor",),
}


def grouped(inside: dict[str, bool]) -> dict[str, bool]:
    return {g: all(inside[k] for k in keys) for g, keys in GROUPS.items()}


def markdown_table(real: dict, sims: dict[str, dict]) -> str:
    """One row per statistic: the real band and median, each simulated median (inside: yes/no)."""
    head = "| statistic | real p10 | real median | real p90 | " + " | ".join(f"{n} median | in band" for n in sims) + " |"
    lines = [head, "|---|---|---|---|" + "---|---|" * len(sims)]
    for k in (*STATISTICS, "noise_floor"):
        if k == "noise_floor":
            r = real["noise_floor"]
            cells = [f"{r:.5f}", f"{r:.5f}", f"{r:.5f}"]
        else:
            s = real["summary"][k]
            cells = [f"{s['p10']:.3g}", f"{s['median']:.3g}", f"{s['p90']:.3g}"]
        for sim in sims.values():
            ins = inside_band(real, sim)[k]
            v = sim["noise_floor"] if k == "noise_floor" else sim["summary"][k]["median"]
            cells += [f"{v:.5f}" if k == "noise_floor" else f"{v:.3g}", "yes" if ins else "**no**"]
        lines.append(f"| {k} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot_histograms(real: dict, sims: dict[str, dict], path: str | Path) -> Path:
    """One PNG: a histogram per statistic, real recordings against each simulated sensor."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = list(STATISTICS)
    fig, axes = plt.subplots(2, (len(keys) + 1) // 2, figsize=(3.0 * ((len(keys) + 1) // 2), 6))
    for ax, k in zip(axes.ravel(), keys, strict=False):
        data = {"real": [r[k] for r in real["rows"]], **{n: [r[k] for r in s["rows"]] for n, s in sims.items()}}
        allv = np.concatenate([np.asarray(v, float)[np.isfinite(v)] for v in data.values()])
        bins = np.linspace(allv.min(), allv.max() + 1e-9, 16) if len(allv) else 10
        for (name, v), colour in zip(data.items(), ("black", "tab:orange", "tab:blue", "tab:green"), strict=False):
            v = np.asarray(v, float)
            ax.hist(v[np.isfinite(v)], bins=bins, density=True, histtype="step" if name == "real" else "stepfilled",
                    alpha=1.0 if name == "real" else 0.35, lw=2 if name == "real" else 1, color=colour, label=name)
        s = real["summary"][k]
        ax.axvspan(s["p10"], s["p90"], color="grey", alpha=0.12)
        ax.set_title(k, fontsize=9)
    for ax in axes.ravel()[len(keys):]:
        ax.axis("off")
    axes.ravel()[0].legend(fontsize=7)
    fig.suptitle("real Myrmex recordings vs simulated hand-overs (grey: real 10th-90th percentile)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return Path(path)
