"""Where planning runs. Behaviours start planning in ``initialise()`` and poll it in ``update()``.
On a real robot a worker thread keeps ticks short; in simulation, where time stands still during a
tick, the inline executor runs it at once and keeps episodes deterministic."""

from __future__ import annotations

from concurrent.futures import Executor, Future, ThreadPoolExecutor


class InlineExecutor(Executor):
    """Runs the callable immediately and returns a completed Future."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        f: Future = Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # delivered to the poller, like a thread would
            f.set_exception(exc)
        return f


_THREAD: ThreadPoolExecutor | None = None


def thread_executor() -> ThreadPoolExecutor:
    """A shared single-thread executor for planning off the tick."""
    global _THREAD
    if _THREAD is None:
        _THREAD = ThreadPoolExecutor(max_workers=1, thread_name_prefix="place_by_touch_planner")
    return _THREAD
