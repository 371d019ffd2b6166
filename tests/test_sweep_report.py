"""The sweep report's plots (issue 14): intervals, units, n and undetected runs, the
normalised confusion matrix and the PNGs' resolution. Synthetic results tables, no
physics: a few seconds."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from PIL import Image

from anat_mj.sweeps import report
from anat_mj.sweeps.intervals import t_interval, wilson_interval
from anat_mj.sweeps.report import (
    confusion_fractions,
    magnitude_table,
    magnitude_unit,
    roc_table,
    threshold_unit,
    write_report,
)
from anat_mj.sweeps.summary import confusion_matrix

THRESHOLD = "fdi.detector.threshold"


def _row(run: int, observer: str, magnitude: float, detected: bool, **kw) -> dict:
    """One results row of a one-fault run, as results.jsonl holds it."""
    joint, target, kind = kw.get("joint", "q3"), kw.get("target", "sensor"), kw.get("type", "bias")
    isolated = kw.get("isolated", joint if detected else None)
    return {
        "run_id": f"{run:016x}",
        "status": kw.get("status", "ok"),
        "observer": observer,
        THRESHOLD: kw.get("threshold", 0.001),
        "false_alarm_rate": kw.get("far", 0.0),
        "false_alarms": int(kw.get("far", 0.0) > 0),
        "residuals": [f"{observer}.gos.q{i}" for i in (2, 3, 4)],
        "fault0.target": target,
        "fault0.joint": joint,
        "fault0.type": kind,
        "fault0.magnitude": magnitude,
        "fault0.detected": detected,
        "fault0.detection_delay": kw.get("delay", 0.02) if detected else None,
        "fault0.isolated_as.target": target if isolated else None,
        "fault0.isolated_as.joint": isolated,
        "fault0.isolation_correct": isolated == joint,
    }


@pytest.fixture
def rows() -> list[dict]:
    """hgo at 0.01 rad: 1 of 3 detected (one more run failed, not scored); at 0.02 rad:
    3 of 3 (delays 0.02, 0.03, 0.04 s). stw_tosmo at 0.01 rad: none of 2 detected.
    One run's fault on q2 is isolated as q3."""
    return [
        _row(1, "hgo", 0.01, True, delay=0.05, threshold=0.001, far=0.02),
        _row(2, "hgo", 0.01, False, threshold=0.001, far=0.04),
        _row(3, "hgo", 0.01, False, threshold=0.002, far=0.0),
        _row(4, "hgo", 0.01, False, status="error"),
        _row(5, "hgo", 0.02, True, delay=0.02, threshold=0.002),
        _row(6, "hgo", 0.02, True, delay=0.03, threshold=0.001, far=0.06),
        _row(7, "hgo", 0.02, True, delay=0.04, joint="q2", isolated="q3", threshold=0.002),
        _row(8, "stw_tosmo", 0.01, False, threshold=0.001),
        _row(9, "stw_tosmo", 0.01, False, threshold=0.002),
    ]


def test_wilson_interval_known_values():
    low, high = wilson_interval(8, 10)
    assert (round(low, 3), round(high, 3)) == (0.490, 0.943)
    z2 = 1.959963984540054**2
    assert wilson_interval(0, 10) == (0.0, pytest.approx(z2 / (10 + z2)))
    assert wilson_interval(10, 10) == (pytest.approx(10 / (10 + z2)), 1.0)
    low, high = wilson_interval(1, 1)
    assert round(low, 3) == 0.207 and high == 1.0  # never a zero-width interval
    with pytest.raises(ValueError):
        wilson_interval(3, 2)
    with pytest.raises(ValueError):
        wilson_interval(0, 0)


def test_t_interval_known_values():
    low, high = t_interval([1.0, 2.0, 3.0, 4.0, 5.0])
    half = 2.776445105 * math.sqrt(2.5) / math.sqrt(5)  # t(0.975, 4) · s / √n
    assert (low, high) == (pytest.approx(3 - half), pytest.approx(3 + half))
    assert t_interval([0.019, 0.019]) == (pytest.approx(0.019), pytest.approx(0.019))
    assert t_interval([0.02]) is None and t_interval([]) is None


def test_magnitude_table_keeps_undetected_runs(rows):
    table = {(r["observer"], r["magnitude"]): r for r in magnitude_table(rows)}
    weak = table[("hgo", 0.01)]
    assert (weak["faults"], weak["detected"], weak["undetected"]) == (3, 1, 2)  # error run out
    assert weak["detection_rate"] == pytest.approx(1 / 3)
    assert (weak["rate_ci_low"], weak["rate_ci_high"]) == pytest.approx(wilson_interval(1, 3))
    assert weak["delay_mean"] == pytest.approx(0.05)  # over the detected run only
    assert weak["delay_ci_low"] is None  # one detected run: no interval
    strong = table[("hgo", 0.02)]
    assert strong["delay_mean"] == pytest.approx(0.03)
    assert (strong["delay_ci_low"], strong["delay_ci_high"]) == pytest.approx(
        t_interval([0.02, 0.03, 0.04])
    )
    assert strong["joints"] == "q2,q3" and strong["unit"] == "rad"
    blind = table[("stw_tosmo", 0.01)]
    assert (blind["undetected"], blind["delay_mean"]) == (2, None)
    assert blind["rate_ci_low"] == 0.0 and blind["rate_ci_high"] > 0.5


def test_magnitude_units_follow_the_fault_menu():
    assert magnitude_unit("sensor", "bias", "q3") == "rad"
    assert magnitude_unit("sensor", "bias", "q1") == "m or rad"  # the lift, if the robot has one
    assert magnitude_unit("sensor", "bias", "q1", "m") == "m"  # fault0.joint_unit says which
    assert magnitude_unit("actuator", "bias", "q1", "m") == "N"
    assert magnitude_unit("actuator", "bias", "q1", "rad") == "N·m"  # anat3_planar
    assert magnitude_unit("actuator", "bias", "q3") == "N·m"
    assert magnitude_unit("sensor", "delay", "q2") == "s"
    assert magnitude_unit("component", "payload", None) == "kg"
    assert magnitude_unit("actuator", "loss_of_effectiveness", "q2") == "–"
    assert magnitude_unit("sensor", "stuck", "q2") == "unused"
    # Series are split by unit: N on the lift and N·m on a hinge never share an axis.
    rows = [_row(1, "x", 5.0, True, target="actuator", joint="q1")]
    rows += [_row(2, "x", 1.0, True, target="actuator", joint="q3")]
    assert {r["unit"] for r in magnitude_table(rows)} == {"N or N·m", "N·m"}
    assert threshold_unit(["hgo.gos.q2", "hgo.gos.q3"]) == "rad"
    assert threshold_unit(["momentum.tau3"]) == "N·m"
    assert threshold_unit(["hgo.gos.q1", "hgo.gos.q2"]) == "rad; m on a lift q1"
    assert threshold_unit(["custom.r1"]) == "residual's unit"


def test_confusion_matrix_is_row_normalised(rows):
    true, isolated, counts = confusion_matrix(rows)
    fractions = confusion_fractions(counts)
    assert np.allclose(fractions.sum(axis=1), 1.0)
    assert np.allclose(fractions * counts.sum(axis=1, keepdims=True), counts)
    q2 = true.index("sensor/q2")
    assert fractions[q2, isolated.index("sensor/q3")] == 1.0
    assert confusion_fractions(np.array([[0, 0], [1, 3]])).tolist() == [[0, 0], [0.25, 0.75]]


def test_roc_table_intervals(rows):
    table = {(r["observer"], r[THRESHOLD]): r for r in roc_table(rows, THRESHOLD)}
    hgo = table[("hgo", 0.001)]
    assert (hgo["runs"], hgo["faults"], hgo["detected"]) == (3, 3, 2)
    assert hgo["false_alarm_rate"] == pytest.approx(0.04)
    low, high = t_interval([0.02, 0.04, 0.06])
    assert hgo["far_ci_low"] == max(0.0, low) == 0.0 and hgo["far_ci_high"] == pytest.approx(high)


@pytest.fixture
def drawn(rows, tmp_path, monkeypatch):
    """write_report on the synthetic sweep; the text of every figure as it is saved."""
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    (sweep / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    axes = ["fdi.observer.type", "faults[0].magnitude", THRESHOLD]
    (sweep / "sweep.json").write_text(json.dumps({"name": "synthetic", "axes": axes}))
    figures: dict[str, dict] = {}
    save = report._save

    def spy(plt, fig, path, grid=()):
        figures[path.name] = {
            "suptitle": fig.get_suptitle(),
            "axes": [
                {
                    "title": ax.get_title(),
                    "xlabel": ax.get_xlabel(),
                    "ylabel": ax.get_ylabel(),
                    "texts": [t.get_text() for t in ax.texts],
                }
                for ax in fig.axes
            ],
        }
        save(plt, fig, path, grid)

    monkeypatch.setattr(report, "_save", spy)
    md = write_report(sweep)
    return md.parent, figures


def test_every_png_is_at_least_150_dpi_and_titled(drawn):
    out, figures = drawn
    assert set(figures) == {
        "detection_vs_magnitude.png",
        "confusion.png",
        "roc.png",
        "coverage.png",
    }
    for name, figure in figures.items():
        with Image.open(out / name) as image:
            dpi = image.info["dpi"]
            assert min(dpi) >= 149.5, (name, dpi)  # PNG stores dots per metre: 199.9996
            assert min(image.size) >= 4 * 150, (name, image.size)
        titles = [figure["suptitle"], *(a["title"] for a in figure["axes"])]
        assert any(t.strip() for t in titles), name
    with Image.open(out / "confusion.png") as image:
        assert image.size[0] >= 3 * 330 and image.size[1] >= 3 * 230  # was 330×230


def test_axis_labels_carry_units(drawn):
    _, figures = drawn
    labels = [
        label
        for figure in figures.values()
        for ax in figure["axes"]
        for label in (ax["xlabel"], ax["ylabel"])
        if label and "/ n" not in label  # count strips: n is the unit
    ]
    categorical = {"true fault (target/joint)", "isolated as (target/joint; none: never isolated)"}
    categorical |= {"component", "fault mode (fault type)"}  # coverage.png
    for label in labels:
        assert label in categorical or ("[" in label and "]" in label), label
    magnitude = figures["detection_vs_magnitude.png"]["axes"]
    assert "sensor bias magnitude [rad]" in {a["xlabel"] for a in magnitude}
    assert {a["ylabel"] for a in magnitude} >= {
        "detection rate\n[% of injected faults]",
        "detection delay [s]\n(mean over detected runs)",
    }
    roc = {a["xlabel"] for a in figures["roc.png"]["axes"]}
    assert f"detector threshold ({THRESHOLD}) [rad]" in roc
    assert "false alarm rate [% of fault-free ticks]" in roc


def test_delay_panel_counts_undetected_runs(drawn):
    _, figures = drawn
    axes = figures["detection_vs_magnitude.png"]["axes"]
    undetected = next(a for a in axes if a["ylabel"].startswith("not detected"))
    # hgo: 2 of 3 at 0.01, 0 of 3 at 0.02; stw_tosmo: 2 of 2 at 0.01 (no delay at all)
    assert sorted(undetected["texts"]) == ["0/3", "2/2", "2/3"]
    detected = next(a for a in axes if a["ylabel"].startswith("detected"))
    assert sorted(detected["texts"]) == ["0/2", "1/3", "3/3"]


def test_confusion_png_shows_fractions_and_counts(drawn):
    _, figures = drawn
    (ax, _colorbar) = figures["confusion.png"]["axes"]
    assert "row-normalised" in ax["title"]
    assert "1.00\n1/1" in ax["texts"]  # q2 isolated as q3
    assert "0.43\n3/7" in ax["texts"] and "0.57\n4/7" in ax["texts"]  # q3: 4 never isolated
