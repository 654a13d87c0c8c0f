"""Running an evaluation and writing its outputs: trials.csv, report.md, results.png, summary.json."""

from __future__ import annotations

import json
from pathlib import Path

from sim_harness.evaluation.plot import plot
from sim_harness.evaluation.protocol import TrialSetup, run_protocol, write_rows
from sim_harness.evaluation.report import markdown
from sim_harness.evaluation.statistics import summarise


def evaluate(objects: list, methods: list[str], trials: int = 20, backend=None, seed: int = 0,
             out: str | Path = "out/eval", setup: TrialSetup = TrialSetup(), progress: bool = True,
             command: str = "place-by-touch evaluate") -> dict:
    """Run the protocol on ``backend`` (default: this process) and write the outputs to ``out``."""
    from sim_harness.backends import LocalBackend

    if trials < 1:
        raise ValueError("trials must be >= 1")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    backend = backend or LocalBackend(1)
    rows, wall = run_protocol(objects, methods, trials, backend, seed, setup, progress)
    write_rows(rows, out / "trials.csv")
    summary = summarise(rows)
    sets = {o.name: o.set for o in objects}
    sensor = setup.sensor or "the robot's default sensor"
    desc = (f"Robot {setup.robot}, sensor model {sensor}"
            + (f", estimates perturbed by ±{setup.perturb_estimate:g} rad" if setup.perturb_estimate else "")
            + (f", options {setup.config}" if setup.config else "") + ". ")
    (out / "report.md").write_text(markdown(rows, summary, sets, command, wall, desc))
    plot(summary, out / "results.png")
    result = {**summary, "wall_time_s": round(wall, 1), "out": str(out), "trials_per_object_and_method": trials,
              "seed": seed, "objects": [o.name for o in objects], "robot": setup.robot, "sensor": setup.sensor,
              "perturb_estimate": setup.perturb_estimate, "config": setup.config,
              "cpu_seconds": round(sum(r["wall_time"] or 0.0 for r in rows), 1), "backend": backend.describe()}
    (out / "summary.json").write_text(json.dumps(result, indent=2))
    return result
