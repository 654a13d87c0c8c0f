"""Skill parameters: defaults, ranges, validation. Units: m, m/s, s, rad, N, normalised taxel units.

``PlaceConfig`` is fixed when the tree is built. Those in ``BLACKBOARD_PARAMETERS`` are also
blackboard keys under the subtree's namespace, so a user (or the ROS node) can change them between
runs; every one of them is validated in the first phase, before the robot moves.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields

import numpy as np

DEFAULT_NAMESPACE = "/place_by_touch"
CARTESIAN_SPEED_LIMIT = 0.25  # m/s: cap on a Cartesian descent (robots without a lift joint)


@dataclass(frozen=True)
class PlaceConfig:
    """Parameters of PlaceByTouch. Blackboard ones: ``estimator``, ``contact_threshold``,
    ``descent_speed``, ``max_travel``, ``retreat_distance``, ``verify_contact``,
    ``probe_on_low_confidence``."""

    estimator: str = "tactile"
    estimator_kwargs: dict = field(default_factory=dict)
    # sensing
    sensor_wait: float = 1.0  # s a phase waits for fresh sensor data before failing with sensor_dropout
    frozen_time: float = 0.25  # s of bit-identical frames (with contact) after which a stream counts as frozen
    estimate_window: float = 0.1  # s of frames whose median the estimate uses
    estimate_max_jump: float = 0.05  # rad the window's halves may disagree by
    # alignment
    path: str = "kept_in_place"  # kept_in_place | joint_line
    alignment_tolerance: float = 0.03  # rad between the commanded and reached placing normal
    settle_time: float = 0.3  # s to hold still after the alignment
    # m of straight descent an arm without a lift joint should reach from the aligned posture: the
    # planner prefers such a posture (fewer descents ended by the arm's reach; 0 = not checked)
    descent_reach: float = 0.2
    slip_threshold: float = 0.2  # rad the re-estimated placing normal may move during the alignment or the descent
    # descent and contact
    contact_threshold: float = 4.0  # free-air standard deviations each pad's reading must move at a contact
    contact_force: float = 0.5  # N: drop of the wrist's carried load that confirms a contact
    contact_calibration_samples: int = 20
    descent_speed: float = 0.03  # m/s, about the paper's 2.9 cm/s
    max_travel: float = 0.30
    force_limit: float = 15.0  # N: wrist force change that stops any motion at once (excessive_force)
    # a robot without a wrist F/T sensor must detect the table by touch alone, which the realistic
    # pads' free-air creep fools (docs/safety.md, "Without a wrist F/T sensor"): refused unless True
    tactile_only_contact: bool = False
    # a press that the wrist feels (PRESS_FORCE) but the pads do not (a thin object sliding along its
    # axis in the grasp) counts as a contact when the release can run its loose-grip test, which then
    # decides between the object and the fingertips standing on the table. Off: measured to place
    # 6 more of 360 tactile trials and to add 2 unsafe outcomes (docs/design.md 22)
    wrist_only_contact: bool = False
    # verify and correct at contact
    # on since 2026-12-20 (evening): measured to place as many or more and with fewer unsafe outcomes
    # on the training and unseen objects and in the fault campaign (docs/design.md 12, docs/safety.md)
    verify_contact: bool = True
    probe_on_low_confidence: bool = True  # on since the probe weighs its landing: more placed, 0 unsafe (docs/safety.md)
    edge_offset: float = 0.01  # m between G and the contact point beyond which the object touches with an edge
    flat_shift: float = 0.006  # m the contact point moves inwards when the face lands flat during a pivot
    max_pivot: float = 0.6  # rad of the longest corrective pivot
    pivot_speed: float = 0.1  # rad/s
    # a probe's landing on a side (wrong_face) lifted, turned base down and placed again (0: held)
    max_reorientations: int = 1
    max_corrections: int = 4  # contacts the verification may locate: the first, then after each lift-off or overload
    # release
    support_fraction: float = 0.6  # of the object's weight the table must carry before opening
    drop_fraction: float = 0.5  # of the weight lost by the wrist while opening that means a fall
    retreat_distance: float = 0.10
    retouch: bool = True  # close on the object again after the release to check that it stood still
    stay_tilt: float = 0.7  # rad from vertical of the re-estimated placing axis (sign-free) beyond which the object fell over
    retreat_speed: float = 0.05
    # per-phase timeouts on the robot's clock
    estimate_timeout: float = 3.0
    align_timeout: float = 20.0
    lower_timeout: float = 15.0
    verify_timeout: float = 60.0  # s: a probe may pivot 34 deg, back and 50 deg the other way: ~40 s at the pivot's regulated pace
    release_timeout: float = 15.0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in RANGES:
                if (why := check_range(f.name, v)) is not None:
                    raise ValueError(f"PlaceConfig.{why}")
        if self.path not in ("kept_in_place", "joint_line"):
            raise ValueError("PlaceConfig.path must be 'kept_in_place' or 'joint_line'")
        if not isinstance(self.estimator, str) or not self.estimator:
            raise ValueError("PlaceConfig.estimator must be a non-empty string")
        if not isinstance(self.estimator_kwargs, dict):
            raise ValueError("PlaceConfig.estimator_kwargs must be a dict")

    @classmethod
    def from_kwargs(cls, **kw) -> PlaceConfig:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(kw) - known)
        if unknown:
            raise TypeError(f"unknown PlaceByTouch option(s) {unknown}; known: {sorted(known)}")
        return cls(**kw)

    def as_dict(self) -> dict:
        return asdict(self)


# name: (low, high, kind) inclusive; kind "bool" and "int" besides numbers
RANGES: dict[str, tuple] = {
    "sensor_wait": (0.0, 10.0, "float"), "frozen_time": (0.01, 10.0, "float"), "estimate_window": (0.0, 2.0, "float"),
    "estimate_max_jump": (1e-3, 1.0, "float"), "alignment_tolerance": (1e-3, 0.5, "float"), "settle_time": (0.0, 5.0, "float"),
    "descent_reach": (0.0, 0.6, "float"),
    "slip_threshold": (0.01, 1.5, "float"), "contact_threshold": (1.0, 100.0, "float"), "contact_force": (0.05, 20.0, "float"),
"contact_calibration_samples": (1, 500, "int"),
    "descent_speed": (1e-3, CARTESIAN_SPEED_LIMIT, "float"), "max_travel": (1e-3, 0.6, "float"),
    "force_limit": (1.0, 200.0, "float"), "tactile_only_contact": (0, 1, "bool"), "wrist_only_contact": (0, 1, "bool"), "verify_contact": (0, 1, "bool"), "probe_on_low_confidence": (0, 1, "bool"),
    "edge_offset": (1e-3, 0.1, "float"), "flat_shift": (1e-3, 0.05, "float"), "max_pivot": (0.05, 1.5, "float"),
    "pivot_speed": (0.01, 1.0, "float"), "max_corrections": (0, 10, "int"), "max_reorientations": (0, 3, "int"),
    "retouch": (0, 1, "bool"), "stay_tilt": (0.05, 1.5, "float"),
    "support_fraction": (0.0, 1.0, "float"), "drop_fraction": (0.05, 1.0, "float"), "retreat_distance": (0.0, 0.5, "float"),
    "retreat_speed": (1e-3, CARTESIAN_SPEED_LIMIT, "float"), "estimate_timeout": (0.1, 600.0, "float"),
    "align_timeout": (0.1, 600.0, "float"), "lower_timeout": (0.1, 600.0, "float"), "verify_timeout": (0.1, 600.0, "float"),
    "release_timeout": (0.1, 600.0, "float"),
}
# parameters that live on the blackboard (the rest are fixed when the tree is built)
BLACKBOARD_PARAMETERS = (
    "estimator", "contact_threshold", "descent_speed", "max_travel", "retreat_distance", "verify_contact",
    "probe_on_low_confidence",
)


def check_range(name: str, value) -> str | None:
    """None if ``value`` suits parameter ``name`` (see RANGES), else the reason."""
    lo, hi, kind = RANGES[name]
    if kind == "bool":
        return None if isinstance(value, bool) else f"{name} must be true or false, got {value!r}"
    if kind == "int":
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = isinstance(value, int | float) and not isinstance(value, bool) and bool(np.isfinite(value))
    if not ok or not (lo <= value <= hi):
        return f"{name} must be {'an integer' if kind == 'int' else 'a number'} in [{lo}, {hi}], got {value!r}"
    return None


def validate_parameter(name: str, value, max_descent_speed: float | None = None) -> str | None:
    """None if ``value`` is acceptable for blackboard parameter ``name``, else the reason.
    ``max_descent_speed``: the robot's limit (its lift joint's velocity limit)."""
    if name == "estimator":
        from estimators import available, is_available

        if not is_available(value):
            return f"unknown estimator {value!r}; available: {', '.join(available())}"
        return None
    if (why := check_range(name, value)) is not None:
        return why
    if name == "descent_speed" and max_descent_speed is not None and value > max_descent_speed + 1e-12:
        return f"descent_speed {value} m/s exceeds this robot's limit of {max_descent_speed:g} m/s"
    return None
