"""SimHarness: ticks a py_trees tree against a PybulletRobot at a fixed tree rate with 1 kHz physics.

Deterministic for a seed: planning runs inline (no threads), sensors are read at tick times only,
and faults fire at fixed simulated times. ``add_fault`` injects a :mod:`sim_harness.faults` fault;
``on_tick`` callbacks see (harness, tick index) after every tick (for storyboards, probes).
"""

from __future__ import annotations

from collections.abc import Callable

import py_trees
from py_trees.common import Status

from place_skill.executor import InlineExecutor
from sim_harness.faults import Fault
from sim_harness.robot import PybulletRobot
from sim_harness.world import SimWorld


class SimHarness:
    def __init__(self, world: SimWorld, robot: PybulletRobot, root: py_trees.behaviour.Behaviour, tree_rate: float = 100.0):
        steps = 1.0 / (tree_rate * world.config.time_step)
        if abs(steps - round(steps)) > 1e-9 or steps < 1:
            raise ValueError(f"tree rate {tree_rate} Hz must divide the physics rate {1 / world.config.time_step:.0f} Hz")
        self.world, self.robot, self.root = world, robot, root
        self.steps_per_tick = int(round(steps))
        self.faults: list[list] = []  # [fault, active, done, injected]
        self.on_tick: list[Callable[[SimHarness, int], None]] = []
        self.ticks = 0
        self.preempted = False
        self.start_time = world.time
        py_trees.trees.setup(root, robot=robot, executor=InlineExecutor())

    def add_fault(self, fault: Fault) -> None:
        self.faults.append([fault, False, False, False])

    @property
    def injected(self) -> list[bool]:
        """Per fault: applied (False: never due, or skipped as not applicable when due)."""
        return [f[3] for f in self.faults]

    def _faults(self) -> None:
        t = self.world.time - self.start_time
        for f in self.faults:
            fault, active, done, _ = f
            if not active and not done and fault.due(self, t):
                if not fault.applicable(self):
                    f[2] = True
                    continue
                fault.apply(self)
                f[1] = f[3] = True
            if f[1] and not f[2] and fault.over(self, t):
                fault.clear(self)
                f[1], f[2] = False, True

    def tick(self) -> Status:
        self._faults()
        self.root.tick_once()
        self.ticks += 1
        for cb in self.on_tick:
            cb(self, self.ticks)
        return self.root.status

    def step_tick(self) -> None:
        """The physics (with trajectory control) between two ticks."""
        for _ in range(self.steps_per_tick):
            self.robot.control()
            self.world.step()

    def advance(self, seconds: float, on_tick: Callable | None = None) -> None:
        """Physics for ``seconds`` without ticking the tree (``on_tick`` still called per tick period)."""
        for _ in range(int(round(seconds / (self.steps_per_tick * self.world.config.time_step)))):
            self.step_tick()
            if on_tick is not None:
                on_tick(self, self.ticks)

    def run(self, max_time: float = 60.0, until: Callable[[], bool] | None = None) -> Status:
        """Tick until the root finishes, ``until()`` holds or ``max_time`` simulated seconds pass
        (then preempt it, which stops the robot)."""
        status = Status.RUNNING
        while self.world.time - self.start_time < max_time:
            status = self.tick()
            if self.preempted:
                return Status.INVALID
            if status in (Status.SUCCESS, Status.FAILURE):
                return status
            if until is not None and until():
                self.preempt()
                return Status.INVALID
            self.step_tick()
        self.preempt()
        return Status.INVALID

    def preempt(self) -> None:
        """Stop the tree the way a parent would: terminate(INVALID) on whatever runs (stops motion)."""
        self.root.stop(Status.INVALID)
