"""Spin a node until SIGINT/SIGTERM, then stop its motion and shut down cleanly.

A single-threaded ``spin()`` (not a loop of ``spin_once`` calls, which rebuild the wait set every
time: measured, that starved 350 sensor messages a second until they went stale). Long work (the
skill's planning) runs on its own worker thread, so callbacks stay short.
"""

from __future__ import annotations

import signal
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor


def spin_until_signal(node, on_stop: Callable[[], None] | None = None) -> int:
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    stopped = {"done": False}

    def stop_once() -> None:
        if not stopped["done"]:
            stopped["done"] = True
            if on_stop is not None:
                try:
                    on_stop()  # e.g. publish a hold trajectory: the context is still up here
                except Exception as exc:  # never let cleanup hide the shutdown
                    node.get_logger().error(f"stopping motion failed: {exc}")

    def handler(signum, frame):
        # leave spin() like Ctrl-C does; motion is stopped below while the context still works
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        stop_once()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
