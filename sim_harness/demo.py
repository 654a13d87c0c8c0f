"""The main job: one simulated hand-over and PlaceByTouch episode with the shipped model, with a
phase-by-phase log, a storyboard PNG, the pad images at estimation time and the tree's picture."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from place_skill.ports import PlaceResult, read, read_result
from place_skill.robot_profile import load_robot_profile
from sim_harness.episode import run_episode
from sim_harness.objects import load_objects
from sim_harness.scenario import evaluation_arm_poses, sample_in_hand

NAMESPACE = "/place_by_touch"
PHASES = ("estimate", "align", "lower", "verify", "release")
LABELS = {"estimate": "estimate (hand-over pose)", "align": "aligned", "lower": "table contact",
          "verify": "verified flat", "release": "released, retracted"}


def run_demo(
    object_name: str = "cylinder", estimator: str = "tactile", seed: int = 0, out: str | Path = "out/demo",
    objects_file: str | None = None, theta_deg: float | None = None, arm_pose: int | None = None,
    say: Callable[[str], None] = print, pictures: bool = True, robot: str | None = None, sensor: str | None = None,
    **config,
) -> dict:
    """One episode; returns the episode's record (``EpisodeResult.as_dict()``) plus the files.
    (Long because its storyboard hook lives inside it, sharing the episode's state.)"""
    from sim_harness.render import save_pads, save_storyboard, snapshot
    from trees.render import render_tree

    profile = load_robot_profile(robot)
    lib = load_objects(objects_file)
    if object_name not in lib:
        raise KeyError(f"unknown object {object_name!r}; known: {', '.join(sorted(lib))}")
    spec = lib[object_name]
    rng = np.random.default_rng(seed)
    poses = evaluation_arm_poses(profile)
    pose_i = seed % len(poses) if arm_pose is None else arm_pose
    in_hand = sample_in_hand(spec, rng, None if theta_deg is None else np.radians(theta_deg), profile.gripper.palm_clearance)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    frames: list[tuple[str, np.ndarray]] = []
    seen: set[str] = set()
    state: dict = {"tactile": None}

    def on_tick(h, k):
        res = read_result(NAMESPACE)
        if k == 1:
            state["target"] = h.world.tcp_pose()[:3, 3] - np.array([0.0, 0.0, 0.12])
            if pictures:
                frames.append((f"1 {LABELS['estimate']}", snapshot(h.world, target=state["target"])))
        obs = read(NAMESPACE, "observation")
        if obs is not None and state["tactile"] is None:
            e = read(NAMESPACE, "estimate")
            state["tactile"] = e.extras.get("window_image", obs.tactile) if e is not None else obs.tactile
            state["z_gt_G"] = obs.R_WG.T @ h.world.placing_normal_W()
        if res is None:
            return
        for ph in PHASES:
            if ph in res.phase_times and ph not in seen:
                seen.add(ph)
                t0, t1 = res.phase_times[ph]
                say(f"[{t1 - h.start_time:6.2f} s] {ph:8s} done in {t1 - t0:5.2f} s  {_detail(ph, res)}")
                if pictures and (ph in ("align", "lower") or (ph == "verify" and config.get("verify_contact"))):
                    frames.append((f"{len(frames) + 1} {LABELS[ph]}", snapshot(h.world, target=state["target"])))
        if res.failure_code and "failed" not in seen:
            seen.add("failed")
            say(f"[{h.world.time - h.start_time:6.2f} s] FAILED in {res.failed_phase}: {res.failure_code}: {res.failure_message}")

    say(f"hand-over: {spec.name} at {np.degrees(in_hand.theta):.0f} deg in hand, arm pose {pose_i}, "
        f"robot {profile.name}, estimator {estimator}, seed {seed}")
    res, harness = run_episode(None, spec, poses[pose_i], in_hand, estimator=estimator, seed=seed, namespace=NAMESPACE,
                               on_tick=[on_tick], robot=robot, sensor=sensor, **config)
    world = harness.world
    try:
        files = {}
        if pictures:
            last = LABELS["release"] if res.tree_status == "SUCCESS" else "end (failed)"
            frames.append((f"{len(frames) + 1} {last}", snapshot(world, target=state.get("target"))))
            est = read(NAMESPACE, "estimate")
            z_p = est.z_p_G if est is not None and est.R_GO is not None else None
            title = f"{spec.name}, {estimator}: {'placed upright' if res.success else 'NOT placed'}" + (
                f", angular error {res.angular_error:.3f} rad" if res.angular_error is not None else "")
            if state["tactile"] is not None:
                files["pads"] = str(save_pads(out / "pads.png", state["tactile"], z_p, state.get("z_gt_G"), title, world.sensors.layout))
            files["storyboard"] = str(save_storyboard(out / "storyboard.png", frames, state["tactile"], z_p, state.get("z_gt_G"),
                                                      title, world.sensors.layout))
            files.update({f"tree_{k}": v for k, v in render_tree(harness.root, out, "place_by_touch_tree").items()})
    finally:
        world.close()
    outcome = "placed upright" if res.success else f"not placed ({res.failure_code}: {res.failure_message})"
    err = f"{res.angular_error:.3f} rad" if res.angular_error is not None else "n/a"
    say(f"outcome: {outcome}; angular error {err}; sim {res.sim_time:.1f} s in {res.wall_time:.1f} s wall")
    d = res.as_dict()
    d.update(arm_pose=pose_i, robot=profile.name, files=files,
             real_time_factor=res.sim_time / res.wall_time if res.wall_time > 0 else None)
    return d


def _detail(phase: str, res: PlaceResult) -> str:
    if phase == "estimate" and res.z_p_G is not None:
        return f"z_p^G = {np.round(res.z_p_G, 3).tolist()} ({res.strategy})"
    if phase == "align" and res.correction_angle is not None:
        return f"turned {np.degrees(res.correction_angle):.1f} deg"
    if phase == "lower" and res.contact_height is not None:
        return f"contact at TCP height {res.contact_height:.3f} m"
    if phase == "verify" and res.contact_tilts:
        return f"corrected a tilt of {np.degrees(res.contact_tilts[-1]):.1f} deg"
    return ""
