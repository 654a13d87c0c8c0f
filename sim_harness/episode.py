"""One simulated hand-over + PlaceByTouch episode, judged by physics (``sim_harness.judge``) and
watched for unsafe outcomes (``sim_harness.safety``). Ground truth (the placing normal at the
moment of the estimate) is scored here, in the simulator room: the skill never sees it.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import numpy as np
from py_trees.common import Status

from estimators.types import Estimate
from motion.rotation import normal_error
from place_skill.ports import read, read_result
from sim_harness.harness import SimHarness
from sim_harness.judge import REST_SPEED, judge
from sim_harness.objects import ObjectSpec
from sim_harness.perturb import perturbed
from sim_harness.robot import PybulletRobot
from sim_harness.safety import SafetyMonitor
from sim_harness.scenario import ArmPose, HandOver, InHandPose, perform_handover
from sim_harness.world import SimWorld

SETTLE_TIME = 1.0  # s of physics after the tree finished, before judging
EXTRA_SETTLE = 2.0  # s more at most, in 0.1 s steps, until the object is at rest


@dataclass
class EpisodeResult:
    object: str
    estimator: str
    seed: int
    success: bool
    angular_error: float | None
    failure_code: str | None
    failure_message: str | None
    tree_status: str
    contact_height: float | None
    correction_angle: float | None
    sim_time: float
    wall_time: float
    phase_times: dict = field(default_factory=dict)
    verdict: dict | None = None
    in_hand: dict | None = None
    arm_pose: int | None = None
    strategy: str | None = None
    corrections: int = 0
    contact_tilts: list[float] = field(default_factory=list)
    residual_tilt: float | None = None
    unsafe: list[str] = field(default_factory=list)
    max_table_force: float = 0.0
    stay_tilt: float | None = None  # rad: the re-touch's re-estimated axis from vertical (PlaceResult.stay_tilt)
    estimate_status: str | None = None  # of the run's first estimate with a rotation (ok, low_confidence, ...)
    confidence: float | None = None  # that estimate's confidence (estimator-specific scale, None if it has none)
    error_probability: float | None = None  # that estimate's error-head probability of being off by > its bound

    def as_dict(self) -> dict:
        return asdict(self)

    def estimate_columns(self) -> dict:
        """The first estimate's status, confidence and error probability as CSV columns (4 decimals)."""
        r4 = lambda v: None if v is None else round(v, 4)  # noqa: E731
        return {"estimate_status": self.estimate_status, "confidence": r4(self.confidence),
                "error_probability": r4(self.error_probability)}


class _GroundTruth:
    """on_tick hook: the true placing normal when the estimate first appears on the blackboard, and
    what the estimator said about that estimate (status, confidence, error probability)."""

    def __init__(self, world: SimWorld, namespace: str):
        self.world, self.ns = world, namespace
        self.error: float | None = None
        self.estimate: Estimate | None = None  # that first estimate

    def __call__(self, harness, k: int) -> None:
        if self.error is not None:
            return
        e, obs = read(self.ns, "estimate"), read(self.ns, "observation")
        if e is not None and e.R_GO is not None and obs is not None and self.world.object is not None:
            self.error = normal_error(obs.R_WG, e.z_p_G, self.world.placing_normal_W())
            self.estimate = e


def run_episode(
    world: SimWorld | None, spec: ObjectSpec, arm_pose: ArmPose, in_hand: InHandPose, estimator: str = "tactile",
    seed: int = 0, tree_rate: float = 100.0, max_time: float = 60.0, namespace: str = "/place_by_touch",
    faults=(), on_tick=(), build_tree=None, robot: str | None = None, sensor: str | None = None,
    perturb_estimate: float = 0.0, estimator_cache: dict | None = None, **config,
) -> tuple[EpisodeResult, SimHarness]:
    """Hand the object over, tick PlaceByTouch (or ``build_tree(robot)``), settle, judge. The
    blackboard is cleared first; its outputs stay readable afterwards.

    ``world=None`` builds a fresh SimWorld (50 ms), which makes the episode independent of what
    ran before: pybullet's contact state carries history across bodies in one world. The caller
    owns ``harness.world`` and closes it. (Long: one episode's steps in their order, read top-down.)"""
    import py_trees

    from trees import create_place_by_touch

    t_wall = time.perf_counter()
    py_trees.blackboard.Blackboard.clear()  # an episode starts from an empty blackboard
    if world is None:
        world = SimWorld(seed=seed, robot=robot, sensor=sensor)
    world.rng = np.random.default_rng(seed)
    world.sensors.pad.reseed_noise(seed + 7)
    perform_handover(world, HandOver(spec, arm_pose, in_hand))
    bot = PybulletRobot(world)
    bot.set_grip_force(min(spec.grip_force, world.profile.gripper.max_grip_force))
    name = perturbed(estimator, perturb_estimate) if perturb_estimate else estimator
    kwargs = config.pop("estimator_kwargs", None)
    kwargs = world.profile.estimator_kwargs() if kwargs is None else kwargs  # the robot's models, if it has its own
    if name != estimator and estimator in kwargs:
        kwargs = {**kwargs, name: kwargs[estimator]}
    config["estimator_kwargs"] = kwargs
    if build_tree is None:
        root = create_place_by_touch(namespace=namespace, estimator=name, estimator_cache=estimator_cache, **config)
    else:
        root = build_tree(bot)
    harness = SimHarness(world, bot, root, tree_rate)
    for f in faults:
        harness.add_fault(f)
    truth, safety = _GroundTruth(world, namespace), SafetyMonitor(world)
    harness.on_tick.extend([truth, safety.on_tick, *on_tick])
    t_start = world.time
    status = harness.run(max_time)
    if status is not Status.SUCCESS:  # failed, preempted or out of time: the robot must stand still
        safety.after_failure(harness)
    harness.advance(SETTLE_TIME, safety.on_tick)
    for _ in range(int(EXTRA_SETTLE / 0.1)):
        if world.object is None or judge(world).speed < REST_SPEED:
            break
        harness.advance(0.1, safety.on_tick)
    result = read_result(namespace)
    verdict = judge(world) if world.object is not None else None
    success = bool(status is Status.SUCCESS and verdict is not None and verdict.success)
    safety.record.false_success = bool(status is Status.SUCCESS and (result is None or result.success) and not success)
    safety.record.judge()
    code = result.failure_code if result else None
    msg = result.failure_message if result else None
    if status is Status.SUCCESS and not success:
        code, msg = "not_upright", f"released but not resting upright: {verdict}"
    if status is Status.INVALID:
        if harness.preempted:
            code, msg = "preempted", "preempted by the episode's parent"
        else:
            code, msg = code or "timeout", msg or f"episode exceeded {max_time} s"
    res = EpisodeResult(
        spec.name, estimator, seed, success, truth.error, code, msg, status.name,
        result.contact_height if result else None, result.correction_angle if result else None,
        world.time - t_start, time.perf_counter() - t_wall, dict(result.phase_times) if result else {},
        verdict.as_dict() if verdict is not None else None, asdict(in_hand), None,
        result.strategy if result else None, result.corrections if result else 0,
        list(result.contact_tilts) if result else [], result.residual_tilt if result else None, list(safety.record.reasons), safety.record.max_table_force,
        result.stay_tilt if result else None,
        *((e.status.value, e.confidence, e.extras.get("error_probability")) if (e := truth.estimate) else (None, None, None)),
    )
    return res, harness
