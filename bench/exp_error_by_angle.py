"""Where in the in-hand angle does a network estimator fail? (an experiment, not part of ``make bench``)

Collects fresh hand-overs of one object with the collection protocol (``place-by-touch collect``:
in-hand angles theta stratified over +-80 deg; the pads at their calibrated values unless
``--randomise``), runs a model's estimator on each pad image and prints, per 20 deg bin of theta,
the angular error of the placing normal (rad; every estimate, refused or not), the share above
0.2 rad, the share the estimator reports ``ok`` and the error head's median probability.
docs/design.md, "Measured and not adopted", stride 1 (where the cuboid is lost).

    .venv/bin/python bench/exp_error_by_angle.py --object cuboid --samples 320 --seed 77   # ~35 s on 2 workers
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

BIN_DEG = 20.0
BAD_ERROR = 0.2  # rad: the error head's bound


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--object", default="cuboid")
    ap.add_argument("--samples", type=int, default=320)
    ap.add_argument("--seed", type=int, default=77, help="collection seed (the shipped models were trained on seed 0)")
    ap.add_argument("--variant", default="tactile", choices=("tactile", "tactile_ft"))
    ap.add_argument("--model", default=None, help="model file (default: the shipped one)")
    ap.add_argument("--randomise", action="store_true", help="draw the pad parameters per grasp as in training")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", action="store_true", help="one JSON object instead of the table")
    a = ap.parse_args(argv)
    if a.samples < 1 or a.workers < 1:
        print("error: --samples and --workers must be >= 1", file=sys.stderr)
        return 2

    from estimators.learned import NetworkEstimator
    from estimators.types import Observation
    from motion.rotation import angular_error
    from sim_harness.backends import LocalBackend
    from sim_harness.collect import collect
    from sim_harness.objects import load_objects

    if a.object not in load_objects(None):
        print(f"error: --object: unknown object {a.object!r}", file=sys.stderr)
        return 2
    ds = collect([a.object], a.samples, backend=LocalBackend(a.workers), seed=a.seed, progress=False,
                 randomise=a.randomise)
    est = NetworkEstimator(a.variant, a.model)
    theta = np.degrees(ds["theta"])
    err, ok, prob = np.empty(len(ds)), np.empty(len(ds), bool), np.empty(len(ds))
    for i in range(len(ds)):
        e = est.estimate(Observation(tactile=ds["tactile"][i], R_WG=ds["R_WG"][i], wrench=ds["wrench"][i]))
        err[i] = np.nan if e.R_GO is None else angular_error(ds["R_WG"][i], e.R_GO, ds["z_gt"][i])
        ok[i] = e.ok
        prob[i] = e.extras.get("error_probability", np.nan)
    rows = []
    for lo in np.arange(-80.0, 80.0, BIN_DEG):
        m = (theta >= lo) & (theta < lo + BIN_DEG)
        if not m.any():
            continue
        e = err[m]
        rows.append({"theta_deg": [float(lo), float(lo + BIN_DEG)], "n": int(m.sum()),
                     "error_median": float(np.nanmedian(e)), "error_mean": float(np.nanmean(e)),
                     "above_bound": float(np.mean(e > BAD_ERROR)), "ok": float(ok[m].mean()),
                     "error_probability_median": float(np.nanmedian(prob[m]))})
    if a.json:
        print(json.dumps({"object": a.object, "samples": len(ds), "seed": a.seed, "randomise": a.randomise,
                          "model": str(est.model_path), "bins": rows}))
        return 0
    print(f"{a.object}, {len(ds)} samples, seed {a.seed}, pads {'randomised' if a.randomise else 'calibrated'}, "
          f"model {est.model_path}")
    print("theta (deg)    n  error median  mean (rad)  > 0.2 rad  ok    p median")
    for r in rows:
        lo, hi = r["theta_deg"]
        print(f"[{lo:4.0f},{hi:4.0f})  {r['n']:4d}  {r['error_median']:12.3f}  {r['error_mean']:10.3f}  "
              f"{r['above_bound']:9.2f}  {r['ok']:4.2f}  {r['error_probability_median']:8.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
