"""Shared fixtures. Rerun's analytics are off for every test."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("RERUN_ANALYTICS", "off")
os.environ.setdefault("MUJOCO_GL", "egl")

REPO = Path(__file__).resolve().parent.parent
MODELS = REPO / "models"


@pytest.fixture
def rng():
    import numpy as np

    return np.random.default_rng(20261213)


@pytest.fixture(autouse=True)
def _no_mujoco_callback_left():
    """After every test, MuJoCo's process-global callbacks must be free again."""
    yield
    import mujoco

    from anat_mj.plant.callbacks import live_owner

    left = {
        "sensor": mujoco.get_mjcb_sensor(),
        "act_gain": mujoco.get_mjcb_act_gain(),
        "act_bias": mujoco.get_mjcb_act_bias(),
        "passive": mujoco.get_mjcb_passive(),  # mujoco_pointers borrows it for one call
    }
    mujoco.set_mjcb_sensor(None)  # so one leak fails one test, not every later one
    mujoco.set_mjcb_act_gain(None)
    mujoco.set_mjcb_act_bias(None)
    mujoco.set_mjcb_passive(None)
    leaked = {k: v for k, v in left.items() if v is not None}
    assert not leaked and live_owner() is None, f"callback left installed: {leaked}"
