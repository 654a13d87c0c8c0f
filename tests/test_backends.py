"""Backends: the same results on this machine's processes and on Ray (one node, and two nodes on
loopback), and a killed worker loses no task."""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from sim_harness.backends import LocalBackend, TaskFailure

pytestmark = pytest.mark.slow


def square_or_die(task):
    """Die (like an OOM kill) the first time a task with a marker file runs, then succeed."""
    value, marker = task
    if marker == "always":
        os._exit(9)
    if marker is not None and not os.path.exists(marker):
        Path(marker).write_text("died once")
        os._exit(9)
    return value * value


def _rows(path):
    with open(path) as f:
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]


def _evaluate(backend, out):
    from sim_harness.evaluation.run import evaluate
    from sim_harness.objects import select_objects

    return evaluate(select_objects("cuboid"), ["mocap", "pca"], trials=2, backend=backend, seed=11, out=out, progress=False)


@pytest.fixture(scope="module")
def ray_local():
    ray = pytest.importorskip("ray")
    from sim_harness.backends import RayBackend

    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    b = RayBackend(cpus_per_task=1.0)
    yield b
    ray.shutdown()


def test_a_killed_local_worker_is_retried_and_a_dead_task_reported(tmp_path):
    tasks = [(i, str(tmp_path / f"m{i}") if i == 2 else None) for i in range(5)]
    got = dict(LocalBackend(2).map_unordered(square_or_die, tasks))
    assert got == {i: i * i for i in range(5)}  # task 2 died once, ran again
    got = dict(LocalBackend(2, retries=1).map_unordered(square_or_die, [(1, None), (2, "always"), (3, None)]))
    assert got[0] == 1 and got[2] == 9
    assert isinstance(got[1], TaskFailure) and got[1].attempts == 2 and "died" in got[1].reason


def test_local_pool_and_ray_give_the_evaluation_of_one_process(tmp_path, ray_local):
    _evaluate(LocalBackend(1), tmp_path / "one")
    _evaluate(LocalBackend(2), tmp_path / "pool")
    _evaluate(ray_local, tmp_path / "ray")
    one = _rows(tmp_path / "one" / "trials.csv")
    assert len(one) == 4 and one == _rows(tmp_path / "pool" / "trials.csv") == _rows(tmp_path / "ray" / "trials.csv")


def test_local_pool_and_ray_collect_the_same_samples(ray_local):
    import numpy as np

    from sim_harness.collect import collect

    runs = [collect(["cylinder", "cuboid"], 12, backend=b, seed=5, progress=False)
            for b in (LocalBackend(1), LocalBackend(2), ray_local)]
    for other in runs[1:]:
        for k in ("tactile", "wrench", "R_GO", "q"):
            np.testing.assert_array_equal(other[k], runs[0][k], err_msg=k)


def test_a_killed_ray_worker_is_retried_and_a_dead_task_reported(tmp_path, ray_local):
    tasks = [(i, str(tmp_path / f"r{i}") if i == 1 else None) for i in range(3)]
    assert dict(ray_local.map_unordered(square_or_die, tasks)) == {0: 0, 1: 1, 2: 4}
    got = dict(ray_local.map_unordered(square_or_die, [(5, "always")]))
    assert isinstance(got[0], TaskFailure) and "died" in got[0].reason


def test_a_two_node_loopback_cluster_runs_the_evaluation(tmp_path):
    ray = pytest.importorskip("ray")
    ray.shutdown()  # the one-node Ray of the tests above (it comes back by itself if needed)
    ray_cli = shutil.which("ray", path=os.path.dirname(sys.executable))
    if ray_cli is None:
        pytest.skip("the ray command is not installed next to this interpreter")
    port = str(6500 + os.getpid() % 400)
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")
    # Ray rewrites 127.0.0.1 to another address, so the loopback cluster lives on 127.0.0.2/.3;
    # a short temp dir keeps its unix socket paths under the length limit
    temp = Path("/tmp") / f"pbt-ray-{os.getpid()}"
    head = ["--head", "--node-ip-address=127.0.0.2", f"--port={port}", "--num-cpus=1", "--include-dashboard=false",
            "--disable-usage-stats", f"--temp-dir={temp}"]
    try:
        subprocess.run([ray_cli, "start", *head], check=True, capture_output=True, env=env, timeout=120)
        subprocess.run([ray_cli, "start", f"--address=127.0.0.2:{port}", "--num-cpus=1", "--node-ip-address=127.0.0.3"],
                       check=True, capture_output=True, env=env, timeout=120)
        out = tmp_path / "cluster"
        r = subprocess.run([sys.executable, "-m", "apps.cli", "evaluate", "--objects", "cuboid", "--methods", "mocap,pca",
                            "--trials", "2", "--seed", "11", "--backend", "ray", "--address", f"127.0.0.2:{port}", "--node-ip", "127.0.0.2",
                            "--out", str(out), "--no-progress", "--json"], capture_output=True, text=True, env=env, timeout=600)
        assert r.returncode == 0, r.stderr
        import json

        summary = json.loads(r.stdout)
        assert summary["backend"]["nodes"] == 2, summary["backend"]
        _evaluate(LocalBackend(1), tmp_path / "local")
        assert _rows(out / "trials.csv") == _rows(tmp_path / "local" / "trials.csv")
    finally:
        subprocess.run([ray_cli, "stop", "--force"], capture_output=True, env=env, timeout=120)
        shutil.rmtree(temp, ignore_errors=True)


def test_the_workers_preload_imports_no_torch():
    """Tasks estimate with the numpy network; torch in the preload cost ~3 s and ~235 MB per run."""
    import subprocess

    code = "import sys; from sim_harness.backends import preload; preload(); print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "False", out.stderr[-500:]


def test_an_address_where_no_ray_head_answers_is_a_cluster_error_not_a_crash(monkeypatch):
    """Something answers at the address (here a plain TCP listener), but it is no Ray head: Ray's
    init gives up with a ConnectionError, which the backend reports as the address's fault (the
    CLI's ``argument --address`` error, before any output) instead of an internal error mid-run."""
    import socket

    ray = pytest.importorskip("ray")
    from sim_harness.backends import ClusterUnreachableError, RayBackend, check_ray_address

    with pytest.raises(ClusterUnreachableError, match="is not 'auto' or host:port"):
        check_ray_address("head-without-port")
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen()
        address = f"127.0.0.1:{listener.getsockname()[1]}"
        check_ray_address(address)  # the port answers

        def no_head(**kw):
            raise ConnectionError(f"Failed to connect to Ray cluster at {kw['address']}")

        monkeypatch.setattr(ray, "is_initialized", lambda: False)
        monkeypatch.setattr(ray, "init", no_head)
        backend = RayBackend(address)
        with pytest.raises(ClusterUnreachableError, match=f"could not join a cluster at {address}"):
            backend.connect()
        with pytest.raises(ClusterUnreachableError):
            list(backend.map_unordered(abs, [1]))
