"""``place-by-touch calibrate``: real Myrmex recordings against simulated hand-overs."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from apps.cli.common import UserError, emit, out_dir, positive_int, say, seed

DEFAULT_REAL = "../shared/real_myrmex"


def add_parser(sub) -> None:
    c = sub.add_parser("calibrate", help="compare the simulated pads with real Myrmex recordings (statistics, histograms)",
                       description="Statistics of real recordings and of simulated hand-overs of the same object, side by side.")
    c.add_argument("--real", type=Path, default=Path(DEFAULT_REAL), help=f"folder of the recordings (default {DEFAULT_REAL})")
    c.add_argument("--object", default="cuboid", help="simulated object (the recordings hold the cuboid)")
    c.add_argument("--sensors", default="myrmex_16x16,ideal", help="comma list of sensor profiles to compare")
    c.add_argument("--samples", type=positive_int, default=60, help="simulated hand-overs")
    c.add_argument("--seed", type=seed, default=0)
    c.add_argument("--fit", type=positive_int, default=None, metavar="N", help="also fit the pad model (N evaluations)")
    c.add_argument("--no-paper-targets", action="store_true", help="fit to the recordings' statistics only")
    c.add_argument("--out", type=Path, default=Path("out/calibration"))
    c.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    c.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    from estimators.sensor_profile import SensorProfileError, load_sensor_profile
    from sim_harness.calibration.compare import (
        grasp_snapshots,
        grouped,
        inside_band,
        markdown_table,
        plot_histograms,
        real_statistics,
        render,
        statistics_of,
    )
    from sim_harness.calibration.real_data import RealDataError, load_recordings
    from sim_harness.objects import load_objects

    out = out_dir(a.out)
    if a.object not in load_objects():
        raise UserError(f"argument --object: unknown object {a.object!r}; known: {', '.join(sorted(load_objects()))}")
    try:
        profiles = {n: load_sensor_profile(n) for n in (s.strip() for s in a.sensors.split(",")) if n}
    except SensorProfileError as exc:
        raise UserError(f"argument --sensors: {exc}") from None
    if not profiles:
        raise UserError("argument --sensors: give at least one sensor profile")
    first = next(iter(profiles.values()))
    try:
        real = real_statistics(a.real, first)
        recs = load_recordings(a.real, first)
    except RealDataError as exc:
        raise UserError(f"argument --real: {exc}", "bad_input") from None
    log = say(a)
    log(f"real: {len(real['rows'])} recordings from {a.real}; simulating {a.samples} hand-overs of {a.object}")
    grasps = grasp_snapshots(a.object, a.samples, a.seed)
    sims = {}
    for name, prof in profiles.items():
        imgs, still = render(grasps, prof, seed=a.seed)
        sims[name] = statistics_of(imgs, still, prof)
    out.mkdir(parents=True, exist_ok=True)
    table = markdown_table(real, sims)
    plot_histograms(real, sims, out / "histograms.png")
    result = {"real": {"summary": real["summary"], "noise_floor": real["noise_floor"], "recordings": real["recordings"]},
              "object": a.object, "samples": a.samples, "sensors": {}}
    for name, s in sims.items():
        g = grouped(inside_band(real, s))
        result["sensors"][name] = {"summary": s["summary"], "noise_floor": s["noise_floor"], "inside": g,
                                   "inside_count": sum(g.values()), "of": len(g)}
    result.update(_labels_and_estimates(recs, first))
    if a.fit:
        result["fit"] = _fit(a, real, first, grasps, log)
    (out / "table.md").write_text(table)
    (out / "calibration.json").write_text(json.dumps(result, indent=2, default=float))
    counts = ", ".join(f"{n}: {r['inside_count']}/{r['of']} statistics inside the real band" for n, r in result["sensors"].items())
    emit(result, a.json, table + f"\n{counts}\nlabels: {result['labels']['verdict']}\nwrote {out}/table.md, histograms.png, calibration.json")
    return 0


def _labels_and_estimates(recs, profile) -> dict:
    from place_skill.robot_profile import load_robot_profile
    from sim_harness.calibration.labels import label_report
    from sim_harness.calibration.real_estimates import estimate_recordings

    labels = label_report(recs, load_robot_profile("tiago").kinematics())
    return {"labels": labels, "real_estimates": estimate_recordings(recs, profile)}


def _fit(a, real, profile, grasps, log) -> dict:
    from sim_harness.calibration.compare import grasp_snapshots
    from sim_harness.calibration.fit import as_yaml, fit

    g = {"cuboid": grasps}
    if not a.no_paper_targets:
        g["cylinder"] = grasp_snapshots("cylinder", a.samples, a.seed + 1)

    def progress(it, r):
        log(f"fit {it}: loss {r.loss:.2f}, PCA error {', '.join(f'{k} {v:.2f}' for k, v in r.pca_error.items())} rad")

    res = fit(real, profile, g, a.fit, a.seed, not a.no_paper_targets, progress)
    log("fitted values:\n" + as_yaml(res))
    return {"loss": res.loss, "params": res.params.as_dict(), "material": {"edge_gain": res.material.edge_gain,
            "edge_length": res.material.edge_length}, "pca_error": res.pca_error, "paper_targets": not a.no_paper_targets,
            "evaluations": res.evaluations, "wall_time_s": round(res.wall_time_s, 1), "yaml": as_yaml(res)}
