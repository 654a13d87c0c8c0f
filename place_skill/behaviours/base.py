"""Shared plumbing of the phases: declared ports, failure reporting, the exception boundary, the
sensor guards and the wait for fresh data.

Conventions (py_trees): configuration in ``__init__``, infrastructure in ``setup(robot=...)``,
per-run state in ``initialise``, a non-blocking ``update``, cleanup in ``terminate``. A failing
phase stops the robot, writes ``<ns>/error`` (a ``Failure``), fills the result and sets its
``feedback_message``; a preempted phase (``terminate(INVALID)``) stops the robot too; no exception
escapes into the tree.
"""

from __future__ import annotations

import threading
import traceback
from collections.abc import Callable
from concurrent.futures import Executor, Future

import numpy as np
import py_trees
from py_trees.common import Access, Status

import estimators
from estimators.base import Estimator
from place_skill.behaviours.reorient import SOURCE as SIDE_LANDING
from place_skill.config import DEFAULT_NAMESPACE, PlaceConfig
from place_skill.errors import Failure, FailureCode, from_exception
from place_skill.executor import thread_executor
from place_skill.ports import PORTS, PlaceResult
from place_skill.robot import MotionState, Robot, carried_load
from place_skill.sensing import Refusal, StreamGuard

PADS_JUDGE = "tactile"  # the pads-only estimator that judges for one that also reads the wrench (pads_judge)


class PhaseBehaviour(py_trees.behaviour.Behaviour):
    """Base of the five phases. Subclasses set ``phase`` (a key of ``ports.PORTS``) and implement
    ``_start`` (in ``initialise``) and ``_step`` (in ``update``)."""

    phase = "phase"

    def __init__(self, name: str, namespace: str = DEFAULT_NAMESPACE, config: PlaceConfig | None = None,
                 robot: Robot | None = None, executor: Executor | None = None, cache: dict | None = None):
        super().__init__(name=name)
        self._cache: dict[str, Estimator] = {} if cache is None else cache  # loaded estimators, shared by the phases
        self.namespace = namespace
        self.config = config or PlaceConfig()
        self.robot = robot
        self.executor = executor
        self.blackboard = self.attach_blackboard_client(name=name, namespace=namespace)
        reads, writes = PORTS[self.phase]
        for k in reads:
            self.blackboard.register_key(k, access=Access.READ)
        for k in writes:
            self.blackboard.register_key(k, access=Access.WRITE)
        self._finished = True
        self._moving = False
        self._t0 = 0.0
        self._withdraw: tuple[Future, threading.Event] | None = None  # the last plan submitted (submit)

    def setup(self, **kwargs) -> None:
        robot = kwargs.get("robot", self.robot)
        if robot is None:
            raise RuntimeError(f"{self.name}: setup() needs robot=<Robot> (or pass robot to the constructor)")
        self.robot = robot
        if "executor" in kwargs:
            self.executor = kwargs["executor"]
        if self.executor is None:
            self.executor = thread_executor()

    # -- blackboard ---------------------------------------------------------------------------
    def get(self, key: str):
        """A port's value (None when unset)."""
        return self.blackboard.get(key) if self.blackboard.exists(key) else None

    def param(self, name: str):
        v = self.get(name)
        return getattr(self.config, name) if v is None else v

    def result(self) -> PlaceResult:
        r = self.get("result")
        if not isinstance(r, PlaceResult):
            r = PlaceResult(estimator=str(self.param("estimator")) if "estimator" in PORTS[self.phase][0] else "")
            self.blackboard.set("result", r)
        return r

    # -- failure ------------------------------------------------------------------------------
    def fail(self, code: FailureCode, message: str) -> Status:
        """Stop the robot, report the failure and return FAILURE."""
        self._finished, self._moving = True, False
        if self.robot is not None:
            self.robot.stop()
        self.feedback_message = f"{code.value}: {message}"
        self.blackboard.set("error", Failure(code, message, self.phase))
        r = self.result()
        r.success, r.failure_code, r.failure_message, r.failed_phase = False, code.value, message, self.phase
        self.logger.warning(self.feedback_message)
        return Status.FAILURE

    def refuse(self, refusal: Refusal) -> Status:
        return self.fail(refusal.code, refusal.reason)

    # -- lifecycle ----------------------------------------------------------------------------
    def initialise(self) -> None:
        self._error: tuple[FailureCode, str] | None = None
        self._finished, self._moving = False, False
        self._pending: tuple[Future, Callable, Callable | None] | None = None  # a plan on the executor (submit_plan)
        self._t0 = self.robot.now() if self.robot is not None else 0.0
        try:
            self._start()
        except Exception as exc:
            self._error = self._code_of(exc)

    def update(self) -> Status:
        if self.robot is None:
            return self.fail(FailureCode.INTERNAL_ERROR, "no robot: call setup(robot=...) first")
        if self._error is not None:
            return self.fail(*self._error)
        try:
            status = self._step()
        except Exception as exc:
            return self.fail(*self._code_of(exc))
        if status is not Status.RUNNING:
            self._finished = True
            self.result().phase_times[self.phase] = [self._t0, self.robot.now()]
        return status

    def _code_of(self, exc: Exception) -> tuple[FailureCode, str]:
        """A motion error keeps its code (``errors.MOTION_ERRORS``); anything else is a bug, logged
        with its traceback."""
        code = from_exception(exc)
        if code is FailureCode.INTERNAL_ERROR:
            self.logger.error(traceback.format_exc())
        return code, f"{type(exc).__name__}: {exc}"

    def terminate(self, new_status: Status) -> None:
        self._withdraw_plan()
        if new_status == Status.INVALID and self.robot is not None and not self._finished:
            if self._moving:
                self.robot.stop()
                self.feedback_message = "preempted: motion stopped"
            self._moving = False

    def _start(self) -> None: ...

    def _step(self) -> Status: ...

    # -- sensing ------------------------------------------------------------------------------
    def guards(self) -> tuple[StreamGuard, StreamGuard]:
        """Fresh tactile and wrench guards for this run."""
        frozen = self.config.frozen_time
        return (StreamGuard("tactile", self.robot.pad_layout.shape, frozen), StreamGuard("wrench", (6,), frozen))

    def waited(self) -> float:
        return self.robot.now() - self._t0

    def execute(self, trajectory) -> None:
        self.robot.execute(trajectory)
        self._moving = True

    def submit(self, plan: Callable, *args) -> Future:
        """``plan(kinematics, *args)`` on the executor with a twin of the robot's kinematics (its own
        Pinocchio data: the tick thread goes on computing poses). The plan is withdrawn when this
        phase terminates (ends, fails or is preempted) before it arrived: a queued one never starts,
        a running one raises ``PlanningCancelled`` at its next IK iteration, so that the planning
        thread is free for the next run at once instead of finishing a plan nobody waits for."""
        withdrawn = threading.Event()
        future = self.executor.submit(plan, self.robot.kinematics.with_own_data(withdrawn.is_set), *args)
        self._withdraw = (future, withdrawn)
        return future

    def _withdraw_plan(self) -> None:
        if self._withdraw is not None:
            future, withdrawn = self._withdraw
            self._withdraw = None
            if not future.done():
                withdrawn.set()
                future.cancel()

    def submit_plan(self, plan: Callable, *args, then: Callable, failed: Callable | None = None) -> None:
        """Plan, ``plan(kinematics, *args)``, on the executor (:meth:`submit`). :meth:`deliver_plan`
        hands the result to ``then`` once it has arrived (at once with the simulator's inline
        executor, on a robot's planning thread a tick or more later)."""
        self._pending = (self.submit(plan, *args), then, failed)

    def deliver_plan(self, *context):
        """The arrived plan's continuation: ``then(result, *context)``, or ``failed(exception,
        *context)`` for a planning error (raised here without ``failed``); what it returns.
        Call it once ``self._pending[0].done()``."""
        f, then, failed = self._pending
        self._pending = None
        try:
            result = f.result()
        except Exception as exc:
            if failed is None:
                raise
            return failed(exc, *context)
        return then(result, *context)

    def execute_planned(self, plan: Callable, *args, then: Callable | None = None) -> None:
        """Plan a move (:meth:`submit_plan`) and execute it once planned, then call
        ``then(trajectory)``. With the simulator's inline executor that is at once, and a planning
        error is raised here as from a direct call; on a robot's planning thread :meth:`planned`
        starts the move at the first tick after the plan arrives."""
        def start(trajectory) -> None:
            self.execute(trajectory)
            if then is not None:
                then(trajectory)
        self.submit_plan(plan, *args, then=start)
        self.planned()

    def planned(self) -> bool:
        """False while a move of :meth:`execute_planned` is still being planned (the robot holds
        still); True once it runs, or when none was asked for. Raises the planning error."""
        if self._pending is None:
            return True
        if not self._pending[0].done():
            return False
        self.deliver_plan()
        return True

    def await_motion(self, running: str, what: str) -> Status | None:
        """While the last trajectory runs: RUNNING (with ``running`` as feedback). When it ended:
        None if it reached its end, else a MOTION_FAILED failure naming ``what``."""
        state, why = self.robot.motion_state()
        if state is MotionState.RUNNING:
            self.feedback_message = running
            return Status.RUNNING
        self._moving = False
        if state is not MotionState.DONE:
            return self.fail(FailureCode.MOTION_FAILED, f"{what} {state.value}: {why}")
        return None

    def load_estimator(self, name: str) -> Estimator:
        """The estimator called ``name`` with the config's keyword arguments for it (the robot's
        model files), loaded once and shared by the phases. Raises what ``estimators.create`` raises."""
        kwargs = self.config.estimator_kwargs.get(name, {})
        key = f"{name}:{sorted(kwargs.items())}"
        if key not in self._cache:
            self._cache[key] = estimators.create(name, **kwargs)
        return self._cache[key]

    def pads_judge(self) -> Estimator | None:
        """``PADS_JUDGE`` with the robot's model, if it loads and reads the pads alone (the robot's
        layout), else None. It stands in for an estimator that reads the pads *and* the wrench
        where only the pads can tell: a re-gripped object the table carries (docs/design.md 20e)."""
        try:
            judge = self.load_estimator(PADS_JUDGE)
        except Exception as exc:  # no such model for this robot: the run's own estimator judges
            self.logger.debug(f"no {PADS_JUDGE!r} estimator ({exc}): the run's estimator judges")
            return None
        if not judge.needs_tactile or judge.needs_wrench or judge.needs_mocap or judge.layout != self.robot.pad_layout:
            return None
        return judge

    def run_estimator(self) -> Estimator | None:
        """The loaded estimator that made the blackboard's estimate, trusted or not (a probing run
        goes on after a refused estimate); None without an estimate. Callers must read ``estimate``."""
        e = self.get("estimate")
        if e is None:
            return None
        return next((v for v in self._cache.values() if v.name == e.estimator), None)

    def trusted_estimator(self) -> Estimator | None:
        """:meth:`run_estimator` if the blackboard's estimate is trusted and its own, else None
        (phases that re-estimate call it; they must read ``estimate``). A base-down estimate from a
        side landing (``TurnBaseDown``) is trusted but not the estimator's: the estimator refused
        this object, so its re-estimates cannot check that placing normal (a turned Cheez-It on the
        Panda, standing 0.1 deg from upright in the hand, read 1.18 rad "slipped", measured)."""
        e = self.get("estimate")
        if e is None or not e.ok or e.extras.get("source") == SIDE_LANDING:
            return None
        return self.run_estimator()

    def load(self, wrench: np.ndarray | None, q: np.ndarray | None, R_WG: np.ndarray | None = None) -> float | None:
        """The wrist's carried load (N, see ``place_skill.robot.carried_load``), None without F/T."""
        return carried_load(self.robot, wrench, q, R_WG) if self.robot.has_wrench else None
