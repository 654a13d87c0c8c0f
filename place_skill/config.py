"""Skill parameters: defaults, validation, and their blackboard keys."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields

DEFAULT_NAMESPACE = "/place_by_touch"


@dataclass(frozen=True)
class PlaceConfig:
    """Parameters of PlaceByTouch (units: m, m/s, s, rad). Those in ``BLACKBOARD_PARAMETERS`` are
    also blackboard keys, read when a phase starts, so a user (or the ROS node) can change them
    between runs."""

    estimator: str = "tactile"
    estimator_kwargs: dict = field(default_factory=dict)
    contact_threshold: float = 0.002
    contact_calibration_samples: int = 20
    descent_speed: float = 0.05
    max_travel: float = 0.30
    descent: str = "torso"  # torso | cartesian
    retreat_distance: float = 0.10
    retreat_speed: float = 0.05
    path: str = "kept_in_place"  # kept_in_place | joint_line
    alignment_tolerance: float = 0.03  # rad between the commanded and reached placing normal
    settle_time: float = 0.3  # s to hold still after the alignment before the descent calibrates
    estimate_timeout: float = 2.0
    align_timeout: float = 20.0
    lower_timeout: float = 15.0
    release_timeout: float = 10.0

    def __post_init__(self):
        for name in ("contact_threshold", "descent_speed", "max_travel", "retreat_speed", "alignment_tolerance",
                     "estimate_timeout", "align_timeout", "lower_timeout", "release_timeout"):
            v = getattr(self, name)
            if not isinstance(v, int | float) or isinstance(v, bool) or not v > 0:
                raise ValueError(f"PlaceConfig.{name} must be a positive number, got {v!r}")
        if not isinstance(self.retreat_distance, int | float) or self.retreat_distance < 0:
            raise ValueError("PlaceConfig.retreat_distance must be >= 0")
        if self.descent not in ("torso", "cartesian"):
            raise ValueError("PlaceConfig.descent must be 'torso' or 'cartesian'")
        if self.path not in ("kept_in_place", "joint_line"):
            raise ValueError("PlaceConfig.path must be 'kept_in_place' or 'joint_line'")
        if not isinstance(self.estimator, str) or not self.estimator:
            raise ValueError("PlaceConfig.estimator must be a non-empty string")

    @classmethod
    def from_kwargs(cls, **kw) -> PlaceConfig:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(kw) - known)
        if unknown:
            raise TypeError(f"unknown PlaceByTouch option(s) {unknown}; known: {sorted(known)}")
        return cls(**kw)

    def as_dict(self) -> dict:
        return asdict(self)


# parameters that live on the blackboard (the rest are fixed when the tree is built)
BLACKBOARD_PARAMETERS = ("estimator", "contact_threshold", "descent_speed", "max_travel", "retreat_distance")
# keys the behaviours write
OUTPUT_KEYS = ("estimate", "observation", "correction", "contact", "result", "error")


def validate_parameter(name: str, value) -> str | None:
    """None if ``value`` is acceptable for blackboard parameter ``name``, else the reason."""
    if name == "estimator":
        from estimators import available

        if not isinstance(value, str) or value not in available():
            return f"unknown estimator {value!r}; available: {', '.join(available())}"
        return None
    limits = {
        "contact_threshold": (1e-4, 0.5),
        "descent_speed": (1e-3, 0.07),  # TIAGo's torso velocity limit
        "max_travel": (1e-3, 0.35),
        "retreat_distance": (0.0, 0.35),
    }
    lo, hi = limits[name]
    if not isinstance(value, int | float) or isinstance(value, bool) or not (lo <= value <= hi):
        return f"{name} must be a number in [{lo}, {hi}], got {value!r}"
    return None
