"""Markdown report of an evaluation: Tables II and III beside the paper's figures."""

from __future__ import annotations

from sim_harness.evaluation.paper import PAPER, PAPER_AVERAGE
from sim_harness.evaluation.statistics import failure_codes, stats

TITLES = {"train": "Table II: training objects", "unseen": "Table III: unseen household objects", "user": "User objects"}


def cell(s: dict | None) -> str:
    if not s or s.get("trials", 0) == 0:
        return "-"
    err = "-" if s["mean_angular_error"] is None else f"{s['mean_angular_error']:.2f} ± {s['std_angular_error']:.2f}"
    return f"{100 * s['success_rate']:.0f} % / {err}"


def paper_cell(v) -> str:
    if v is None:
        return "-"
    suc, m, sd = v
    return f"{suc:g} % / " + ("-" if m is None else f"{m:.2f} ± {sd:.2f}")


def markdown(rows: list[dict], summary: dict, sets: dict[str, str], command: str, wall: float, setup: str = "") -> str:
    methods = list(summary["methods"])
    out = [
        "# Placing results in simulation", "",
        "Each cell: success rate / angular error (rad, mean ± std over trials with an estimate) of "
        "the estimate against ground truth. Success is judged by physics: after release and retreat "
        "the object rests upright on the table. The paper's real-robot figures are in the *paper* rows.",
        "", f"{setup}Regenerate: `{command}` (wall time {wall / 60:.1f} min).",
    ]
    for group in ("train", "unseen", "user"):
        objs = [o for o in summary["per_object"] if sets.get(o) == group]
        if not objs:
            continue
        out += ["", f"## {TITLES[group]}", "", "| Method | | " + " | ".join(objs) + " | Average |", "|---|---|" + "---|" * (len(objs) + 1)]
        for m in methods:
            per = [summary["per_object"][o][m] for o in objs]
            avg = stats([r for r in rows if r["method"] == m and r["object"] in objs])
            out.append(f"| {m} | ours | " + " | ".join(cell(s) for s in per) + f" | {cell(avg)} |")
            if group != "user":
                paper = [PAPER.get(o, {}).get(m) for o in objs]
                if any(paper):
                    out.append("| | paper | " + " | ".join(paper_cell(v) for v in paper) + f" | {paper_cell(PAPER_AVERAGE[group].get(m))} |")
    codes = failure_codes(rows)
    out += ["", "## Failures by code", "", "| Method | failures | unsafe outcomes |", "|---|---|---|"]
    for m in methods:
        fails = ", ".join(f"{k}: {v}" for k, v in sorted(codes.get(m, {}).items())) or "none"
        out.append(f"| {m} | {fails} | {summary['methods'][m]['unsafe']} |")
    return "\n".join(out) + "\n"
