"""Robot and sensor profiles: validation, the layout every room follows, the second robot and the
second pad layout, and no TIAGo or taxel constant outside the profiles."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

import estimators
from estimators.sensor_profile import SensorProfileError, load_sensor_profile
from estimators.types import Observation, Status
from place_skill.robot_profile import RobotProfileError, builtin_robots, load_robot_profile

ROOT = Path(__file__).resolve().parents[1]
TIAGO = ROOT / "place_skill" / "robots" / "tiago.yaml"


def _variant(tmp_path, edit) -> Path:
    doc = yaml.safe_load(TIAGO.read_text())
    edit(doc)
    p = tmp_path / "robot.yaml"
    p.write_text(yaml.safe_dump(doc))
    return p


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["planning"].pop("joints"), "field 'planning.joints'"),
    (lambda d: d["planning"]["acceleration"].pop("arm_3_joint"), "needs a limit for every planning joint"),
    (lambda d: d["planning"].update(lift_joint="elbow"), "'planning.lift_joint' must be one of the planning joints"),
    (lambda d: d["gripper"].update(open=5), "'gripper.open'"),
    (lambda d: d.update(sensor="no_such_pad"), "field 'sensor' names no usable sensor profile"),
    (lambda d: d.update(colour="red"), "colour"),
    (lambda d: d["scenario"]["table"].update(height="high"), "'scenario.table.height'"),
    (lambda d: d.update(models="nowhere"), "field 'models'"),
])
def test_robot_profile_errors_name_the_file_and_field(tmp_path, edit, message):
    with pytest.raises(RobotProfileError, match=re.escape(message)) as e:
        load_robot_profile(_variant(tmp_path, edit))
    assert "robot.yaml" in str(e.value)


def test_builtin_robots_and_their_differences():
    assert {"tiago", "panda"} <= set(builtin_robots())
    t, p = load_robot_profile("tiago"), load_robot_profile("panda")
    assert t.descent == "lift" and p.descent == "cartesian"
    assert len(t.kinematics().joint_names) == 8 and len(p.kinematics().joint_names) == 7
    assert p.kinematics().lift_index is None and t.kinematics().joint_names[t.kinematics().lift_index] == "torso_lift_joint"
    with pytest.raises(RobotProfileError, match="unknown robot"):
        load_robot_profile("r2d2")


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["layout"].update(rows=0), "'layout.rows' must be an integer"),
    (lambda d: d["layout"].update(pitch=1.0), "'layout.pitch'"),
    (lambda d: d["layout"].update(row_axis="+x", column_axis="-x"), "must be perpendicular"),
    (lambda d: d["layout"].update(row_axis="+q"), "axis must be one of"),
    (lambda d: d.update(normalisation={"raw_max": -1}), "'normalisation.raw_max'"),
])
def test_sensor_profile_errors_name_the_field(tmp_path, edit, message):
    doc = yaml.safe_load((ROOT / "estimators" / "sensors" / "tactile_8x8.yaml").read_text())
    edit(doc)
    p = tmp_path / "pad.yaml"
    p.write_text(yaml.safe_dump(doc))
    with pytest.raises(SensorProfileError, match=re.escape(message)):
        load_sensor_profile(str(p))


def _line(layout, angle: float) -> np.ndarray:
    """A line contact through the pad centre at ``angle`` (rad from z_G towards x_G), both pads."""
    out = []
    for pad in (0, 1):
        x, z = layout.taxel_xz(pad)
        d = x * np.cos(angle) - z * np.sin(angle)  # distance from the line along its normal
        out.append(0.6 * np.exp(-0.5 * (d / layout.pitch) ** 2))
    return np.stack(out).astype(np.float32)


@pytest.mark.parametrize("name, tolerance", [("pca", 0.1), ("hough", 0.25)])  # Hough votes on 8 binarised pixels a side
def test_line_fits_follow_the_8x8_layout(name, tolerance):
    small = load_sensor_profile("tactile_8x8").layout
    est = estimators.create(name)
    for angle in (0.3, -0.5):
        e = est.estimate(Observation(_line(small, angle), np.eye(3), None, layout=small))
        assert e.ok, e.reason
        z = e.z_p_G
        assert abs(z[1]) < 1e-6  # the placing normal lies in the pad plane
        got = np.arctan2(z[0], z[2])  # angle of the axis from z_G towards x_G (mod pi)
        diff = (got - angle + np.pi / 2) % np.pi - np.pi / 2
        assert abs(diff) < tolerance, (name, angle, got)


def test_the_network_refuses_pads_of_another_layout_with_invalid_input():
    small = load_sensor_profile("tactile_8x8").layout
    e = estimators.create("tactile").estimate(Observation(_line(small, 0.3), np.eye(3), np.zeros(6), layout=small))
    assert e.status is Status.INVALID_INPUT and "layout" in e.reason
    wrong_shape = np.zeros((2, 8, 8), np.float32)  # 8x8 frames claimed as the default 16x16 layout
    e = estimators.create("tactile").estimate(Observation(wrong_shape, np.eye(3), np.zeros(6)))
    assert e.status is Status.INVALID_INPUT and "(2, 16, 16)" in e.reason


# what only the profiles may know: TIAGo's joint and link names, the pads' geometry
TIAGO_NAMES = re.compile(r"torso_lift_joint|arm_[1-7]_joint|arm_tool_link|wrist_ft_tool_link|tiago_no_hand|gripper_(left|right)_finger_joint")
TAXEL_LITERALS = re.compile(r"\(\s*16\s*,\s*16\s*\)|\b16\s*\*\s*16\b|\b256\b|\b0\.005\b.*(pitch|taxel)|(pitch|taxel).*\b0\.005\b")
ROOMS = ("place_skill", "estimators", "motion", "trees", "sim_harness", "apps")


OWNERS = {"estimators/sensor_profile.py", "place_skill/robot_profile.py"}  # they define the fields


def _docstring_lines(text: str) -> set[int]:
    lines = set()
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            lines.update(range(node.lineno, node.end_lineno + 1))
    return lines


def test_no_tiago_or_taxel_constant_outside_the_profiles():
    hits = []
    for room in ROOMS:
        for f in (ROOT / room).rglob("*.py"):
            if str(f.relative_to(ROOT)) in OWNERS:
                continue
            text = f.read_text()
            docs = _docstring_lines(text)
            for n, line in enumerate(text.splitlines(), 1):
                if n in docs:
                    continue
                code = line.split("#")[0]
                if TIAGO_NAMES.search(code) or TAXEL_LITERALS.search(code):
                    hits.append(f"{f.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not hits, "robot or sensor constants outside the profiles:\n" + "\n".join(hits)


def test_a_hand_of_meshes_loads_without_hand_points_and_says_so(tmp_path, caplog):
    """The verify pivot keeps the hand's collision boxes off the table; a profile whose hand has
    mesh collisions still loads (planning needs no hand shape), with a warning and no points."""
    assert load_robot_profile("tiago").kinematics().hand_points.shape == (24, 3)
    p = load_robot_profile(_variant(tmp_path, lambda d: d["gripper"].update(palm_link="arm_7_link")))
    with caplog.at_level("WARNING"):
        model = p.kinematics()
    assert model.hand_points.shape == (0, 3) and "the hand's shape is unknown" in caplog.text
