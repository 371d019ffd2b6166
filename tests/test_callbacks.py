"""Ownership of MuJoCo's process-global callbacks: installed only inside the
with-block, restored on exit and on error, one live plant at a time, and calls for
other models passed through."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from test_fault_helpers import CLEAN, Q0, anat5

from anat_mj.errors import CallbackOwnershipError
from anat_mj.faults import FaultSpec
from anat_mj.model import build
from anat_mj.plant import EncoderConfig, Plant
from anat_mj.plant.callbacks import installed, live_owner

BIAS = FaultSpec(target="sensor", joint="q2", type="bias", magnitude=0.5, onset=0.0)


def test_installed_only_inside_the_block() -> None:
    plant = Plant(anat5(), [BIAS], CLEAN)
    assert all(v is None for v in installed().values())
    with plant:
        assert all(v is not None for v in installed().values())
        assert live_owner() is not None
    assert all(v is None for v in installed().values()) and live_owner() is None


def test_second_live_plant_is_refused_clearly() -> None:
    a, b = Plant(anat5(), [BIAS], CLEAN), Plant(anat5(), [], CLEAN)
    with a:
        with pytest.raises(CallbackOwnershipError, match="already owned by Plant"), b:
            pass
        y = a.reset(Q0)  # the first plant is untouched by the refusal
        assert y[1] == pytest.approx(Q0[1] + 0.5, abs=1e-12)
    with b:  # one after the other is fine
        np.testing.assert_array_equal(b.reset(Q0), Q0)


def test_previous_callbacks_restored_after_an_exception() -> None:
    calls: list[int] = []

    def mine(m, d, stage):
        calls.append(stage)

    model = anat5()  # compiled first: compiling runs the sensor callback MuJoCo holds
    mujoco.set_mjcb_sensor(mine)
    try:
        with pytest.raises(RuntimeError, match="boom"), Plant(model, [BIAS], CLEAN) as p:
            p.reset(Q0)
            raise RuntimeError("boom")
        assert mujoco.get_mjcb_sensor() is mine
        assert mujoco.get_mjcb_act_gain() is None and live_owner() is None
    finally:
        mujoco.set_mjcb_sensor(None)


def test_other_models_are_passed_to_the_previous_callback() -> None:
    other = build(trunk=2, wrist=False)  # has a fault_hook user sensor too
    d = mujoco.MjData(other)
    d.qpos[:] = [0.8, 0.2, -0.1]
    model = anat5()  # compiled first: compiling runs the sensor callback MuJoCo holds
    seen: list[object] = []
    mujoco.set_mjcb_sensor(lambda m, dd, s: seen.append(m))
    try:
        noisy = EncoderConfig(noise_std=0.1)
        with Plant(model, [BIAS], noisy, rng=np.random.default_rng(0)) as plant:
            plant.reset(Q0)
            y = plant.step(np.zeros(5))
            mujoco.mj_forward(other, d)  # e.g. the controller's nominal model
            np.testing.assert_array_equal(d.sensordata[:3], d.qpos)  # no noise, no fault
            assert seen == [other]
            np.testing.assert_array_equal(plant.truth.y, y)  # the plant's y untouched
            scratch = mujoco.MjData(plant.model)  # a scratch data of the plant's own model
            scratch.qpos[:] = Q0
            mujoco.mj_forward(plant.model, scratch)
            np.testing.assert_array_equal(scratch.sensordata[:5], Q0)
            np.testing.assert_array_equal(plant.truth.y, y)
    finally:
        mujoco.set_mjcb_sensor(None)


def test_step_outside_the_block_is_refused() -> None:
    plant = Plant(anat5(), [], CLEAN)
    with pytest.raises(CallbackOwnershipError, match="with-block"):
        plant.reset(Q0)
    with plant:
        plant.reset(Q0)
    with pytest.raises(CallbackOwnershipError, match="with-block"):
        plant.step(np.zeros(5))


def test_repeated_callback_calls_are_idempotent() -> None:
    faults = [
        BIAS,
        FaultSpec(target="sensor", joint="q3", type="garbage", onset=0.0),
        FaultSpec(target="sensor", joint="q4", type="stuck", onset=0.002),
        FaultSpec(target="actuator", joint="q5", type="stuck", onset=0.002),
    ]
    with Plant(
        anat5(), faults, EncoderConfig(bias_walk_std=0.01), rng=np.random.default_rng(1)
    ) as p:
        p.reset(Q0)
        for _ in range(5):
            y = p.step(np.full(5, 0.3))
            act = p.truth.tau_act.copy()
            mujoco.mj_forward(p.model, p.data)  # runs every callback again at the same time
            np.testing.assert_array_equal(p.truth.y, y)
            np.testing.assert_array_equal(p.truth.tau_act, act)
