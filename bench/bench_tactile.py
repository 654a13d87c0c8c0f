"""Cost of one simulated tactile frame (both pads) and of one simulated second (1 kHz physics, a
held object, the arm holding still). Budget (DESIGN.md): < 1 ms per frame.

    .venv/bin/python bench/bench_tactile.py
"""

from __future__ import annotations

import time

import numpy as np

from sim_harness.objects import load_objects
from sim_harness.scenario import HandOver, InHandPose, evaluation_arm_poses, perform_handover
from sim_harness.world import SimWorld


def main() -> None:
    lib = load_objects()
    w = SimWorld(seed=0)
    pose = evaluation_arm_poses(w.profile)[0]
    for name in ("cylinder", "cuboid", "pringles"):
        perform_handover(w, HandOver(lib[name], pose, InHandPose(np.radians(30))))
        ts = []
        for _ in range(300):
            t = time.perf_counter()
            w.tactile()
            ts.append(time.perf_counter() - t)
        print(f"tactile frame, both pads, {name:9s}: median {np.median(ts) * 1e3:.3f} ms  p95 {np.percentile(ts, 95) * 1e3:.3f} ms")
    runs = []
    for _ in range(3):
        t = time.perf_counter()
        w.step(1000)
        runs.append(time.perf_counter() - t)
    print(f"one simulated second (1000 physics steps, object held): median {np.median(runs) * 1e3:.0f} ms wall "
          f"-> {1 / np.median(runs):.1f}x real time (without sensing or control)")
    w.close()


if __name__ == "__main__":
    main()
