"""The simulated pad's electronics and model parameters: each effect on/off changes what it should
(seeded, no physics), and the sensor profiles' model sections are validated."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from estimators.sensor_profile import load_sensor_profile
from sim_harness.calibration.statistics import LIT, noise_floor, pair_statistics
from sim_harness.pad_model import PadModelError, PadModelParams, parse_params, randomised_params
from sim_harness.pad_readout import Readout, ReadoutConfig, StuckTaxel

SHAPE = (2, 16, 16)
QUIET = ReadoutConfig(gain_spread=0.0)  # no per-taxel gain spread, no offsets, no noise


def point_load(force: float = 0.5) -> np.ndarray:
    f = np.zeros(SHAPE)
    f[:, 8, 8] = force
    return f


def band_load(force: float = 0.2) -> np.ndarray:
    f = np.zeros(SHAPE)
    f[:, 6:10, 2:14] = force
    return f


def test_the_hyperbolic_transfer_is_half_scale_at_its_force_and_saturates():
    r = Readout(QUIET, SHAPE)
    x = r.transfer(np.array([0.0, 0.16, 1.6, 100.0]))
    assert x[0] == 0.0 and x[1] == pytest.approx(0.5) and 0.9 < x[2] < x[3] < 1.0
    lin = Readout(replace(QUIET, transfer="linear", full_scale_force=1.0, saturation_knee=0.8), SHAPE)
    y = lin.transfer(np.array([0.5, 0.8, 2.0]))
    assert y[0] == pytest.approx(0.5) and y[1] == pytest.approx(0.8) and 0.8 < y[2] < 1.0


def test_foam_crosstalk_spreads_a_point_load_over_neighbouring_taxels():
    sharp = Readout(QUIET, SHAPE).read(point_load())
    soft = Readout(replace(QUIET, crosstalk_sigma=1.0), SHAPE).read(point_load())
    assert (sharp[0] > LIT).sum() == 1
    assert (soft[0] > LIT).sum() > 4 and soft[0].max() < sharp[0].max()


def test_pad_gain_sets_the_right_left_ratio():
    img = Readout(replace(QUIET, pad_gain=(1.0, 3.0)), SHAPE).read(band_load(0.05))
    stats = pair_statistics(img, load_sensor_profile().layout)
    assert stats["ratio"] == pytest.approx(3.0, rel=0.02)


def test_gain_spread_and_offsets_are_fixed_by_the_seed_and_offsets_light_unloaded_taxels():
    cfg = replace(QUIET, gain_spread=0.1, offset_fraction=0.2, offset_range=(0.06, 0.08))
    a, b, c = (Readout(cfg, SHAPE, seed=s).read(np.zeros(SHAPE)) for s in (1, 1, 2))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert 0.1 < (a > LIT).mean() < 0.3  # about offset_fraction of the unloaded taxels read > LIT
    assert (Readout(QUIET, SHAPE).read(np.zeros(SHAPE)) == 0).all()


def test_read_noise_gives_the_configured_noise_floor():
    still = Readout(replace(QUIET, noise_std=0.004), SHAPE, seed=3)
    loaded = np.full(SHAPE, 0.2)  # every taxel away from the clip at 0
    frames = np.stack([still.read(loaded) for _ in range(40)])
    assert noise_floor(frames) == pytest.approx(0.004, rel=0.3)
    quiet = Readout(QUIET, SHAPE, seed=3)
    assert noise_floor(np.stack([quiet.read(band_load()) for _ in range(10)])) == 0.0


def test_stuck_and_dead_taxels():
    stuck = Readout(replace(QUIET, stuck=(StuckTaxel(1, 0, 15, 0.59),)), SHAPE).read(np.zeros(SHAPE))
    assert stuck[1, 0, 15] == pytest.approx(0.59, abs=1e-3) and stuck.sum() == pytest.approx(stuck[1, 0, 15])
    dead = Readout(replace(QUIET, dead_fraction=0.5), SHAPE, seed=4).read(np.full(SHAPE, 1.0))
    assert 0.35 < (dead == 0).mean() < 0.65


def test_readings_are_quantised_to_the_adc_and_clipped():
    img = Readout(replace(QUIET, bits=4, noise_std=0.5), SHAPE, seed=5).read(band_load())
    assert img.dtype == np.float32 and img.min() >= 0.0 and img.max() <= 1.0
    assert np.allclose(img * 15, np.round(img * 15), atol=1e-5)


def test_the_calibrated_profile_parses_and_its_randomisation_stays_in_range():
    profile = load_sensor_profile("myrmex_16x16")
    base = parse_params(profile.model, profile)
    assert base.contact == "winkler" and base.transfer == "hyperbolic"
    rng = np.random.default_rng(0)
    drawn = [randomised_params(profile, rng, base) for _ in range(20)]
    assert len({d.taxel_stiffness for d in drawn}) == 20  # really drawn per sensor
    assert all(isinstance(d, PadModelParams) and d.taxel_stiffness > 0 and d.half_scale_force > 0 for d in drawn)
    ideal = load_sensor_profile("ideal")
    assert parse_params(ideal.model, ideal).contact == "ideal"


@pytest.mark.parametrize("field, value", [
    ("taxel_stiffness", -1.0), ("taxel_stiffness", float("nan")), ("contact", "rubber"), ("transfer", "log"),
    ("noise_std", "loud"), ("pad_gain", [1.0]), ("bits", 0),
])
def test_an_invalid_model_field_is_named(field, value):
    profile = load_sensor_profile("myrmex_16x16")
    model = dict(profile.model, **{field: value})
    with pytest.raises(PadModelError, match=field):
        parse_params(model, profile)


def _winkler_by_full_sort(gap: np.ndarray, k: np.ndarray, load: float) -> np.ndarray:
    """The Winkler solve by sorting every finite gap (the definition, slow)."""
    fin = np.isfinite(gap)
    order = np.flatnonzero(fin)[np.argsort(gap[fin])]
    gs, ks = gap[order], k[order]
    delta = None
    for j in range(len(gs)):  # delta between gs[j] and the next gap, rays 0..j loaded
        d = (load + float((ks[: j + 1] * gs[: j + 1]).sum())) / float(ks[: j + 1].sum())
        if j + 1 == len(gs) or d <= gs[j + 1]:
            delta = d
            break
    return np.where(fin, np.maximum(0.0, delta - np.where(fin, gap, 0.0)), 0.0) * k


@pytest.mark.parametrize("load", [0.05, 2.0, 40.0])
def test_the_winkler_solve_equals_the_full_sort_and_carries_the_load(load):
    from sim_harness.pad_contact import WINKLER_PROBE, winkler_forces

    rng = np.random.default_rng(3)
    n = 4096
    gap = rng.uniform(-1e-3, 2e-2, n)
    gap[rng.random(n) < 0.4] = np.inf  # rays that miss the object
    k = 600.0 * (1.0 + 4.0 * (rng.random(n) < 0.1))  # some rays stiffened at a face edge
    f = winkler_forces(gap, k, load)
    assert n > WINKLER_PROBE  # the depth bound is in use
    assert f.sum() == pytest.approx(load, rel=1e-9)
    np.testing.assert_allclose(f, _winkler_by_full_sort(gap, k, load), rtol=1e-9, atol=1e-12)
    assert np.all(f[~np.isfinite(gap)] == 0)


def test_the_winkler_depth_bound_holds_when_the_strided_probe_misses():
    """Hits only on rays the strided probe skips: the bound falls back to all rays, same solve."""
    from sim_harness.pad_contact import WINKLER_STRIDE, _depth_bound, winkler_forces

    rng = np.random.default_rng(4)
    gap = rng.uniform(-1e-3, 2e-2, 4096)
    gap[::WINKLER_STRIDE] = np.inf
    k = np.full(4096, 600.0)
    f = winkler_forces(gap, k, 5.0)
    delta = float(np.max(gap[f > 0] + f[f > 0] / k[f > 0]))
    assert np.isfinite(_depth_bound(gap, k.__getitem__, 5.0)) and _depth_bound(gap, k.__getitem__, 5.0) >= delta
    np.testing.assert_allclose(f, _winkler_by_full_sort(gap, k, 5.0), rtol=1e-9, atol=1e-12)


def _first_hit(o, d, prim) -> float:
    """Entry distance of one ray into one primitive by marching (slow reference), +inf on a miss."""
    ts = np.linspace(-0.05, 0.2, 25001)
    x = (o[None] + ts[:, None] * d[None] - prim.p_OP) @ prim.R_OP
    if prim.kind == "box":
        inside = np.all(np.abs(x) <= np.asarray(prim.dims), axis=1)
    else:
        inside = (np.hypot(x[:, 0], x[:, 1]) <= prim.dims[0]) & (np.abs(x[:, 2]) <= prim.dims[1])
    hit = np.flatnonzero(inside)
    return float(ts[hit[0]]) if len(hit) and ts[hit[-1]] > 0 else np.inf


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
def test_the_ray_cast_finds_the_nearest_surface_of_boxes_and_cylinders(compiled):
    from motion.rotation import axis_angle
    from sim_harness.pad_geometry import Primitive, ray_hits

    prims = [
        Primitive("box", (0.03, 0.02, 0.05), axis_angle([0.0, 0.0, 1.0], 0.3), np.array([0.0, 0.06, 0.0])),
        Primitive("cylinder", (0.025, 0.04), axis_angle([1.0, 0.0, 0.0], 1.2), np.array([0.01, 0.05, 0.03])),
    ]
    rng = np.random.default_rng(0)
    origins = np.column_stack([rng.uniform(-0.06, 0.06, 300), np.zeros(300), rng.uniform(-0.06, 0.08, 300)])
    d = np.array([0.0, 1.0, 0.0])
    gap, edge = ray_hits(origins.T.copy(), d, np.eye(3), np.zeros(3), prims, compiled=compiled)
    ref = np.array([min(_first_hit(o, d, pr) for pr in prims) for o in origins])
    hit = np.isfinite(ref)
    assert 50 < hit.sum() < 290  # hits and misses of both primitives
    assert np.array_equal(np.isfinite(gap), hit)
    np.testing.assert_allclose(gap[hit], ref[hit], atol=2e-5)  # the march's step is 1e-5 m
    assert np.all(edge[hit] >= 0) and np.all(np.isinf(edge[~hit]))


def test_the_compiled_ray_cast_is_built_and_equals_the_numpy_reference_bit_for_bit():
    """The C loops (sim_harness/_pad_rays.c) must give the very floats of the numpy reference, so
    that a frame does not depend on whether the install had a compiler: random boxes and
    cylinders, tilted and axis-aligned (direction components exactly 0), hits and misses."""
    from motion.rotation import axis_angle
    from sim_harness import pad_geometry
    from sim_harness.pad_geometry import Primitive, ray_hits

    assert pad_geometry._pad_rays is not None, "sim_harness._pad_rays was not built: install with a C compiler"
    rng = np.random.default_rng(1)
    hits = 0
    for _ in range(400):
        prims = []
        for _ in range(int(rng.integers(1, 3))):
            R = np.eye(3) if rng.random() < 0.15 else axis_angle(rng.standard_normal(3), rng.uniform(0, np.pi))
            if rng.random() < 0.5:
                prims.append(Primitive("box", tuple(rng.uniform(0.005, 0.05, 3)), R, rng.uniform(-0.03, 0.03, 3)))
            else:
                prims.append(Primitive("cylinder", (float(rng.uniform(0.005, 0.04)), float(rng.uniform(0.01, 0.1))), R,
                                       rng.uniform(-0.03, 0.03, 3)))
        origins = np.vstack([rng.uniform(-0.06, 0.06, 300), rng.uniform(-0.08, 0.0, 300), rng.uniform(-0.06, 0.06, 300)])
        d = np.array([0.0, 1.0, 0.0]) if rng.random() < 0.3 else axis_angle(rng.standard_normal(3), 0.2) @ np.array([0.0, 1.0, 0.0])
        R_WO = np.eye(3) if rng.random() < 0.3 else axis_angle(rng.standard_normal(3), rng.uniform(0, 0.5))
        p_WO = rng.uniform(-0.01, 0.01, 3)
        ref = ray_hits(origins, d, R_WO, p_WO, prims, compiled=False)
        got = ray_hits(origins, d, R_WO, p_WO, prims, compiled=True)
        assert ref[0].tobytes() == got[0].tobytes()
        np.testing.assert_array_equal(got[1], ref[1])
        hits += int(np.isfinite(ref[0]).sum())
    assert hits > 20_000  # the cases exercise the hit paths, not only misses
