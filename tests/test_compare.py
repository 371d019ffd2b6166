"""The ch4 comparison's claim arithmetic, on run figures with known answers."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from anat_mj.analysis.compare import RunFigures, tabulate

THESIS = Path(__file__).resolve().parents[1] / "scenarios" / "thesis"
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


def test_momentum_rows_and_the_response_none_column_are_produced(tmp_path):
    # The ch4 files shortened: fault at 1.5 s, 2.5 s runs, metrics from 0.5 s.
    import yaml

    from anat_mj.analysis.compare import run_all

    paths = []
    for stem in (
        "ch4_ftc_pd_q3",
        "ch4_ftc_pd_free",
        "ch4_ftc_stw_sosm_ftc_q3",
        "ch4_ftc_stw_sosm_ftc_free",
        "ch4_ftc_stw_sosm_ftc_momentum_q3",
        "ch4_ftc_stw_sosm_ftc_momentum_free",
    ):
        doc = yaml.safe_load((THESIS / f"{stem}.yaml").read_text())
        doc.update(duration=2.5, output={"rerun": False, "settling_time": 0.5})
        for fault in doc.get("faults", []):
            fault["onset"] = 1.5
        path = tmp_path / f"{stem}.yaml"
        path.write_text(yaml.safe_dump(doc))
        paths.append(str(path))
    runs = run_all(sorted(paths), jobs=1, baseline=True)
    # PD states response: none (its own baseline): 6 runs + 4 reruns
    assert len(runs) == 10 and sum(r.baseline for r in runs) == 4
    assert {r.response for r in runs if r.controller == "pd"} == {"none"}
    text = tabulate(runs)
    assert "| RMSE post, response: none |" in text.splitlines()[0]
    rows = {line.split(" | ")[0]: line for line in text.splitlines() if "| q3 | ok |" in line}
    assert set(rows) == {"| pd", "| stw_sosm_ftc", "| stw_sosm_ftc, f̂ momentum"}
    # compensation "always" ignores the supervisor's accommodation: none = auto
    cells = rows["| stw_sosm_ftc, f̂ momentum"].split(" | ")
    assert cells[3] == "auto" and cells[5] == cells[6]
    assert "(b) f̂ momentum (≤ 2.0)" in text
