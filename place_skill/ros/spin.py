"""Spin a node until SIGINT/SIGTERM, then stop its motion and shut down cleanly."""

from __future__ import annotations

import signal
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor


def spin_until_signal(node, on_stop: Callable[[], None] | None = None) -> int:
    executor = MultiThreadedExecutor(num_threads=2)
    executor.add_node(node)
    stopping = {"flag": False}

    def handler(signum, frame):
        stopping["flag"] = True

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    try:
        while rclpy.ok() and not stopping["flag"]:
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if on_stop is not None:
            try:
                on_stop()
                executor.spin_once(timeout_sec=0.1)  # let the stop command go out
            except Exception:  # the context may already be gone
                pass
        executor.shutdown()
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0
