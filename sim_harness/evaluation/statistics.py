"""Statistics of evaluation rows (one row per trial)."""

from __future__ import annotations

import numpy as np


def stats(rows: list[dict]) -> dict:
    errs = [r["angular_error"] for r in rows if r.get("angular_error") is not None]
    return {
        "trials": len(rows),
        "success_rate": float(np.mean([bool(r["success"]) for r in rows])) if rows else None,
        "mean_angular_error": float(np.mean(errs)) if errs else None,
        "std_angular_error": float(np.std(errs)) if errs else None,
        "crashes": sum(r.get("failure_code") == "crash" for r in rows),
        "unsafe": sum(bool(r.get("unsafe")) for r in rows),
    }


def summarise(rows: list[dict]) -> dict:
    methods = list(dict.fromkeys(r["method"] for r in rows))
    objects = list(dict.fromkeys(r["object"] for r in rows))
    return {
        "methods": {m: stats([r for r in rows if r["method"] == m]) for m in methods},
        "per_object": {o: {m: stats([r for r in rows if r["object"] == o and r["method"] == m]) for m in methods} for o in objects},
    }


def failure_codes(rows: list[dict]) -> dict[str, dict[str, int]]:
    codes: dict[str, dict[str, int]] = {}
    for r in rows:
        if not r["success"]:
            c = codes.setdefault(r["method"], {})
            c[str(r["failure_code"])] = c.get(str(r["failure_code"]), 0) + 1
    return codes
