"""A finished run's columns as a rerun recording (``run.rrd``).

Everything temporal is sent with ``rr.send_columns`` on the ``sim_time`` timeline
(a duration, seconds of simulated time), one call per entity; nothing is logged per
tick. Entity paths (see docs/rerun.md):

- ``joints/<j>/position``: true, measured, reference, estimate [rad or m], one entity
  with one series per signal, so one panel shows them together;
- ``joints/<j>/torque``: commanded and applied [N·m or N];
- ``joints/<j>/fault/estimate`` (f̂) and ``joints/<j>/fault/injected/<fault>`` (β·magnitude);
- ``residuals/<r>/value`` and ``residuals/<r>/threshold``;
- ``faults/<fault>``: profile β of faults attached to no joint;
- ``events/{faults,alarms,decisions}``: TextLog;
- ``scenario/yaml``, ``scenario/faults``, ``run/summary``: TextDocument (static);
- ``world/...``: the arm, one entity per MJCF body (rerun_geometry), and the scene's
  obstacles (``world/group1/obstacle_*``);
- ``world/task/...`` and ``events/brakes``: a ``tool_path`` run's path, tool trace and
  brakes (rerun_task);
- recording properties ``run`` and ``metrics``.

Piecewise-constant series (thresholds, abrupt fault profiles) are sent at their change
rows only, drawn with step interpolation: the plot is the same, the file smaller.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import rerun as rr

from anat_mj.errors import AnatError
from anat_mj.record import rerun_events as ev
from anat_mj.record import rerun_geometry as geo
from anat_mj.record import rerun_task
from anat_mj.record.files import RECORDING
from anat_mj.record.rerun_blueprint import default_blueprint

__all__ = [
    "RecordingError",
    "joint_signals",
    "log_arm",
    "log_documents",
    "log_joint_signals",
    "log_properties",
    "log_residuals",
    "log_run",
    "send_series",
    "write_recording",
]

APPLICATION_ID = "anat-mj"
TIMELINE = "sim_time"
#: (column prefix, series name, colour, panel) of each joint's signals.
SIGNALS = (
    ("q", "true", (31, 119, 180), "position"),
    ("y", "measured", (150, 150, 150), "position"),
    ("qref", "reference", (44, 160, 44), "position"),
    ("qhat", "estimate", (214, 39, 40), "position"),
    ("tau_cmd", "τ_cmd", (31, 119, 180), "torque"),
    ("tau_act", "τ_act", (255, 127, 14), "torque"),
    ("fhat", "f̂", (214, 39, 40), "fault"),
)
#: A series with fewer change rows than this fraction of its rows is sent sparse.
SPARSE_FRACTION = 0.5


class RecordingError(AnatError, ValueError):
    """Columns that cannot be recorded (missing ``t``, unequal lengths)."""


def _joints(columns: Mapping[str, np.ndarray]) -> list[str]:
    return [k[2:] for k in columns if k.startswith("q.")]


def _residuals(columns: Mapping[str, np.ndarray]) -> list[str]:
    return [k.removeprefix("residual.") for k in columns if k.startswith("residual.")]


def _check(columns: Mapping[str, np.ndarray]) -> np.ndarray:
    if "t" not in columns:
        raise RecordingError(f"columns: expected a 't' column, got {sorted(columns)[:8]}")
    t = np.asarray(columns["t"], dtype=float)
    bad = {k: len(v) for k, v in columns.items() if len(v) != len(t)}
    if bad:
        raise RecordingError(f"columns: expected {len(t)} rows each, got {bad}")
    if len(t) == 0:
        raise RecordingError("columns: expected at least one row, got none")
    return t


def _series(rec, path: str, names, colours, step: bool = False) -> None:
    """Static series styling: names, colours and interpolation of an entity's series."""
    mode = "StepAfter" if step else "Linear"
    style = rr.SeriesLines(names=list(names), colors=list(colours), interpolation_mode=mode)
    rr.log(path, style, static=True, recording=rec)


def _send_block(rec, path: str, t: np.ndarray, names, colours, values) -> None:
    """Several dense series in one entity: one time column, one series per column."""
    _series(rec, path, names, colours)
    block = np.column_stack([np.asarray(v, float) for v in values])
    ev.send_timed(rec, path, t, rr.Scalars.columns(scalars=block))


def send_series(rec, path: str, t: np.ndarray, value: np.ndarray, name: str, colour) -> None:
    """One scalar series, sent at its change rows only if it is piecewise constant."""
    value = np.asarray(value, dtype=float)
    rows = ev.change_rows(value)
    sparse = len(rows) < SPARSE_FRACTION * len(value)
    _series(rec, path, [name], [colour], step=sparse)
    sent = rows if sparse else slice(None)
    ev.send_timed(rec, path, t[sent], rr.Scalars.columns(scalars=value[sent]))


def joint_signals(columns: Mapping[str, np.ndarray], joint: str) -> list[tuple[str, ...]]:
    """The (prefix, name, colour, panel) of each signal this joint has, in entity order."""
    return [sig for sig in SIGNALS if f"{sig[0]}.{joint}" in columns]


def log_joint_signals(rec, t, columns, faults: Sequence[Mapping[str, Any]]) -> None:
    """Per joint one entity ``joints/<j>/signals`` with every dense signal as a series
    (one time column for all of them); the injected faults at their change rows."""
    for j in _joints(columns):
        present = joint_signals(columns, j)
        names, colours = [s[1] for s in present], [s[2] for s in present]
        values = [columns[f"{s[0]}.{j}"] for s in present]
        _send_block(rec, f"joints/{j}/signals", t, names, colours, values)
    for fault in faults:
        beta = columns.get(f"fault.{fault['id']}")
        if beta is None:
            continue
        fid = rr.escape_entity_path_part(str(fault["id"]))
        joint = fault.get("joint")
        if joint and f"q.{joint}" in columns:
            injected = np.asarray(beta, float) * float(fault.get("magnitude") or 1.0)
            path = f"joints/{joint}/injected/{fid}"
            send_series(rec, path, t, injected, f"injected {fault['id']}", (0, 0, 0))
        else:
            send_series(rec, f"faults/{fid}", t, beta, f"{fault['id']} profile β", (0, 0, 0))


def log_residuals(rec, t, columns) -> dict[str, str]:
    """All residuals in one entity ``residuals/values`` (one series each); each threshold
    at ``residuals/<r>/threshold`` at its change rows, or, if it varies at most rows, in
    ``residuals/thresholds`` with the others like it.

    Returns:
        Residual name → where its threshold is: ``"sparse"``, ``"dense"`` or ``"none"``.
    """
    names = _residuals(columns)
    if not names:
        return {}
    values = [columns[f"residual.{r}"] for r in names]
    _send_block(rec, "residuals/values", t, names, [(31, 119, 180)] * len(names), values)
    where, dense = {}, []
    for r in names:
        thr = columns.get(f"threshold.{r}")
        if thr is None:
            where[r] = "none"
        elif len(ev.change_rows(thr)) < SPARSE_FRACTION * len(thr):
            path = f"residuals/{rr.escape_entity_path_part(r)}/threshold"
            send_series(rec, path, t, thr, "threshold", (214, 39, 40))
            where[r] = "sparse"
        else:
            dense.append(r)
            where[r] = "dense"
    if dense:
        names = [f"threshold {r}" for r in dense]
        values = [columns[f"threshold.{r}"] for r in dense]
        _send_block(rec, "residuals/thresholds", t, names, [(214, 39, 40)] * len(dense), values)
    return where


def _markdown_faults(faults: Sequence[Mapping[str, Any]]) -> str:
    keys = ["id", "target", "joint", "type", "magnitude", "onset", "end", "profile"]
    lines = ["| " + " | ".join(keys) + " |", "|" + " --- |" * len(keys)]
    lines += ["| " + " | ".join(str(f.get(k, "")) for k in keys) + " |" for f in faults]
    return "# Injected faults\n\n" + ("\n".join(lines) if faults else "No faults.")


def log_documents(rec, summary: Mapping[str, Any], scenario_yaml: str) -> None:
    """The scenario YAML, the fault list and the summary, as static documents."""
    body = json.dumps(summary, indent=2, default=str)
    for path, text in (
        ("scenario/yaml", f"```yaml\n{scenario_yaml}\n```"),
        ("scenario/faults", _markdown_faults(summary.get("faults") or [])),
        ("run/summary", f"```json\n{body}\n```"),
    ):
        doc = rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN)
        rr.log(path, doc, static=True, recording=rec)


def _scalar(v: Any) -> Any:
    return v if isinstance(v, (bool, int, float, str)) else json.dumps(v, default=str)


def log_properties(rec: rr.RecordingStream, summary: Mapping[str, Any], name: str) -> None:
    """Recording name and the ``run`` / ``metrics`` recording properties."""
    rec.send_recording_name(name)
    keys = ("scenario", "seed", "status", "sim_time", "steps", "wall_time", "realtime_factor")
    run = {k: _scalar(summary[k]) for k in keys if summary.get(k) is not None}
    run["false_alarms"] = _scalar(summary.get("false_alarms", 0))
    rec.send_property("run", rr.AnyValues(**run))
    flat = {
        f"{fid}.{k}": _scalar(v)
        for fid, m in (summary.get("metrics") or {}).items()
        for k, v in m.items()
        if v is not None
    }
    if flat:
        rec.send_property("metrics", rr.AnyValues(**flat))


def _pose_rows(t: np.ndarray, rate_hz: float) -> np.ndarray:
    """Rows at ``rate_hz`` [Hz] of simulated time, always including the last row."""
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    stride = max(1, round(1.0 / (rate_hz * dt)))
    return np.unique(np.concatenate([np.arange(0, len(t), stride), [len(t) - 1]]))


def log_arm(rec, model: mujoco.MjModel, t, columns, summary, body_rate_hz: float) -> None:
    """The arm: static geometry, body transforms at ``body_rate_hz``, module colours."""
    geoms = geo.log_geometry(model, rec)
    q = {j: np.asarray(columns[f"q.{j}"], float) for j in _joints(columns)}
    q = {j: v for j, v in q.items() if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) >= 0}
    rows = _pose_rows(t, body_rate_hz)
    geo.log_body_transforms(model, rec, t, q, rows)
    faults, detections = summary.get("faults") or [], summary.get("detections") or []
    states = ev.module_states(model, t, columns, faults, detections, summary.get("brakes"))
    ev.log_module_colours(rec, t, geoms, states)
    rerun_task.log_task(rec, t, columns, summary, rows)


def log_run(
    rec: rr.RecordingStream,
    model: mujoco.MjModel,
    columns: Mapping[str, np.ndarray],
    summary: Mapping[str, Any],
    scenario_yaml: str,
    body_rate_hz: float = 50.0,
    recording_name: str | None = None,
) -> None:
    """Log a finished run into ``rec`` (a file sink, or the notebook viewer's stream):
    everything :func:`write_recording` puts in run.rrd."""
    t = _check(columns)
    name = recording_name or f"{summary.get('scenario', 'run')} seed {summary.get('seed', '?')}"
    faults = summary.get("faults") or []
    log_properties(rec, summary, name)
    log_documents(rec, summary, scenario_yaml)
    log_joint_signals(rec, t, columns, faults)
    thresholds = log_residuals(rec, t, columns)
    layout = {j: [s[3] for s in joint_signals(columns, j)] for j in _joints(columns)}
    rec.send_blueprint(default_blueprint(layout, thresholds), make_active=True)
    ev.log_fault_events(rec, t, columns, faults)
    ev.log_alarm_events(rec, t, columns, _residuals(columns))
    detections, responses = summary.get("detections") or [], summary.get("responses") or []
    ev.log_decisions(rec, detections, summary.get("status", "?"), t[-1], responses)
    log_arm(rec, model, t, columns, summary, body_rate_hz)


def write_recording(
    run_dir: Path,
    model: mujoco.MjModel,
    columns: Mapping[str, np.ndarray],
    summary: Mapping[str, Any],
    scenario_yaml: str,
    *,
    body_rate_hz: float = 50.0,
    recording_name: str | None = None,
) -> Path:
    """Write ``run_dir/run.rrd`` from a finished run's columns.

    Args:
        run_dir: The run directory (created if missing).
        model: The true model (geometry source).
        columns: Contract column name → 1-D array, one row per control tick.
        summary: The run's summary (DESIGN.md keys).
        scenario_yaml: The scenario file's text.
        body_rate_hz: Rate of the logged body transforms [Hz].
        recording_name: Shown in the viewer; default ``"<scenario> seed <seed>"``.

    Returns:
        The path of the written ``.rrd``.

    Raises:
        RecordingError: ``t`` missing or columns of unequal length.
    """
    _check(columns)
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    path = run_dir / RECORDING
    rec = rr.RecordingStream(APPLICATION_ID, send_properties=True)
    try:
        rec.save(path)
        log_run(rec, model, columns, summary, scenario_yaml, body_rate_hz, recording_name)
        rec.flush()
    finally:
        rec.disconnect()
    return path
