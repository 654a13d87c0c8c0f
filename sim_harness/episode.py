"""One simulated hand-over + PlaceByTouch episode, judged by physics (DESIGN.md section 5).

Success: after release, retreat and 1 s of settling, the object rests on the table on its placing
face: placing normal within ``upright_tolerance`` of +z_W, its origin at the expected rest height,
nearly still, and touching no gripper link.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import numpy as np
from py_trees.common import Status

from sim_harness.harness import SimHarness
from sim_harness.objects import ObjectSpec
from sim_harness.robot import PybulletRobot
from sim_harness.scenario import ArmPose, HandOver, InHandPose, perform_handover
from sim_harness.world import SimWorld, p

UPRIGHT_TOLERANCE = np.radians(8.0)
REST_SPEED = 0.05  # m/s (angular speed weighted by 0.05 m)


@dataclass
class PhysicsVerdict:
    upright: bool
    tilt: float  # rad between the placing normal and +z_W
    height_error: float  # m
    speed: float  # m/s
    touching_gripper: bool
    on_table: bool

    @property
    def success(self) -> bool:
        return self.upright and self.on_table and not self.touching_gripper and abs(self.height_error) < 0.015 and self.speed < REST_SPEED


def judge(world: SimWorld) -> PhysicsVerdict:
    spec = world.object_spec
    z = world.placing_normal_W()
    tilt = float(np.arccos(np.clip(z[2], -1, 1)))
    _, pos = world.object_pose()
    v, w = world.object_velocity()
    height_error = float(pos[2] - (world.config.table_height + spec.rest_height))
    touching = bool(p.getContactPoints(world.object, world.robot, physicsClientId=world.cid))
    on_table = bool(p.getContactPoints(world.object, world.table, physicsClientId=world.cid))
    return PhysicsVerdict(tilt < UPRIGHT_TOLERANCE, tilt, height_error, float(np.linalg.norm(v) + 0.05 * np.linalg.norm(w)), touching, on_table)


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

    def as_dict(self) -> dict:
        return asdict(self)


def run_episode(
    world: SimWorld | None,
    spec: ObjectSpec,
    arm_pose: ArmPose,
    in_hand: InHandPose,
    estimator: str = "tactile",
    seed: int = 0,
    tree_rate: float = 100.0,
    max_time: float = 40.0,
    namespace: str = "/place_by_touch",
    faults=(),
    on_tick=(),
    build_tree=None,
    **config,
) -> tuple[EpisodeResult, SimHarness]:
    """Hand the object over, tick PlaceByTouch (or ``build_tree(robot)``), settle, judge.

    ``world=None`` builds a fresh SimWorld(seed) (50 ms), which makes the episode independent of
    what ran before: pybullet's contact state carries history across bodies in one world. The
    caller owns ``harness.world`` and closes it."""
    import py_trees

    from trees import create_place_by_touch

    t_wall = time.perf_counter()
    if world is None:
        world = SimWorld(seed=seed)
    world.rng = np.random.default_rng(seed)
    world.sensor.reseed_noise(seed + 7)
    perform_handover(world, HandOver(spec, arm_pose, in_hand))
    robot = PybulletRobot(world)
    if build_tree is None:
        root = create_place_by_touch(namespace=namespace, estimator=estimator, **config)
    else:
        root = build_tree(robot)
    harness = SimHarness(world, robot, root, tree_rate)
    for f in faults:
        harness.add_fault(f)
    harness.on_tick.extend(on_tick)
    t_start = world.time
    status = harness.run(max_time)
    harness.advance(1.0)
    for _ in range(20):  # then up to 2 s more until the object is at rest
        if world.object is None or judge(world).speed < REST_SPEED:
            break
        harness.advance(0.1)
    bb = py_trees.blackboard.Blackboard
    result = bb.get(f"{namespace}/result") if bb.exists(f"{namespace}/result") else {}
    result = result or {}
    verdict = judge(world) if status is Status.SUCCESS else None
    success = bool(verdict and verdict.success)
    code, msg = result.get("failure_code"), result.get("failure_message")
    if status is Status.SUCCESS and not success:
        code, msg = "not_upright", f"released but not standing upright: {verdict}"
    if status is Status.INVALID:
        code, msg = code or "timeout", msg or f"episode exceeded {max_time} s"
    res = EpisodeResult(
        spec.name, estimator, seed, success, result.get("angular_error"), code, msg, status.name,
        result.get("contact_height"), result.get("correction_angle"), world.time - t_start,
        time.perf_counter() - t_wall, result.get("phase_times", {}),
        None if verdict is None else {k: (bool(v) if isinstance(v, bool | np.bool_) else float(v)) for k, v in asdict(verdict).items()},
        asdict(in_hand),
    )
    return res, harness
