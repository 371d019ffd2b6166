"""Every fault type under every profile inside one lockstep batch of plants: each takes
its effect in its own world, against the same formulas as tests/test_faults.py, bit for
bit what it does alone, and a fault-free world among them stays fault-free."""

from __future__ import annotations

from contextlib import ExitStack

import numpy as np
from test_fault_helpers import CLEAN, Q0, Run, anat5, command, run
from test_faults import (
    CASES,
    STEPS,
    _check_actuator,
    _check_beta,
    _check_component,
    _check_sensor,
    _component_probe,
    _spec,
)

from anat_mj.plant import Plant
from anat_mj.plant.callbacks import batch_callbacks


def _lockstep(fault_lists, steps: int, probes) -> list[Run]:
    """Each fault list in its own plant (seeds 7, as tests/test_faults.py's run),
    every plant stepped once per tick, under one owner of the callbacks."""
    model = anat5()  # compiled before the callbacks are installed, as run_batch does
    with batch_callbacks("fault batch"), ExitStack() as stack:
        plants = [
            stack.enter_context(Plant(model, faults, CLEAN, rng=np.random.default_rng(7)))
            for faults in fault_lists
        ]
        n = plants[0].n
        cols = [
            {k: np.zeros((steps + 1, n)) for k in ("y", "q", "qd", "tau_cmd", "tau_act")}
            for _ in plants
        ]
        t = [np.zeros(steps + 1) for _ in plants]
        beta = [np.zeros((steps + 1, len(p.fault_ids))) for p in plants]
        extra: list[list] = [[] for _ in plants]

        def grab(w: int, i: int, y: np.ndarray) -> None:
            tr = plants[w].truth
            t[w][i], beta[w][i] = tr.t, tr.beta
            c = cols[w]
            c["y"][i], c["q"][i], c["qd"][i] = y, tr.q, tr.qd
            c["tau_cmd"][i], c["tau_act"][i] = tr.tau_cmd, tr.tau_act
            if probes[w] is not None:
                extra[w].append(probes[w](plants[w]))

        for w, plant in enumerate(plants):
            grab(w, 0, plant.reset(Q0[:n]))
        for k in range(steps):
            for w, plant in enumerate(plants):
                grab(w, k + 1, plant.step(command(k)[:n]))
    return [Run(t[w], beta=beta[w], extra=extra[w], **cols[w]) for w in range(len(plants))]


def test_every_fault_acts_in_its_own_world_of_a_batch():
    specs = [_spec(*case) for case in CASES]
    probes = [_component_probe(s) if s.target == "component" else None for s in specs]
    runs = _lockstep([[s] for s in specs] + [[]], STEPS, [*probes, None])
    free = runs[-1]
    np.testing.assert_array_equal(free.y, free.q)  # clean encoders, no fault
    np.testing.assert_array_equal(free.tau_act[1:], free.tau_cmd[1:])
    np.testing.assert_array_equal(free.q, run([], STEPS).q)
    for spec, probe, r in zip(specs, probes, runs, strict=False):
        _check_beta(spec, r.t, r.beta[:, 0])
        if spec.target == "sensor":
            _check_sensor(spec, r)
        elif spec.target == "actuator":
            _check_actuator(spec, r)
        else:
            _check_component(spec, r, anat5())
        alone = run([spec], STEPS, probe=_component_probe(spec) if probe else None)
        for name in ("y", "q", "qd", "tau_act", "beta"):
            np.testing.assert_array_equal(getattr(r, name), getattr(alone, name), err_msg=name)
