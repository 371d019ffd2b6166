"""The results of a sweep directory: a journal and the table made from it.

``results.jsonl`` is the journal: one JSON object per finished run, appended and
flushed as each run finishes (fsync'd at every table rewrite), so a crash of the
driver loses at most the runs in flight. A torn last line (the driver killed
mid-write) is ignored on reading. When a run id appears twice (``--retry-failed``),
the later row wins.

``results.parquet`` is rewritten from the journal, atomically (a temporary file
renamed over the old one), when the first row comes, then every ``flush_every``
seconds and at the end: readers never see a half-written table. The early first
rewrite puts a table there to read from the first finished run on, and it moves the
slowest rewrite (pyarrow loads pandas on its first conversion, about 0.3 s) to while
the workers run rather than after the last of them. Rows are in expansion order,
whatever the order in which runs finished, so the table does not depend on the worker
count.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from anat_mj.record.dictionary import field_metadata

__all__ = [
    "ResultsStore",
    "read_journal",
    "read_manifest",
    "read_results",
    "rows_to_table",
    "write_manifest",
    "write_table_atomic",
    "write_text_atomic",
]

JOURNAL = "results.jsonl"
TABLE = "results.parquet"
MANIFEST = "sweep.json"


def read_journal(path: Path) -> dict[str, dict[str, Any]]:
    """Rows by run id (later rows win); a torn or corrupt line is skipped."""
    rows: dict[str, dict[str, Any]] = {}
    if not path.exists():
        return rows
    with path.open("rb") as handle:
        for line in handle:
            try:
                row = json.loads(line)
            except (ValueError, UnicodeDecodeError):
                continue
            if isinstance(row, dict) and "run_id" in row:
                rows.pop(row["run_id"], None)
                rows[row["run_id"]] = row
    return rows


def _ends_with_newline(path: Path) -> bool:
    with path.open("rb") as handle:
        handle.seek(-1, os.SEEK_END)
        return handle.read(1) == b"\n"


def _column(values: list[Any]) -> pa.Array:
    lists = [v for v in values if isinstance(v, list)]
    if lists and len(lists) == sum(v is not None for v in values):
        flat = {type(x) for v in lists for x in v}
        if flat <= {str} or flat <= {int, float} or flat <= {bool} or not flat:
            try:  # a Parquet list column (residuals_fired, residuals)
                return pa.array(values)
            except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError, OverflowError):
                pass
    if any(isinstance(v, list | dict) for v in values):
        values = [None if v is None else json.dumps(v, sort_keys=True) for v in values]
    try:
        return pa.array(values)
    except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError, OverflowError):
        return pa.array([None if v is None else str(v) for v in values], pa.string())


def rows_to_table(rows: Sequence[dict[str, Any]], first: Sequence[str] = ()) -> pa.Table:
    """One column per key seen in any row (missing → null); ``first`` leads (the run
    id, the swept axes, …). Each field carries its data-dictionary ``unit`` and
    ``description`` (docs/data-dictionary.md) as metadata."""
    names = [n for n in first if any(n in r for r in rows)]
    rest = sorted({k for r in rows for k in r} - set(names))
    arrays = {n: _column([r.get(n) for r in rows]) for n in [*names, *rest]}
    axes = tuple(first)
    fields = [
        pa.field(n, a.type, metadata=field_metadata(n, "results", axes) or None)
        for n, a in arrays.items()
    ]
    return pa.table(arrays, schema=pa.schema(fields))


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to a temporary sibling, then rename it over ``path`` (a reader
    never sees half a file)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def write_table_atomic(table: pa.Table, path: Path) -> None:
    """Write parquet to a temporary sibling, then rename it over ``path``."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    pq.write_table(table, tmp, compression="zstd")
    os.replace(tmp, path)


def read_results(sweep_dir: Path) -> list[dict[str, Any]]:
    """The rows of a sweep directory: results.parquet, else the journal."""
    table, journal = sweep_dir / TABLE, sweep_dir / JOURNAL
    if table.exists():
        return pq.read_table(table).to_pylist()
    return list(read_journal(journal).values())


class ResultsStore:
    """Appends finished rows to the journal and keeps results.parquet current.

    Args:
        out: The sweep directory.
        order: Run ids in expansion order (rows are sorted by it).
        first_columns: Columns that lead the table (run_id, the swept keys, ...).
        flush_every: Seconds between table rewrites.
    """

    def __init__(
        self, out: Path, order: Sequence[str], first_columns: Sequence[str], flush_every: float
    ) -> None:
        self.out = out
        self.rank = {rid: i for i, rid in enumerate(order)}
        self.first = list(first_columns)
        self.flush_every = flush_every
        self.rows = read_journal(out / JOURNAL)
        self._handle = (out / JOURNAL).open("a", encoding="utf-8")
        if self._handle.tell() and not _ends_with_newline(out / JOURNAL):
            self._handle.write("\n")  # end a torn last line, or the next row joins it
        self._last_flush = -math.inf  # the first row rewrites the table (see above)

    def finished_ids(self, retry_failed: bool = False) -> set[str]:
        """Run ids with a row (with ``retry_failed``, only those that succeeded)."""
        return {rid for rid, r in self.rows.items() if not retry_failed or r["status"] == "ok"}

    def append(self, row: dict[str, Any]) -> None:
        """Journal one finished row now; rewrite the table if it is due."""
        row = {  # NaN and ±inf: null in the journal and the table
            k: None if isinstance(v, float) and not math.isfinite(v) else v for k, v in row.items()
        }
        self._handle.write(json.dumps(row, allow_nan=False) + "\n")
        self._handle.flush()
        self.rows.pop(row["run_id"], None)
        self.rows[row["run_id"]] = row
        if time.monotonic() - self._last_flush >= self.flush_every:
            self.flush()

    def flush(self) -> None:
        """fsync the journal and rewrite results.parquet from every row."""
        self._handle.flush()
        os.fsync(self._handle.fileno())
        ordered = sorted(self.rows.values(), key=lambda r: self.rank.get(r["run_id"], 1 << 62))
        write_table_atomic(rows_to_table(ordered, self.first), self.out / TABLE)
        self._last_flush = time.monotonic()

    def close(self) -> None:
        """Final flush; the journal stays (it is what --resume reads)."""
        if not self._handle.closed:
            self.flush()
            self._handle.close()


def write_manifest(out: Path, manifest: dict[str, Any]) -> None:
    """sweep.json: the sweep's name, axes, default grouping and source."""
    write_text_atomic(out / MANIFEST, json.dumps(manifest, indent=2) + "\n")


def read_manifest(sweep_dir: Path) -> dict[str, Any]:
    path = sweep_dir / MANIFEST
    return json.loads(path.read_text()) if path.exists() else {}
