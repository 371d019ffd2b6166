"""Compact human-readable tables of a run (the CLI's output)."""

from __future__ import annotations

from typing import Any

__all__ = ["print_run_table", "run_table"]


def _fmt(value: Any, unit: str = "") -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}{unit}"
    return f"{value}{unit}"


def run_table(summary: dict[str, Any], run_dir: Any = None) -> str:
    """Status, realtime factor, and each fault against its detection."""
    lines = [
        f"scenario   {summary['scenario']}  (seed {summary['seed']})",
        f"status     {summary['status']}"
        + (f" at t = {summary['diverged_at']:.4g} s" if summary.get("diverged_at") else ""),
        f"sim time   {_fmt(summary['sim_time'], ' s')}   wall {_fmt(summary['wall_time'], ' s')}"
        f"   realtime x{_fmt(summary['realtime_factor'])}",
        f"alarms     {len(summary['detections'])} onsets, "
        f"{summary['false_alarms']} while fault-free",
    ]
    if summary["faults"]:
        lines += ["", f"{'fault':<34}{'onset':>8}{'detected':>10}{'delay':>10}  isolated as"]
        for fault in summary["faults"]:
            m = summary["metrics"][fault["id"]]
            iso = m["isolated_as"]
            iso_text = (
                "-"
                if iso is None
                else f"{iso['target']} {iso['joint']}"
                + (" (correct)" if m["isolation_correct"] else " (wrong)")
            )
            onset = "never" if fault["onset"] is None else f"{fault['onset']:>7.3g}s"
            lines.append(
                f"{fault['id']:<34}{onset:>8}{_fmt(m['detected']):>10}"
                f"{_fmt(m['detection_delay'], ' s'):>10}  {iso_text}"
            )
    task = summary.get("task")
    if task is not None:  # a tool_path run (docs/task.md); lengths in mm
        mm = {
            k: 1e3 * v if isinstance(v, float) else None
            for k, v in task.items()
            if not isinstance(v, bool)
        }
        lines.append("")
        lines.append(
            f"task       tool RMSE {_fmt(mm['tool_rmse'], ' mm')}, max "
            f"{_fmt(mm['tool_max_error'], ' mm')}, post-fault "
            f"{_fmt(mm['tool_rmse_post_fault'], ' mm')}; completed "
            f"{_fmt(task['completed'])} (within {_fmt(mm['completion_tolerance'], ' mm')}), "
            f"reachable {_fmt(task['reachable'])}"
        )
        lines.append(
            f"           ISO 9283 over {task['iso_cycles']} cycles: AP max "
            f"{_fmt(mm['iso_ap_max'], ' mm')}, RP max {_fmt(mm['iso_rp_max'], ' mm')}; "
            f"braked {', '.join(task['braked']) or '-'}"
        )
        if task.get("min_obstacle_distance") is not None:
            lines.append(
                f"           obstacles: min distance {_fmt(mm['min_obstacle_distance'], ' mm')}, "
                f"contact {_fmt(task['obstacle_contact'])} "
                f"({task['obstacle_contact_ticks']} ticks)"
            )
    responses = [r for r in summary.get("responses", []) if not r["action"].startswith("none")]
    if responses:
        lines += ["", f"responses  ({summary.get('response', 'auto')})"]
        lines.extend(f"  {r['time']:>8.4g} s  {r['action']}" for r in responses)
    if run_dir is not None:
        lines += ["", f"wrote      {run_dir}"]
    return "\n".join(lines)


def print_run_table(result: Any) -> None:
    print(run_table(result.summary, result.run_dir))
