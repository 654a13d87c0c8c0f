"""``place-by-touch ros place`` and ``ros sim-call``: talk to running nodes without writing rclpy code.

``place`` sends a PlaceByTouch goal to ``<namespace>/place_by_touch_skill/place``, prints each
phase change of the feedback to stderr and the result (one JSON object with ``--json``). Exit 0 on
success, 1 when the skill failed, 2 when it could not be reached, 130 on Ctrl-C (the goal is
cancelled first, which stops the arm). ``sim-call`` calls ``handover`` or ``judge`` of the simulator.
"""

from __future__ import annotations

import json
import sys
import time

from apps.cli.common import UserError


def _node(name: str):
    import rclpy

    from apps.ros_spin import init_without_signals

    init_without_signals()
    return rclpy.create_node(name)


def _prefix(namespace: str) -> str:
    ns = namespace.rstrip("/")
    if ns and not ns.startswith("/"):
        raise UserError(f"argument --namespace: must start with '/', got {namespace!r}")
    return ns


def place(a) -> int:
    import rclpy
    from rclpy.action import ActionClient

    from apps.ros_action import action_type as _action_type
    from apps.ros_action import result_to_dict

    A = _action_type()
    if A is None:
        raise UserError("the PlaceByTouch action is not built: run `make interfaces` (or use the ~/start service)")
    if a.timeout <= 0:
        raise UserError("argument --timeout: must be positive")
    name = f"{_prefix(a.namespace)}/place_by_touch_skill/place"
    node = _node("place_by_touch_client")
    client = ActionClient(node, A, name)
    try:
        if not client.wait_for_server(timeout_sec=min(a.timeout, 30.0)):
            return _unreachable(a, f"no action server at {name} (is `place-by-touch ros skill` running?)")
        goal = A.Goal(estimator=a.estimator or "")
        last = {"phase": None}

        def on_feedback(msg):
            fb = msg.feedback
            if fb.phase != last["phase"]:
                last["phase"] = fb.phase
                print(f"[{fb.elapsed:6.2f} s] phase {fb.phase}", file=sys.stderr)

        fut = client.send_goal_async(goal, feedback_callback=on_feedback)
        rclpy.spin_until_future_complete(node, fut, timeout_sec=10.0)
        handle = fut.result() if fut.done() else None
        if handle is None or not handle.accepted:
            return _unreachable(a, "the skill refused the goal (busy with another run?)")
        res_fut = handle.get_result_async()
        t0 = time.monotonic()
        try:
            while not res_fut.done() and time.monotonic() - t0 < a.timeout:
                rclpy.spin_once(node, timeout_sec=0.1)
        except KeyboardInterrupt:
            handle.cancel_goal_async()
            rclpy.spin_once(node, timeout_sec=1.0)
            raise
        if not res_fut.done():
            c = handle.cancel_goal_async()
            rclpy.spin_until_future_complete(node, c, timeout_sec=5.0)
            raise UserError(f"argument --timeout: no result within {a.timeout:g} s; the goal was cancelled")
        out = result_to_dict(res_fut.result().result)
        out["status"] = {4: "succeeded", 5: "canceled", 6: "aborted"}.get(res_fut.result().status, str(res_fut.result().status))
        _print(a, out, f"{'success' if out['success'] else 'failed'}: {out['failure_code'] or ''} {out['failure_message'] or ''}")
        return 0 if out["success"] else 1
    finally:
        client.destroy()
        node.destroy_node()
        rclpy.try_shutdown()


def sim_call(a) -> int:
    import rclpy
    from std_srvs.srv import Trigger

    name = f"{_prefix(a.namespace)}/place_by_touch_sim/{a.service}"
    node = _node("place_by_touch_sim_client")
    try:
        client = node.create_client(Trigger, name)
        if not client.wait_for_service(timeout_sec=min(a.timeout, 30.0)):
            return _unreachable(a, f"no service {name} (is `place-by-touch ros sim` running?)")
        fut = client.call_async(Trigger.Request())
        rclpy.spin_until_future_complete(node, fut, timeout_sec=a.timeout)
        if not fut.done():
            return _unreachable(a, f"{name} did not answer within {a.timeout:g} s")
        r = fut.result()
        try:
            detail = json.loads(r.message)
        except ValueError:
            detail = r.message
        _print(a, {"service": a.service, "success": r.success, "detail": detail}, f"{a.service}: {r.success} {r.message}")
        return 0 if r.success else 1
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def _print(a, obj: dict, text: str) -> None:
    print(json.dumps(obj) if a.json else text)


def _unreachable(a, message: str) -> int:
    if a.json:
        print(json.dumps({"error": {"code": "unreachable", "message": message}}))
    print(f"error: {message}", file=sys.stderr)
    return 2


def run(a) -> int:
    return place(a) if a.client == "place" else sim_call(a)
