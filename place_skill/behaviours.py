"""The four phases of placing by touch as py_trees behaviours, and a clock-driven Timeout.

Conventions (py_trees): configuration in ``__init__``, infrastructure in ``setup(robot=...)``,
per-run state in ``initialise``, a non-blocking ``update``, cleanup in ``terminate``. A preempted
behaviour (``terminate(INVALID)``) stops the robot. A failing behaviour writes
``<ns>/error = {"code", "message", "phase"}``, fills ``<ns>/result`` and sets its
``feedback_message``; no exception escapes into the tree.
"""

from __future__ import annotations

import traceback
from concurrent.futures import Executor, Future

import numpy as np
import py_trees
from py_trees.common import Access, Status

import estimators
from estimators.types import Observation
from estimators.types import Status as EstStatus
from motion.alignment import AlignmentOptions, plan_alignment
from motion.descent import cartesian_descent, descent_plan, retreat_plan
from motion.errors import MotionError
from motion.rotation import Z
from place_skill.config import (
    BLACKBOARD_PARAMETERS,
    DEFAULT_NAMESPACE,
    OUTPUT_KEYS,
    PlaceConfig,
    validate_parameter,
)
from place_skill.contact import ContactConfig, ContactDetector
from place_skill.errors import FailureCode
from place_skill.executor import thread_executor
from place_skill.robot import MotionState, Robot, gripper_pose


def new_result(estimator: str) -> dict:
    return {
        "success": False,
        "estimator": estimator,
        "z_p_G": None,
        "confidence": None,
        "angular_error": None,
        "correction_angle": None,
        "contact_height": None,
        "failure_code": None,
        "failure_message": None,
        "failed_phase": None,
        "phase_times": {},
        "estimated_at": None,
    }


class PhaseBehaviour(py_trees.behaviour.Behaviour):
    """Shared plumbing: blackboard client, robot, failure reporting, exception boundary."""

    phase = "phase"

    def __init__(
        self,
        name: str,
        namespace: str = DEFAULT_NAMESPACE,
        config: PlaceConfig | None = None,
        robot: Robot | None = None,
        executor: Executor | None = None,
    ):
        super().__init__(name=name)
        self.namespace = namespace
        self.config = config or PlaceConfig()
        self.robot = robot
        self.executor = executor
        self.blackboard = self.attach_blackboard_client(name=name, namespace=namespace)
        for k in BLACKBOARD_PARAMETERS:
            self.blackboard.register_key(k, access=Access.READ)
        for k in OUTPUT_KEYS:
            self.blackboard.register_key(k, access=Access.WRITE)
        self._t0 = 0.0

    def setup(self, **kwargs) -> None:
        robot = kwargs.get("robot", self.robot)
        if robot is None:
            raise RuntimeError(f"{self.name}: setup() needs robot=<Robot> (or pass robot to the constructor)")
        self.robot = robot
        if "executor" in kwargs:
            self.executor = kwargs["executor"]
        if self.executor is None:
            self.executor = thread_executor()

    # -- helpers ----------------------------------------------------------------------------
    def param(self, name: str):
        v = self.blackboard.get(name) if self.blackboard.exists(name) else getattr(self.config, name)
        return v

    def result(self) -> dict:
        if not self.blackboard.exists("result"):
            self.blackboard.set("result", new_result(str(self.param("estimator"))))
        return self.blackboard.get("result")

    def fail(self, code: FailureCode, message: str) -> Status:
        """Report a failure (robot stopped) and return FAILURE."""
        self._finished = True
        if self.robot is not None:
            self.robot.stop()
        self.feedback_message = f"{code.value}: {message}"
        self.blackboard.set("error", {"code": code.value, "message": message, "phase": self.phase})
        r = self.result()
        r.update(success=False, failure_code=code.value, failure_message=message, failed_phase=self.phase)
        self.logger.warning(self.feedback_message)
        return Status.FAILURE

    def initialise(self) -> None:
        self._error: tuple[FailureCode, str] | None = None
        self._finished = False
        self._t0 = self.robot.now() if self.robot is not None else 0.0
        try:
            self._start()
        except Exception as exc:
            self._error = (FailureCode.INTERNAL_ERROR, f"{type(exc).__name__}: {exc}")
            self.logger.error(traceback.format_exc())

    def update(self) -> Status:
        if self.robot is None:
            return self.fail(FailureCode.INTERNAL_ERROR, "no robot: call setup(robot=...) first")
        if self._error is not None:
            return self.fail(*self._error)
        try:
            status = self._step()
        except Exception as exc:
            self.logger.error(traceback.format_exc())
            return self.fail(FailureCode.INTERNAL_ERROR, f"{type(exc).__name__}: {exc}")
        if status is not Status.RUNNING:
            self._finished = True
            self.result()["phase_times"][self.phase] = [self._t0, self.robot.now()]
        return status

    def terminate(self, new_status: Status) -> None:
        finished = getattr(self, "_finished", True)
        if new_status == Status.INVALID and self.robot is not None and not finished and self._started_motion():
            self.robot.stop()
            self.feedback_message = "preempted: motion stopped"

    def _started_motion(self) -> bool:
        return False

    def _start(self) -> None: ...

    def _step(self) -> Status: ...


class EstimatePlacingNormal(PhaseBehaviour):
    """Phase 1: one observation through the Robot protocol -> the estimator named by ``estimator``
    -> ``<ns>/estimate`` (an :class:`estimators.Estimate`). Only an ``ok`` estimate succeeds."""

    phase = "estimate"

    def __init__(self, name: str = "EstimatePlacingNormal", **kw):
        super().__init__(name, **kw)
        self._cache: dict[str, estimators.Estimator] = {}

    def setup(self, **kwargs) -> None:
        """Also loads the configured estimator now (a model file takes ~1 s to load with torch), so
        the first tick does not stall; a failure here is reported again when the phase runs."""
        super().setup(**kwargs)
        name = self.param("estimator")
        if validate_parameter("estimator", name) is None:
            try:
                self._estimator(name)
            except Exception as exc:
                self.logger.warning(f"estimator {name!r} could not be loaded at setup: {exc}")

    def _start(self) -> None:
        self.blackboard.set("result", new_result(str(self.param("estimator"))))
        for k in ("estimate", "correction", "contact", "error", "observation"):
            self.blackboard.set(k, None)

    def _estimator(self, name: str) -> estimators.Estimator:
        if name not in self._cache:
            self._cache[name] = estimators.create(name, **self.config.estimator_kwargs.get(name, {}))
        return self._cache[name]

    def _step(self) -> Status:
        name = self.param("estimator")
        if (why := validate_parameter("estimator", name)) is not None:
            return self.fail(FailureCode.UNKNOWN_ESTIMATOR, why)
        try:
            est = self._estimator(name)
        except Exception as exc:  # e.g. a missing or mismatched model file
            return self.fail(FailureCode.INVALID_INPUT, f"estimator {name!r} could not be created: {exc}")
        q = self.robot.joint_positions()
        if q is None:
            return self.fail(FailureCode.SENSOR_DROPOUT, "no joint state")
        tactile = self.robot.tactile()
        if tactile is None and est.needs_tactile:
            return self.fail(FailureCode.SENSOR_DROPOUT, "no tactile data (stream missing or stale)")
        wrench = self.robot.wrench()
        if wrench is None and est.needs_wrench:
            return self.fail(FailureCode.SENSOR_DROPOUT, "no wrench data (stream missing or stale)")
        R_WG = gripper_pose(self.robot, q)[:3, :3]
        obs = Observation(
            tactile if tactile is not None else np.zeros((2, 16, 16), np.float32), R_WG, wrench,
            self.robot.now(), self.robot.mocap() if name == "mocap" else None,
        )
        e = est.estimate(obs)
        self.blackboard.set("estimate", e)
        self.blackboard.set("observation", obs)
        r = self.result()
        r["estimated_at"] = self.robot.now()
        r["confidence"] = e.confidence
        if e.R_GO is not None:
            r["z_p_G"] = e.z_p_G.tolist()
            z_gt = self.robot.ground_truth_placing_normal()
            if z_gt is not None:
                r["angular_error"] = float(np.arccos(np.clip((R_WG @ e.z_p_G) @ z_gt, -1, 1)))
        if e.status is not EstStatus.OK:
            return self.fail(FailureCode(e.status.value), e.reason)
        self.feedback_message = f"z_p^G = {np.round(e.z_p_G, 3).tolist()}"
        return Status.SUCCESS


class AlignObject(PhaseBehaviour):
    """Phase 2: corrective rotation, feasibility check, 20-seed IK, kept-in-place path, TOPP-RA
    (planned in ``initialise`` on the executor), then execution; succeeds once the reached
    orientation puts the estimated placing normal within ``alignment_tolerance`` of +z_W."""

    phase = "align"

    def __init__(self, name: str = "AlignObject", placing_configurations=(), **kw):
        super().__init__(name, **kw)
        self.placing_configurations = tuple(placing_configurations)

    def _start(self) -> None:
        self._future: Future | None = None
        self._executing = False
        self._plan = None
        self._done_at: float | None = None
        e = self.blackboard.get("estimate") if self.blackboard.exists("estimate") else None
        if e is None or not e.ok:
            self._error = (FailureCode.INVALID_INPUT, "no trusted estimate on the blackboard")
            return
        q = self.robot.joint_positions()
        if q is None:
            self._error = (FailureCode.SENSOR_DROPOUT, "no joint state")
            return
        self._z_p_G = e.z_p_G
        opts = AlignmentOptions(path=self.config.path)
        self._future = self.executor.submit(
            plan_alignment, self.robot.kinematics, q, e.z_p_G, opts, self.placing_configurations
        )

    def _started_motion(self) -> bool:
        return self._executing

    def _step(self) -> Status:
        if not self._executing:
            if not self._future.done():
                self.feedback_message = "planning"
                return Status.RUNNING
            exc = self._future.exception()
            if isinstance(exc, MotionError):
                return self.fail(FailureCode(exc.code), str(exc))
            if exc is not None:
                return self.fail(FailureCode.INTERNAL_ERROR, f"{type(exc).__name__}: {exc}")
            self._plan = self._future.result()
            self.blackboard.set(
                "correction",
                {"R_GG": self._plan.R_GG, "angle": self._plan.angle, "path_kind": self._plan.path_kind,
                 "duration": self._plan.trajectory.duration},
            )
            self.result()["correction_angle"] = self._plan.angle
            self.robot.execute(self._plan.trajectory)
            self._executing = True
        state, why = self.robot.motion_state()
        if state is MotionState.RUNNING:
            self.feedback_message = "turning the object upright"
            return Status.RUNNING
        if state is not MotionState.DONE:
            return self.fail(FailureCode.MOTION_FAILED, f"alignment trajectory {state.value}: {why}")
        if self._done_at is None:
            self._done_at = self.robot.now()
        if self.robot.now() - self._done_at < self.config.settle_time:
            self.feedback_message = "settling"
            return Status.RUNNING
        T = gripper_pose(self.robot)
        err = float(np.arccos(np.clip((T[:3, :3] @ self._z_p_G) @ Z, -1, 1)))
        if err > self.config.alignment_tolerance:
            return self.fail(FailureCode.MOTION_FAILED, f"reached orientation is {err:.3f} rad off the target")
        self.feedback_message = f"aligned ({self._plan.angle:.3f} rad turn)"
        return Status.SUCCESS


class LowerUntilContact(PhaseBehaviour):
    """Phase 3: move down (torso, or a Cartesian line) while the contact detector watches the
    tactile stream; halt on contact; fail at the maximum travel or on a sensor dropout."""

    phase = "lower"

    def __init__(self, name: str = "LowerUntilContact", **kw):
        super().__init__(name, **kw)
        self._moving = False

    def _start(self) -> None:
        self._moving = False
        for k in ("descent_speed", "max_travel", "contact_threshold"):
            if (why := validate_parameter(k, self.param(k))) is not None:
                self._error = (FailureCode.BAD_PARAMETER, why)
                return
        self.detector = ContactDetector(
            ContactConfig(self.param("contact_threshold"), self.config.contact_calibration_samples)
        )
        q = self.robot.joint_positions()
        if q is None:
            self._error = (FailureCode.SENSOR_DROPOUT, "no joint state")
            return
        model = self.robot.kinematics
        speed, travel = float(self.param("descent_speed")), float(self.param("max_travel"))
        if self.config.descent == "torso":
            traj = descent_plan(model.limits, q, travel, speed)
        else:
            traj = cartesian_descent(model, q, travel, speed)
        self._travel = travel
        self.robot.execute(traj)
        self._moving = True

    def _started_motion(self) -> bool:
        return self._moving

    def _step(self) -> Status:
        tactile = self.robot.tactile()
        if tactile is None:
            age = getattr(self.robot, "age", None)
            ages = "" if age is None else f" (last pad images {age('left')}, {age('right')} s ago)"
            return self.fail(FailureCode.SENSOR_DROPOUT, f"tactile stream lost during the descent{ages}")
        contact = self.detector.update(tactile, self.robot.now())
        if self.detector.slipped:
            self._moving = False
            return self.fail(FailureCode.OBJECT_SLIPPED, f"pad pressure dropped by {-self.detector.last_change.min():.3f}: the object slipped in the grasp")
        if contact:
            self.robot.stop()
            self._moving = False
            q = self.robot.joint_positions()
            T = gripper_pose(self.robot, q)
            contact = {"time": self.robot.now(), "q": None if q is None else q.tolist(),
                       "tcp_height": None if T is None else float(T[2, 3]),
                       "pressure_change": self.detector.last_change.tolist(),
                       "reference": self.detector.reference.tolist(), "threshold": self.detector.config.threshold}
            self.blackboard.set("contact", contact)
            self.result()["contact_height"] = contact["tcp_height"]
            self.feedback_message = f"contact at TCP height {contact['tcp_height']:.3f} m"
            return Status.SUCCESS
        state, why = self.robot.motion_state()
        if state is MotionState.DONE:
            self._moving = False
            return self.fail(FailureCode.NO_TABLE_CONTACT, f"no table contact within {self._travel:.3f} m of descent")
        if state is not MotionState.RUNNING:
            return self.fail(FailureCode.MOTION_FAILED, f"descent {state.value}: {why}")
        self.feedback_message = "lowering" if self.detector.calibrated else "lowering (calibrating contact reference)"
        return Status.RUNNING


class ReleaseAndRetract(PhaseBehaviour):
    """Phase 4: unload, open the gripper, move up by ``retreat_distance``; writes the final result.

    Unloading: the descent stops only once the table pushes back, so the object is pressed onto it;
    opening the gripper then would let that stored force kick a light object over (measured in
    simulation for the 30 g lipstick). The torso first rises slowly until both pads' mean pressure is
    back within half the contact threshold of its free-air reference (at most ``unload_travel``)."""

    phase = "release"

    def __init__(self, name: str = "ReleaseAndRetract", unload_travel: float = 0.006, unload_speed: float = 0.01, **kw):
        super().__init__(name, **kw)
        self.unload_travel, self.unload_speed = unload_travel, unload_speed
        self._moving = False

    def _start(self) -> None:
        self._stage = "unloading"
        self._moving = False
        if (why := validate_parameter("retreat_distance", self.param("retreat_distance"))) is not None:
            self._error = (FailureCode.BAD_PARAMETER, why)
            return
        contact = self.blackboard.get("contact") if self.blackboard.exists("contact") else None
        q = self.robot.joint_positions()
        if not contact or contact.get("reference") is None or q is None or self.unload_travel <= 0:
            self._open()
            return
        self._reference = np.asarray(contact["reference"])
        self._tolerance = 0.5 * float(contact["threshold"])
        lim = self.robot.kinematics.limits
        self.robot.execute(retreat_plan(lim, q, self.unload_travel, min(self.unload_speed, float(lim.velocity[0]))))
        self._moving = True

    def _open(self) -> None:
        self.robot.open_gripper()
        self._stage = "opening"

    def _started_motion(self) -> bool:
        return self._moving

    def _step(self) -> Status:
        if self._stage == "unloading":
            tactile = self.robot.tactile()
            state, _ = self.robot.motion_state()
            unloaded = tactile is not None and np.all(
                np.asarray(tactile).reshape(2, -1).mean(axis=1) - self._reference < self._tolerance
            )
            if unloaded or state is not MotionState.RUNNING:
                self.robot.stop()
                self._moving = False
                self._open()
            else:
                self.feedback_message = "unloading the table contact"
                return Status.RUNNING
        if self._stage == "opening":
            if not self.robot.gripper_is_open():
                self.feedback_message = "opening the gripper"
                return Status.RUNNING
            q = self.robot.joint_positions()
            if q is None:
                return self.fail(FailureCode.SENSOR_DROPOUT, "no joint state")
            lim = self.robot.kinematics.limits
            dist = float(self.param("retreat_distance"))
            self.robot.execute(retreat_plan(lim, q, dist, min(self.config.retreat_speed, float(lim.velocity[0]))))
            self._moving = True
            self._stage = "retracting"
        state, why = self.robot.motion_state()
        if state is MotionState.RUNNING:
            self.feedback_message = "retracting"
            return Status.RUNNING
        self._moving = False
        if state is not MotionState.DONE:
            return self.fail(FailureCode.MOTION_FAILED, f"retreat {state.value}: {why}")
        self.result()["success"] = True
        self.feedback_message = "released and retracted"
        return Status.SUCCESS


class ClockTimeout(py_trees.decorators.Decorator):
    """Like ``py_trees.decorators.Timeout`` but on the robot's clock (simulated time in simulation),
    and it reports ``timeout`` on the blackboard. The clock comes from ``setup(robot=...)``."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, duration: float, namespace: str = DEFAULT_NAMESPACE, clock=None):
        super().__init__(name=name, child=child)
        if not duration > 0:
            raise ValueError("timeout duration must be positive")
        self.duration = duration
        self.clock = clock
        self.blackboard = self.attach_blackboard_client(name=name, namespace=namespace)
        self.blackboard.register_key("error", access=Access.WRITE)
        self.blackboard.register_key("result", access=Access.WRITE)
        self.finish_time = 0.0

    def setup(self, **kwargs) -> None:
        robot = kwargs.get("robot")
        if self.clock is None:
            if robot is None:
                raise RuntimeError(f"{self.name}: setup() needs robot=<Robot> for its clock")
            self.clock = robot.now

    def initialise(self) -> None:
        self.finish_time = self.clock() + self.duration

    def update(self) -> Status:
        if self.decorated.status == Status.RUNNING and self.clock() > self.finish_time:
            msg = f"{self.decorated.name} did not finish within {self.duration:.1f} s"
            self.feedback_message = f"timeout: {msg}"
            self.blackboard.set("error", {"code": FailureCode.TIMEOUT.value, "message": msg, "phase": self.decorated.name})
            r = self.blackboard.get("result") if self.blackboard.exists("result") else None
            if isinstance(r, dict):
                r.update(success=False, failure_code=FailureCode.TIMEOUT.value, failure_message=msg, failed_phase=self.decorated.name)
            return Status.FAILURE
        return self.decorated.status
