"""The task-space part of a ``tool_path`` run's recording.

- ``world/task/reference``: the tool path (``tool_ref``) as a 3D line strip (static);
- ``world/task/trace``: the true tool trace as line strips, one before the first brake
  and one after (static, coloured apart);
- ``world/task/tool``: the tool's position as a point, at the body-pose rate;
- ``events/brakes``: a TextLog entry at each brake the supervisor commanded.

The obstacles are geoms of the model, drawn with the arm (``world/group1/obstacle_*``);
the braked joint's module is coloured from its brake on (``rerun_events.BRAKED_RGBA``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import rerun as rr

from anat_mj.record import rerun_events as ev

__all__ = ["REFERENCE_RGBA", "TRACE_AFTER_BRAKE_RGBA", "TRACE_RGBA", "log_task"]

#: Colours [RGBA, 0-255] of the reference path and of the tool trace before / after a brake.
REFERENCE_RGBA = (44, 160, 44, 255)
TRACE_RGBA = (31, 119, 180, 255)
TRACE_AFTER_BRAKE_RGBA = (148, 103, 189, 255)
#: Line widths [m].
REFERENCE_RADIUS, TRACE_RADIUS = 0.0008, 0.0005
#: Largest number of vertices a drawn strip keeps (it is subsampled evenly).
MAX_VERTICES = 20_000


def _xyz(columns: Mapping[str, np.ndarray], prefix: str) -> np.ndarray:
    return np.stack([np.asarray(columns[f"{prefix}.{a}"], float) for a in "xyz"], axis=1)


def _thin(points: np.ndarray) -> np.ndarray:
    step = max(1, int(np.ceil(len(points) / MAX_VERTICES)))
    return np.concatenate([points[::step], points[-1:]]) if len(points) else points


def log_task(
    rec: rr.RecordingStream,
    t: np.ndarray,
    columns: Mapping[str, np.ndarray],
    summary: Mapping[str, Any],
    pose_rows: np.ndarray,
) -> None:
    """Log the path, the trace, the tool point and the brake events of a ``tool_path``
    run; does nothing for a run without ``tool.*`` columns.

    Args:
        rec: The recording.
        t: (T,) tick times [s].
        columns: The run's columns (``tool.x/y/z`` and ``tool_ref.x/y/z`` [m]).
        summary: The summary (its ``brakes`` list).
        pose_rows: Row indices at which the arm's poses are logged.
    """
    if "tool.x" not in columns:
        return
    tool, ref = _xyz(columns, "tool"), _xyz(columns, "tool_ref")
    reference = rr.LineStrips3D([_thin(ref)], radii=REFERENCE_RADIUS, colors=[REFERENCE_RGBA])
    rr.log("world/task/reference", reference, static=True, recording=rec)
    brakes = list(summary.get("brakes") or [])
    split = int(np.searchsorted(t, brakes[0]["time"])) if brakes else len(t)
    strips = [_thin(tool[: split + 1])]
    colours = [TRACE_RGBA]
    if split < len(t) - 1:
        strips.append(_thin(tool[split:]))
        colours.append(TRACE_AFTER_BRAKE_RGBA)
    trace = rr.LineStrips3D(strips, radii=TRACE_RADIUS, colors=colours)
    rr.log("world/task/trace", trace, static=True, recording=rec)
    tool_now = rr.Points3D.columns(positions=tool[pose_rows])
    ev.send_timed(rec, "world/task/tool", t[pose_rows], tool_now)
    text = (
        "brake on {joint} at {feedback:.6g} (the plant's holding brake); {joint} frozen in the "
        "IK, the other joints carry the task"
    )
    rows = [(float(b["time"]), text.format(**b), "WARN") for b in brakes]
    ev.send_log(rec, "events/brakes", rows)
