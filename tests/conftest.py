from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"
REAL_MYRMEX = Path(__file__).resolve().parents[2] / "shared" / "real_myrmex"


@pytest.fixture(scope="session")
def lib():
    from sim_harness.objects import load_objects

    return load_objects()


@pytest.fixture(scope="session")
def tiago():
    from place_skill.robot_profile import load_robot_profile

    return load_robot_profile("tiago")


@pytest.fixture
def world(tiago):
    """A fresh pybullet world per test (tests change it: objects, grasps, faults)."""
    from sim_harness.world import SimWorld

    w = SimWorld(seed=0, robot=tiago)
    yield w
    w.close()


@pytest.fixture(scope="session")
def arm_poses(tiago):
    from sim_harness.scenario import evaluation_arm_poses

    return evaluation_arm_poses(tiago)


@pytest.fixture(scope="session")
def model(tiago):
    return tiago.kinematics()


@pytest.fixture(scope="session")
def recorded():
    from sim_harness.dataset import load_dataset

    return load_dataset(DATA / "recorded_samples.npz")


@pytest.fixture
def rng():
    return np.random.default_rng(1234)


@pytest.fixture
def real_myrmex():
    if not (REAL_MYRMEX / "index.json").is_file():
        pytest.skip(f"real Myrmex recordings not found at {REAL_MYRMEX} (shared/real_myrmex is not part of this checkout)")
    return REAL_MYRMEX


@pytest.fixture(autouse=True)
def clean_blackboard():
    """py_trees' blackboard is process-global: start every test with an empty one."""
    import py_trees

    py_trees.blackboard.Blackboard.enable_activity_stream(maximum_size=0)
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


@pytest.fixture
def registry():
    """Register estimators for one test only (the registry is process-wide)."""
    import estimators.registry as reg

    saved = dict(reg._registered)
    yield reg
    reg._registered.clear()
    reg._registered.update(saved)
