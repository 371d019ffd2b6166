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
