"""The ch4 comparison's claim arithmetic, on run figures with known answers."""

from __future__ import annotations

import numpy as np

from anat_mj.compare import RunFigures, tabulate

T = np.arange(0.0, 4.0, 0.01)


def figures(controller: str, case: str, err_after: float, chatter: float) -> RunFigures:
    onset = None if case == "free" else 2.0
    err = np.full((T.size, 2), 0.01)
    err[T >= 2.0, 1] = err_after
    tau = np.zeros((T.size, 2))
    tau[::2, 1] = chatter  # a square wave of amplitude chatter: index = chatter per tick
    return RunFigures("x.yaml", controller, case, onset, "ok", T, err, tau, ("q1", "q2"), 0.5)


def test_claims_and_active_passive_ratios():
    runs = [
        figures("pd", "free", 0.01, 0.0),
        figures("pd", "q2", 0.1, 0.0),  # degrades 10x: (c) holds
        figures("stw_sosm_ftc", "free", 0.01, 0.1),
        figures("stw_sosm_ftc", "q2", 0.03, 0.1),  # 3x: (b) fails
        figures("smc_ftc", "free", 0.01, 1.0),
        figures("smc_ftc", "q2", 0.01, 1.0),  # STW/SMC chattering 0.1: (a) holds
        figures("smc", "q2", 0.02, 1.0),
        figures("stw_sosm", "q2", 0.06, 0.1),
    ]
    text = tabulate(runs)
    claims = next(line for line in text.splitlines() if line.startswith("| q2 | 0.100"))
    assert "0.100 holds" in claims and "3.00 **fails**" in claims and "10.00 holds" in claims
    ratios = text.splitlines()[-1]
    assert ratios == "| q2 | 0.5 | 0.5 |"
