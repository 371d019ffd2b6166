"""The data dictionary covers every column a run or a sweep writes (docs/
data-dictionary.md), and the Parquet files carry each column's unit and meaning."""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq

import anat_mj
from anat_mj.record.dictionary import RESULTS, TIMESERIES, describe

ROOT = Path(__file__).resolve().parents[1]


def test_every_timeseries_column_has_an_entry_and_metadata(tmp_path):
    # two banks, a sensor and an actuator fault: every family of column at once
    r = anat_mj.run(ROOT / "scenarios" / "examples" / "mixed_faults.yaml",
                    overrides={"duration": 6.5})  # fmt: skip
    missing = [c for c in r.columns if describe(c) is None]
    assert not missing, missing
    schema = pq.read_schema(r.save(tmp_path / "run") / "timeseries.parquet")
    for name in schema.names:
        meta = schema.field(name).metadata
        assert meta[b"unit"] and meta[b"description"] == describe(name).meaning.encode()


def test_every_results_column_has_an_entry_and_metadata(tmp_path):
    result = anat_mj.sweep(ROOT / "scenarios" / "sweeps" / "ci_small.yaml", out=tmp_path, jobs=2)
    schema = pq.read_schema(result.out / "results.parquet")
    axes = ("faults[0].joint", "faults[0].magnitude", "seed")
    missing = [c for c in schema.names if describe(c, "results", axes) is None]
    assert not missing, missing
    assert schema.field("fault0.detection_delay").metadata[b"unit"] == b"s"
    assert schema.field("faults[0].joint").metadata[b"description"].startswith(b"each swept")


def test_the_docs_list_every_entry():
    text = (ROOT / "docs" / "data-dictionary.md").read_text(encoding="utf-8")
    for entry in (*TIMESERIES, *RESULTS):
        assert f"`{entry.pattern}`" in text, entry.pattern
