"""Object library and the validation of user object files."""

from __future__ import annotations

import pytest

from sim_harness.objects import ObjectFileError, load_objects, select_objects


def load_objects_text(text: str):
    import tempfile
    from pathlib import Path

    d = Path(tempfile.mkdtemp())
    (d / "o.yaml").write_text(text)
    return load_objects(d / "o.yaml")


def test_library_has_the_papers_objects(lib):
    train = {o.name for o in lib.values() if o.set == "train"}
    unseen = {o.name for o in lib.values() if o.set == "unseen"}
    assert train == {"cylinder", "cuboid"}
    assert unseen == {"pringles", "glue_bottle", "tabasco", "mallow_pop", "cheez_it", "shampoo", "lipstick"}
    assert lib["cylinder"].radius == pytest.approx(0.0225) and lib["cylinder"].height == pytest.approx(0.15)
    assert lib["cuboid"].size == pytest.approx((0.05, 0.05, 0.19))
    for o in lib.values():
        assert 0.01 < o.mass < 1.0 and 0.3 < o.friction <= 1.5
        assert o.rest_height == pytest.approx(o.height / 2)


def _write(tmp_path, text):
    p = tmp_path / "objs.yaml"
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "body, message",
    [
        ("objects: []", "top-level 'objects' list"),
        ("objects: [{shape: box, size: [0.1, 0.05, 0.2], mass: 0.2, friction: 1}]", "missing or empty field 'name'"),
        ("objects: [{name: a, shape: cone, mass: 0.2, friction: 1}]", "field 'shape' must be one of"),
        ("objects: [{name: a, shape: cylinder, height: 0.1, mass: 0.2, friction: 1}]", "missing field 'radius'"),
        ("objects: [{name: a, shape: cylinder, radius: 0.02, height: 0.1, mass: -1, friction: 1}]", "'mass' must be positive"),
        ("objects: [{name: a, shape: cylinder, radius: 0.02, height: 0.1, mass: x, friction: 1}]", "'mass' must be a number"),
        ("objects: [{name: a, shape: box, size: [0.1, 0.05], mass: 0.2, friction: 1}]", "'size' must be a list"),
        ("objects: [{name: a, shape: box, size: [0.1, 9.0, 0.2], mass: 0.2, friction: 1}]", "'size' must lie in"),
        ("objects: [{name: a, shape: box, size: [0.1, 0.05, 0.2], mass: 0.2, friction: 1, colour: red}]", "unknown field(s) ['colour']"),
        ("objects: [{name: a, shape: box, size: [0.1, 0.05, 0.2], mass: 0.2, friction: 1, placing_frame: {rpy: [0, 0]}}]", "placing_frame.rpy' must be 3 numbers"),
        ("objects: [{name: a, urdf: nothere.urdf, mass: 0.2, friction: 1, grasp_width: 0.05, height: 0.1}]", "not found"),
        ("objects:\n - {name: a, shape: cylinder, radius: 0.02, height: 0.1, mass: 0.2, friction: 1}\n - {name: a, shape: cylinder, radius: 0.02, height: 0.1, mass: 0.2, friction: 1}", "duplicate name 'a'"),
        ("objects: [{name: a", "not valid YAML"),
    ],
)
def test_bad_object_files_name_the_field(tmp_path, body, message):
    with pytest.raises(ObjectFileError) as e:
        load_objects(_write(tmp_path, body))
    assert message in str(e.value)
    assert "objs.yaml" in str(e.value)


def test_user_file_and_selectors(tmp_path):
    p = _write(tmp_path, "objects: [{name: mug, shape: cylinder, radius: 0.04, height: 0.1, mass: 0.3, friction: 0.8, placing_frame: {xyz: [0, 0, -0.05]}}]")
    objs = select_objects(str(p))
    assert [o.name for o in objs] == ["mug"] and objs[0].set == "user"
    assert [o.name for o in select_objects("train")] == ["cylinder", "cuboid"]
    assert len(select_objects("all")) == 9
    with pytest.raises(ObjectFileError, match="unknown object"):
        select_objects("cylinder,teapot")


def test_an_object_wider_than_the_robots_gripper_is_refused_naming_both(tiago):
    from sim_harness.scenario import ObjectDoesNotFitError, check_fits_gripper

    wide = load_objects_text("objects: [{name: wide, shape: box, size: [0.1, 0.2, 0.2], mass: 0.2, friction: 1}]")["wide"]
    with pytest.raises(ObjectDoesNotFitError, match="'wide'.*exceeds the gripper opening of robot 'tiago'"):
        check_fits_gripper(wide, tiago)
    check_fits_gripper(load_objects()["cylinder"], tiago)  # the library's objects fit
