"""Estimators on the real recordings: does an estimate stay put while the object does not move?

Each recording is ~0.7 s of lowering with the object fixed in the hand, so every frame pair before
table contact should give the same placing normal. Per recording and estimator, for single frames
and for the skill's windows (``estimators.window``: ``WINDOW`` frames, sliding by half a window):
how many came back ``ok``, ``low_confidence`` or otherwise, and the largest angle between two
``ok`` estimates (``jump_rad``; the goal is <= 0.1 rad, or no ``ok`` at all). Wrench-based variants are
left out: the recordings' wrench is untared and in ``wrist_ft_link``. The in-plane angle of each
estimate (rad, from -z_G towards +x_G) is reported beside the tracker's ``object_angle``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

import estimators
from estimators.sensor_profile import SensorProfile
from estimators.types import Observation
from estimators.window import window_estimate
from sim_harness.calibration.real_data import Recording

METHODS = ("tactile", "pca", "hough")
JUMP_LIMIT = 0.1  # rad
WINDOW = 20  # frames (~0.1 s at the recordings' ~200 Hz)
WINDOW_JUMP = 0.05  # rad: the skill's default for a window's halves (PlaceConfig.estimate_max_jump)


def _max_pairwise_angle(z: np.ndarray) -> float:
    if len(z) < 2:
        return 0.0
    return float(np.arccos(np.clip((z @ z.T).min(), -1, 1)))


def estimate_recordings(recs: Sequence[Recording], profile: SensorProfile, methods: Sequence[str] = METHODS) -> dict:
    ests, errors = {}, {}
    for m in methods:
        try:
            ests[m] = estimators.create(m)
        except Exception as exc:  # e.g. a model file of an older format
            errors[m] = f"{type(exc).__name__}: {exc}"
    out: dict = {"jump_limit_rad": JUMP_LIMIT, "recordings": {}, "unavailable": errors}
    for rec in recs:
        frames = rec.frames_before_contact(n=10_000)
        row = {"object_angle_rad": float(rec.object_angle[0]), "frames": len(frames)}
        obs = [Observation(f, np.eye(3), layout=profile.layout) for f in frames]
        windows = [obs[i : i + WINDOW] for i in range(0, len(obs) - WINDOW + 1, WINDOW // 2)]
        for m, est in ests.items():
            row[m] = {"frames": _judge([est.estimate(o) for o in obs]),
                      "windows": _judge([window_estimate(est, w, WINDOW_JUMP) for w in windows])}
        out["recordings"][rec.name] = row
    for m in ests:
        out[m] = {}
        for kind in ("frames", "windows"):
            rows = [r[m][kind] for r in out["recordings"].values()]
            out[m][kind] = {
                "recordings_stable": sum(r["stable"] for r in rows),
                "recordings_with_ok": sum(r["jump_rad"] is not None for r in rows),
                "recordings": len(rows),
                "max_jump_rad": max((r["jump_rad"] for r in rows if r["jump_rad"] is not None), default=None),
            }
    return out


def _judge(estimates: list) -> dict:
    counts: dict[str, int] = {}
    for e in estimates:
        counts[e.status.value] = counts.get(e.status.value, 0) + 1
    z = np.array([e.z_p_G for e in estimates if e.ok])
    jump = _max_pairwise_angle(z) if len(z) else None
    angle = None if not len(z) else float(np.median(np.arctan2(z[:, 0], -z[:, 2])))
    return {"counts": counts, "jump_rad": jump, "in_plane_angle_rad": angle, "stable": jump is None or jump <= JUMP_LIMIT}
