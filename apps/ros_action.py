"""PlaceByTouch action messages from and to the skill's Python types (both nodes and the client)."""

from __future__ import annotations

import math

import numpy as np

from place_skill.ports import read


def _vector(msg, v) -> None:
    if v is not None:
        msg.x, msg.y, msg.z = (float(x) for x in np.asarray(v, dtype=float)[:3])


def _f(v) -> float:
    return float("nan") if v is None else float(v)


def phase_of(root) -> str:
    tip = root.tip()
    while tip is not None and not hasattr(tip, "phase") and getattr(tip, "children", None):
        tip = tip.children[0]
    if tip is not None and not hasattr(tip, "phase") and getattr(tip, "decorated", None) is not None:
        tip = tip.decorated
    return getattr(tip, "phase", "") if tip is not None else ""


def feedback_message(action, root, namespace: str, elapsed: float):
    fb = action.Feedback(phase=phase_of(root), elapsed=float(elapsed))
    e = read(namespace, "estimate")
    if e is not None and getattr(e, "R_GO", None) is not None:
        fb.estimated = bool(e.ok)
        _vector(fb.placing_normal, e.z_p_G)
        fb.confidence = _f(e.confidence)
    else:
        fb.confidence = float("nan")
    c = read(namespace, "contact")
    fb.touched = c is not None
    fb.contact_height = _f(c.tcp_height) if c is not None else float("nan")
    return fb


def result_message(action, res: dict):
    r = action.Result(success=bool(res.get("success")), failure_code=str(res.get("failure_code") or ""),
                      failure_message=str(res.get("failure_message") or ""), failed_phase=str(res.get("failed_phase") or ""),
                      estimator=str(res.get("estimator") or ""))
    _vector(r.placing_normal, res.get("z_p_G"))
    r.confidence, r.correction_angle = _f(res.get("confidence")), _f(res.get("correction_angle"))
    r.contact_height, r.residual_tilt = _f(res.get("contact_height")), _f(res.get("residual_tilt"))
    times = res.get("phase_times") or {}
    r.phase_names = list(times)
    r.phase_durations = [float(t[1] - t[0]) for t in times.values()]
    import json

    r.result_json = json.dumps(res, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))
    return r


def result_to_dict(r) -> dict:
    """A received Result as plain data (NaN -> None)."""
    n = lambda v: None if math.isnan(v) else v  # noqa: E731
    return {
        "success": r.success, "failure_code": r.failure_code or None, "failure_message": r.failure_message or None,
        "failed_phase": r.failed_phase or None, "estimator": r.estimator,
        "placing_normal": [r.placing_normal.x, r.placing_normal.y, r.placing_normal.z],
        "confidence": n(r.confidence), "correction_angle": n(r.correction_angle), "contact_height": n(r.contact_height),
        "residual_tilt": n(r.residual_tilt), "phase_durations": dict(zip(r.phase_names, r.phase_durations, strict=False)),
    }


def action_type():
    """The generated action type, or None when the interface package was not built (make interfaces)."""
    try:
        from place_by_touch_interfaces.action import PlaceByTouch

        return PlaceByTouch
    except ImportError:
        return None


def json_default(o):
    """json.dumps ``default``: arrays as lists, anything else as its string."""
    if isinstance(o, np.ndarray | np.generic):
        return o.tolist()
    return str(o)
