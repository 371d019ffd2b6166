"""The data dictionary: every column a run (timeseries.parquet) or a sweep
(results.parquet) writes, with its unit and meaning.

Columns are matched by pattern: ``<joint>`` is a joint name (``q3``), ``<residual>`` a
residual name (``stw_tosmo.gos.q3``), ``<fault>`` a fault id, ``<i>`` a fault's
position in the scenario, ``<axis>`` a swept key path. The same entries go into the
Parquet schema as field metadata (``unit``, ``description``) and into
docs/data-dictionary.md; a test fails when a written column has no entry.
"""

from __future__ import annotations

import re
from typing import NamedTuple

__all__ = ["RESULTS", "TIMESERIES", "Entry", "describe", "field_metadata"]


class Entry(NamedTuple):
    """One column pattern.

    Attributes:
        pattern: The column name with placeholders (``q.<joint>``).
        unit: Its unit (``m or rad``: m for the lift q1, rad for a rotary joint; ``-``
            for a count, flag, ratio or name).
        meaning: What it holds.
    """

    pattern: str
    unit: str
    meaning: str


_POS = "m or rad"
_VEL = "m/s or rad/s"
_FORCE = "N or N·m"

TIMESERIES: tuple[Entry, ...] = (
    Entry("t", "s", "time of the control tick (one row per tick)"),
    Entry("q.<joint>", _POS, "true joint position (ground truth; stages never see it)"),
    Entry("qd.<joint>", _VEL, "true joint velocity (ground truth)"),
    Entry("y.<joint>", _POS, "the encoder reading, after noise and sensor faults"),
    Entry("qref.<joint>", _POS, "the reference position"),
    Entry(
        "qhat.<joint>",
        _POS,
        "the position feedback the controller used: the reading, the supervisor's "
        "corrected reading, or a substitute estimate",
    ),
    Entry("tau_cmd.<joint>", _FORCE, "commanded joint force, after the torque-limit clip"),
    Entry(
        "tau_act.<joint>",
        _FORCE,
        "joint force the plant applied over the step after the tick (actuator faults, force range)",
    ),
    Entry("fhat.<joint>", _FORCE, "the controller's fault estimate f̂ (its fhat_source bank)"),
    Entry(
        "residual.<residual>",
        "residual's own",
        "residual value (rad/m for output residuals, N·m/N for torque residuals)",
    ),
    Entry("threshold.<residual>", "residual's own", "the detector's threshold in force"),
    Entry("alarm.<residual>", "-", "true while the residual is in alarm (after persistence)"),
    Entry("fault.<fault>", "-", "the fault's profile β(t) in [0, 1] (0: not active)"),
    Entry(
        "tool.<axis3>",
        "m",
        "true position of the tool site, world frame (tool_path runs; ground truth)",
    ),
    Entry(
        "tool_ref.<axis3>",
        "m",
        "the tool path's position at the tick, world frame (tool_path runs; before "
        "reference.start the approach to the first waypoint)",
    ),
)

_PER_JOINT = "per joint, after output.settling_time"
RESULTS: tuple[Entry, ...] = (
    Entry("run_id", "-", "the run's stable id (hash of its resolved scenario and seed)"),
    Entry("<axis>", "axis's own", "each swept key path's value in this run"),
    Entry("seed", "-", "the run's seed"),
    Entry("scenario", "-", "the scenario's name"),
    Entry("observer", "-", "fdi.observer.type, with its tuning when any is set"),
    Entry("status", "-", "ok, diverged, failed or timeout"),
    Entry("error", "-", "why the run did not finish (null when ok)"),
    Entry("wall_time", "s", "wall-clock time of the run"),
    Entry("attempts", "-", "1, or 2 after a worker crash"),
    Entry("sim_time", "s", "simulated time"),
    Entry("steps", "-", "control ticks recorded"),
    Entry("diverged_at", "s", "time of divergence (null when ok)"),
    Entry("false_alarms", "-", "alarm onsets while no fault was active"),
    Entry(
        "false_alarm_rate",
        "-",
        "share of fault-free ticks with some residual in alarm (sample-based, not a count)",
    ),
    Entry(
        "faulty_ticks_in_alarm",
        "-",
        "share of faulty ticks with some residual in alarm (sample-based; not whether a "
        "fault was detected: that is fault<i>.detected)",
    ),
    Entry("residuals", "-", "the run's residual names (list)"),
    Entry(
        "fault_free_time", "s", "time from the detector's startup to the first onset (or the end)"
    ),
    Entry("fault_free_alarms", "-", "alarm onsets in that time (the benchmark's false alarms)"),
    Entry("output.score_from", "s", "start of the fault-free peak score's window (bench)"),
    Entry(
        "fault_free_peak_score",
        "-",
        "largest threshold multiple at which the fault-free ticks alarm (record/scores.py)",
    ),
    Entry("tracking_rmse.<joint>", _POS, f"RMSE of q_ref − q, {_PER_JOINT}"),
    Entry("tracking_max_error.<joint>", _POS, f"max |q_ref − q|, {_PER_JOINT}"),
    Entry("tracking_rmse_pre_fault.<joint>", _POS, "RMSE of q_ref − q before the first onset"),
    Entry("tracking_rmse_post_fault.<joint>", _POS, "RMSE of q_ref − q from the first onset"),
    Entry("chattering.<joint>", f"{_FORCE} per tick", f"mean |Δτ_cmd|, {_PER_JOINT}"),
    Entry("control_effort.<joint>", _FORCE, f"RMS τ_cmd, {_PER_JOINT}"),
    Entry("fault<i>.id", "-", "the i-th fault's id"),
    Entry("fault<i>.target", "-", "sensor, actuator or component"),
    Entry("fault<i>.joint", "-", "the joint it acts on (null for a payload)"),
    Entry("fault<i>.joint_unit", "-", "that joint's position unit: m on a slide, rad on a hinge"),
    Entry("fault<i>.type", "-", "its type (bias, scale, stuck, …)"),
    Entry("fault<i>.magnitude", "type's own", "its magnitude (docs/faults.md)"),
    Entry("fault<i>.onset", "s", "its onset: the actual one of a triggered fault, null if never"),
    Entry(
        "fault<i>.status", "-", "not triggered: its start never fired (no fault; docs/faults.md)"
    ),
    Entry("fault<i>.profile", "-", "abrupt, incipient, ramp or intermittent"),
    Entry("fault<i>.detected", "-", "an alarm of its signature row rose at or after onset"),
    Entry("fault<i>.detection_delay", "s", "that alarm − onset (null if not detected)"),
    Entry("fault<i>.isolated_as.target", "-", "target of the isolation credited to it"),
    Entry("fault<i>.isolated_as.joint", "-", "joint of the isolation credited to it"),
    Entry("fault<i>.isolation_correct", "-", "whether that isolation names this fault"),
    Entry("fault<i>.isolation_delay", "s", "isolation − onset (null if not isolated)"),
    Entry("fault<i>.residuals_fired", "-", "residuals in alarm while it was on (list)"),
    Entry(
        "fault<i>.detection_score",
        "-",
        "largest threshold multiple at which any residual alarms while it is on",
    ),
    Entry(
        "fault<i>.peak_score",
        "-",
        "largest threshold multiple at which its signature residuals alarm while it is on",
    ),
    # its fault-tolerance figures over its window, onset to its end or the run's end
    # (anat_mj/record/recovery.py; docs/metrics.md, "Fault tolerance")
    Entry("fault<i>.peak_deviation.<joint>", _POS, "max |q_ref − q| from its onset"),
    Entry(
        "fault<i>.tool_peak_deviation",
        "m",
        "max ‖tool − tool_ref‖ from its onset (tool_path runs; null otherwise)",
    ),
    Entry(
        "fault<i>.recovery_time",
        "s",
        "first tick − onset from which its joint's |q_ref − q| stays within "
        "recovery_band.limit to the end, for at least recovery_band.hold (null: see "
        "recovery_status)",
    ),
    Entry(
        "fault<i>.recovery_status",
        "-",
        "recovered, never_recovered, run_ended, fault_ended (before the hold was "
        "complete) or no_band",
    ),
    Entry(
        "fault<i>.rmse_after_recovery.<joint>",
        _POS,
        "RMSE of q_ref − q from the recovery to its window's end",
    ),
    Entry("fault<i>.control_effort.<joint>", _FORCE, "RMS τ_cmd from its onset"),
    Entry(
        "recovery_band.source",
        "-",
        "the band the recovery figures used: pre_fault (the run's own), reference "
        "(passed by the caller), fault_free (a run without faults), null (none)",
    ),
    Entry("recovery_band.start", "s", "start of the band's window (settling_time)"),
    Entry("recovery_band.stop", "s", "end of the band's window (the first onset)"),
    Entry("recovery_band.factor", "-", "limit = factor × max(band, floor) (2)"),
    Entry("recovery_band.hold", "s", "how long the error must stay within the limit (0.5)"),
    Entry("recovery_band.floor_sigmas", "-", "floor = floor_sigmas × std(y − q) (3)"),
    Entry("recovery_band.band.<joint>", _POS, "max |q_ref − q| over the band's window"),
    Entry(
        "recovery_band.floor.<joint>",
        _POS,
        "floor_sigmas × std(y − q) over the fault-free ticks: the encoder's spread",
    ),
    Entry("recovery_band.limit.<joint>", _POS, "factor × max(band, floor)"),
    # the summary's task block (tool_path runs; docs/task.md)
    Entry("task.solver", "-", "ik.solver of the run (pinv or mink)"),
    Entry("task.ik_rate", "Hz", "ik.rate: IK solves per second"),
    Entry("task.tool_rmse", "m", "RMSE of ‖tool − tool_ref‖ from reference.start on"),
    Entry("task.tool_max_error", "m", "max ‖tool − tool_ref‖ from reference.start on"),
    Entry("task.tool_rmse_post_fault", "m", "RMSE of ‖tool − tool_ref‖ from the first onset"),
    Entry(
        "task.completion_tolerance",
        "m",
        "the distance within which every waypoint visit must come for completed",
    ),
    Entry(
        "task.completed",
        "-",
        "the tool came within completion_tolerance of every waypoint in every cycle",
    ),
    Entry("task.iso_ap", "m", "ISO 9283 pose accuracy AP per waypoint, over the cycles (list)"),
    Entry("task.iso_rp", "m", "ISO 9283 pose repeatability RP per waypoint (list)"),
    Entry("task.iso_ap_max", "m", "the largest AP over the waypoints"),
    Entry("task.iso_rp_max", "m", "the largest RP over the waypoints"),
    Entry("task.iso_cycles", "-", "cycles the ISO figures are taken over (tool_path cycles)"),
    Entry("task.braked", "-", "joints the supervisor braked, in order (list)"),
    Entry(
        "task.ik_max_error",
        "m",
        "the IK's own kinematic tool error on the nominal model, its largest from "
        "reference.start on, leaving out 0.5 s after each brake",
    ),
    Entry(
        "task.reachable",
        "-",
        "ik_max_error <= 5 mm (the completion tolerance): the path stayed reachable "
        "with the joints left (false: not reachable, e.g. with a braked joint)",
    ),
    Entry(
        "task.min_obstacle_distance",
        "m",
        "smallest signed arm-obstacle distance over the run (negative: penetration; "
        "null without obstacles)",
    ),
    Entry("task.obstacle_contact_ticks", "-", "ticks with a contact between arm and obstacle"),
    Entry("task.obstacle_contact", "-", "whether the arm touched an obstacle at all"),
)

_PLACEHOLDER = re.compile(r"<(\w+)>")
_GROUPS = {
    "joint": r"q\d+",
    "residual": r"[\w.]+",
    "fault": r"[\w.\-]+",
    "i": r"\d+",
    "axis": r".+",
    "axis3": r"[xyz]",
}


def _regex(pattern: str) -> re.Pattern[str]:
    parts = _PLACEHOLDER.split(pattern)
    out = "".join(re.escape(p) if k % 2 == 0 else f"(?:{_GROUPS[p]})" for k, p in enumerate(parts))
    return re.compile(f"^{out}$")


def describe(column: str, table: str = "timeseries", axes: tuple[str, ...] = ()) -> Entry | None:
    """The entry of a column of ``table`` (``timeseries`` or ``results``), or None.

    Args:
        column: The column name.
        table: Which file it is in.
        axes: The sweep's axes (results only): the ``<axis>`` entry matches them only.
    """
    entries = TIMESERIES if table == "timeseries" else RESULTS
    for entry in entries:
        if entry.pattern != "<axis>" and _regex(entry.pattern).match(column):
            return entry
    if table == "results" and column in axes:
        return next(e for e in RESULTS if e.pattern == "<axis>")
    return None


def field_metadata(column: str, table: str = "timeseries", axes: tuple[str, ...] = ()) -> dict:
    """Parquet field metadata for a column: ``unit`` and ``description`` (empty when the
    column has no entry)."""
    entry = describe(column, table, axes)
    if entry is None:
        return {}
    return {b"unit": entry.unit.encode(), b"description": entry.meaning.encode()}
