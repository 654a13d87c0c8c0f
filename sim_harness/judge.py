"""Physics verdicts: what only the simulator can know.

``judge`` says whether the object rests upright on the table (DESIGN.md section 5): placing normal
within ``UPRIGHT_TOLERANCE`` of +z_W, origin at the expected rest height, nearly still, touching no
gripper link. (Estimates are scored by ``motion.rotation.normal_error``.)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from sim_harness.world import SimWorld, p

UPRIGHT_TOLERANCE = np.radians(8.0)
REST_SPEED = 0.05  # m/s (angular speed weighted by 0.05 m)
REST_HEIGHT_TOLERANCE = 0.015  # m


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
        return (self.upright and self.on_table and not self.touching_gripper
                and abs(self.height_error) < REST_HEIGHT_TOLERANCE and self.speed < REST_SPEED)

    def as_dict(self) -> dict:
        return {k: (bool(v) if isinstance(v, bool | np.bool_) else float(v)) for k, v in asdict(self).items()}


def judge(world: SimWorld) -> PhysicsVerdict:
    spec = world.object_spec
    z = world.placing_normal_W()
    tilt = float(np.arccos(np.clip(z[2], -1, 1)))
    _, pos = world.object_pose()
    v, w = world.object_velocity()
    height_error = float(pos[2] - (world.table_height + spec.rest_height))
    touching = bool(p.getContactPoints(world.object, world.robot, physicsClientId=world.cid))
    on_table = bool(p.getContactPoints(world.object, world.table, physicsClientId=world.cid))
    speed = float(np.linalg.norm(v) + 0.05 * np.linalg.norm(w))
    return PhysicsVerdict(tilt < UPRIGHT_TOLERANCE, tilt, height_error, speed, touching, on_table)

