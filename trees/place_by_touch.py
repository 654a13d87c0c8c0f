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
    TurnBaseDown,
    VerifyAndCorrect,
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
    estimator_cache: dict | None = None,
    **config,
) -> py_trees.behaviour.Behaviour:
    """A memory Sequence of the five phases, each under a Timeout on the robot's clock; align,
    lower and verify under :class:`~place_skill.behaviours.TurnBaseDown`, which runs them again,
    base down, after a probe landed a box on a side (``max_reorientations`` times at most).

    Buildable without ROS or a simulator (pass ``robot`` here or later via ``tree.setup(robot=...)``);
    nothing in it is robot-specific: it reads the robot through the ``Robot`` protocol.
    ``config``: any :class:`~place_skill.config.PlaceConfig` field, e.g. ``estimator="pca"``. The
    blackboard parameters (see ``place_skill.ports.PARAMETERS``) are written under ``namespace``:
    values given here overwrite the blackboard, defaults do not. Raises ValueError for an unknown
    estimator or a bad value. ``estimator_cache``: a dict (name -> estimator) to share loaded
    estimators between trees (a model file takes ~0.2-1 s to load); default: this tree's own.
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
    cache = {} if estimator_cache is None else estimator_cache

    def timed(b: py_trees.behaviour.Behaviour, duration: float) -> ClockTimeout:
        return ClockTimeout(f"{b.name}Timeout", b, duration, namespace, clock=clock or (robot.now if robot else None))

    placing = py_trees.composites.Sequence(name="AlignLowerVerify", memory=True, children=[
        timed(AlignObject("AlignObject", placing_configurations=placing_configurations, cache=cache, **common), cfg.align_timeout),
        timed(LowerUntilContact("LowerUntilContact", cache=cache, **common), cfg.lower_timeout),
        timed(VerifyAndCorrect("VerifyAndCorrect", **common), cfg.verify_timeout),
    ])
    seq = py_trees.composites.Sequence(name=name, memory=True)
    seq.add_children([
        timed(EstimatePlacingNormal("EstimatePlacingNormal", cache=cache, **common), cfg.estimate_timeout),
        TurnBaseDown("TurnBaseDown", placing, cfg.max_reorientations, namespace),
        timed(ReleaseAndRetract("ReleaseAndRetract", cache=cache, **common), cfg.release_timeout),
    ])
    return seq
