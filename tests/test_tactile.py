"""Tactile simulation: taxel mapping, geometry of contact images, sensor model statistics."""

from __future__ import annotations

import numpy as np
import pytest

from sim_harness.scenario import HandOver, InHandPose, perform_handover, sample_in_hand
from sim_harness.tactile import (
    Primitive,
    SensorConfig,
    SensorModel,
    indentation_image,
    pad_points,
    ray_gaps,
)

PITCH = 0.005


def _pad_image(side, prim_pose, prim):
    """Ideal indentation image of one pad whose frame is G itself (surface at y=0)."""
    pts = pad_points(1, side)
    d = np.array([0.0, -side, 0.0])
    gaps = ray_gaps(pts, d, prim_pose[0], prim_pose[1], [prim])
    return indentation_image(gaps, 1, 1e-3)


def test_taxel_mapping_with_synthetic_geometry():
    """A small box touching the pads at x_G = +22.5 mm, z_G = +27.5 mm lights the documented taxel."""
    box = Primitive("box", (0.002, 0.01, 0.002), np.eye(3), np.zeros(3))
    x, z = 0.0225, 0.0275  # centre of row 2, left-pad column 12
    left = _pad_image(+1, (np.eye(3), np.array([x, -0.0095, z])), box)
    assert np.argwhere(left > 0).tolist() == [[2, 12]]  # row 0 at the fingertips, columns along +x_G
    right = _pad_image(-1, (np.eye(3), np.array([x, 0.0095, z])), box)
    assert np.argwhere(right > 0).tolist() == [[2, 3]]  # right pad columns run along -x_G
    merged = (left + np.fliplr(right)) / 2
    assert np.argwhere(merged > 0).tolist() == [[2, 12]]


def test_no_contact_gives_all_zero_image(world, lib):
    from motion.rotation import axis_angle

    world.remove_object()
    assert not world.tactile_forces().any()
    assert world.tactile().max() < 0.02  # only read noise, below the estimators' contact threshold
    T = world.tcp_pose()
    # object far from the pads: geometry and forces both zero
    world.spawn_object(lib["cylinder"], axis_angle([1, 0, 0], 0.3), T[:3, 3] + np.array([0.0, 0.0, 0.5]))
    assert not world.tactile_forces().any()
    ideal = SensorModel(SensorConfig.ideal())
    assert not ideal.read(world.tactile_forces()).any()
    world.remove_object()


def _principal_angle(img, side):
    """Angle (rad) of the band's major axis in the pad's (x_G, z_G) plane, measured from -z_G."""
    idx = np.arange(16)
    X, Z = np.meshgrid(side * (idx - 7.5), 7.5 - idx)
    w = np.where(img > 0.02, img, 0.0)
    w = w / w.sum()
    mx, mz = (w * X).sum(), (w * Z).sum()
    C = np.cov(np.stack([X.ravel() - mx, Z.ravel() - mz]), aweights=w.ravel() + 1e-12)
    v = np.linalg.eigh(C)[1][:, 1]
    return np.arctan2(v[0], v[1])


def _axis_angle_in_pad(R_GO):
    z = R_GO[:, 2]
    return np.arctan2(z[0], z[2])


def _line_diff(a, b):
    d = (a - b) % np.pi
    return min(d, np.pi - d)


def test_cylinder_band_follows_the_in_hand_angle(world, lib, arm_poses, rng):
    errors = []
    for deg in (-70, -40, -15, 0, 20, 45, 75):
        for _ in range(3):
            ho = HandOver(lib["cylinder"], arm_poses[0], sample_in_hand(lib["cylinder"], rng, np.radians(deg)))
            perform_handover(world, ho)
            img = world.tactile()
            R_GO = world.tcp_pose()[:3, :3].T @ world.placing_frame_W()
            truth = _axis_angle_in_pad(R_GO)
            assert np.degrees(_line_diff(truth, np.radians(deg))) < 5  # the grasp kept the commanded angle
            for pad, side in ((0, +1), (1, -1)):
                errors.append(np.degrees(_line_diff(_principal_angle(img[pad], side), truth)))
    assert np.percentile(errors, 90) < 2.0, errors


def test_box_gives_a_broad_patch_and_cylinder_a_band(world, lib, arm_poses):
    counts = {}
    for name in ("cylinder", "cuboid"):
        perform_handover(world, HandOver(lib[name], arm_poses[0], InHandPose(np.radians(30))))
        img = world.tactile()
        counts[name] = int((img[0] > 0.02).sum())
    assert counts["cuboid"] > 1.8 * counts["cylinder"], counts
    assert counts["cuboid"] > 100


def test_contact_force_rises_with_grip_force(world, lib, arm_poses):
    from dataclasses import replace

    sums = []
    for grip in (8.0, 15.0, 25.0):
        spec = replace(lib["cylinder"], grip_force=grip)
        perform_handover(world, HandOver(spec, arm_poses[0], InHandPose(0.2)))
        sums.append(world.tactile_forces().sum())
        assert world.pad_contact_forces()[:, 0] == pytest.approx([grip, grip], rel=0.05)
    assert sums[0] < sums[1] < sums[2]


def test_grasp_is_stable_at_rest(world, lib, arm_poses):
    for name in ("cylinder", "cuboid", "pringles"):
        perform_handover(world, HandOver(lib[name], arm_poses[1], InHandPose(np.radians(50), 0.01, 0.005)))
        z0 = (world.tcp_pose()[:3, :3].T @ world.placing_normal_W())
        world.step(2000)
        z1 = (world.tcp_pose()[:3, :3].T @ world.placing_normal_W())
        assert np.degrees(np.arccos(np.clip(z0 @ z1, -1, 1))) < 1.0, name


def test_sensor_noise_statistics_match_config():
    cfg = SensorConfig(blur_sigma=0.0, gain_spread=0.0, noise_std=0.01, saturation_knee=1.0)
    m = SensorModel(cfg, seed=3)
    forces = np.full((2, 16, 16), 0.4 * cfg.full_scale_force)
    reads = np.stack([m.read(forces) for _ in range(200)])
    assert reads.mean() == pytest.approx(0.4, abs=1e-3)
    assert reads.std() == pytest.approx(0.01, rel=0.05)
    assert np.allclose(reads * 4095, np.round(reads * 4095), atol=1e-3)  # 12-bit levels
    g = SensorModel(SensorConfig(blur_sigma=0.0, gain_spread=0.1, noise_std=0.0, saturation_knee=1.0), seed=4)
    img = g.read(forces)
    assert img.std() / img.mean() == pytest.approx(0.1, rel=0.15)
    assert np.array_equal(img, g.read(forces))  # gains fixed per sensor


def test_saturation_clipping_and_dead_taxels():
    m = SensorModel(SensorConfig(noise_std=0.0, gain_spread=0.0, blur_sigma=0.0, saturation_knee=0.8, dead_taxel_fraction=0.1), seed=5)
    big = m.read(np.full((2, 16, 16), 5.0 * m.config.full_scale_force))
    assert big.max() <= 1.0
    assert abs((big == 0).mean() - 0.1) < 0.05
    mid = m.read(np.full((2, 16, 16), 0.9 * m.config.full_scale_force))
    assert 0.8 < mid.max() < 0.9  # compressed above the knee


def test_sensor_config_rejects_bad_values():
    with pytest.raises(ValueError, match="noise_std"):
        SensorConfig(noise_std=-1)
    with pytest.raises(ValueError):
        SensorConfig(supersample=0)


def test_wrench_is_tared_and_sees_the_object_weight(world, lib, arm_poses):
    perform_handover(world, HandOver(lib["cuboid"], arm_poses[0], InHandPose(0.3)))
    f = world.wrench()[:3]
    weight = lib["cuboid"].mass * 9.81
    assert np.linalg.norm(f) == pytest.approx(weight, rel=0.25)
    # the force points along gravity expressed in G
    g_G = world.tcp_pose()[:3, :3].T @ np.array([0, 0, -1.0])
    assert abs(abs(f @ g_G) / np.linalg.norm(f) - 1) < 0.1


def test_mocap_noise_and_dropouts(world, lib, arm_poses):
    perform_handover(world, HandOver(lib["cylinder"], arm_poses[0], InHandPose(0.0)))
    truth = world.placing_frame_W()
    reads = [world.mocap() for _ in range(500)]
    drops = sum(r is None for r in reads)
    assert 0 < drops < 30  # 2 % nominal
    errs = [np.arccos(np.clip((np.trace(truth.T @ r) - 1) / 2, -1, 1)) for r in reads if r is not None]
    assert 0 < np.median(errs) < np.radians(1.0)


def test_urdf_object_feels_like_its_primitive_twin(world, arm_poses, tmp_path):
    """A user URDF object (tactile by pybullet ray casts) gives the same contact band as the
    analytic cylinder of the same size."""
    from sim_harness.objects import load_objects

    (tmp_path / "can.urdf").write_text(
        '<robot name="can"><link name="base"><inertial><mass value="0.1"/>'
        '<inertia ixx="2e-4" ixy="0" ixz="0" iyy="2e-4" iyz="0" izz="3e-5"/></inertial>'
        '<collision><geometry><cylinder radius="0.0225" length="0.15"/></geometry></collision>'
        '<visual><geometry><cylinder radius="0.0225" length="0.15"/></geometry></visual></link></robot>'
    )
    (tmp_path / "objs.yaml").write_text(
        "objects: [{name: can, urdf: can.urdf, mass: 0.1, friction: 1.0, grasp_width: 0.045, height: 0.15}]"
    )
    can = load_objects(tmp_path / "objs.yaml")["can"]
    ideal = SensorModel(SensorConfig.ideal())
    imgs = []
    for spec in (can, load_objects()["cylinder"]):
        perform_handover(world, HandOver(spec, arm_poses[0], InHandPose(np.radians(30))))
        assert not world.primitives or spec.shape != "urdf"
        imgs.append(ideal.read(world.tactile_forces()))
    a, b = (_principal_angle(i[0], +1) for i in imgs)
    assert imgs[0].max() > 0.05 and np.degrees(_line_diff(a, b)) < 3.0
