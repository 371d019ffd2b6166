"""The C hooks (anat_mj.plant.native) give bit for bit the readings, forces and profiles
of the Python callbacks: every fault type under every profile, on noisy, quantized,
drifting encoders, with several faults on one channel, with substeps, in a batch,
and on a whole closed-loop run. Their layouts match the ctypes mirrors, and their
pointers come from MuJoCo. The tests of the C build are skipped, with the reason, where
no C compiler is found (tests/c_build.py), except under CI=true; without one, plants and
``anat-mj run`` take the Python callbacks and say so."""

from __future__ import annotations

import copy
import ctypes
from pathlib import Path

import mujoco
import numpy as np
import pytest
from c_build import needs_c_build
from test_fault_helpers import anat5, run
from test_faults import CASES, STEPS, _component_probe, _spec

from anat_mj.config.scenario import read_yaml
from anat_mj.loop.batch import run_batch
from anat_mj.loop.runner import run_scenario
from anat_mj.loop.validate import parse_scenario
from anat_mj.native import compiled
from anat_mj.native.compiled import compiler, mujoco_pointers
from anat_mj.plant import EncoderConfig, Plant
from anat_mj.plant.callbacks import installed
from anat_mj.plant.native import (
    _World,
    c_layout,
    callbacks_line,
    layout_mismatches,
    native_hooks,
    native_status,
    python_layout,
)

#: Marks a test of the C build: skipped where no compiler is found (outside CI).
C_BUILD = needs_c_build()

REPO = Path(__file__).resolve().parent.parent
#: Every part of the encoder model at once: noise, a bias walk, quantization on 4 of 5.
NOISY = EncoderConfig(
    noise_std=2e-4, resolution=np.array([1e-4, 1e-4, 0.0, 1e-4, 1e-4]), bias_walk_std=1e-3
)
COLUMNS = ("y", "q", "qd", "tau_act", "beta")


def _both(monkeypatch, go):
    """``go()`` with the Python callbacks, then with the C hooks."""
    monkeypatch.setenv("ANAT_MJ_NATIVE", "0")
    python = go()
    monkeypatch.setenv("ANAT_MJ_NATIVE", "1")
    return python, go()


def _assert_same(a, b, label: str) -> None:
    for name in COLUMNS:
        got, want = getattr(b, name), getattr(a, name)
        np.testing.assert_array_equal(got, want, err_msg=f"{label}: {name}")


@C_BUILD
def test_the_c_hooks_are_built_and_serve_a_plant():
    assert native_status().startswith("native"), native_status()
    assert callbacks_line().startswith("plant callbacks in C")
    with Plant(anat5(), [], NOISY, rng=np.random.default_rng(0)) as plant:
        assert plant._native_live and installed()["sensor"] is not None
    assert all(v is None for v in installed().values())  # restored on exit


@C_BUILD
def test_the_ctypes_mirrors_match_the_c_layouts():
    """native_hooks.c declares the World and the enums once and reports them; the
    mirrors in native.py agree field by field (name, offset, size, in order) and value
    by value. A field moved on either side, or a constant renumbered, is caught."""
    c = c_layout(native_hooks().lib)
    assert layout_mismatches(c) == []
    assert [name for name, *_ in c["world"]] == [name for name, _ in _World._fields_]
    assert {"FAULT_COLS", "CONTROL_LEN", "F_K0", "C_QUANT_ALL", "DELAY"} <= set(c["constants"])

    fields = list(_World._fields_)
    swapped = type(
        "Swapped",
        (ctypes.Structure,),
        {"_fields_": [fields[3], fields[2], *fields[:2], *fields[4:]]},
    )
    assert any("World field" in w for w in layout_mismatches(c, python_layout(swapped)))
    c_moved = dict(c, world=[c["world"][1], c["world"][0], *c["world"][2:]])
    assert any("World field" in w for w in layout_mismatches(c_moved))
    c_renumbered = dict(c, constants=dict(c["constants"], F_LAG=99))
    assert layout_mismatches(c_renumbered) == ["F_LAG: C 99, Python 8"]


@C_BUILD
def test_mujoco_pointers_come_from_mujoco_and_leave_everything_as_it_was():
    """Any model (no user sensor, no actuator, springs and dampers disabled): the same
    mjModel* for each of its MjData, a different mjData* per MjData, the same answer
    twice; the passive callback, the flags and every array of the data unchanged."""
    xml = """<mujoco><option><flag spring="disable" damper="disable"/></option>
      <worldbody><body><joint type="hinge" damping="0.3"/><geom size=".1" mass="1"/></body>
      </worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d1, d2 = mujoco.MjData(m), mujoco.MjData(m)
    d1.qpos[:], d1.qvel[:] = 0.4, -1.0
    mujoco.mj_forward(m, d1)
    seen = []
    mujoco.set_mjcb_passive(lambda m, d: seen.append(d))  # someone's callback, kept
    flags = m.opt.disableflags
    before = {
        k: np.copy(getattr(d1, k)) for k in dir(d1) if isinstance(getattr(d1, k, None), np.ndarray)
    }
    try:
        (m1, p1), (m2, p2) = mujoco_pointers(m, d1), mujoco_pointers(m, d2)
        assert m1 == m2 and p1 != p2 and 0 not in (m1, p1, p2)
        assert mujoco_pointers(m, d1) == (m1, p1)
        other = anat5()
        assert mujoco_pointers(other, mujoco.MjData(other))[0] != m1
    finally:
        kept = mujoco.get_mjcb_passive()
        mujoco.set_mjcb_passive(None)
    assert kept is not None and not seen and m.opt.disableflags == flags
    for key, value in before.items():
        np.testing.assert_array_equal(getattr(d1, key), value, err_msg=key)


@C_BUILD
@pytest.mark.parametrize("case", CASES, ids=lambda c: "-".join(c))
def test_every_fault_and_profile_is_bit_identical_in_c(monkeypatch, case):
    spec = _spec(*case)
    probe = _component_probe(spec) if spec.target == "component" else None
    python, native = _both(monkeypatch, lambda: run([spec], STEPS, NOISY, probe=probe))
    _assert_same(python, native, "-".join(case))
    assert not np.array_equal(native.y, native.q)  # the encoder model did act


@C_BUILD
def test_several_faults_on_one_channel_compose_alike_in_c(monkeypatch):
    kinds = [
        ("sensor", "bias", "ramp"), ("sensor", "noise", "intermittent"),
        ("sensor", "stuck", "incipient"), ("sensor", "delay", "abrupt"),
        ("actuator", "loss_of_effectiveness", "incipient"), ("actuator", "stuck", "ramp"),
        ("actuator", "bias", "intermittent"), ("actuator", "saturation", "abrupt"),
        ("component", "payload", "ramp"),  # its mj_setConst scratch beside faulted motors
    ]  # fmt: skip
    specs = [_spec(*k).model_copy(update={"id": f"f{i}"}) for i, k in enumerate(kinds)]
    python, native = _both(monkeypatch, lambda: run(specs, STEPS, NOISY, seed=3))
    _assert_same(python, native, "composed")


@C_BUILD
def test_substeps_and_a_batch_are_bit_identical_in_c(monkeypatch):
    specs = [_spec("sensor", "garbage", "intermittent"), _spec("actuator", "float", "ramp")]

    def substeps() -> list[np.ndarray]:
        with Plant(anat5(), specs[:1], NOISY, rng=np.random.default_rng(5), substeps=3) as p:
            out = [p.reset(np.zeros(5))]
            out += [p.step(np.full(5, 0.5)) for _ in range(120)]
        return out

    python, native = _both(monkeypatch, substeps)
    np.testing.assert_array_equal(np.array(python), np.array(native))

    path = REPO / "scenarios" / "thesis" / "ch4_ftc_stw_sosm_ftc_q3.yaml"
    data = read_yaml(path)
    data["duration"], data["faults"][0]["onset"] = 1.5, 0.7
    scenario = parse_scenario(data, path.name, base_dir=path.parent)
    python, native = _both(monkeypatch, lambda: run_batch([scenario] * 3, [0, 1, 2]))
    alone = run_scenario(scenario, 1)  # C hooks, one plant
    for a, b in zip(python, native, strict=True):
        assert a.columns.keys() == b.columns.keys()
        for key in a.columns:
            np.testing.assert_array_equal(a.columns[key], b.columns[key], err_msg=key)
    for key in alone.columns:
        np.testing.assert_array_equal(alone.columns[key], native[1].columns[key], err_msg=key)


@C_BUILD
def test_a_plant_falls_back_to_python_where_c_cannot_follow():
    model = anat5()
    rk4 = copy.deepcopy(model)
    rk4.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    with Plant(rk4, [_spec("actuator", "bias", "abrupt")], NOISY) as plant:
        assert not plant.native_capable and not plant._native_live  # 4 calls per step
    previous = mujoco.get_mjcb_sensor()
    mujoco.set_mjcb_sensor(lambda m, d, stage: None)  # someone else's Python callback
    try:
        with Plant(model, [], NOISY) as plant:
            assert plant.native_capable and not plant._native_live
    finally:
        mujoco.set_mjcb_sensor(previous)


def test_anat_mj_native_0_turns_the_c_hooks_off(monkeypatch):
    monkeypatch.setenv("ANAT_MJ_NATIVE", "0")
    assert native_status() == "python: ANAT_MJ_NATIVE=0"
    with Plant(anat5(), [], NOISY) as plant:
        assert not plant.native_capable


def test_without_a_compiler_plants_run_in_python_and_anat_mj_run_says_so(
    monkeypatch, tmp_path, capsys
):
    """CC=false and an empty cache: no compiler, the reason names it, plants take the
    Python callbacks, and ``anat-mj run`` says so in one line on stderr."""
    from anat_mj.cli.main import main

    monkeypatch.setenv("CC", "false")
    monkeypatch.setenv("ANAT_MJ_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(compiled, "_loaded", {})  # this process's libraries, forgotten
    monkeypatch.setattr(compiled, "_compilers", {})
    monkeypatch.setattr(compiled, "_capture", {})
    cc, why = compiler()
    assert cc is None and why.startswith("no C compiler: $CC=false"), why
    assert native_status() == f"python: {why}"
    with pytest.raises(OSError, match="no C compiler"):
        mujoco_pointers(anat5(), mujoco.MjData(anat5()))
    with Plant(anat5(), [_spec("actuator", "bias", "abrupt")], NOISY) as plant:
        assert not plant.native_capable and not plant._native_live
        plant.reset(np.zeros(5))
        plant.step(np.zeros(5))
    text = (REPO / "scenarios" / "examples" / "fault_free.yaml").read_text()
    scenario = tmp_path / "short.yaml"
    scenario.write_text(text.replace("duration: 10.0", "duration: 0.3"))
    capsys.readouterr()
    assert main(["run", str(scenario), "--no-rerun", "--out", str(tmp_path / "run")]) == 0
    lines = [line for line in capsys.readouterr().err.splitlines() if "callbacks" in line]
    assert lines == [
        f"anat-mj: plant callbacks, nominal models and physics steps in Python ({why}): "
        "the same results as in C, slower"
    ]
    assert not (tmp_path / "cache").exists() or not any((tmp_path / "cache").iterdir())
