"""Data collection: fields, shapes, protocol, file round trip, CLI JSON output."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from sim_harness.backends import LocalBackend
from sim_harness.collect import collect
from sim_harness.dataset import ARRAYS, DatasetError, load_dataset


@pytest.fixture(scope="module")
def small():
    return collect(["cylinder", "cuboid"], 12, backend=LocalBackend(1), seed=7, progress=False)


def test_dataset_fields_shapes_and_protocol(small, tmp_path):
    assert len(small) == 12
    assert sorted(set(small.objects)) == ["cuboid", "cylinder"]
    for k, (shape, _) in ARRAYS.items():
        if shape is not None:  # the rest depend on the robot (q) and the sensor's layout (tactile)
            assert small[k].shape == (12, *shape), k
    assert small["tactile"].shape == (12, 2, 16, 16) and small["q"].shape == (12, 8)
    t = small["tactile"]
    assert t.dtype == np.float32 and t.min() >= 0 and t.max() <= 1 and (t.max(axis=(1, 2, 3)) > 0.05).all()
    # ground truth is consistent: z_gt = R_WG R_GO z
    assert np.allclose(np.einsum("nij,nj->ni", small["R_WG"], small["R_GO"][:, :, 2]), small["z_gt"], atol=1e-9)
    # per arm pose the in-hand angles spread over the 160 deg range
    for g in np.unique(small["arm_pose"]):
        th = np.degrees(small["theta"][small["arm_pose"] == g])
        assert th.min() >= -80 and th.max() <= 80
        if len(th) >= 5:
            assert th.max() - th.min() > 100
    meta = small.meta
    for key in ("seed", "sim", "sensor", "package_version", "format_version", "objects"):
        assert key in meta
    path = small.save(tmp_path / "d.npz")
    back = load_dataset(path)
    assert np.array_equal(back["tactile"], small["tactile"]) and list(back.objects) == list(small.objects)
    assert back.meta["seed"] == 7


def test_bad_dataset_files(tmp_path):
    with pytest.raises(DatasetError, match="no such"):
        load_dataset(tmp_path / "x.npz")
    junk = tmp_path / "junk.npz"
    junk.write_text("nope")
    with pytest.raises(DatasetError, match="not a readable"):
        load_dataset(junk)
    partial = tmp_path / "partial.npz"
    np.savez(partial, tactile=np.zeros((1, 2, 16, 16)))
    with pytest.raises(DatasetError, match="missing arrays"):
        load_dataset(partial)


def test_collect_gives_the_same_samples_whatever_ran_before_and_on_any_worker_count(small):
    # a world kept across groups carried contact state into the next group: the same seed then
    # gave other pad images after an earlier collection in the process, or with more workers
    collect(["cuboid"], 3, backend=LocalBackend(1), seed=2, progress=False)
    again = collect(["cylinder", "cuboid"], 12, backend=LocalBackend(1), seed=7, progress=False)
    pooled = collect(["cylinder", "cuboid"], 12, backend=LocalBackend(2), seed=7, progress=False)
    for other in (again, pooled):
        for k in ("tactile", "wrench", "R_WG", "R_GO", "q", "theta"):
            np.testing.assert_array_equal(other[k], small[k], err_msg=k)


def test_collect_cli_prints_one_json_object(tmp_path):
    out = tmp_path / "c.npz"
    r = subprocess.run(
        [sys.executable, "-m", "apps.cli", "collect", "--objects", "cylinder", "--samples", "3",
         "--workers", "1", "--seed", "1", "--out", str(out), "--json"],
        capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 0, r.stderr
    obj = json.loads(r.stdout)
    assert obj["samples"] == 3 and obj["path"] == str(out) and out.is_file()
    bad = subprocess.run(
        [sys.executable, "-m", "apps.cli", "collect", "--objects", "teapot", "--samples", "3", "--out", str(out)],
        capture_output=True, text=True, timeout=300,
    )
    assert bad.returncode == 2 and "unknown object" in bad.stderr


def test_collect_with_another_sensor_profile_records_its_layout():
    d = collect(["cylinder"], 2, backend=LocalBackend(1), seed=3, progress=False, sensor="tactile_8x8")
    assert d["tactile"].shape == (2, 2, 8, 8)
    assert d.meta["sensor"]["name"] == "tactile_8x8"
