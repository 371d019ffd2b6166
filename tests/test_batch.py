"""Runs stepped in lockstep (anat_mj.loop.batch): world for world, the results of
run_scenario, bit for bit; faults act in their own world only; a diverging world drops
out without touching the others; the callbacks are owned by the batch and released."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest
from conftest import REPO

from anat_mj.config.scenario import read_yaml
from anat_mj.errors import CallbackOwnershipError, ScenarioError
from anat_mj.loop.batch import run_batch
from anat_mj.loop.runner import run_scenario
from anat_mj.loop.validate import parse_scenario
from anat_mj.plant.callbacks import batch_callbacks, installed, live_owner

EXAMPLES = REPO / "scenarios" / "examples"
THESIS = REPO / "scenarios" / "thesis"
#: Summary keys that are wall-clock figures, not results.
CLOCK_KEYS = ("wall_time", "realtime_factor")


def _scenario(path, duration: float, onset: float | None = None, **changes):
    data = read_yaml(path)
    data["duration"] = duration
    data["output"] = {"rerun": False}
    if onset is not None:
        for fault in data["faults"]:
            fault["onset"] = onset
    data.update(changes)
    return parse_scenario(copy.deepcopy(data), path.name, base_dir=path.parent)


def _mixed():
    """Different robots' configurations, stages, faults, gains and durations."""
    return [
        _scenario(EXAMPLES / "sensor_bias.yaml", 2.5, onset=1.5),  # GOS, PD, the hold
        _scenario(THESIS / "ch4_ftc_stw_sosm_ftc_q3.yaml", 2.0, onset=1.2),  # actuator
        _scenario(EXAMPLES / "mixed_faults.yaml", 6.5),  # two banks, two faults
        _scenario(EXAMPLES / "fault_free.yaml", 1.5),
    ]


def _comparable(summary: dict) -> dict:
    """The summary without its clock figures (a divergence message included: it
    names the robot, not the Plant object, so it is the same in every process)."""
    return {k: v for k, v in summary.items() if k not in CLOCK_KEYS}


def _assert_same(batch, solo) -> None:
    assert batch.status == solo.status
    assert batch.columns.keys() == solo.columns.keys()
    for name, column in solo.columns.items():
        np.testing.assert_array_equal(batch.columns[name], column, err_msg=name)
    assert _comparable(batch.summary) == _comparable(solo.summary)
    assert batch.events == solo.events


@pytest.mark.slow
def test_a_mixed_batch_equals_its_runs_one_by_one():
    """Four worlds with different faults (sensor, actuator, both, none), banks,
    controllers, seeds and durations: every column, the summary and the event log of
    each world are those of run_scenario on the same scenario and seed. The worlds'
    faults therefore act in their own world only (a fault-free world beside three
    faulty ones is fault-free, to the bit)."""
    scenarios = _mixed()
    seeds = [2, 7, 11, 3]
    batch = run_batch(scenarios, seeds)
    assert [r.summary["seed"] for r in batch] == seeds
    assert batch[0].summary["detections"] and batch[1].summary["detections"]
    assert not batch[3].summary["detections"]
    for result, scenario, seed in zip(batch, scenarios, seeds, strict=True):
        _assert_same(result, run_scenario(scenario, seed))
    assert live_owner() is None and all(v is None for v in installed().values())


def test_a_world_that_diverges_drops_out_and_the_others_are_unchanged():
    """A world whose controller returns NaN diverges at 0.1–0.2 s, as it does alone;
    the two worlds beside it run to their end and equal their solo runs."""
    unstable = _scenario(
        EXAMPLES / "fault_free.yaml", 1.0, controller={"type": "stage_spies:NanController"}
    )
    others = [
        _scenario(EXAMPLES / "sensor_bias.yaml", 1.5, onset=1.0),
        _scenario(EXAMPLES / "fault_free.yaml", 1.2),
    ]
    batch = run_batch([others[0], unstable, others[1]], [5, 5, 6])
    assert batch[1].status == "diverged"
    assert 0.1 <= batch[1].summary["diverged_at"] < 0.2
    _assert_same(batch[1], run_scenario(unstable, 5))
    _assert_same(batch[0], run_scenario(others[0], 5))
    _assert_same(batch[2], run_scenario(others[1], 6))
    assert batch[0].summary["steps"] == 1500 and batch[2].summary["steps"] == 1200


def test_lockstep_needs_one_control_period_and_one_seed_per_world():
    a = _scenario(EXAMPLES / "fault_free.yaml", 0.2)
    b = _scenario(EXAMPLES / "fault_free.yaml", 0.2, timestep=0.002)
    with pytest.raises(ScenarioError, match="one control period"):
        run_batch([a, b])
    with pytest.raises(ScenarioError, match="one seed per scenario"):
        run_batch([a, a], [1])
    with pytest.raises(ScenarioError, match="at least one scenario"):
        run_batch([])


def test_the_batch_owns_the_callbacks_and_refuses_a_plant_outside_it():
    """Inside the batch, plants register with it; another owner is refused while it is
    live, and the previous callbacks are back after it."""
    from test_fault_helpers import CLEAN, anat5

    from anat_mj.plant import Plant

    models = anat5(), anat5()  # compiled before the batch's callbacks are installed
    with batch_callbacks("test batch"):
        assert live_owner() == "test batch"
        with Plant(models[0], [], CLEAN), Plant(models[1], [], CLEAN):
            assert mujoco.get_mjcb_act_gain() is not None  # two live plants, one owner
        refused = pytest.raises(CallbackOwnershipError, match="already owned by test batch")
        with refused, batch_callbacks("another"):
            pass
    assert live_owner() is None and all(v is None for v in installed().values())


def _ftc(name: str, duration: float = 2.5, onset: float = 1.6, magnitude=None, **controller):
    """A chapter-4 FTC scenario, shortened, with its fault or controller changed."""
    data = read_yaml(THESIS / f"{name}.yaml")
    data["duration"] = duration
    data["output"] = {"rerun": False}
    for fault in data.get("faults", []):
        fault["onset"] = onset
        if magnitude is not None:
            fault["magnitude"] = magnitude
    data["controller"].update(controller)
    return parse_scenario(copy.deepcopy(data), f"{name}.yaml", base_dir=THESIS)


def _stacking(scenarios, seeds):
    """Which worlds the batch steps as one world axis (anat_mj.loop.batch.structure_key):
    the groups of world indices, in order of their first world."""
    from anat_mj.loop.batch import structure_key

    groups: dict = {}
    for w, s in enumerate(scenarios):
        groups.setdefault(structure_key(s), []).append(w)
    return list(groups.values())


@pytest.mark.slow
def test_stacked_stages_give_each_world_its_run_one_by_one():
    """Chapter-4 FTC worlds whose STW-TOSM banks, threshold detectors and sliding-mode
    controllers step their world axes (anat_mj.loop.lockstep, a group per structure_key):
    different faults (a q1 fault that saturates the lift, a wrist fault of 15 N·m),
    onsets, gains, compensation modes (always, isolated with the momentum bank's f̂,
    which switches u_c on and off), anti-windup on and off, beside a PD world and a
    GOS sensor world; the momentum banks of the two-bank worlds are a stack of their
    own. Every column, summary and event log equals run_scenario's."""
    scenarios = [
        _ftc("ch4_ftc_stw_sosm_ftc_q3"),
        _ftc("ch4_ftc_stw_sosm_ftc_q3", magnitude=-4.0, onset=1.3, lam=8.0),
        _ftc("ch4_ftc_stw_sosm_ftc_q1", magnitude=250.0),
        _ftc("ch4_ftc_stw_sosm_ftc_q5", magnitude=15.0),
        _ftc("ch4_ftc_stw_sosm_ftc_free", anti_windup=False),
        _ftc("ch4_ftc_stw_sosm_ftc_momentum_isolated_q2"),
        _ftc("ch4_ftc_stw_sosm_ftc_momentum_isolated_q4", magnitude=6.0),
        _ftc("ch4_ftc_smc_ftc_q4"),
        _ftc("ch4_ftc_smc_ftc_q1", magnitude=150.0, nu=3.0),
        _ftc("ch4_ftc_pd_q2"),
        _scenario(THESIS / "ch4_gos_sensor_q3.yaml", 2.5, onset=1.6),
    ]
    seeds = list(range(len(scenarios)))
    # one world axis per stage configuration (gains, compensation, anti-windup, banks)
    assert _stacking(scenarios, seeds) == [[0, 2, 3], [1], [4], [5, 6], [7], [8], [9], [10]]
    batch = run_batch(scenarios, seeds)
    assert any(r.summary["isolations"] for r in batch[5:7])  # u_c switched on
    for result, scenario, seed in zip(batch, scenarios, seeds, strict=True):
        _assert_same(result, run_scenario(scenario, seed))


def test_a_world_that_diverges_inside_a_stack_leaves_the_stack_unchanged():
    """A diverging world whose GOS bank is stacked with two others: it drops out of
    the stack (its state zeroed) and the others equal their solo runs."""
    fdi = {  # fixed thresholds: the example's calibration is for its PD
        "observer": {"type": "stw_tosmo", "scheme": "gos"},
        "detector": {"type": "threshold", "threshold": 0.01, "startup": 0.5},
    }
    nan = {"type": "stage_spies:NanController"}
    unstable = _scenario(EXAMPLES / "sensor_bias.yaml", 1.0, onset=0.8, fdi=fdi, controller=nan)
    good = _scenario(EXAMPLES / "sensor_bias.yaml", 1.6, onset=1.1, fdi=fdi)
    scenarios, seeds = [good, unstable, good], [4, 4, 9]
    assert _stacking(scenarios, seeds) == [[0, 2], [1]]  # the NaN controller: its own axis
    batch = run_batch(scenarios, seeds)
    assert batch[1].status == "diverged"
    _assert_same(batch[1], run_scenario(unstable, 4))
    _assert_same(batch[0], run_scenario(good, 4))
    _assert_same(batch[2], run_scenario(good, 9))


@pytest.mark.slow
def test_stacked_gos_banks_and_pd_follow_each_worlds_sensor_responses():
    """The README example's GOS bank and PD stacked over six worlds with different
    sensor faults: each world's supervisor holds, identifies, corrects (remapping its
    bank's slice of the stack) or refuses on its own, and every world equals its run
    one by one."""
    faults = [("q2", "bias", 0.05), ("q3", "scale", 0.3), ("q4", "stuck", None)]
    faults += [("q5", "bias", -0.03), ("q3", "constant", 0.1), ("q4", "scale", -0.2)]
    scenarios = []
    for joint, kind, magnitude in faults:
        data = read_yaml(EXAMPLES / "sensor_bias.yaml")
        data.update(duration=2.6, output={"rerun": False})
        fault = data["faults"][0]
        fault.update(joint=joint, type=kind, onset=2.0)
        fault.pop("magnitude", None)
        if magnitude is not None:
            fault["magnitude"] = magnitude
        scenarios.append(parse_scenario(data, "sensor_bias.yaml", base_dir=EXAMPLES))
    seeds = list(range(len(scenarios)))
    assert _stacking(scenarios, seeds) == [list(range(6))]
    batch = run_batch(scenarios, seeds)
    texts = [" ".join(e["action"] for e in r.events) for r in batch]
    assert "corrected as a bias" in texts[0] and "corrected as a scale" in texts[1]
    assert "response refused" in texts[2]
    for result, scenario, seed in zip(batch, scenarios, seeds, strict=True):
        _assert_same(result, run_scenario(scenario, seed))


@pytest.mark.slow
def test_stacked_momentum_observers_equal_their_runs_one_by_one():
    """Momentum banks (De Luca and Mattone) stacked in three groups, the default
    second-order velocity, the filtered difference, and no matched filter, each with
    faults of different joints, sizes and onsets and fixed thresholds (the calibration
    is for the default observer): every world equals its run one by one, and the
    residual estimates each world's own fault."""
    variants = [{}, {}, {"velocity": "filtered_difference"}, {"velocity": "filtered_difference"}]
    variants += [{"matched": False}, {"matched": False}]
    faults = [("q2", 3.0, 1.3), ("q5", 0.8, 1.5), ("q3", 2.0, 1.2)]
    faults += [("q4", -1.5, 1.4), ("q1", 150.0, 1.6), ("q3", 1.0, 1.3)]
    scenarios = []
    for extra, (joint, magnitude, onset) in zip(variants, faults, strict=True):
        data = read_yaml(THESIS / "ch3_momentum_actuator_q3.yaml")
        data.update(duration=2.0, output={"rerun": False})
        data["faults"][0].update(joint=joint, magnitude=magnitude, onset=onset, id="f")
        data["fdi"] = {
            "observer": {"type": "momentum", **extra},
            "detector": {"type": "threshold", "threshold": [60.0, 1.0, 1.0, 1.0, 0.4]},
        }
        scenarios.append(parse_scenario(data, "momentum.yaml", base_dir=THESIS))
    seeds = list(range(len(scenarios)))
    assert _stacking(scenarios, seeds) == [[0, 1], [2, 3], [4, 5]]
    batch = run_batch(scenarios, seeds)
    for result, scenario, seed in zip(batch, scenarios, seeds, strict=True):
        _assert_same(result, run_scenario(scenario, seed))
        joint = scenario.faults[0].joint
        late = result.columns["t"] >= scenario.faults[0].onset + 0.3
        fhat = result.columns[f"fhat.{joint}"][late]
        assert abs(np.median(fhat) - scenario.faults[0].magnitude) < 0.2 * abs(
            scenario.faults[0].magnitude
        )
