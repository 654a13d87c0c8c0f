"""The real Myrmex recordings on our layout, the contact model's effects on simulated grasps, the
plausibility gate on garbage patterns, and a CI-sized calibration run.

Tests that read the recordings skip with a message only where ``../shared/real_myrmex`` is absent."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from estimators.sensor_profile import load_sensor_profile
from sim_harness.calibration.real_data import authors_to_ours
from sim_harness.calibration.statistics import LIT, pair_statistics

REAL = Path(__file__).resolve().parents[1].parent / "shared" / "real_myrmex"
needs_real = pytest.mark.skipif(not (REAL / "index.json").is_file(), reason=f"real recordings not found at {REAL}")


def test_a_raw_taxel_lands_where_the_layout_mapping_says():
    for r, c in [(0, 0), (3, 11), (15, 15), (15, 0)]:
        raw = np.zeros((16, 16))
        raw[r, c] = 1.0
        left, right = authors_to_ours(raw, raw)
        assert left[c, 15 - r] == 1.0 and left.sum() == 1.0
        assert right[15 - c, r] == 1.0 and right.sum() == 1.0


def test_the_mapping_keeps_the_authors_merged_view():
    """The authors' merged image rot90_cw((L + fliplr(R)) / 2) equals our canonical merge."""
    rng = np.random.default_rng(0)
    L, R = rng.random((16, 16)), rng.random((16, 16))
    theirs = np.rot90((L + np.fliplr(R)) / 2, -1)
    left, right = authors_to_ours(L, R)
    layout = load_sensor_profile().layout
    ours = (layout.canonical(left, 0) + layout.canonical(right, 1)) / 2
    assert np.allclose(ours, theirs)


@needs_real
def test_the_recordings_load_and_show_the_documented_stuck_corner():
    from sim_harness.calibration.real_data import load_hold, load_recordings

    profile = load_sensor_profile()
    recs = load_recordings(REAL, profile)
    assert len(recs) >= 12
    stuck = np.array([float(r.image()[1, 0, 15]) for r in recs])  # raw (15, 15) of the right pad
    assert (stuck > 0.5).all() and stuck.std() < 0.1  # high in every recording, load or not
    assert np.median([r.image()[1, 15, 0] for r in recs]) < 0.05  # the opposite corner is quiet
    hold = load_hold(REAL)
    assert hold.ndim == 4 and hold.shape[1:] == (2, 16, 16) and np.isfinite(hold).all()


def test_the_plausibility_gate_refuses_garbage_patterns(recorded):
    import estimators
    from estimators.types import Observation

    est = estimators.create("tactile")
    x = recorded
    good = est.estimate(Observation(tactile=x["tactile"][0], wrench=x["wrench"][0], R_WG=x["R_WG"][0]))
    assert good.status.value == "ok"
    rng = np.random.default_rng(1)
    sparse = (rng.random((2, 16, 16)) < 0.05).astype(np.float32) * 0.3
    hot = np.zeros((2, 16, 16), np.float32)
    hot[:, 4, 4] = 0.9
    dead = np.array(x["tactile"][0], copy=True)
    dead[1] = 0.0
    for t in (sparse, hot, dead):
        e = est.estimate(Observation(tactile=t, wrench=x["wrench"][0], R_WG=x["R_WG"][0]))
        assert e.status.value in ("low_confidence", "no_contact"), e


@pytest.fixture(scope="module")
def cuboid_grasps():
    from sim_harness.calibration.compare import grasp_snapshots

    return grasp_snapshots("cuboid", 6, seed=3)


@pytest.mark.slow
def test_misalignment_breaks_the_pads_symmetry(cuboid_grasps):
    from sim_harness.calibration.compare import render
    from sim_harness.pad_model import parse_params

    profile = load_sensor_profile("myrmex_16x16")
    base = parse_params(profile.model, profile)
    flat = replace(base, misalignment_deg=((0.0, 0.0), (0.0, 0.0)), misalignment_random_deg=0.0)

    def stats(params):
        imgs, _ = render(cuboid_grasps, profile, params, seed=0)
        rows = [pair_statistics(i, profile.layout) for i in imgs]
        return {k: np.nanmedian([r[k] for r in rows]) for k in ("axis_deg", "lit_left", "lit_right")}

    tilted, parallel = stats(base), stats(flat)
    # tilted pads touch a flat face along one edge: far fewer lit taxels, axes no longer parallel
    assert parallel["axis_deg"] < 10 and tilted["axis_deg"] > parallel["axis_deg"] + 15
    assert tilted["lit_left"] < parallel["lit_left"] / 2


@pytest.mark.slow
def test_a_stiffer_layer_lights_fewer_taxels_and_a_higher_peak(cuboid_grasps):
    from sim_harness.calibration.compare import render
    from sim_harness.pad_model import parse_params

    profile = load_sensor_profile("myrmex_16x16")
    base = parse_params(profile.model, profile)

    def lit_and_peak(stiffness):
        imgs, _ = render(cuboid_grasps, profile, replace(base, taxel_stiffness=stiffness), seed=0)
        lit = np.median([(i > LIT).sum() for i in imgs])
        return lit, np.median([i.max() for i in imgs])

    soft, stiff = lit_and_peak(base.taxel_stiffness / 10), lit_and_peak(base.taxel_stiffness * 10)
    assert stiff[0] < soft[0] and stiff[1] > soft[1]


@pytest.mark.slow
def test_the_edge_weight_of_cardboard_raises_the_face_rim(cuboid_grasps):
    from sim_harness.calibration.compare import render
    from sim_harness.materials import materials

    profile = load_sensor_profile("myrmex_16x16")
    mats = materials()
    pla, card = mats["pla"], mats["cardboard"]
    assert card.edge_gain > pla.edge_gain
    a, _ = render(cuboid_grasps, profile, seed=0, material=pla)
    b, _ = render(cuboid_grasps, profile, seed=0, material=card)
    assert not all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


@needs_real
@pytest.mark.slow
def test_a_ci_sized_calibration_run_writes_its_table(tmp_path):
    out = tmp_path / "cal"
    r = subprocess.run([sys.executable, "-m", "apps.cli", "calibrate", "--real", str(REAL), "--samples", "8",
                        "--out", str(out), "--json"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    result = json.loads(r.stdout)
    assert set(result["sensors"]) == {"myrmex_16x16", "ideal"}
    for s in result["sensors"].values():
        assert 0 <= s["inside_count"] <= s["of"] == 8
    table = (out / "table.md").read_text()
    assert "lit_left" in table and "noise_floor" in table
    assert (out / "histograms.png").stat().st_size > 10_000
