"""Discrete things in a run: fault activity, alarms, isolation decisions, module colours.

Everything here is derived from the finished columns and the summary, and sent with
``send_columns`` (one call per entity), on the ``sim_time`` timeline.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import mujoco
import numpy as np
import rerun as rr

from anat_mj.record.rerun_geometry import GeomEntity

__all__ = [
    "change_rows",
    "edges",
    "log_alarm_events",
    "log_decisions",
    "log_fault_events",
    "log_module_colours",
    "module_states",
    "send_log",
    "send_timed",
]

#: Module colours [RGBA, 0-255]: fault active, fault isolated on this joint, joint braked.
ACTIVE_RGBA = np.array([255, 140, 0, 255], dtype=np.uint8)
ISOLATED_RGBA = np.array([220, 20, 60, 255], dtype=np.uint8)
BRAKED_RGBA = np.array([110, 40, 160, 255], dtype=np.uint8)


def edges(flag: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows where a boolean column rises and where it falls (row 0 counts as a rise)."""
    f = np.asarray(flag).astype(bool)
    prev = np.concatenate([[False], f[:-1]])
    return np.flatnonzero(f & ~prev), np.flatnonzero(~f & prev)


def change_rows(x: np.ndarray) -> np.ndarray:
    """Rows where a column differs from the previous row, plus the first and last row."""
    x = np.asarray(x)
    rows = np.flatnonzero(x[1:] != x[:-1]) + 1
    head = [0] if len(x) else []
    tail = [len(x) - 1] if len(x) > 1 and (not len(rows) or rows[-1] != len(x) - 1) else []
    return np.concatenate([head, rows, tail]).astype(np.int64)


def send_timed(rec: rr.RecordingStream, path: str, times: np.ndarray, columns: Any) -> None:
    """Send an entity's ``columns`` at ``times`` [s] on the ``sim_time`` timeline."""
    rr.send_columns(
        path, indexes=[rr.TimeColumn("sim_time", duration=times)], columns=columns, recording=rec
    )


def send_log(rec: rr.RecordingStream, path: str, rows: Sequence[tuple[float, str, str]]) -> None:
    """A TextLog entity from (time [s], text, level) rows, in time order."""
    if not rows:
        return
    times, text, level = zip(*sorted(rows, key=lambda row: row[0]), strict=True)
    send_timed(rec, path, np.array(times), rr.TextLog.columns(text=list(text), level=list(level)))


def _describe_fault(fault: Mapping[str, Any]) -> str:
    where = f" on {fault['joint']}" if fault.get("joint") else ""
    return (
        f"{fault.get('target', '?')} {fault.get('type', '?')}{where}, magnitude "
        f"{fault.get('magnitude', '?')}, {fault.get('profile', '?')} profile"
    )


def log_fault_events(rec, t: np.ndarray, columns, faults: Sequence[Mapping[str, Any]]) -> None:
    """``events/faults``: a line when each fault's profile becomes non-zero and zero again."""
    rows = []
    for fault in faults:
        beta = columns.get(f"fault.{fault['id']}")
        if beta is None:
            continue
        on, off = edges(np.asarray(beta) > 0)
        active = f"fault {fault['id']} active: {_describe_fault(fault)}"
        rows += [(t[i], active, "WARN") for i in on]
        rows += [(t[i], f"fault {fault['id']} inactive", "INFO") for i in off]
        rows += _trigger_rows(fault)
    send_log(rec, "events/faults", rows)


def _trigger_rows(fault: Mapping[str, Any]) -> list[tuple[float, str, str]]:
    """A line when a fault's start or stop trigger fired (summary ``trigger`` block)."""
    rows = []
    for edge, entry in (fault.get("trigger") or {}).items():
        if entry.get("fired_at") is None:
            continue
        when = fault.get("onset" if edge == "start" else "end")
        at = f"{edge} at t = {when:.6g} s"
        text = f"fault {fault['id']} {edge} trigger fired: {entry['when']} ({at})"
        rows.append((float(entry["fired_at"]), text, "WARN"))
    return rows


def log_alarm_events(rec, t: np.ndarray, columns, residuals: Sequence[str]) -> None:
    """``events/alarms``: a line at every rising and falling edge of every alarm column."""
    rows = []
    for r in residuals:
        alarm = columns.get(f"alarm.{r}")
        if alarm is None:
            continue
        on, off = edges(alarm)
        value, thr = columns[f"residual.{r}"], columns.get(f"threshold.{r}")
        for i in on:
            limit = "" if thr is None else f" > threshold {thr[i]:.4g}"
            rows.append((t[i], f"alarm {r}: residual {value[i]:.4g}{limit}", "WARN"))
        rows += [(t[i], f"alarm {r} cleared", "DEBUG") for i in off]
    send_log(rec, "events/alarms", rows)


def log_decisions(
    rec,
    detections: Sequence[Mapping[str, Any]],
    status: str,
    end: float,
    responses: Sequence[Mapping[str, Any]] = (),
) -> None:
    """``events/decisions``: every detection with its isolation, every response of the
    supervisor (what the loop did, or why it did nothing), and how the run ended."""
    rows = []
    for d in detections:
        iso = d.get("isolated")
        what = "not isolated" if not iso else f"isolated as {iso['target']} fault on {iso['joint']}"
        rows.append((float(d["time"]), f"detection by {d['residual']}: {what}", "ERROR"))
    for r in responses:
        level = "INFO" if str(r["action"]).startswith("none") else "WARN"
        text = f"response to {r['target']} {r['joint']} ({r.get('bank')}): {r['action']}"
        rows.append((float(r["time"]), text, level))
    level = "INFO" if status == "ok" else "CRITICAL"
    rows.append((end, f"run ended: status {status}", level))
    send_log(rec, "events/decisions", rows)


def module_states(
    model: mujoco.MjModel,
    t: np.ndarray,
    columns: Mapping[str, np.ndarray],
    faults: Sequence[Mapping[str, Any]],
    detections: Sequence[Mapping[str, Any]],
    brakes: Sequence[Mapping[str, Any]] | None = None,
) -> dict[int, np.ndarray]:
    """Per body whose joint is faulty, isolated or braked: 0 normal, 1 fault active,
    2 isolated, 3 braked (from the brake's time on; ``brakes``: the summary's)."""
    states: dict[int, np.ndarray] = {}

    def mark(joint: str | None, rows: np.ndarray, state: int) -> None:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint) if joint else -1
        if jid >= 0:
            body = int(model.jnt_bodyid[jid])
            states.setdefault(body, np.zeros(len(t), dtype=np.int8))[rows] = state

    for fault in faults:
        beta = columns.get(f"fault.{fault['id']}")
        if beta is not None:
            mark(fault.get("joint"), np.asarray(beta) > 0, 1)
    for d in detections:
        mark((d.get("isolated") or {}).get("joint"), t >= float(d["time"]), 2)
    for brake in brakes or []:
        mark(brake.get("joint"), t >= float(brake["time"]), 3)
    return states


def log_module_colours(
    rec: rr.RecordingStream, t: np.ndarray, geoms: Sequence[GeomEntity], states
) -> None:
    """Geom colours as temporal columns: the model colour at the start, and the state
    colour of a faulty module at every change of its state."""
    for geom in geoms:
        state = states.get(geom.body)
        if state is None:
            rows, palette_rows = np.array([0]), geom.rgba[None]
        else:
            rows = change_rows(state)
            palette = np.stack([geom.rgba, ACTIVE_RGBA, ISOLATED_RGBA, BRAKED_RGBA])
            palette_rows = palette[state[rows]]
        field = "albedo_factor" if geom.archetype is rr.Mesh3D else "colors"
        send_timed(rec, geom.path, t[rows], geom.archetype.columns(**{field: palette_rows}))
