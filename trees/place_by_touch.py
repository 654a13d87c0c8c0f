"""The PlaceByTouch subtree factory."""

from __future__ import annotations

from concurrent.futures import Executor

import py_trees
from py_trees.common import Access

from place_skill.behaviours import (
    AlignObject,
    ClockTimeout,
    EstimatePlacingNormal,
    LowerUntilContact,
    ReleaseAndRetract,
)
from place_skill.config import (
    BLACKBOARD_PARAMETERS,
    DEFAULT_NAMESPACE,
    PlaceConfig,
    validate_parameter,
)
from place_skill.robot import Robot


def create_place_by_touch(
    name: str = "PlaceByTouch",
    namespace: str = DEFAULT_NAMESPACE,
    robot: Robot | None = None,
    executor: Executor | None = None,
    placing_configurations=(),
    clock=None,
    **config,
) -> py_trees.behaviour.Behaviour:
    """A memory Sequence of the four phases, each under a Timeout on the robot's clock.

    Buildable without ROS or a simulator (pass ``robot`` here or later via ``tree.setup(robot=...)``).
    ``config``: any :class:`~place_skill.config.PlaceConfig` field, e.g. ``estimator="pca"``. The
    blackboard parameters (``estimator``, ``contact_threshold``, ``descent_speed``, ``max_travel``,
    ``retreat_distance``) are written under ``namespace``: values given here overwrite the
    blackboard, defaults do not. Raises ValueError for an unknown estimator or a bad value.
    """
    if not namespace.startswith("/") or "." in namespace:
        raise ValueError(f"namespace must be absolute and contain no '.', got {namespace!r}")
    cfg = PlaceConfig.from_kwargs(**config)
    writer = py_trees.blackboard.Client(name=f"{name}/parameters", namespace=namespace)
    for key in BLACKBOARD_PARAMETERS:
        writer.register_key(key, access=Access.WRITE)
        value = getattr(cfg, key)
        if (why := validate_parameter(key, value)) is not None:
            raise ValueError(why)
        writer.set(key, value, overwrite=key in config)
    common = {"namespace": namespace, "config": cfg, "robot": robot, "executor": executor}
    phases = [
        (EstimatePlacingNormal("EstimatePlacingNormal", **common), cfg.estimate_timeout),
        (AlignObject("AlignObject", placing_configurations=placing_configurations, **common), cfg.align_timeout),
        (LowerUntilContact("LowerUntilContact", **common), cfg.lower_timeout),
        (ReleaseAndRetract("ReleaseAndRetract", **common), cfg.release_timeout),
    ]
    seq = py_trees.composites.Sequence(name=name, memory=True)
    for b, t in phases:
        seq.add_child(ClockTimeout(f"{b.name}Timeout", b, t, namespace, clock=clock or (robot.now if robot else None)))
    return seq
