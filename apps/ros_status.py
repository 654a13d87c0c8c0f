"""What the skill node tells about itself: the tree snapshot on ``~/tree`` and the ``diagnostics``
status (tree state, last failure, the run's ticks and how many re-read old pad images, every
stream's age, the last rejected pad image and why)."""

from __future__ import annotations

import json

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

REJECTION_MEMORY = 5.0  # s a rejected pad image keeps the diagnostics at WARN
STREAMS = ("joints", "left", "right", "wrench", "mocap")


def tree_snapshot(root, running: bool) -> str:
    """JSON: the subtree's status, the running behaviour and each phase's status (the leaves)."""
    return json.dumps({
        "status": root.status.name, "running": running,
        "tip": root.tip().name if root.tip() is not None else None,
        "phases": [{"name": c.name, "status": c.status.name} for c in root.iterate() if not c.children],
    })


def diagnostics(name: str, root, running: bool, last_result: dict | None, robot, estimator: str,
                ticks: tuple[int, int, int]) -> DiagnosticArray:
    """One DiagnosticStatus: ERROR after a failed run, WARN while a rejected pad image is recent.
    ``ticks``: (tree ticks, ticks that re-read pad images an earlier tick read, ticks the pad pacing
    let through on old images after its wait) of the current or last run."""
    st = DiagnosticStatus(name=name, hardware_id="place_by_touch")
    tip = root.tip().name if root.tip() is not None else ""
    st.level, st.message = DiagnosticStatus.OK, "running" if running else "idle"
    if last_result and not last_result.get("success") and not running:
        st.level = DiagnosticStatus.ERROR
        st.message = f"last run failed: {last_result.get('failure_code')}: {last_result.get('failure_message')}"
    r = robot
    if r.rejected is not None and r.rejected_at is not None and r.now() - r.rejected_at < REJECTION_MEMORY:
        st.level = max(st.level, DiagnosticStatus.WARN)
        st.message = f"pad image rejected: {r.rejected}"
    st.values = [KeyValue(key="tree_status", value=root.status.name), KeyValue(key="running_behaviour", value=tip),
                 KeyValue(key="estimator", value=estimator), KeyValue(key="ticks", value=str(ticks[0])),
                 KeyValue(key="ticks.repeated_pads", value=str(ticks[1])),
                 KeyValue(key="ticks.after_wait", value=str(ticks[2]))]
    for key in STREAMS:
        age = r.age(key)
        st.values.append(KeyValue(key=f"age.{key}", value="never" if age is None else f"{age:.3f}"))
    arr = DiagnosticArray()
    arr.status = [st]
    return arr
