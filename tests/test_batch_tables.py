"""The C tables of a lockstep batch (anat_mj.loop.stacked: copies, references,
physics) against their Python originals: row copies land in their own world's row and
nowhere else, a gather follows an input whose arrays change, the sine samples are
``_Sines._sample_one``'s bits, and bad tables are refused with what was received.
The libraries must build on this machine (CI has cc)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from anat_mj.loop.reference import _Sines
from anat_mj.loop.stacked.copies import (
    BoundRows,
    InputGather,
    RowCopies,
    RowCopy,
    RowSelects,
    input_arrays,
)
from anat_mj.loop.stacked.references import Presampled, StackedReferences
from anat_mj.loop.stages import ControlInput, ReferenceSample


def test_row_copies_write_row_k_of_live_worlds_only():
    rng = np.random.default_rng(0)
    sources = [rng.standard_normal(5) for _ in range(3)]
    flags = [np.array([True, False, True]), np.array([False, False, True])]
    rows = [np.zeros((4, 5)) for _ in range(3)]
    alarms = [np.zeros((4, 3), bool) for _ in range(3)]
    live = np.array([True, False, True])
    table = RowCopies(
        [RowCopy(s, r, w) for w, (s, r) in enumerate(zip(sources, rows, strict=True))]
        + [RowCopy(flags[0], alarms[0], 0), RowCopy(flags[1], alarms[2], 2)],
        live,
    )
    table(2)
    for w in range(3):
        expected = np.zeros((4, 5))
        if live[w]:
            expected[2] = sources[w]
        np.testing.assert_array_equal(rows[w], expected)
    np.testing.assert_array_equal(alarms[0][2], flags[0])
    np.testing.assert_array_equal(alarms[2][2], flags[1])
    assert not alarms[1].any() and not alarms[0][[0, 1, 3]].any()
    sources[0][:] = 7.0  # read at every call, in place
    live[1] = True
    table(3)
    np.testing.assert_array_equal(rows[0][3], np.full(5, 7.0))
    np.testing.assert_array_equal(rows[1][3], sources[1])


def test_a_copy_into_one_array_ignores_the_row():
    src, dst = np.arange(4.0), np.zeros(4)
    RowCopies([RowCopy(src, dst, 0, rows=False)], np.ones(1, bool))(5)
    np.testing.assert_array_equal(dst, src)


@pytest.mark.parametrize(
    ("copy", "message"),
    [
        (RowCopy(np.zeros(5, np.float32), np.zeros((3, 5)), 0), "float64 source of 5 values"),
        (RowCopy(np.zeros(4), np.zeros((3, 5)), 0), "got float64 \\(4,\\)"),
        (RowCopy(np.zeros(10)[::2], np.zeros((3, 5)), 0), "contiguous float64 source"),
        (RowCopy(np.zeros(3), np.zeros((3, 5))[:, ::2], 0), "row is not contiguous"),
        (RowCopy(np.zeros(5), np.zeros((3, 5)), 4), "world 4 outside 0..1"),
    ],
)
def test_a_bad_copy_is_refused_with_what_was_received(copy, message):
    with pytest.raises(ValueError, match=message):
        RowCopies([copy], np.ones(2, bool))


def _input(n: int, rng) -> ControlInput:
    ref = ReferenceSample(*(rng.standard_normal(n) for _ in range(3)))
    return ControlInput(
        t=0.0,
        q=rng.standard_normal(n),
        qd=rng.standard_normal(n),
        fhat=rng.standard_normal(n),
        reference=ref,
        sensor_ok=np.ones(n, bool),
        accommodate=rng.random(n) > 0.5,
    )


def test_the_input_gather_follows_arrays_that_change():
    """A hold feeds its own velocity array for a while: the gather rebuilds its table
    and copies what the inputs hold now, then follows them back."""
    rng = np.random.default_rng(1)
    W, n = 3, 5
    stacks = [np.zeros((W, n)) for _ in range(6)] + [np.zeros((W, n), bool)]
    live = np.ones(W, bool)
    gather = InputGather(stacks, live)
    inputs = [_input(n, rng) for _ in range(W)]

    def check(us):
        for w, u in enumerate(us):
            if u is None:
                continue
            for stack, a in zip(stacks, input_arrays(u), strict=True):
                np.testing.assert_array_equal(stack[w], a)

    gather.run(inputs)
    check(inputs)
    own = inputs[1].qd
    inputs[1].qd = rng.standard_normal(n)  # another array object
    inputs[0].q[:] = 3.0  # the same object, new values
    gather.run(inputs)
    check(inputs)
    inputs[1].qd = own
    gather.run(inputs)
    check(inputs)
    before = stacks[0][2].copy()
    live[2] = False
    inputs[2].q[:] = -1.0
    gather.run([inputs[0], inputs[1], None])  # an ended world keeps its row
    np.testing.assert_array_equal(stacks[0][2], before)


class _Loop:
    """What StackedReferences reads of a loop."""

    def __init__(self, trajectory, period: float, n: int) -> None:
        self.trajectory, self.period = trajectory, period
        self.ref = ReferenceSample(np.zeros(n), np.zeros(n), np.zeros(n))


def test_sine_references_sampled_in_c_are_the_python_samples():
    """Per-world amplitudes, frequencies, phases and offsets, a joint with zero
    amplitude (its offset, at rest) and one with zero amplitude at offset −0.0 (the
    general formula), over ticks that reach 600 s: the same bits as
    ``_Sines._sample_one``. A two-component reference is left to its own loop."""
    rng = np.random.default_rng(2)
    n, loops, python = 5, [], []
    for w in range(4):
        amp = rng.uniform(-0.4, 0.4, (1, n))
        offset = rng.uniform(-1, 1, n)
        amp[0, 1] = 0.0
        if w == 2:
            amp[0, 3], offset[3] = 0.0, -0.0
        omega = np.full((1, n), 2 * math.pi * rng.uniform(0.05, 2.0))
        phase = rng.uniform(0, 2 * math.pi, (1, n))
        python.append(_Sines(offset, amp, omega, phase))
        loops.append(_Loop(_Sines(offset, amp, omega, phase), 1e-3 * (1 + w % 2), n))
    two = _Sines(np.zeros(n), rng.uniform(0.1, 0.2, (2, n)), np.ones((2, n)), np.zeros((2, n)))
    loops.append(_Loop(two, 1e-3, n))
    live = np.ones(len(loops), bool)
    refs = StackedReferences(loops, live)
    assert all(isinstance(loop.trajectory, Presampled) for loop in loops[:4])
    assert loops[4].trajectory is two
    want = ReferenceSample(np.zeros(n), np.zeros(n), np.zeros(n))
    for k in [0, 1, 2, 777, 123_457, 600_000]:
        refs.sample(k)
        for loop, trajectory in zip(loops, python, strict=False):
            trajectory._sample_one(k * loop.period, want)
            for name in ("q", "qd", "qdd"):
                got, exp = getattr(loop.ref, name), getattr(want, name)
                assert got.tobytes() == exp.tobytes(), (k, name)
        assert not loops[4].ref.q.any()  # not written by the table


def test_an_ended_world_keeps_its_last_reference():
    n = 5
    sine = (np.zeros(n), np.full((1, n), 0.3), np.ones((1, n)), np.zeros((1, n)))
    loops = [_Loop(_Sines(*sine), 1e-3, n) for _ in range(2)]
    live = np.ones(2, bool)
    refs = StackedReferences(loops, live)
    refs.sample(100)
    kept = loops[1].ref.q.copy()
    live[1] = False
    refs.sample(200)
    np.testing.assert_array_equal(loops[1].ref.q, kept)
    assert not np.array_equal(loops[0].ref.q, kept)


def test_bound_rows_copy_the_bound_lists_in_c_and_any_other_by_numpy():
    rng = np.random.default_rng(3)
    Y, tau = np.zeros((3, 5)), np.zeros((3, 5))
    active = np.array([True, True, False])
    rows = BoundRows([Y, tau], active)
    ys, taus = (
        [rng.standard_normal(5) for _ in range(3)],
        [rng.standard_normal(5) for _ in range(3)],
    )
    rows.bind(ys, taus)
    assert rows._bound is not None  # the C table
    rows(ys, taus)
    np.testing.assert_array_equal(Y[:2], np.stack(ys[:2]))
    np.testing.assert_array_equal(tau[:2], np.stack(taus[:2]))
    assert not Y[2].any() and not tau[2].any()  # inactive
    other = [a + 1.0 for a in ys]  # another list: copied by numpy, the same rows
    rows(other, taus)
    np.testing.assert_array_equal(Y[:2], np.stack(other[:2]))
    assert not Y[2].any()


def test_row_selects_write_what_the_two_copies_write():
    """``where(ok, a, b)``, bit for bit (a NaN and a −0.0 included), for live worlds
    only; a mask of the wrong dtype is refused."""
    rng = np.random.default_rng(4)
    n, rows, want = 5, [], []
    live = np.array([True, False, True])
    for w in range(3):
        ok = rng.random(n) > 0.5
        a, b = rng.standard_normal(n), rng.standard_normal(n)
        a[0], b[1] = np.nan, -0.0
        out = np.full(n, 9.0)
        expected = out.copy()
        if live[w]:
            np.copyto(expected, b)
            np.copyto(expected, a, where=ok)
        rows.append((ok, a, b, out, w))
        want.append(expected)
    RowSelects(rows, live)()
    for (_, _, _, out, _), expected in zip(rows, want, strict=True):
        assert out.tobytes() == expected.tobytes()
    with pytest.raises(ValueError, match="expected \\(5,\\) contiguous bool, got float64"):
        RowSelects([(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), 0)], live)


def test_a_ring_copy_writes_row_k_modulo_the_rows():
    src, ring = np.zeros(3), np.zeros((4, 3))
    table = RowCopies([RowCopy(src, ring, 0, ring=True)], np.ones(1, bool))
    for k in range(10):
        src[:] = k
        table(k)
    np.testing.assert_array_equal(ring[:, 0], [8.0, 9.0, 6.0, 7.0])  # rows 8, 9 wrapped


def test_the_stacked_matmul_is_each_worlds_dot():
    """StackedSliding computes M(q) (q̈_d − λė − v) for every world in one
    ``np.matmul``, where a run alone calls ``np.dot``: both call BLAS's dgemv per
    world, so the products are the same bits (this guards that premise)."""
    rng = np.random.default_rng(5)
    for _ in range(200):
        W = int(rng.integers(2, 40))
        M = rng.standard_normal((W, 5, 5)) * 10 ** rng.uniform(-4, 4, (W, 1, 1))
        a = rng.standard_normal((W, 5)) * 10 ** rng.uniform(-4, 4, (W, 1))
        one, stacked = np.empty((W, 5)), np.empty((W, 5))
        for w in range(W):
            np.dot(M[w], a[w], out=one[w])
        np.matmul(M, a[:, :, None], out=stacked[:, :, None])
        assert one.tobytes() == stacked.tobytes()


def test_worlds_stepped_in_c_beside_a_world_with_substeps_equal_their_runs():
    """One control period, two ways: a world with two physics substeps per tick is
    stepped by its own Plant.step (its hooks' inputs change between substeps), beside
    worlds stepped in the C call; every world equals its run alone."""
    from pathlib import Path

    from anat_mj.config.scenario import read_yaml
    from anat_mj.loop.batch import run_batch
    from anat_mj.loop.runner import run_scenario
    from anat_mj.loop.stacked.physics import StackedPhysics
    from anat_mj.loop.validate import parse_scenario

    path = Path(__file__).resolve().parent.parent / "scenarios/thesis/ch4_ftc_stw_sosm_ftc_q3.yaml"
    data = read_yaml(path)
    data["duration"], data["faults"][0]["onset"] = 1.2, 0.6
    one = parse_scenario(data, path.name, base_dir=path.parent)
    data = read_yaml(path)
    data["duration"], data["faults"][0]["onset"] = 1.2, 0.6
    data["timestep"], data["control_period"] = 0.0005, 0.001
    two = parse_scenario(data, path.name, base_dir=path.parent)
    seen = []
    original = StackedPhysics.__init__

    def spy(self, *args, **kwargs):
        original(self, *args, **kwargs)
        seen.append(self.native.tolist())

    StackedPhysics.__init__ = spy
    try:
        batch = run_batch([one, two, one], [0, 1, 2])
    finally:
        StackedPhysics.__init__ = original
    assert seen == [[True, False, True]]
    for result, scenario, seed in zip(batch, [one, two, one], [0, 1, 2], strict=True):
        solo = run_scenario(scenario, seed)
        assert result.columns.keys() == solo.columns.keys()
        for key, column in solo.columns.items():
            np.testing.assert_array_equal(result.columns[key], column, err_msg=key)


def test_encoder_rows_written_for_many_worlds_equal_each_worlds_own():
    """Worlds whose sensor hook reads only the encoder row and the step (no sensor
    fault, no bias walk) get them from one table; beside them a world with a sensor
    fault and one with a bias walk prepare their own. Over 2.2 s (two noise-block
    refills) every world equals its run alone, and each encoder ends where its run
    alone leaves it (row, step, noise block)."""
    from pathlib import Path

    from anat_mj.config.scenario import read_yaml
    from anat_mj.loop.batch import run_batch
    from anat_mj.loop.runner import run_scenario
    from anat_mj.loop.stacked import physics
    from anat_mj.loop.validate import parse_scenario
    from anat_mj.plant.encoders import Encoders
    from anat_mj.plant.native import NativeWorld

    path = Path(__file__).resolve().parent.parent / "scenarios/thesis/ch4_ftc_stw_sosm_ftc_q3.yaml"

    def scenario(extra_faults=(), **changes):
        data = read_yaml(path)
        data["duration"], data["faults"][0]["onset"] = 2.2, 1.1
        data["faults"] += list(extra_faults)
        data.update(changes)
        return parse_scenario(data, path.name, base_dir=path.parent)

    plain = scenario()
    sensor = {"target": "sensor", "joint": "q2", "type": "bias", "magnitude": 0.01, "onset": 0.7}
    faulted = scenario([sensor])
    walking = scenario(sensors={"bias_walk_std": 1e-4})
    scenarios, seeds = [plain, faulted, walking, plain], [0, 1, 2, 3]
    tables, made = [], []
    original_rows, original_enc = physics._EncoderRows.__init__, Encoders.__init__

    def rows_spy(self, *args, **kwargs):
        original_rows(self, *args, **kwargs)
        tables.append(self.on.tolist())

    original_native = NativeWorld.__init__

    def enc_spy(self, *args, **kwargs):
        original_enc(self, *args, **kwargs)
        made.append(self)

    def native_spy(self, *args, **kwargs):
        original_native(self, *args, **kwargs)
        made.append(self)

    physics._EncoderRows.__init__, Encoders.__init__ = rows_spy, enc_spy
    NativeWorld.__init__ = native_spy
    try:
        batch = run_batch(scenarios, seeds)
        in_batch = list(made)
        made.clear()
        solos = [run_scenario(s, seed) for s, seed in zip(scenarios, seeds, strict=True)]
    finally:
        physics._EncoderRows.__init__, Encoders.__init__ = original_rows, original_enc
        NativeWorld.__init__ = original_native
    assert tables == [[True, False, False, True]]
    # per plant, in world order: its encoder model, then its registration with the hooks
    assert len(in_batch) == len(made) == 8
    for mine, alone in zip(in_batch, made, strict=True):
        if isinstance(mine, NativeWorld):  # what the C hooks last read: row and step
            np.testing.assert_array_equal(mine.control, alone.control)
            continue
        assert (mine._row, mine._k) == (alone._row, alone._k)
        np.testing.assert_array_equal(mine.noise_block, alone.noise_block)
        assert mine._noise_row is mine._noise_rows[mine._row - 1]
    for result, solo in zip(batch, solos, strict=True):
        for key, column in solo.columns.items():
            np.testing.assert_array_equal(result.columns[key], column, err_msg=key)
