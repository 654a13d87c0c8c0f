"""Cost of the pad contact model (ray cast + Winkler solve, both pads) on the contact states of
real episodes: one placing episode per object is run, every 7th tactile frame's physics snapshot
is kept (with the pads' per-grasp tilts of that moment), and the model is then timed on them alone,
without physics. Use it to compare versions of `sim_harness/pad_contact.py` / `pad_geometry.py`
(run both on one host, or alternate them in one process: this host's speed varies 2x by the day).

    .venv/bin/python bench/bench_pad_contact.py [object ...]
"""

from __future__ import annotations

import sys
import time

import numpy as np

from place_skill.robot_profile import load_robot_profile
from sim_harness import sensing
from sim_harness.episode import run_episode
from sim_harness.evaluation.protocol import trial_plan
from sim_harness.objects import load_objects
from sim_harness.pad_model import sensor
from sim_harness.scenario import evaluation_arm_poses

KEEP_EVERY = 7  # frames


def record(names: list[str]) -> dict[str, list]:
    """(snapshot, tilts) pairs per object from one evaluation trial each (trial 0, seed 0)."""
    profile, lib = load_robot_profile("tiago"), load_objects()
    recorded: dict[str, list] = {}
    original = sensing.Sensors.snapshot
    count = [0]

    def keep(self):
        snap = original(self)
        count[0] += 1
        if count[0] % KEEP_EVERY == 0 and snap.R_WO is not None:
            recorded[current].append((snap, [t.copy() for t in self.pad.contact._tilts]))
        return snap

    sensing.Sensors.snapshot = keep
    try:
        for current in names:
            recorded[current] = []
            spec = lib[current]
            plan = trial_plan(spec, 0, 0, profile.gripper.palm_clearance)
            _, harness = run_episode(None, spec, evaluation_arm_poses(profile)[plan["arm_pose"]], plan["in_hand"],
                                     seed=plan["episode_seed"])
            harness.world.close()
    finally:
        sensing.Sensors.snapshot = original
    return recorded


def main() -> None:
    names = sys.argv[1:] or list(load_objects())
    recorded = record(names)
    pad = sensor()
    for name, snaps in recorded.items():
        per_frame = []
        for _ in range(3):
            t = time.perf_counter()
            for snap, tilts in snaps:
                pad.contact._tilts = tilts
                pad.forces(snap)
            per_frame.append((time.perf_counter() - t) / max(1, len(snaps)))
        print(f"contact model, both pads, {name:12s}: {np.median(per_frame) * 1e3:.3f} ms per frame ({len(snaps)} frames)")


if __name__ == "__main__":
    main()
