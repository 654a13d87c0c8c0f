"""Shape domain randomisation: variants stay in their family and the gripper, and are recorded."""

from __future__ import annotations

import numpy as np
import pytest

from sim_harness.backends import LocalBackend
from sim_harness.collect import collect
from sim_harness.materials import materials
from sim_harness.objects import load_objects
from sim_harness.shape_variation import FACE_WIDTH, HEIGHT, MASS, MIN_WIDTH, draw_variant


@pytest.mark.parametrize("name", ["cylinder", "cuboid"])
def test_variants_keep_their_family_fit_the_gripper_and_stand_on_their_bottom_face(name):
    spec = load_objects()[name]
    rng = np.random.default_rng(0)
    widths = []
    for _ in range(200):
        v, draw = draw_variant(spec, 0.07, rng)
        assert v.shape == spec.shape and v.name == spec.name and v.set == spec.set
        sx, sy, sz = v.size
        assert MIN_WIDTH <= sy <= 0.07 and HEIGHT[0] <= sz <= HEIGHT[1] and MASS[0] <= v.mass <= MASS[1]
        if spec.shape == "cylinder":
            assert sx == sy
        else:
            assert FACE_WIDTH[0] <= sx <= FACE_WIDTH[1]
        assert np.allclose(v.placing_xyz, [0, 0, -sz / 2]) and v.rest_height == pytest.approx(sz / 2)
        assert v.material in materials() and draw.as_dict()["size"] == [round(s, 5) for s in v.size]
        widths.append(sy)
    assert max(widths) - min(widths) > 0.03  # the range is used, not a constant
    assert spec.size == load_objects()[name].size  # the library's object is untouched


def test_shape_variation_refuses_what_it_cannot_vary():
    spec = load_objects()["cuboid"]
    with pytest.raises(ValueError, match="at most"):
        draw_variant(spec, 0.01, np.random.default_rng(0))
    from dataclasses import replace

    with pytest.raises(ValueError, match="cylinder or a box"):
        draw_variant(replace(spec, shape="urdf"), 0.07, np.random.default_rng(0))
    with pytest.raises(ValueError, match="share"):
        collect(["cuboid"], 2, backend=LocalBackend(1), progress=False, vary_shapes=1.5)


def test_collect_with_varied_shapes_records_each_samples_shape():
    d = collect(["cuboid"], 20, backend=LocalBackend(1), seed=2, progress=False, vary_shapes=1.0)
    draws = d.meta["shape_draws"]
    assert d.meta["vary_shapes"] == 1.0 and len(draws) == len(d) > 0
    assert all(s is not None for s in draws)
    # one variant per arm pose (group), different between groups
    groups = {}
    for g, s in zip(d["arm_pose"], draws, strict=True):
        groups.setdefault(int(g), []).append(tuple(s["size"]))
    assert all(len(set(v)) == 1 for v in groups.values()) and len({v[0] for v in groups.values()}) == len(groups) == 2
    assert all(tuple(s["size"]) != (0.05, 0.05, 0.19) for s in draws)
    plain = collect(["cuboid"], 2, backend=LocalBackend(1), seed=2, progress=False)
    assert plain.meta["vary_shapes"] == 0.0 and plain.meta["shape_draws"] is None
