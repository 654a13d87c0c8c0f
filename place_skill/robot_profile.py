"""Robot profiles: the single owner of everything robot-specific (YAML, ``place_skill/robots/``).

Sections (every error names the file and the field):

``description``   the URDF: ``example_robot_data: <path under its robots folder>`` or ``urdf: <path>``
                  (relative to the profile), ``remove_links`` (e.g. the robot's own hand), and
                  ``gripper: {model, attach_link, xyz, rpy}`` (our gripper; omit if the URDF has it)
``sensor``        the sensor profile of the pads (``estimators/sensors``)
``models``        optional: the learned estimators' models for this robot, a folder of
                  ``tactile.npz``, ``tactile_ft.npz``, ``ft.npz`` (a name: ``estimators/models/<name>``;
                  else a path relative to the profile); default: the package's (trained on TIAGo)
``planning``      ``joints`` (chain order), ``acceleration`` per joint, optional ``velocity`` overrides,
                  ``velocity_scale``, optional ``lift_joint`` (descent axis), ``tcp_frame``, ``wrist_frame``,
                  ``max_descent_speed`` (m/s)
``gripper``       ``finger_joints``, ``pad_links``, ``palm_link``, ``ft_joint``, ``tcp_from_palm`` (m),
                  ``palm_clearance`` (m from G to the palm face, with a margin: how deep an object may
                  sit), ``open`` (m per finger), ``max_grip_force`` (N)
``scenario``      simulation only: ``table`` (centre, size, height), ``nominal_seed`` (q), and the
                  placing poses (``evaluation_poses``, ``random_poses``) of the hand-over scenarios
``ros``           ROS topic names (relative) and ``joint_names`` (URDF name -> name on the robot)
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from estimators.model_io import MODEL_SUFFIX
from estimators.sensor_profile import SensorProfile, load_sensor_profile
from estimators.yaml_input import YamlInputError, load_yaml_mapping, short
from motion.description import assemble_urdf, robots_dir
from motion.hand_geometry import HandShapeError
from motion.kinematics import RobotModel
from place_skill.profile_fields import RobotProfileError
from place_skill.profile_fields import Section as _Section

DEFAULT_ROBOT = "tiago"
_SECTIONS = {"name", "summary", "description", "sensor", "models", "planning", "gripper", "scenario", "ros"}
_log = logging.getLogger(__name__)
LEARNED = ("tactile", "tactile_ft", "ft")  # the estimators whose model a profile may choose


@dataclass(frozen=True)
class GripperSpec:
    finger_joints: tuple[str, str]
    pad_links: tuple[str, str]
    palm_link: str
    ft_joint: str
    tcp_from_palm: float
    palm_clearance: float
    open: float
    max_grip_force: float


@dataclass(frozen=True)
class PlacingPose:
    """A gripper placing pose: TCP position (m, W), approach pitch below horizontal, yaw, roll (deg)."""

    position: tuple[float, float, float]
    pitch_deg: float
    yaw_deg: float
    roll_deg: float


@dataclass(frozen=True)
class ScenarioSpec:
    table_centre: tuple[float, float]
    table_size: tuple[float, float]
    table_height: float
    nominal_seed: tuple[float, ...]
    evaluation_poses: tuple[PlacingPose, ...]
    random_position: tuple[tuple[float, float], tuple[float, float], tuple[float, float]]
    random_pitch_deg: tuple[float, float]
    random_yaw_deg: tuple[float, float]
    random_roll_deg: tuple[float, float]


@dataclass(frozen=True)
class RosNames:
    joint_states: str = "joint_states"
    arm_command: str = "arm_controller/joint_trajectory"
    gripper_command: str = "gripper_controller/joint_trajectory"
    joint_names: Mapping[str, str] = field(default_factory=dict)  # URDF joint -> name on the robot

    def ros_name(self, urdf_joint: str) -> str:
        return self.joint_names.get(urdf_joint, urdf_joint)


@dataclass(frozen=True)
class RobotProfile:
    name: str
    summary: str
    urdf_source: Path
    gripper_model: str | None
    attach_link: str
    attach_xyz: tuple[float, float, float]
    attach_rpy: tuple[float, float, float]
    remove_links: tuple[str, ...]
    sensor_name: str
    joints: tuple[str, ...]
    acceleration: Mapping[str, float]
    velocity: Mapping[str, float]
    velocity_scale: float
    lift_joint: str | None
    tcp_frame: str
    wrist_frame: str
    max_descent_speed: float
    gripper: GripperSpec
    scenario: ScenarioSpec | None
    ros: RosNames
    source: str
    models: Path | None = None

    def estimator_kwargs(self) -> dict:
        """``PlaceConfig.estimator_kwargs`` that load this robot's models (empty: the defaults)."""
        if self.models is None:
            return {}
        return {v: {"model": str(self.models / f"{v}{MODEL_SUFFIX}")} for v in LEARNED
                if (self.models / f"{v}{MODEL_SUFFIX}").is_file()}

    @property
    def sensor(self) -> SensorProfile:
        return load_sensor_profile(self.sensor_name)

    @property
    def descent(self) -> str:
        """How G moves down: 'lift' (a lift joint) or 'cartesian' (the arm along -z_W)."""
        return "lift" if self.lift_joint else "cartesian"

    def urdf(self) -> Path:
        """The assembled URDF (robot + gripper), cached per content."""
        return assemble_urdf(self.urdf_source, self.gripper_model, self.attach_link, self.attach_xyz,
                             self.attach_rpy, self.remove_links, name=self.name)

    def kinematics(self) -> RobotModel:
        """The planning model, built once per process and profile (parsing costs ~0.2 s)."""
        key = f"{self.source}:{self.name}"
        if key not in _MODELS:
            args = (self.urdf(), self.joints, self.tcp_frame, self.wrist_frame, self.acceleration,
                    self.velocity, self.velocity_scale, self.lift_joint)
            try:
                _MODELS[key] = RobotModel(*args, (self.gripper.palm_link, *self.gripper.pad_links))
            except HandShapeError as exc:  # e.g. mesh collisions: verify's pivot then cannot keep the hand up
                _log.warning("%s: the hand's shape is unknown (%s): a corrective pivot will not keep the "
                             "palm and fingers off the table", self.name, exc)
                _MODELS[key] = RobotModel(*args)
        return _MODELS[key]


_MODELS: dict[str, RobotModel] = {}


# -- parsing ---------------------------------------------------------------------------------------
def _parse_description(top: _Section, base_dir: Path | None) -> tuple[Path, str | None, str, tuple, tuple, tuple]:
    d = top.section("description", {"example_robot_data", "urdf", "remove_links", "gripper"})
    if ("example_robot_data" in d.doc) == ("urdf" in d.doc):
        d.fail("", "must give exactly one of 'example_robot_data' and 'urdf'")
    if "example_robot_data" in d.doc:
        rel = Path(d.text("example_robot_data"))
        if rel.is_absolute() or ".." in rel.parts:
            d.fail("example_robot_data", "must be a path inside example-robot-data's robots folder")
        src = robots_dir() / rel
    else:
        src = Path(d.text("urdf"))
        if not src.is_absolute() and base_dir is not None:
            src = base_dir / src
    if not src.is_file():
        d.fail("example_robot_data" if "example_robot_data" in d.doc else "urdf", f"file {src} not found")
    remove = d.names("remove_links", default=[])
    if "gripper" not in d.doc:
        return src, None, "", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), remove
    g = d.section("gripper", {"model", "attach_link", "xyz", "rpy"})
    return (src, g.text("model"), g.text("attach_link"), g.numbers("xyz", 3, -1, 1, default=[0, 0, 0]),
            g.numbers("rpy", 3, -7, 7, default=[0, 0, 0]), remove)


def _pose_range(s: _Section, key: str) -> tuple[float, float]:
    lo, hi = s.numbers(key, 2, -360, 360)
    if lo > hi:
        s.fail(key, "must be [low, high]")
    return lo, hi


def _parse_scenario(top: _Section, n_joints: int) -> ScenarioSpec | None:
    if "scenario" not in top.doc:
        return None
    s = top.section("scenario", {"table", "nominal_seed", "evaluation_poses", "random_poses"})
    t = s.section("table", {"centre", "size", "height"})
    poses = s.get("evaluation_poses")
    if not isinstance(poses, list) or not poses:
        s.fail("evaluation_poses", "must be a non-empty list of poses")
    eval_poses = []
    for i, p in enumerate(poses):
        ps = _Section(p, s.where, f"scenario.evaluation_poses[{i}]", {"position", "pitch_deg", "yaw_deg", "roll_deg"})
        eval_poses.append(PlacingPose(ps.numbers("position", 3, -3, 3), ps.number("pitch_deg", 0, 90),
                                      ps.number("yaw_deg", -180, 180), ps.number("roll_deg", -180, 180)))
    r = s.section("random_poses", {"x", "y", "z", "pitch_deg", "yaw_deg", "roll_deg"})
    box = tuple(_pose_range(r, k) for k in ("x", "y", "z"))
    seed = s.numbers("nominal_seed", n_joints, -10, 10)
    return ScenarioSpec(t.numbers("centre", 2, -5, 5), t.numbers("size", 2, 0.1, 5), t.number("height", 0.1, 2), seed,
                        tuple(eval_poses), box, _pose_range(r, "pitch_deg"), _pose_range(r, "yaw_deg"), _pose_range(r, "roll_deg"))


def parse_robot_profile(doc: Mapping, where: str, base_dir: Path | None = None) -> RobotProfile:
    top = _Section(doc, where, "", _SECTIONS)
    name = top.text("name")
    src, gmodel, attach, xyz, rpy, remove = _parse_description(top, base_dir)
    sensor = top.text("sensor")
    try:
        load_sensor_profile(sensor)
    except ValueError as exc:
        top.fail("sensor", f"names no usable sensor profile: {exc}")
    pl = top.section("planning", {"joints", "acceleration", "velocity", "velocity_scale", "lift_joint", "tcp_frame",
                                  "wrist_frame", "max_descent_speed"})
    joints = pl.names("joints")
    acc = pl.get("acceleration")
    vel = pl.get("velocity", {})
    for key, m in (("acceleration", acc), ("velocity", vel)):
        if not isinstance(m, Mapping) or not all(isinstance(v, int | float) and not isinstance(v, bool) and 0 < v < 100 for v in m.values()):
            pl.fail(key, "must map joint names to positive numbers")
        unknown = sorted(set(m) - set(joints))
        if unknown:
            pl.fail(key, f"names joints that are not planning joints: {unknown}")
    if set(acc) != set(joints):
        pl.fail("acceleration", f"needs a limit for every planning joint; missing {sorted(set(joints) - set(acc))}")
    lift = pl.get("lift_joint", None)
    if lift is not None and lift not in joints:
        pl.fail("lift_joint", f"must be one of the planning joints, got {short(lift)}")
    g = top.section("gripper", {"finger_joints", "pad_links", "palm_link", "ft_joint", "tcp_from_palm", "palm_clearance",
                                "open", "max_grip_force"})
    grip = GripperSpec(g.names("finger_joints", 2), g.names("pad_links", 2), g.text("palm_link"), g.text("ft_joint"),
                       g.number("tcp_from_palm", 0.01, 0.5), g.number("palm_clearance", 0.0, 0.5), g.number("open", 0.005, 0.2),
                       g.number("max_grip_force", 1, 500))
    ros = top.section("ros", {"joint_states", "arm_command", "gripper_command", "joint_names"}, default={})
    jn = ros.get("joint_names", {})
    if not isinstance(jn, Mapping) or not all(isinstance(k, str) and isinstance(v, str) for k, v in jn.items()):
        ros.fail("joint_names", "must map URDF joint names to robot joint names")
    names = RosNames(ros.text("joint_states", "joint_states"), ros.text("arm_command", RosNames.arm_command),
                     ros.text("gripper_command", RosNames.gripper_command), dict(jn))
    return RobotProfile(
        name, str(top.get("summary", "")), src, gmodel, attach, xyz, rpy, remove, sensor, joints, dict(acc), dict(vel),
        pl.number("velocity_scale", 0.01, 1.0, 1.0), lift, pl.text("tcp_frame"), pl.text("wrist_frame"),
        pl.number("max_descent_speed", 1e-3, 0.5), grip, _parse_scenario(top, len(joints)), names, where,
        _models_dir(top, base_dir),
    )


def _models_dir(top: _Section, base_dir: Path | None) -> Path | None:
    raw = top.get("models", None)
    if raw is None:
        return None
    if not isinstance(raw, str) or not raw:
        top.fail("models", "must be a folder name or path")
    if "/" not in raw:
        path = Path(str(resources.files("estimators") / "models" / raw))
    else:
        path = (base_dir / raw) if base_dir is not None and not Path(raw).is_absolute() else Path(raw)
    if not path.is_dir():
        top.fail("models", f"folder {path} does not exist (make models ROBOT=<name> writes it)")
    return path


def builtin_robots() -> list[str]:
    folder = resources.files("place_skill") / "robots"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))


_CACHE: dict[str, RobotProfile] = {}


def load_robot_profile(name_or_path: str | Path | None = None) -> RobotProfile:
    """A built-in profile by name (default ``tiago``) or a YAML file by path."""
    key = str(name_or_path or DEFAULT_ROBOT)
    if key in _CACHE:
        return _CACHE[key]
    if key.endswith((".yaml", ".yml")) or "/" in key:
        path = Path(key)
        where, base = key, path.parent
    else:
        if key not in builtin_robots():
            raise RobotProfileError(f"unknown robot profile {key!r}; built in: {', '.join(builtin_robots())} (or give a .yaml path)")
        path = Path(str(resources.files("place_skill") / "robots" / f"{key}.yaml"))
        where, base = f"{key}.yaml", path.parent
    try:
        doc = load_yaml_mapping(path)
    except YamlInputError as exc:
        raise RobotProfileError(str(exc)) from exc
    prof = parse_robot_profile(doc, where, base)
    _CACHE[key] = prof
    return prof
