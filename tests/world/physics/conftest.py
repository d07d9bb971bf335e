"""Fixtures of the physics world's tests: one world per process (compiling the scene and
making a GL context take a while), and a requirement that MuJoCo is installed."""

from __future__ import annotations

import os

import pytest

from tests.helpers import IN_CI

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering


def _need(module: str):
    try:
        return __import__(module)
    except ImportError:
        if IN_CI:
            pytest.fail(f"CI needs {module} (pip install 'langboot[physics]')")
        pytest.skip(f"{module} is not installed (pip install 'langboot[physics]')")


@pytest.fixture(scope="session")
def physics_world():
    os.environ.setdefault("MUJOCO_GL", "egl")
    _need("mujoco")
    from langboot.world.physics.world import PhysicsWorld

    return PhysicsWorld(camera=False)


@pytest.fixture(scope="session")
def camera_world():
    os.environ.setdefault("MUJOCO_GL", "egl")
    _need("mujoco")
    from langboot.world.physics.world import PhysicsWorld

    return PhysicsWorld(camera=True)
