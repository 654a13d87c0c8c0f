"""Where independent simulation tasks run: this machine's processes, or a Ray cluster.

A backend maps a picklable function over tasks and yields ``(index, result)`` as tasks finish, in
any order; the caller (the driver) writes every output. A task that cannot finish (its worker was
killed, or it raised past the task's own handler) comes back as ``(index, TaskFailure)`` after
``retries`` further attempts: never lost, never silently dropped.

* :class:`LocalBackend` (default): with one worker, inline; else a ``ProcessPoolExecutor`` whose
  workers are forked after the heavy modules (pybullet, pinocchio, toppra, the estimators) were
  imported in the parent, and live for the whole run. A killed worker breaks the pool: the tasks
  that were in flight are retried in a fresh pool, then reported as failures.
* :class:`RayBackend` (``pip install place-by-touch[ray]``): one Ray task per item with
  ``num_cpus=cpus_per_task``, Ray's own retries for dead workers, results streamed by ``ray.wait``.
  ``address=None`` starts a local Ray; ``"auto"`` or ``"host:port"`` joins a running cluster.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import socket
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass

BACKENDS = ("local", "ray")
CONNECT_TIMEOUT = 5.0  # s to wait for a Ray head's port to accept a TCP connection


class ClusterUnreachableError(ConnectionError):
    """A Ray address that is malformed or where nothing answers (checked before Ray is started,
    which would otherwise wait for minutes)."""


def check_ray_address(address: str, timeout: float = CONNECT_TIMEOUT) -> None:
    """Raise :class:`ClusterUnreachableError` unless ``address`` is ``auto`` (Ray finds the
    cluster) or ``[ray://]host:port`` with a port that accepts a TCP connection within ``timeout``."""
    if address == "auto":
        return
    hostport = address.removeprefix("ray://")
    host, sep, port = hostport.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ClusterUnreachableError(f"{address!r} is not 'auto' or host:port (e.g. 127.0.0.2:6379)")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout):
            pass
    except OSError as exc:
        raise ClusterUnreachableError(f"no Ray cluster answers at {address} ({exc.strerror or exc})") from None


@dataclass(frozen=True)
class TaskFailure:
    """A task that did not return: why, after how many attempts."""

    reason: str
    attempts: int


def preload() -> None:
    """Import what every simulation task needs, once, before workers are forked. Not torch: the
    network runs in numpy (docs/design.md 18) and no task trains; importing it cost every run
    ~3 s and ~235 MB per process (measured, `/usr/bin/time` of this function with and without)."""
    import pinocchio  # noqa: F401
    import toppra  # noqa: F401

    import estimators.learned  # noqa: F401
    import sim_harness.pb  # noqa: F401


def _worker_init() -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")  # for anything a task starts


class LocalBackend:
    def __init__(self, workers: int = 1, retries: int = 1):
        if workers < 1:
            raise ValueError("workers must be >= 1")
        self.workers, self.retries = workers, retries

    def describe(self) -> dict:
        return {"name": "local", "workers": self.workers}

    def map_unordered(self, fn: Callable, tasks: Sequence) -> Iterator[tuple[int, object]]:
        if self.workers == 1:
            for i, t in enumerate(tasks):
                yield i, fn(t)
            return
        preload()
        pending = list(range(len(tasks)))
        attempts = dict.fromkeys(pending, 0)
        while pending:
            ctx = mp.get_context("fork")
            with ProcessPoolExecutor(self.workers, mp_context=ctx, initializer=_worker_init) as pool:
                futures = {pool.submit(fn, tasks[i]): i for i in pending}
                pending = []
                not_done = set(futures)
                while not_done:
                    done, not_done = wait(not_done, return_when=FIRST_COMPLETED)
                    for f in done:
                        i = futures[f]
                        attempts[i] += 1
                        try:
                            yield i, f.result()
                        except BrokenProcessPool:
                            if attempts[i] > self.retries:
                                yield i, TaskFailure("worker process died", attempts[i])
                            else:
                                pending.append(i)
                        except Exception as exc:  # the task's own handler failed: report, do not retry
                            yield i, TaskFailure(f"{type(exc).__name__}: {exc}", attempts[i])


class RayBackend:
    """Tasks as Ray tasks: a local one-node Ray on loopback, or a running cluster at `address`.

    `node_ip` is the address this driver announces to the cluster (Ray's `_node_ip_address`); on a
    loopback cluster it must be the head's address (127.0.0.1 itself is rewritten by Ray, so a
    loopback cluster uses e.g. 127.0.0.2 for the head, see README)."""

    def __init__(self, address: str | None = None, cpus_per_task: float = 1.0, retries: int = 1,
                 node_ip: str | None = None):
        if address is not None:
            check_ray_address(address)
        try:
            import ray
        except ImportError as exc:
            raise RuntimeError("the Ray backend needs Ray: pip install 'place-by-touch[ray]'") from exc
        if not cpus_per_task > 0:
            raise ValueError("cpus_per_task must be positive")
        self.ray, self.address, self.cpus, self.retries = ray, address, cpus_per_task, retries
        self.node_ip = node_ip or (None if address else "127.0.0.1")

    def connect(self) -> None:
        """Start the local Ray or join the cluster (once). Raises :class:`ClusterUnreachableError`
        where Ray cannot join the cluster at ``address`` (something answers there, not a Ray head)."""
        try:
            self._init()
        except ConnectionError as exc:
            raise ClusterUnreachableError(f"Ray could not join a cluster at {self.address}: {exc}") from None

    def _init(self) -> None:
        ray = self.ray
        if ray.is_initialized():
            return
        # a local Ray stays on loopback (no cluster traffic leaves this machine)
        kw = {"address": self.address} if self.address else {"num_cpus": os.cpu_count()}
        if self.node_ip:
            kw["_node_ip_address"] = self.node_ip
        runtime_env = {"env_vars": {"OMP_NUM_THREADS": "1"}}
        ray.init(**kw, include_dashboard=False, log_to_driver=False, runtime_env=runtime_env, ignore_reinit_error=True)

    def describe(self) -> dict:
        """Name, address and the cluster's alive nodes and CPUs (starts Ray if needed)."""
        self.connect()
        nodes = [n for n in self.ray.nodes() if n.get("Alive")]
        return {"name": "ray", "address": self.address or "local", "nodes": len(nodes),
                "cpus": sum(n.get("Resources", {}).get("CPU", 0) for n in nodes), "cpus_per_task": self.cpus}

    def map_unordered(self, fn: Callable, tasks: Sequence) -> Iterator[tuple[int, object]]:
        ray = self.ray
        self.connect()
        remote = ray.remote(num_cpus=self.cpus, max_retries=self.retries, retry_exceptions=False)(fn)
        refs = {remote.remote(t): i for i, t in enumerate(tasks)}
        not_done = list(refs)
        while not_done:
            done, not_done = ray.wait(not_done, num_returns=1)
            for r in done:
                i = refs[r]
                try:
                    yield i, ray.get(r)
                except ray.exceptions.RayError as exc:
                    reason = "worker process died" if isinstance(exc, ray.exceptions.WorkerCrashedError) else type(exc).__name__
                    yield i, TaskFailure(f"{reason}: {str(exc).splitlines()[0][:200]}", self.retries + 1)


def make_backend(name: str = "local", workers: int = 1, address: str | None = None, cpus_per_task: float = 1.0,
                 node_ip: str | None = None):
    if name == "local":
        return LocalBackend(workers)
    if name == "ray":
        return RayBackend(address, cpus_per_task, node_ip=node_ip)
    raise ValueError(f"unknown backend {name!r}; known: {', '.join(BACKENDS)}")
