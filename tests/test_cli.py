"""The CLI's contract: a user error is one ``error:`` line naming the argument and exit 2, never a
traceback; ``--json`` prints exactly one JSON object, errors included; ``--help`` is instant (no
torch, no pybullet) and works for every command and both ROS nodes."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import pytest

CLI = [sys.executable, "-m", "apps.cli"]


def run(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=timeout)


CASES = [
    (("demo", "--object", "teapot"), "unknown object"),
    (("demo", "--seed", "-3"), "argument --seed"),
    (("demo", "--estimator", "telepathy"), "unknown estimator"),
    (("demo", "--robot", "r2d2"), "unknown robot"),
    (("demo", "--sensor", "no_such_pad"), "unknown sensor profile"),
    (("collect", "--samples", "0"), "argument --samples"),
    (("collect", "--objects", "cylinder", "--samples", "2", "--out", "/proc/nope/x.npz"), "argument --out"),
    (("collect", "--objects", "cylinder", "--samples", "2", "--out", "data.txt"), "must end in .npz"),
    (("collect", "--objects", "cylinder", "--samples", "2", "--workers", "two"), "argument --workers"),
    (("train", "--data", "/nonexistent.npz"), "--data"),
    (("train", "--data", "x.npz", "--epochs", "0"), "argument --epochs"),
    (("evaluate", "--methods", "mocap,telepathy"), "unknown method"),
    (("evaluate", "--trials", "-1"), "argument --trials"),
    (("evaluate", "--perturb", "nan"), "argument --perturb"),
    (("evaluate", "--backend", "spark"), "argument --backend"),
    (("faults", "--episodes", "0"), "argument --episodes"),
    (("calibrate", "--real", "/nonexistent"), "--real"),
    (("ros", "skill", "-p", "x:=1"), "argument ros_args"),
    (("ros", "place", "--timeout", "-1"), "argument --timeout"),
    (("frobnicate",), "invalid choice"),
    (("demo", "--theta", "nan"), "argument --theta"),
    (("demo", "--arm-pose", "99"), "argument --arm-pose"),
    (("evaluate", "--out", __file__), "argument --out"),  # an existing file where a folder goes
    (("collect", "--workers", "0"), "argument --workers"),
    (("evaluate", "--address", "127.0.0.1:6379"), "only with --backend ray"),
    (("evaluate", "--backend", "ray", "--address", "head-without-port"), "is not 'auto' or host:port"),
    (("evaluate", "--backend", "ray", "--address", "127.0.0.1:1"), "no Ray cluster answers at 127.0.0.1:1"),  # Ray would wait for minutes
]


@pytest.mark.parametrize("args, message", CASES, ids=[" ".join(a) for a, _ in CASES])
def test_user_errors_are_one_line_naming_the_argument(args, message):
    r = run(*args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout
    errors = [line for line in r.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and message in errors[0], r.stderr
    assert r.stderr.strip().splitlines() == errors, r.stderr  # nothing else: no banner, no warning
    j = run(*args, "--json")
    obj = json.loads(j.stdout)  # exactly one JSON object, even for an error
    assert j.returncode == 2 and set(obj) == {"error"} and message in obj["error"]["message"]


def test_help_of_every_command_is_instant_and_imports_no_heavy_module():
    probe = ("import sys, apps.cli as c\n"
             "for a in ([], ['demo'], ['collect'], ['train'], ['calibrate'], ['evaluate'], ['faults'], ['ros', 'place']):\n"
             "    try:\n        c.build_parser().parse_args([*a, '--help'])\n    except SystemExit:\n        pass\n"
             "print(sorted(m for m in ('torch', 'pybullet', 'rclpy', 'pinocchio', 'toppra') if m in sys.modules))")
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "[]"
    assert time.perf_counter() - t0 < 10


@pytest.mark.parametrize("node", ["skill", "sim"])
def test_ros_nodes_print_their_parameter_table(node):
    r = run("ros", node, "--help")
    assert r.returncode == 0 and "Traceback" not in r.stderr
    assert "use_sim_time" in r.stdout and ("estimator" in r.stdout if node == "skill" else "theta_deg" in r.stdout)


@pytest.mark.ros
def test_a_bad_node_parameter_is_one_error_line_not_a_crash():
    r = run("ros", "skill", "--ros-args", "-p", "descent_speed:=fast", timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert any(line.startswith("error:") and "descent_speed" in line for line in r.stderr.splitlines()), r.stderr
    r = run("ros", "sim", "--ros-args", "-p", "object:=teapot", timeout=120)
    assert r.returncode == 2 and "unknown object 'teapot'" in r.stderr and "Traceback" not in r.stderr


def test_the_ros_page_lists_the_parameters_the_nodes_declare():
    from pathlib import Path

    from apps.ros_parameters import markdown

    page = (Path(__file__).resolve().parents[1] / "docs" / "ros.md").read_text()
    for node in ("skill", "sim"):
        assert markdown(node).strip() in page, f"docs/ros.md is out of date for the {node} node: python -m apps.ros_parameters"


def test_the_readme_names_every_parameter_output_and_failure_code():
    from pathlib import Path

    from place_skill.config import BLACKBOARD_PARAMETERS
    from place_skill.errors import FailureCode
    from place_skill.ports import OUTPUTS

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    for name in (*BLACKBOARD_PARAMETERS, *OUTPUTS, *(c.value for c in FailureCode)):
        assert f"`{name}`" in readme, f"README.md does not name `{name}`"
