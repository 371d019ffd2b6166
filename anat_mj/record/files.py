"""The run directory: timeseries.parquet and summary.json (contract, DESIGN.md).

A run directory is written whole or not at all: files go to a temporary sibling
directory that is renamed into place once complete.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from anat_mj.errors import AnatError
from anat_mj.record.dictionary import field_metadata

__all__ = [
    "RunDirectoryError",
    "read_timeseries",
    "write_run_directory",
    "write_summary",
    "write_timeseries",
]

TIMESERIES = "timeseries.parquet"
SUMMARY = "summary.json"
RECORDING = "run.rrd"


class RunDirectoryError(AnatError):
    """The output directory exists and is not an anat-mj run directory."""


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def write_timeseries(path: Path, columns: Mapping[str, np.ndarray]) -> None:
    """timeseries.parquet, each field with its ``unit`` and ``description`` from the
    data dictionary (docs/data-dictionary.md) in the schema's field metadata."""
    import pyarrow as pa  # here: a sweep worker that keeps no run never loads it
    import pyarrow.parquet as pq

    arrays = {name: pa.array(values) for name, values in columns.items()}
    schema = pa.schema(
        [pa.field(n, a.type, metadata=field_metadata(n) or None) for n, a in arrays.items()]
    )
    pq.write_table(pa.table(arrays, schema=schema), path, compression="zstd")


def write_summary(path: Path, summary: Mapping[str, Any]) -> None:
    path.write_text(json.dumps(_jsonable(summary), indent=2, allow_nan=False) + "\n")


def read_timeseries(path: Path) -> dict[str, np.ndarray]:
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    return {name: table.column(name).to_numpy() for name in table.column_names}


def write_run_directory(
    out: Path,
    columns: Mapping[str, np.ndarray],
    summary: Mapping[str, Any],
    extra: Callable[[Path], None] | None = None,
) -> Path:
    """Write a complete run directory at ``out``, atomically.

    Args:
        out: The run directory. An existing run directory (one holding
            summary.json) is replaced; any other existing non-empty path is refused.
        columns: The timeseries columns.
        summary: The summary mapping.
        extra: Called with the temporary directory to add more files (run.rrd).
    """
    out = Path(out)
    if out.exists() and (not out.is_dir() or (any(out.iterdir()) and not (out / SUMMARY).exists())):
        raise RunDirectoryError(
            f"{out}: exists and is not an anat-mj run directory; refusing to overwrite it"
        )
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    umask = os.umask(0)
    os.umask(umask)
    tmp.chmod(0o777 & ~umask)  # mkdtemp makes it private; a run directory is not
    try:
        write_timeseries(tmp / TIMESERIES, columns)
        write_summary(tmp / SUMMARY, summary)
        if extra is not None:
            extra(tmp)
        if out.exists():
            old = out.with_name(f".{out.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            out.rename(old)
            tmp.rename(out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out
