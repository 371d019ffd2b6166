"""Campaign coverage (issue 27): the matrix of anat-mj report, against the per-run rows.

The counts are recomputed here from results.parquet with pyarrow alone, not through
anat_mj.sweeps.summary or coverage, so that a bug there cannot cancel out.
"""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest
import yaml

from anat_mj.cli.sweep import main
from anat_mj.faults.spec import MENU
from anat_mj.sweeps.coverage import NO_REFERENCE, OTHER_WINDOW, coverage
from anat_mj.sweeps.spec import expand, load_sweep

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGN = ROOT / "scenarios" / "sweeps" / "campaign_anat5.yaml"
JOINTS = ["q1", "q2", "q3", "q4", "q5"]  # anat5


def _anat5_cells() -> set[tuple[str, str]]:
    """Every (component, mode) of anat5 that the fault menu allows, written out here."""
    cells = {(f"sensor/{j}", t) for j in JOINTS for t in MENU["sensor"]}
    cells |= {(f"actuator/{j}", t) for j in JOINTS for t in MENU["actuator"]}
    cells |= {(f"component/{j}", t) for j in JOINTS for t in ("friction", "frictionloss")}
    cells |= {(f"component/{j}", "locked") for j in JOINTS}
    return cells | {("component/tool", "payload")}


def _cell_of(fault: dict) -> tuple[str, str]:
    if fault["type"] == "payload":
        return ("component/tool", "payload")
    return (f"{fault['target']}/{fault['joint']}", fault["type"])


def test_campaign_expansion_covers_every_cell():
    """Each point of the campaign maps to one cell; together they are every applicable
    cell of anat5, once each, plus one fault-free point."""
    points, dropped = expand(load_sweep(CAMPAIGN))
    assert dropped == 0
    cells = [_cell_of(f) for p in points for f in p.scenario["faults"]]
    assert sorted(cells) == sorted(_anat5_cells())  # every cell, none twice
    assert [p.scenario["faults"] for p in points].count([]) == 1
    assert {p.seed for p in points} == {points[0].seed}
    # tolerated needs the fault-free RMSE window to be the post-fault one
    onsets = {f["onset"] for p in points for f in p.scenario["faults"]}
    assert onsets == {points[0].scenario["output"]["settling_time"]}


def _recount(sweep_dir: Path) -> dict[tuple[str, str], list[int]]:
    """[executed, detected, isolated, tolerated] per cell, from the parquet rows."""
    rows = pq.read_table(sweep_dir / "results.parquet").to_pylist()
    free = {r["seed"]: r for r in rows if r["fault0.id"] is None and r["status"] == "ok"}
    counts: dict[tuple[str, str], list[int]] = {}
    for r in rows:
        if r["status"] != "ok" or r["fault0.id"] is None:
            continue
        fault = {k: r[f"fault0.{k}"] for k in ("target", "joint", "type")}
        joints = JOINTS if fault["type"] == "payload" else [fault["joint"]]
        ref = free[r["seed"]]
        tolerated = all(
            r[f"tracking_rmse_post_fault.{j}"] <= 2.0 * ref[f"tracking_rmse.{j}"] for j in joints
        )
        c = counts.setdefault(_cell_of(fault), [0, 0, 0, 0])
        for i, hit in enumerate((True, r["fault0.detected"], r["fault0.isolation_correct"])):
            c[i] += bool(hit)
        c[3] += tolerated
    return counts


@pytest.fixture(scope="module")
def campaign(tmp_path_factory) -> Path:
    """The whole campaign, run (77 runs of 1.5 s: about 10 s on 2 cores), and reported."""
    out = tmp_path_factory.mktemp("campaign") / "out"
    assert main(["sweep", str(CAMPAIGN), "--out", str(out), "-j", "2", "--no-progress"]) == 0
    assert main(["report", str(out)]) == 0
    return out


@pytest.mark.slow
def test_campaign_report_has_every_cell_filled(campaign):
    block = json.loads((campaign / "report" / "report.json").read_text())["coverage"]
    assert block["not_executed"] == []
    executed = {
        (k, m) for k, row in block["cells"].items() for m, c in row.items() if c["state"] != "n/a"
    }
    assert executed == _anat5_cells()
    assert all(block["cells"][k][m]["state"] == "executed" for k, m in executed)
    md = (campaign / "report" / "report.md").read_text()
    assert "NOT EXECUTED (0 of the applicable cells):\n- none" in md
    assert (campaign / "report" / "coverage.png").stat().st_size > 10_000


@pytest.mark.slow
def test_campaign_counts_equal_the_rows(campaign):
    block = json.loads((campaign / "report" / "report.json").read_text())["coverage"]
    expected = _recount(campaign)
    got = {
        (k, m): [c["executed"], c["detected"], c["isolated"], c["tolerated"]]
        for k, row in block["cells"].items()
        for m, c in row.items()
        if c["state"] == "executed"
    }
    assert got == expected
    # every fault judged: the campaign's windows match
    assert all(
        c["judged"] == c["executed"] and not c["unjudged"]
        for row in block["cells"].values()
        for c in row.values()
        if c["state"] == "executed"
    )
    md = (campaign / "report" / "report.md").read_text()
    e, d, i, t = expected[("sensor/q3", "bias")]
    assert f"| sensor q3 | {e} / {d} / {i} / {t} |" in md


def test_a_missing_mode_is_listed_not_executed(tmp_path):
    """Two real runs: a sensor bias on q3 and the fault-free one. Every other applicable
    cell is NOT EXECUTED, in the JSON and in report.md; the rest are n/a."""
    campaign = yaml.safe_load(CAMPAIGN.read_text())
    campaign["base"] = str(CAMPAIGN.parent / campaign["base"])
    bias = [{"target": "sensor", "joint": "q3", "type": "bias", "magnitude": 0.05, "onset": 1.0}]
    campaign["grid"] = {"faults": [[], bias]}
    sweep_file = tmp_path / "tiny.yaml"
    sweep_file.write_text(yaml.safe_dump(campaign))
    out = tmp_path / "out"
    assert main(["sweep", str(sweep_file), "--out", str(out), "-j", "1", "--no-progress"]) == 0
    assert main(["report", str(out)]) == 0
    block = json.loads((out / "report" / "report.json").read_text())["coverage"]
    missing = {tuple(c) for c in block["not_executed"]}
    assert missing == _anat5_cells() - {("sensor/q3", "bias")}
    cell = block["cells"]["sensor/q3"]["bias"]
    assert cell["state"] == "executed" and cell["executed"] == 1
    assert block["cells"]["sensor/q3"]["float"] == {"state": "n/a"}
    assert block["cells"]["component/tool"]["friction"] == {"state": "n/a"}
    md = (out / "report" / "report.md").read_text()
    assert f"NOT EXECUTED ({len(missing)} of the applicable cells):" in md
    assert "- sensor q1: bias" in md and "- payload (tool): payload" in md
    assert "- sensor q3: bias" not in md
    row = next(line for line in md.splitlines() if line.startswith("| actuator q2 |"))
    assert row.count("NOT EXECUTED") == len(MENU["actuator"]) and row.count("n/a") == 9


def _row(run: str, seed: int, post: float | None, whole: float | None, **fault) -> dict:
    r = {"run_id": run, "status": "ok", "seed": seed}
    r["tracking_rmse.q2"] = whole
    r["tracking_rmse_post_fault.q2"] = post
    if fault:
        r.update({f"fault0.{k}": v for k, v in fault.items()})
        r.update({"fault0.id": "f", "fault0.detected": True, "fault0.isolation_correct": False})
    return r


def test_tolerated_is_at_most_twice_the_fault_free_rmse():
    """Post-fault RMSE exactly 2x the fault-free one is tolerated, a hair above is not;
    another window or no fault-free run on that seed leaves the fault unjudged."""
    act = {"target": "actuator", "joint": "q2", "type": "bias"}
    rows = [
        _row("free0", 0, None, 0.01),
        _row("at", 0, 0.02, 0.02, **act),
        _row("above", 0, 0.0200001, 0.0200001, **act),
        _row("window", 0, 0.01, 0.009, **act),  # settling_time != onset
        _row("orphan", 1, 0.01, 0.01, **act),  # no fault-free run on seed 1
    ]
    cell = coverage(rows, ["faults[0].magnitude", "seed"])["cells"]["actuator/q2"]["bias"]
    assert (cell["executed"], cell["detected"], cell["isolated"]) == (4, 4, 0)
    assert (cell["judged"], cell["tolerated"]) == (2, 1)
    assert cell["unjudged"] == {OTHER_WINDOW: 1, NO_REFERENCE: 1}
    assert cell["runs"] == ["at", "above", "window", "orphan"]
