from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def lib():
    from sim_harness.objects import load_objects

    return load_objects()


@pytest.fixture(scope="session")
def world():
    from sim_harness.world import SimWorld

    w = SimWorld(seed=0)
    yield w
    w.close()


@pytest.fixture(scope="session")
def arm_poses():
    from sim_harness.scenario import evaluation_arm_poses

    return evaluation_arm_poses()


@pytest.fixture(scope="session")
def model():
    from motion.kinematics import RobotModel

    return RobotModel()


@pytest.fixture(scope="session")
def recorded():
    from sim_harness.dataset import load_dataset

    return load_dataset(DATA / "recorded_samples.npz")


@pytest.fixture
def rng():
    return np.random.default_rng(1234)


@pytest.fixture(autouse=True)
def clean_blackboard():
    """py_trees' blackboard is process-global: start every test with an empty one."""
    try:
        import py_trees
    except ImportError:  # pragma: no cover
        yield
        return
    py_trees.blackboard.Blackboard.enable_activity_stream(maximum_size=0)
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()
