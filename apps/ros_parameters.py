"""The ROS 2 parameters of both nodes: one table that declares them, checks them, prints ``--help``
and writes the parameter tables of docs/ros.md (``python -m apps.ros_parameters``).

Every parameter is declared with ``dynamic_typing`` and checked here instead of by rclpy, so an
integer given for a double (``-p descent_speed:=1``) is accepted as 1.0 rather than crashing the
node at start-up, and every refusal names the parameter and the allowed values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from place_skill.config import BLACKBOARD_PARAMETERS, RANGES, PlaceConfig

# parameter kinds: "double" (ints accepted), "int", "bool", "string"
_PY = {"double": (int, float), "int": (int,), "bool": (bool,), "string": (str,)}


@dataclass(frozen=True)
class Param:
    name: str
    default: object
    kind: str
    description: str
    low: float | None = None  # inclusive range for double/int
    high: float | None = None
    read_only: bool = True  # False: may change between runs (ros2 param set)
    nan_ok: bool = False

    def coerce(self, value):
        """The value as its kind (int -> float for doubles), or raise ValueError with the reason."""
        ok = isinstance(value, _PY[self.kind]) and not (self.kind in ("double", "int") and isinstance(value, bool))
        if not ok:
            raise ValueError(f"parameter {self.name!r} must be {self.kind_text()}, got {value!r}")
        if self.kind == "double":
            value = float(value)
            if math.isnan(value) and self.nan_ok:
                return value
            if not math.isfinite(value):
                raise ValueError(f"parameter {self.name!r} must be finite, got {value!r}")
        if self.low is not None and not (self.low <= value <= self.high):
            raise ValueError(f"parameter {self.name!r} must lie in [{self.low:g}, {self.high:g}], got {value!r}")
        return value

    def kind_text(self) -> str:
        return {"double": "a number", "int": "an integer", "bool": "true or false", "string": "a string"}[self.kind]

    def range_text(self) -> str:
        r = f"[{self.low:g}, {self.high:g}]" if self.low is not None else ""
        return r + (" or NaN" if self.nan_ok else "")


def _skill_params() -> list[Param]:
    d = PlaceConfig()
    texts = {
        "estimator": "estimator of the placing normal: tactile, tactile_ft, ft, pca, hough, mocap or a plugin's name",
        "contact_threshold": "free-air standard deviations the pads' reading must move at a table contact",
        "descent_speed": "speed of the descent (m/s; at most the robot's limit)",
        "max_travel": "longest descent before failing with no_table_contact (m)",
        "retreat_distance": "upward retreat after the release (m)",
        "verify_contact": "verify (and correct) the tilt at table contact (needs wrist F/T)",
        "probe_on_low_confidence": "when the estimate is low_confidence, find the face by touching the table",
    }
    out = []
    for k in BLACKBOARD_PARAMETERS:
        v = getattr(d, k)
        if k == "estimator":
            out.append(Param(k, v, "string", texts[k], read_only=False))
            continue
        lo, hi, kind = RANGES[k]
        kind = {"float": "double"}.get(kind, kind)
        out.append(Param(k, v, kind, texts[k], None if kind == "bool" else lo, None if kind == "bool" else hi, read_only=False))
    out += [
        Param("robot", "tiago", "string", "robot profile: a built-in name (tiago, panda) or a YAML file"),
        Param("sensor", "", "string", "sensor profile of the pads ('' = the robot profile's)"),
        Param("tree_rate", 100.0, "double", "tree tick rate (Hz)", 5.0, 1000.0),
        Param("tick_on_new_pads", False, "bool",
              "tick only once both pads sent a new image (no pad image judged twice; raised table-force peaks at equal rates, docs/ros.md)"),
        Param("sensor_max_age", 0.1, "double", "a message older than this (s, robot clock) counts as missing", 0.01, 5.0),
        Param("sensor_wait", d.sensor_wait, "double", "a phase waits this long (s) for fresh data before sensor_dropout", *RANGES["sensor_wait"][:2]),
        Param("tactile_only_contact", d.tactile_only_contact, "bool",
              "run without a wrist F/T (topics.wrench ''): the table contact by touch alone, measured unsafe in simulation (docs/safety.md)"),
        Param("feedback_rate", 10.0, "double", "action feedback rate while running (Hz)", 0.5, 100.0),
    ]
    for k in ("estimate_timeout", "align_timeout", "lower_timeout", "verify_timeout", "release_timeout"):
        out.append(Param(k, getattr(d, k), "double", f"timeout of the {k.split('_')[0]} phase (s, robot clock)", *RANGES[k][:2]))
    out += [
        Param("topics.joint_states", "", "string", "sensor_msgs/JointState ('' = the robot profile's, relative)"),
        Param("topics.tactile_left", "tactile/left/image", "string", "sensor_msgs/Image of the left pad (32FC1, the sensor's rows x columns, [0, 1])"),
        Param("topics.tactile_right", "tactile/right/image", "string", "sensor_msgs/Image of the right pad"),
        Param("topics.wrench", "wrist_ft", "string", "geometry_msgs/WrenchStamped in G, tared with the gripper empty ('' = no F/T)"),
        Param("topics.mocap", "mocap/object_pose", "string", "geometry_msgs/PoseStamped of the object's placing frame (mocap estimator; '' = none)"),
        Param("topics.arm_command", "", "string", "trajectory_msgs/JointTrajectory to the arm controller ('' = the profile's)"),
        Param("topics.gripper_command", "", "string", "trajectory_msgs/JointTrajectory to the gripper controller ('' = the profile's)"),
    ]
    return out


def _sim_params() -> list[Param]:
    return [
        Param("robot", "tiago", "string", "robot profile: a built-in name (tiago, panda) or a YAML file"),
        Param("sensor", "", "string", "sensor profile of the simulated pads ('' = the robot profile's)"),
        Param("object", "cylinder", "string", "object of the next hand-over (a name in objects_file)", read_only=False),
        Param("objects_file", "", "string", "YAML object file ('' = the built-in library)"),
        Param("seed", 0, "int", "seed of the next hand-over", 0, 2**31 - 1, read_only=False),
        Param("theta_deg", float("nan"), "double", "in-hand angle of the next hand-over (deg; NaN: random)", -80.0, 80.0, read_only=False, nan_ok=True),
        Param("arm_pose", -1, "int", "placing pose of the next hand-over (index; -1: seed modulo their number)", -1, 99, read_only=False),
        Param("speed", 1.0, "double", "simulated seconds per wall second", 0.05, 10.0),
        Param("publish_rate", 100.0, "double", "sensor publishing rate (Hz, simulated time)", 10.0, 1000.0),
        Param("publish_clock", True, "bool", "publish /clock (run the skill with use_sim_time:=true); one simulator per ROS domain"),
    ]


NODES: dict[str, tuple[str, list[Param]]] = {
    "skill": ("place_by_touch_skill", _skill_params()),
    "sim": ("place_by_touch_sim", _sim_params()),
}


def table(node: str) -> dict[str, Param]:
    return {p.name: p for p in NODES[node][1]}


def declare(ros_node, node: str) -> dict:
    """Declare every parameter of ``node`` on ``ros_node``; returns their checked values.
    Raises ValueError naming the first bad one."""
    from rcl_interfaces.msg import ParameterDescriptor

    values = {}
    for p in NODES[node][1]:
        desc = ParameterDescriptor(description=p.description + (f" {p.range_text()}" if p.range_text() else ""),
                                   read_only=p.read_only, dynamic_typing=True)
        ros_node.declare_parameter(p.name, p.default, desc)
        values[p.name] = p.coerce(ros_node.get_parameter(p.name).value)
    return values


def help_text(node: str) -> str:
    name, params = NODES[node]
    lines = [f"usage: place-by-touch ros {node} [--ros-args -p NAME:=VALUE ... -r FROM:=TO ... -r __ns:=/robot1]", "",
             f"ROS 2 node '{name}'. Parameters (rw: may change between runs):", ""]
    for p in params:
        default = "''" if p.default == "" else p.default
        lines.append(f"  {p.name:<26} {p.kind:<6} {'rw' if not p.read_only else 'ro'}  default {default} {p.range_text()}")
        lines.append(f"      {p.description}")
    lines += ["", "use_sim_time (bool, rclpy's): take the robot's clock from /clock. See docs/ros.md."]
    return "\n".join(lines)


def goal_overrides(parameters, allowed, check) -> dict:
    """A goal's rcl_interfaces/Parameter[] -> {name: checked value}; ValueError with the reason for
    a name outside ``allowed``, a wrong type, or a value ``check(name, value)`` refuses."""
    from rclpy.parameter import parameter_value_to_python

    params, out = table("skill"), {}
    for p in parameters:
        if p.name not in allowed:
            raise ValueError(f"goal parameter {p.name!r} cannot be set per goal; allowed: {', '.join(allowed)}")
        value = params[p.name].coerce(parameter_value_to_python(p.value))
        if (why := check(p.name, value)) is not None:
            raise ValueError(why)
        out[p.name] = value
    return out


def markdown(node: str) -> str:
    name, params = NODES[node]
    rows = [f"| `{p.name}` | {p.kind} | {'' if p.default == '' else p.default} | {p.range_text()} | {'yes' if not p.read_only else ''} | {p.description} |"
            for p in params]
    return "\n".join([f"Parameters of `{name}`:", "", "| name | type | default | range | changeable | meaning |",
                      "|---|---|---|---|---|---|", *rows])


if __name__ == "__main__":
    print("\n\n".join(markdown(n) for n in NODES))
