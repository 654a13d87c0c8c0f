"""The main job: one simulated hand-over and PlaceByTouch episode with the shipped model, with a
phase-by-phase log, a storyboard PNG, the pad images at estimation time and the tree's picture."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import py_trees

from sim_harness.episode import run_episode
from sim_harness.objects import load_objects
from sim_harness.scenario import evaluation_arm_poses, sample_in_hand

PHASES = ("estimate", "align", "lower", "release")
LABELS = {"estimate": "1 estimate (hand-over pose)", "align": "2 aligned", "lower": "3 table contact", "release": "4 released, retracted"}


def run_demo(
    object_name: str = "cylinder",
    estimator: str = "tactile",
    seed: int = 0,
    out: str | Path = "out/demo",
    objects_file: str | None = None,
    theta_deg: float | None = None,
    arm_pose: int | None = None,
    say: Callable[[str], None] = print,
    pictures: bool = True,
) -> dict:
    from sim_harness.render import save_pads, save_storyboard, snapshot
    from trees.render import render_tree

    lib = load_objects(objects_file)
    if object_name not in lib:
        raise KeyError(f"unknown object {object_name!r}; known: {', '.join(sorted(lib))}")
    spec = lib[object_name]
    rng = np.random.default_rng(seed)
    poses = evaluation_arm_poses()
    pose_i = seed % len(poses) if arm_pose is None else arm_pose
    in_hand = sample_in_hand(spec, rng, None if theta_deg is None else np.radians(theta_deg))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ns = "/place_by_touch"
    frames: list[tuple[str, np.ndarray]] = []
    seen: set[str] = set()
    state = {"tactile": None}

    def on_tick(h, k):
        bb = py_trees.blackboard.Blackboard
        res = bb.get(f"{ns}/result") if bb.exists(f"{ns}/result") else None
        if k == 1:
            state["target"] = h.world.tcp_pose()[:3, 3] - np.array([0.0, 0.0, 0.12])
            if pictures:
                frames.append((LABELS["estimate"], snapshot(h.world, target=state["target"])))
            obs = bb.get(f"{ns}/observation") if bb.exists(f"{ns}/observation") else None
            state["tactile"] = None if obs is None else obs.tactile
            z_gt = h.robot.ground_truth_placing_normal()
            state["z_gt_G"] = None if obs is None or z_gt is None else obs.R_WG.T @ z_gt
        if not res:
            return
        for ph in PHASES:
            if ph in res["phase_times"] and ph not in seen:
                seen.add(ph)
                t0, t1 = res["phase_times"][ph]
                say(f"[{t1 - h.start_time:6.2f} s] {ph:8s} done in {t1 - t0:5.2f} s  {_detail(ph, res)}")
                if pictures and ph in ("align", "lower"):
                    frames.append((LABELS[ph], snapshot(h.world, target=state["target"])))
        if res.get("failure_code") and "failed" not in seen:
            seen.add("failed")
            say(f"[{h.world.time - h.start_time:6.2f} s] FAILED in {res['failed_phase']}: {res['failure_code']}: {res['failure_message']}")

    say(f"hand-over: {spec.name} at {np.degrees(in_hand.theta):.0f} deg in hand, arm pose {pose_i}, estimator {estimator}, seed {seed}")
    py_trees.blackboard.Blackboard.clear()
    res, harness = run_episode(None, spec, poses[pose_i], in_hand, estimator=estimator, seed=seed, namespace=ns, on_tick=[on_tick])
    world = harness.world
    try:
        files = {}
        if pictures:
            frames.append((LABELS["release"] if res.tree_status == "SUCCESS" else "end (failed)", snapshot(world, target=state.get("target"))))
            bb = py_trees.blackboard.Blackboard
            est = bb.get(f"{ns}/estimate") if bb.exists(f"{ns}/estimate") else None
            z_p = est.z_p_G if est is not None and est.R_GO is not None else None
            z_gt = state.get("z_gt_G")
            title = f"{spec.name}, {estimator}: {'placed upright' if res.success else 'NOT placed'}" + (
                f", angular error {res.angular_error:.3f} rad" if res.angular_error is not None else "")
            if state["tactile"] is not None:
                files["pads"] = str(save_pads(out / "pads.png", state["tactile"], z_p, z_gt, title))
            files["storyboard"] = str(save_storyboard(out / "storyboard.png", frames, state["tactile"], z_p, z_gt, title))
            root = harness.root
            files.update({f"tree_{k}": v for k, v in render_tree(root, out, "place_by_touch_tree").items()})
    finally:
        world.close()
    outcome = "placed upright" if res.success else f"not placed ({res.failure_code}: {res.failure_message})"
    err = f"{res.angular_error:.3f} rad" if res.angular_error is not None else "n/a"
    say(f"outcome: {outcome}; angular error {err}; contact height {res.contact_height}; sim {res.sim_time:.1f} s in {res.wall_time:.1f} s wall")
    d = res.as_dict()
    d["arm_pose"] = pose_i
    d["files"] = files
    d["real_time_factor"] = res.sim_time / res.wall_time if res.wall_time > 0 else None
    return d


def _detail(phase: str, res: dict) -> str:
    if phase == "estimate" and res.get("z_p_G") is not None:
        e = res.get("angular_error")
        return f"z_p^G = {np.round(res['z_p_G'], 3).tolist()}" + (f", error vs ground truth {e:.3f} rad" if e is not None else "")
    if phase == "align" and res.get("correction_angle") is not None:
        return f"turned {np.degrees(res['correction_angle']):.1f} deg"
    if phase == "lower" and res.get("contact_height") is not None:
        return f"contact at TCP height {res['contact_height']:.3f} m"
    return ""
