"""What every subcommand shares: argument types that validate (so that a bad value is one
``error:`` line naming the argument), output paths checked before any work, and the one-object
``--json`` output."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path


class UserError(Exception):
    """A problem with the user's input: printed as one ``error:`` line, exit code 2."""

    def __init__(self, message: str, code: str = "bad_argument"):
        super().__init__(message)
        self.code = code


def positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number in [0, 2^31), got {text!r}") from None
    if not 0 <= v < 2**31:
        raise argparse.ArgumentTypeError(f"must lie in [0, 2^31), got {v}")
    return v


def finite_float(lo: float, hi: float):
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number in [{lo:g}, {hi:g}], got {text!r}") from None
        if not math.isfinite(v) or not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"must be a number in [{lo:g}, {hi:g}], got {text!r}")
        return v

    return parse


def _writable_dir(path: Path, arg: str) -> None:
    """Create the folder now (before any work) and prove it takes a file."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".place_by_touch_write_test.{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise UserError(f"argument {arg}: cannot write to {path} ({exc.strerror or exc})", "bad_output") from None


def out_dir(path: Path, arg: str = "--out") -> Path:
    """An output folder: must not be an existing file, and must be creatable."""
    if path.exists() and not path.is_dir():
        raise UserError(f"argument {arg}: {path} exists and is not a folder", "bad_output")
    _writable_dir(path, arg)
    return path


def out_file(path: Path, arg: str = "--out", suffix: str | None = None, overwrite: bool = True) -> Path:
    """An output file: not a folder, parent creatable, the right suffix; optionally not existing."""
    if path.is_dir():
        raise UserError(f"argument {arg}: {path} is a folder, expected a file name", "bad_output")
    if suffix and path.suffix != suffix:
        raise UserError(f"argument {arg}: {path} must end in {suffix}", "bad_output")
    if path.exists() and not overwrite:
        raise UserError(f"argument {arg}: {path} exists (use --force to replace it)", "bad_output")
    _writable_dir(path.parent, arg)
    return path


def emit(obj: dict, as_json: bool, human: str) -> None:
    """The result: one JSON object on stdout with --json, else the human summary."""
    if as_json:
        print(json.dumps(obj, default=_json_default))
    else:
        print(human)


def _json_default(o):
    import numpy as np

    if isinstance(o, np.ndarray | np.generic):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    return str(o)


def say(args) -> callable:
    """Progress lines: stderr with --json (stdout holds the one object), else stdout."""
    if getattr(args, "json", False):
        return lambda m: print(m, file=sys.stderr)
    return print


def quiet_logging() -> None:
    """py_trees' console logger prints to stdout (PITFALLS), which ``--json`` keeps for one object:
    only errors are logged, to stderr, one line each (a behaviour logs a bug's traceback; the
    episode's result keeps the failure code and message). Worker processes forked after this
    call inherit it."""
    import py_trees

    py_trees.logging.level = py_trees.logging.Level.ERROR
    py_trees.console.logerror = py_trees.console.logfatal = _log_line


def _log_line(message: str) -> None:
    """``[ERROR] <behaviour> : <last line>``: a traceback shortened to the exception it ends with."""
    lines = [line for line in str(message).splitlines() if line.strip()]
    if not lines:
        return
    head, sep, _ = lines[0].partition("Traceback (most recent call last):")
    print(f"[ERROR] {head}{lines[-1].strip()}" if sep else f"[ERROR] {lines[0]}", file=sys.stderr)


def add_robot_args(p, sensor: bool = True) -> None:
    p.add_argument("--robot", default="tiago", help="robot profile: a built-in name (tiago, panda) or a YAML file")
    if sensor:
        p.add_argument("--sensor", default=None,
                       help="sensor profile of the simulated pads: myrmex_16x16 (realistic, the robot's default), ideal, "
                            "tactile_8x8 or a YAML file")


def add_backend_args(p) -> None:
    p.add_argument("--workers", type=positive_int, default=2, help="local worker processes (default 2)")
    p.add_argument("--backend", choices=["local", "ray"], default="local", help="where the tasks run (default local)")
    p.add_argument("--address", default=None, help="Ray cluster address (ray backend; default: start a local Ray)")
    p.add_argument("--node-ip", default=None, help="address this driver announces to the Ray cluster (default: Ray's choice)")
    p.add_argument("--cpus-per-task", type=finite_float(0.01, 64), default=1.0, help="CPUs Ray reserves per task (default 1)")


def add_skill_args(p, verify_help: str = "verify (and correct) the tilt at contact") -> None:
    """``--verify/--no-verify`` and ``--probe/--no-probe`` (defaults PlaceConfig's)."""
    from place_skill.config import PlaceConfig

    on_off = {True: "on", False: "off"}
    p.add_argument("--verify", action=argparse.BooleanOptionalAction, default=PlaceConfig.verify_contact,
                   help=f"{verify_help} (default {on_off[PlaceConfig.verify_contact]}; --no-verify: the open loop; "
                        "docs/safety.md)")
    p.add_argument("--probe", action=argparse.BooleanOptionalAction, default=PlaceConfig.probe_on_low_confidence,
                   help=f"probe the table on a low-confidence estimate (default {on_off[PlaceConfig.probe_on_low_confidence]}; "
                        "--no-probe: refuse it; docs/safety.md)")


def skill_config(a: argparse.Namespace) -> dict:
    """The PlaceByTouch options of ``add_skill_args``."""
    return {"verify_contact": a.verify, "probe_on_low_confidence": a.probe}


def skill_flags(a: argparse.Namespace) -> list[str]:
    """The command-line flags that reproduce ``a``'s skill options (defaults left out)."""
    from place_skill.config import PlaceConfig

    flags = {"verify": (a.verify, PlaceConfig.verify_contact), "probe": (a.probe, PlaceConfig.probe_on_low_confidence)}
    return [f"--{name}" if value else f"--no-{name}" for name, (value, default) in flags.items() if value != default]


def add_batch_args(p, out: Path) -> None:
    """The arguments every batch command (collect, evaluate, faults) shares: robot and sensor,
    backend, ``--out`` (default ``out``), ``--json`` and ``--no-progress``."""
    add_robot_args(p)
    add_backend_args(p)
    p.add_argument("--out", type=Path, default=out, help=f"output (default {out})")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")


def load_profiles(a) -> tuple:
    """(robot profile, sensor profile name) of the arguments, as UserErrors when invalid."""
    from estimators.sensor_profile import SensorProfileError, load_sensor_profile
    from place_skill.robot_profile import RobotProfileError, load_robot_profile

    try:
        robot = load_robot_profile(a.robot)
    except RobotProfileError as exc:
        raise UserError(f"argument --robot: {exc}") from None
    sensor = getattr(a, "sensor", None)
    if sensor:
        try:
            load_sensor_profile(sensor)
        except SensorProfileError as exc:
            raise UserError(f"argument --sensor: {exc}") from None
    if robot.scenario is None:
        raise UserError(f"argument --robot: profile {robot.name!r} has no 'scenario' section: it cannot be simulated")
    return robot, sensor


def make_backend(a):
    from sim_harness.backends import ClusterUnreachableError
    from sim_harness.backends import make_backend as make

    if a.backend != "ray":
        for flag, value in (("--address", a.address), ("--node-ip", a.node_ip)):
            if value is not None:
                raise UserError(f"argument {flag}: only with --backend ray")
    try:
        backend = make(a.backend, a.workers, a.address, a.cpus_per_task, a.node_ip)
        if a.address is not None:
            backend.connect()  # before any output: a wrong address is the user's error, not a crash mid-run
        return backend
    except ClusterUnreachableError as exc:
        raise UserError(f"argument --address: {exc}", "cluster_unreachable") from None
    except RuntimeError as exc:
        raise UserError(f"argument --backend: {exc}", "missing_dependency") from None
