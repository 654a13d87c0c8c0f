"""Spin a node until SIGINT/SIGTERM, then stop its motion and exit 0.

The executor wakes every WAKE_PERIOD s on the steady clock so the handler always gets to run.
``rclpy.init`` must be called with ``SignalHandlerOptions.NO`` (``init_without_signals``): rclpy's
own handler shuts the context down on a signal, after which no hold command can be published.
Ours only leaves the executor; ``on_stop`` (the hold) then runs while the context still works,
and only then the node and the context go. Any exception out of the executor (measured once in
ten SIGTERMs under traffic: a RuntimeError) ends the same way, with exit status 0 for a signal.
SIGUSR1 prints every thread's stack to stderr and lets the node run on (for a node that does not
exit: the ROS tests send it before they kill one).
"""

from __future__ import annotations

import faulthandler
import signal
import sys
from collections.abc import Callable

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

WAKE_PERIOD = 0.1  # s (steady clock): the longest a signal waits to be handled


def init_without_signals(args=None) -> None:
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)


def start_node(factory: Callable[[], object], args=None):
    """``rclpy.init`` without rclpy's signal handlers, then ``factory()``; a node that cannot be
    built (a bad parameter) prints one ``error:`` line, shuts rclpy down and gives None."""
    init_without_signals(args)
    try:
        return factory()
    except Exception as exc:
        print(f"error: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return None


def spin_until_signal(node, on_stop: Callable[[], None] | None = None, threads: int = 1) -> int:
    """Spin on a SingleThreadedExecutor (``threads`` 1, both nodes) or a MultiThreadedExecutor."""
    executor = SingleThreadedExecutor() if threads == 1 else MultiThreadedExecutor(num_threads=threads)
    executor.add_node(node)
    # A Python signal handler runs only once the main thread is back in the interpreter; under
    # use_sim_time with no /clock every other timer is idle and the executor would wait forever.
    node.create_timer(WAKE_PERIOD, lambda: None, clock=Clock(clock_type=ClockType.STEADY_TIME))
    state = {"signal": None}

    def handler(signum, frame):
        state["signal"] = signum
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    if hasattr(signal, "SIGUSR1"):
        faulthandler.register(signal.SIGUSR1, all_threads=True)
    status = 0
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:  # never a traceback and a non-zero exit for a stop the user asked for
        if state["signal"] is None:
            print(f"error: executor stopped: {type(exc).__name__}: {exc}", file=sys.stderr)
            status = 1
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second signal must not interrupt the hold
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if on_stop is not None:
            try:
                on_stop()  # e.g. publish a hold trajectory: the context is still up here
            except Exception as exc:
                print(f"error: stopping motion failed: {exc}", file=sys.stderr)
        try:
            executor.shutdown(timeout_sec=1.0)
            node.destroy_node()
        finally:
            rclpy.try_shutdown()
    return status
