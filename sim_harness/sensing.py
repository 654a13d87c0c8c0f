"""The simulated robot's sensors, sampled on demand (never every physics step): the two tactile
pads (a :class:`~sim_harness.pad_model.PadSensor` fed by a :class:`ContactSnapshot` of the physics),
the wrist F/T sensor and the motion-capture oracle.

The F/T sensor reads what a tool-compensated wrist sensor reads (the gripper's own weight removed
at every orientation): the wrench the gripper exerts on the held object, computed from the object's
Newton-Euler balance, m (a - g) minus its table contacts (rotational inertia neglected; a over the
last 10 ms), plus the table's contacts on the gripper itself, plus read noise (``FT_NOISE``).
pybullet's own numbers are not usable for this: the wrist joint's reaction wrench, even with the
gripper's weight compensated by a fitted model, read 0.15 and 2.1 N for a 1 N object after the
alignment turned the gripper, and the pads' reported contact forces summed to 3.2 N (measured):
solver residuals of the 15-30 N squeeze and of the friction that winds up between the pads.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from estimators.sensor_profile import SensorProfile, load_sensor_profile
from motion.rotation import axis_angle
from sim_harness.materials import material
from sim_harness.pad_contact import ContactSnapshot
from sim_harness.pad_model import PadSensor
from sim_harness.pb import p

if TYPE_CHECKING:
    from sim_harness.world import SimWorld

OBJECT_RAY_GROUP = 0x8  # collision group bit of URDF objects, for the tactile ray casts
FT_NOISE = np.array([0.02, 0.02, 0.02, 0.001, 0.001, 0.001])  # read noise std (N, N m): a small wrist F/T sensor


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors: np.cross's products and differences in its order (bit-identical),
    without its ~10 us of array set-up (the wrench is read every tick)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


class Sensors:
    def __init__(self, world: SimWorld, sensor: SensorProfile | str, seed: int = 0):
        self.world = world
        prof = sensor if isinstance(sensor, SensorProfile) else load_sensor_profile(sensor)
        self.pad = PadSensor(prof, seed=seed)
        self.ft_tare = np.zeros(6)
        self._ft_noise = np.random.default_rng(seed + 3)
        self._model = world.profile.kinematics()


    @property
    def layout(self):
        return self.pad.layout

    def use(self, pad: PadSensor) -> None:
        """Replace the pad sensor (domain randomisation: a new draw per hand-over group)."""
        self.pad = pad

    # ---- tactile ---------------------------------------------------------------------------
    def pad_contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """(normal force per pad (2,) in N, tangential force vectors per pad (2, 3) in W)."""
        w = self.world
        fn, ft = np.zeros(2), np.zeros((2, 3))
        if w.object is None:
            return fn, ft
        for i, link in enumerate(w.pads):
            for c in p.getContactPoints(w.object, w.robot, -1, link, physicsClientId=w.cid):
                fn[i] += c[9]
                ft[i] += c[10] * np.asarray(c[11]) + c[12] * np.asarray(c[13])
        return fn, ft

    def pad_contact_forces(self) -> np.ndarray:
        """(2, 2): per pad [normal force, tangential force magnitude] between pad and object (N)."""
        fn, ft = self.pad_contacts()
        return np.stack([fn, np.linalg.norm(ft, axis=1)], axis=1)

    def snapshot(self) -> ContactSnapshot:
        """The physics state the pad model needs, now."""
        w = self.world
        fn, ft = self.pad_contacts()
        pads = tuple(w.link_pose(link) for link in w.pads)
        if w.object is None:
            return ContactSnapshot(pads, fn, ft)
        R_WO, p_WO = w.object_pose()
        mat = material(w.object_spec.material)
        cast = None if w.primitives else self._raycast
        return ContactSnapshot(pads, fn, ft, R_WO, p_WO, list(w.primitives), mat, cast)

    def _raycast(self, origins: np.ndarray, direction: np.ndarray, back: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
        """Gaps by pybullet ray casts (URDF/mesh objects; no face-edge distances) for ray origins
        (3, N): rays start ``back`` m behind the pad."""
        w = self.world
        origins = origins.T
        start = origins - back * direction
        end = origins + 0.05 * direction
        res = p.rayTestBatch(start.tolist(), end.tolist(), collisionFilterMask=OBJECT_RAY_GROUP, physicsClientId=w.cid)
        gaps = np.full(len(origins), np.inf)
        for i, r in enumerate(res):
            if r[0] == w.object:
                gaps[i] = r[2] * (0.05 + back) - back
        return gaps, np.full(len(origins), np.inf)

    def tactile_forces(self) -> np.ndarray:
        """Per-taxel forces (2, rows, columns) in N, before the electronics."""
        return self.pad.forces(self.snapshot())

    def tactile(self) -> np.ndarray:
        """Pad readings (2, rows, columns) float32 in [0, 1]: channel 0 left pad, 1 right pad."""
        return self.pad.read(self.snapshot())

    # ---- wrist F/T -------------------------------------------------------------------------
    def _forces_on(self, body: int, other: int) -> list[tuple[np.ndarray, np.ndarray]]:
        """(point, force on ``body``) of every contact between ``body`` and ``other`` (W)."""
        out = []
        for c in p.getContactPoints(bodyA=body, bodyB=other, physicsClientId=self.world.cid):
            # body is A: the force on it is normal * n_B - friction (n_B points towards A); checked:
            # the pads' forces on a held object sum to +W
            f = c[9] * np.asarray(c[7]) - c[10] * np.asarray(c[11]) - c[12] * np.asarray(c[13])
            out.append((np.asarray(c[5]), f))
        return out

    def contact_wrench(self) -> np.ndarray:
        """The wrench (6,) the wrist exerts on what the gripper holds, in G axes, torque about the
        origin of the robot model's wrist frame: from the object's motion and its table contacts
        (see the module docstring), plus the table's contacts on the gripper itself."""
        w = self.world
        R = w.tcp_pose()[:3, :3]
        o = self._model.wrist_pose(w.arm_positions())[:3, 3]
        F, tau = np.zeros(3), np.zeros(3)
        if w.object is not None and self._touching_gripper():
            m = w.object_spec.mass
            com = np.asarray(p.getBasePositionAndOrientation(w.object, physicsClientId=w.cid)[0])
            f = m * (w.object_acceleration() - np.array([0.0, 0.0, -9.81]))
            tau = _cross(com - o, f)
            for r, ft in self._forces_on(w.object, w.table):
                f = f - ft
                tau = tau - _cross(r - o, ft)
            F = f
        for r, ft in self._forces_on(w.robot, w.table):  # the gripper itself on the table
            F, tau = F - ft, tau - _cross(r - o, ft)
        return np.concatenate([R.T @ F, R.T @ tau])

    def _touching_gripper(self) -> bool:
        w = self.world
        return bool(p.getContactPoints(bodyA=w.object, bodyB=w.robot, physicsClientId=w.cid))

    def raw_wrench(self) -> np.ndarray:
        """The sensor's reading before taring: the contact wrench plus read noise."""
        return self.contact_wrench() + FT_NOISE * self._ft_noise.standard_normal(6)

    def tare_wrench(self) -> None:
        """Zero the sensor, with the gripper empty (the model has no offsets to remove)."""
        self.ft_tare = self.contact_wrench()

    def wrench(self) -> np.ndarray:
        """Tared wrist wrench (6,) = [force (N); torque (N m)] in G axes: the force the wrist
        exerts on what the gripper holds (a held weight W reads +W along +z_W)."""
        return self.raw_wrench() - self.ft_tare

    # ---- motion capture --------------------------------------------------------------------
    def mocap(self) -> np.ndarray | None:
        """Tracked R^W_O' with the tracker's noise; None on a dropout."""
        w = self.world
        cfg = w.config
        if w.object is None or w.rng.random() < cfg.mocap_dropout:
            return None
        noise = axis_angle(w.rng.normal(size=3), w.rng.normal() * cfg.mocap_rotation_noise)
        return noise @ w.placing_frame_W()
