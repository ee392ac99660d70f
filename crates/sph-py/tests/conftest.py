"""Shared fixtures: the GPU backend (lavapipe where there is no GPU), small scenes."""

import os

import pytest

import sph

FALLING_BALL = """
name = "falling_ball"
description = "a ball of water released at rest, far from every wall"
[params]
spacing = 0.005
h = 0.01
box_max = [0.3, 0.3, 0.3]
[[sphere]]
center = [0.15, 0.2, 0.15]
radius = 0.03
"""


@pytest.fixture(scope="session")
def gpu_backend():
    """"gpu" when wgpu gives a device (lavapipe counts). Where none exists the GPU tests are
    skipped, unless SPH_PY_REQUIRE_GPU=1 (CI, which installs lavapipe) makes that a failure."""
    try:
        sph.Simulation(sph.Scene.builtin("drop", particles=300), backend="gpu")
    except RuntimeError as e:
        if os.environ.get("SPH_PY_REQUIRE_GPU") == "1":
            pytest.fail(f"no GPU device, and SPH_PY_REQUIRE_GPU=1: {e}")
        pytest.skip(f"no GPU device: {e}")
    return "gpu"


@pytest.fixture(scope="session")
def falling_ball():
    return sph.Scene.from_toml(FALLING_BALL, path="falling_ball.toml")


@pytest.fixture(scope="session")
def small_dam_break():
    return sph.Scene.builtin("dam_break", particles=1500)
