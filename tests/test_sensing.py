"""Sensor validity (``place_skill.sensing.StreamGuard``): every refusal class, frame by frame."""

from __future__ import annotations

import numpy as np
import pytest

from place_skill.errors import FailureCode
from place_skill.sensing import CONTACT_LEVEL, MAX_FORCE, StreamGuard

SHAPE = (2, 16, 16)


def _tactile(level: float = 0.3, seed: int = 0) -> np.ndarray:
    return np.clip(np.random.default_rng(seed).normal(level, 0.01, SHAPE), 0.0, 1.0)


def _code(guard: StreamGuard, frame, now: float = 0.0):
    r = guard.check(frame, now)
    return None if r is None else r.code


def test_a_clean_changing_stream_passes():
    g, w = StreamGuard("tactile", SHAPE, 0.25), StreamGuard("wrench", (6,), 0.25)
    for k in range(100):
        assert g.check(_tactile(seed=k), 0.01 * k) is None
        assert w.check(np.array([0.1, 0.0, 9.8, 0.0, 0.0, 0.0]) + 1e-4 * k, 0.01 * k) is None


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("kind", ["tactile", "wrench"])
def test_non_finite_values_anywhere_are_invalid(kind, bad):
    g = StreamGuard(kind, SHAPE if kind == "tactile" else (6,), 0.25)
    x = _tactile() if kind == "tactile" else np.ones(6)
    for i in (0, x.size // 2, x.size - 1):  # first, middle and last value
        y = x.copy().reshape(-1)
        y[i] = bad
        r = g.check(y.reshape(x.shape), 0.0)
        assert r is not None and r.code is FailureCode.SENSOR_INVALID and "NaN or infinite" in r.reason


def test_missing_frames_are_a_dropout_and_wrong_shapes_or_types_invalid():
    g = StreamGuard("tactile", SHAPE, 0.25)
    assert _code(g, None) is FailureCode.SENSOR_DROPOUT
    assert _code(g, np.zeros((2, 16, 15))) is FailureCode.SENSOR_INVALID
    assert _code(g, [["a"]]) is FailureCode.SENSOR_INVALID


def test_values_outside_their_range_are_invalid():
    g, w = StreamGuard("tactile", SHAPE, 0.25), StreamGuard("wrench", (6,), 0.25)
    for v in (-0.01, 1.01):
        x = _tactile()
        x[1, 3, 4] = v
        assert _code(g, x) is FailureCode.SENSOR_INVALID
    assert _code(w, np.array([0.0, 0.0, -2 * MAX_FORCE, 0.0, 0.0, 0.0])) is FailureCode.SENSOR_INVALID
    assert _code(w, np.array([0.0, 0.0, -0.5 * MAX_FORCE, 0.0, 0.0, 0.0])) is None


def test_a_frozen_stream_is_refused_after_frozen_time_but_an_unloaded_pad_may_read_constant():
    g = StreamGuard("tactile", SHAPE, 0.25)
    x = _tactile()
    assert x.max() > CONTACT_LEVEL
    codes = [_code(g, x.copy(), 0.01 * k) for k in range(40)]
    first = codes.index(FailureCode.SENSOR_INVALID)
    assert all(c is None for c in codes[:first]) and first == 25  # 0.25 s of identical frames
    idle = StreamGuard("tactile", SHAPE, 0.25)
    assert all(idle.check(np.zeros(SHAPE), 0.01 * k) is None for k in range(100))
    w = StreamGuard("wrench", (6,), 0.25)  # a real wrench always has read noise, even unloaded
    assert any(_code(w, np.zeros(6), 0.01 * k) is FailureCode.SENSOR_INVALID for k in range(40))


def test_one_changed_value_keeps_a_stream_alive():
    g = StreamGuard("tactile", SHAPE, 0.25)
    x = _tactile()
    for k in range(100):
        y = x.copy()
        y[1, 15, 15] += 1e-6 * (k % 2)
        assert g.check(y, 0.01 * k) is None
