"""The plant: encoder model, timing of y, ground truth, determinism, divergence and
fault definitions checked against the model."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from pydantic import ValidationError
from test_fault_helpers import CLEAN, DT, Q0, anat5, run

from anat_mj.errors import FaultDefinitionError, ModelParameterError, SimulationDivergedError
from anat_mj.faults import FaultSpec
from anat_mj.model import build
from anat_mj.plant import EncoderConfig, Plant, PlantStateError


def test_y_is_read_at_the_time_it_reports() -> None:
    r = run([], 50)
    np.testing.assert_array_equal(r.y, r.q)  # clean encoders: y is q at the same t
    np.testing.assert_allclose(r.t, np.arange(51) * DT, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(r.tau_act[1:], r.tau_cmd[1:])


def test_substeps_hold_the_command() -> None:
    with Plant(anat5(), encoder=CLEAN, substeps=4) as plant:
        plant.reset(Q0)
        plant.step(np.array([300.0, 1.0, 0.0, 0.0, 0.0]))
        assert plant.time == pytest.approx(4 * DT, abs=1e-12)
        assert plant.dt == pytest.approx(4 * DT)
        assert plant.truth.tau_act[1] == 1.0


def test_caller_model_is_not_modified() -> None:
    m = build(trunk=4, wrist=False)
    before = (m.actuator_gaintype.copy(), m.dof_damping.copy(), m.body_mass.copy())
    faults = [
        FaultSpec(target="actuator", joint="q2", type="stuck", onset=0.0),
        FaultSpec(target="component", joint="q3", type="friction", magnitude=1.0, onset=0.0),
        FaultSpec(target="component", type="payload", magnitude=1.0, onset=0.0),
    ]
    with Plant(m, faults, CLEAN, rng=np.random.default_rng(0)) as plant:
        plant.reset(Q0)
        for _ in range(5):
            plant.step(np.zeros(5))
        assert plant.model.actuator_gaintype[1] == mujoco.mjtGain.mjGAIN_USER
        assert plant.model.actuator_gaintype[0] == mujoco.mjtGain.mjGAIN_FIXED
    after = (m.actuator_gaintype, m.dof_damping, m.body_mass)
    for a, b in zip(before, after, strict=True):
        np.testing.assert_array_equal(a, b)


def test_reset_undoes_component_faults() -> None:
    spec = FaultSpec(target="component", type="payload", magnitude=3.0, onset=0.0)
    with Plant(anat5(), [spec], CLEAN, rng=np.random.default_rng(0)) as plant:
        plant.reset(Q0)
        plant.step(np.zeros(5))
        assert plant.model.body_mass.sum() == pytest.approx(anat5().body_mass.sum() + 3.0)
        plant.reset(Q0)
        np.testing.assert_array_equal(plant.model.body_mass, anat5().body_mass)


def _residual(steps: int, encoder: EncoderConfig, seed: int = 3) -> np.ndarray:
    r = run([], steps, encoder=encoder, seed=seed, cmd=lambda k: np.array([290.0, 0, 0, 0, 0]))
    return r.y - r.q


def test_noise_std_within_3_percent_over_1e5_samples() -> None:
    std = np.array([2e-5, 1e-4, 3e-4, 1e-3, 5e-3])
    e = _residual(100_000, EncoderConfig(noise_std=std, resolution=0.0))
    np.testing.assert_allclose(e.std(axis=0) / std, 1.0, atol=0.03)
    assert np.abs(e.mean(axis=0) / std).max() < 0.03
    assert np.abs(np.corrcoef(e.T) - np.eye(5)).max() < 0.03


def test_noise_default_is_the_mjcf_noise_attribute() -> None:
    e = _residual(20_000, EncoderConfig(resolution=0.0))
    expected = anat5().sensor_noise[:5]
    np.testing.assert_allclose(e.std(axis=0) / expected, 1.0, atol=0.05)


def test_quantization_step_is_exact() -> None:
    m = anat5()
    res = np.array([m.numeric(f"encoder_resolution_q{i}").data[0] for i in range(1, 6)])
    r = run([], 400, encoder=EncoderConfig(noise_std=0.0))
    counts = r.y / res
    np.testing.assert_allclose(counts, np.rint(counts), rtol=0, atol=1e-6)
    assert np.all(np.abs(r.y - r.q) <= res / 2 * (1 + 1e-9))
    moved = np.abs(r.q[-1] - r.q[0]) > 10 * res
    assert moved.all()  # every channel crossed many steps
    assert np.any(r.y != r.q, axis=0).all()


def test_bias_walk_variance_grows_linearly() -> None:
    sigma = 0.01
    b = _residual(100_000, EncoderConfig(noise_std=0.0, resolution=0.0, bias_walk_std=sigma))
    assert np.all(b[0] == 0.0)
    for lag in (1, 10, 100):
        inc = b[lag:] - b[:-lag]
        ratio = inc.var() / (sigma**2 * lag * DT)
        assert abs(ratio - 1.0) < 0.1, (lag, ratio)


def test_same_seed_bit_identical_different_seed_differs() -> None:
    faults = [
        FaultSpec(target="sensor", joint="q2", type="garbage", onset=0.1, end=0.2),
        FaultSpec(target="sensor", joint="q3", type="noise", magnitude=1e-3, onset=0.05),
        FaultSpec(target="actuator", joint="q4", type="bias", magnitude=0.5, onset=0.1,
                  profile="intermittent", period=0.03, duty=0.4),
        FaultSpec(target="component", type="payload", magnitude=1.0, onset=0.15,
                  profile="ramp", ramp_time=0.1),
    ]  # fmt: skip
    enc = EncoderConfig(bias_walk_std=1e-3)
    a, b, c = (run(faults, 400, encoder=enc, seed=s) for s in (11, 11, 12))
    assert np.array_equal(a.y, b.y) and np.array_equal(a.tau_act, b.tau_act)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.beta, b.beta)
    assert not np.array_equal(a.y, c.y)
    assert not np.array_equal(a.beta[:, 2], c.beta[:, 2])  # jitter is seeded


def test_divergence_raises_with_time() -> None:
    with Plant(anat5(), encoder=CLEAN, rng=np.random.default_rng(0)) as plant:
        plant.reset(Q0)
        plant.step(np.zeros(5))
        plant.data.qvel[2] = 1e12  # a blown-up state (MuJoCo flags |qvel| > 1e10)
        with pytest.raises(SimulationDivergedError) as info:
            plant.step(np.zeros(5))
        assert info.value.time == pytest.approx(plant.time)
        assert "diverged" in str(info.value)
        with pytest.raises(PlantStateError, match="reset"):
            plant.step(np.zeros(5))  # not ready until reset
        plant.reset(Q0)
        with pytest.raises(SimulationDivergedError, match="BADCTRL"):
            plant.step(np.full(5, np.nan))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"target": "sensor", "joint": "q2", "type": "melted", "onset": 1.0}, "type"),
        ({"target": "actuator", "joint": "q2", "type": "garbage", "onset": 1.0}, "type"),
        ({"target": "sensor", "joint": "q2", "type": "bias", "onset": 2.0, "end": 1.0}, "end"),
        (
            {"target": "actuator", "joint": "q2", "type": "loss_of_effectiveness",
             "magnitude": 1.5, "onset": 1.0},
            "magnitude",
        ),
        (
            {"target": "sensor", "joint": "q2", "type": "bias", "onset": 1.0,
             "profile": "incipient"},
            "rate",
        ),
        ({"target": "sensor", "joint": "q2", "type": "bias", "onset": 1.0, "rate": 2.0}, "rate"),
        (
            {"target": "sensor", "joint": "q2", "type": "bias", "onset": 1.0,
             "profile": "intermittent", "period": 1.0, "duty": 0.0},
            "duty",
        ),
        ({"target": "sensor", "type": "bias", "onset": 1.0}, "joint"),
        ({"target": "sensor", "joint": "q2", "type": "delay", "magnitude": -1, "onset": 0},
         "magnitude"),
        ({"target": "sensor", "joint": "q2", "type": "bias", "onset": -1.0}, "onset"),
        ({"target": "sensor", "joint": "q2", "type": "bias", "magnitude": float("nan"),
          "onset": 0.0}, "magnitude"),
        ({"target": "sensor", "joint": "q2", "type": "bias", "onset": 0.0, "size": 1}, "size"),
        ({"target": "component", "type": "payload", "magnitude": -2.0, "onset": 0.0}, "magnitude"),
    ],
)  # fmt: skip
def test_bad_definition_names_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ValidationError) as info:
        FaultSpec(**kwargs)
    locs = [e["loc"] for e in info.value.errors()]
    assert (field,) in locs, locs
    assert field in str(info.value)


@pytest.mark.parametrize(
    ("spec", "field", "words"),
    [
        (FaultSpec(target="sensor", joint="q9", type="bias", onset=0.0), "joint", "q9"),
        (FaultSpec(target="actuator", joint="q2", type="saturation", magnitude=50.0, onset=0.0),
         "magnitude", "limit"),
        (FaultSpec(id="x", target="sensor", joint="q2", type="bias", onset=0.0), "id", "duplicate"),
    ],
)  # fmt: skip
def test_model_dependent_errors_name_fault_and_field(spec, field, words) -> None:
    faults = [spec] if field != "id" else [spec, spec]
    with pytest.raises(FaultDefinitionError) as info:
        Plant(anat5(), faults)
    err = info.value
    fid = spec.id or f"{spec.target}_{spec.type}_{spec.joint}"
    assert str(err).startswith(f"fault '{fid}' field '{field}': ")
    assert err.fault_id == fid and err.field == field and words in str(err)


def test_garbage_needs_a_limited_joint() -> None:
    spec = FaultSpec(id="g7", target="sensor", joint="q7", type="garbage", onset=0.0)
    with pytest.raises(FaultDefinitionError, match="fault 'g7' field 'joint': garbage needs"):
        Plant(build(trunk=3), [spec])


def test_bad_encoder_config_and_state() -> None:
    with pytest.raises(ModelParameterError, match="noise_std"):
        Plant(anat5(), encoder=EncoderConfig(noise_std=-1.0))
    with pytest.raises(ModelParameterError, match="resolution"):
        Plant(anat5(), encoder=EncoderConfig(resolution=np.ones(3)))
    with Plant(anat5()) as plant, pytest.raises(ModelParameterError, match="q0"):
        plant.reset(np.zeros(4))


def test_truth_is_complete() -> None:
    faults = [
        FaultSpec(id="a", target="sensor", joint="q2", type="bias", magnitude=0.1, onset=0.01),
        FaultSpec(id="b", target="actuator", joint="q3", type="float", onset=0.02, end=0.03),
    ]
    with Plant(anat5(), faults, CLEAN, rng=np.random.default_rng(0)) as plant:
        assert plant.fault_ids == ("a", "b") and plant.n == 5
        assert plant.joint_names == ("q1", "q2", "q3", "q4", "q5")
        plant.reset(Q0)
        for _ in range(25):
            y = plant.step(np.ones(5))
        tr = plant.truth
        assert tr.t == plant.time
        np.testing.assert_array_equal(tr.beta, [1.0, 1.0])
        np.testing.assert_array_equal(tr.y, y)
        np.testing.assert_array_equal(tr.tau_act, [1.0, 1.0, 0.0, 1.0, 1.0])
        np.testing.assert_array_equal(tr.tau_cmd, np.ones(5))
