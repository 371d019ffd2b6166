"""The default blueprint sent with every recording.

Layout: left column the 3D arm over the events log; centre one time-series panel per
joint (true, measured, reference and estimate together); right a tab set whose first
tab shows one panel per residual with its threshold, then torques (τ_cmd vs τ_act),
fault estimates (f̂ vs the injected fault) and the scenario/summary documents.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import rerun as rr
import rerun.blueprint as rrb

__all__ = ["default_blueprint", "joint_view", "residual_view"]


def _grid(views: list[rrb.View], name: str) -> rrb.Grid:
    return rrb.Grid(*views, name=name, grid_columns=1 if len(views) <= 3 else 2)


def _only(path: str, visible: Sequence[bool]) -> dict[str, rr.SeriesLines]:
    """A view override showing only some series of a multi-series entity."""
    return {f"/{path}": rr.SeriesLines(visible_series=list(visible))}


def joint_view(joint: str, panels: Sequence[str], panel: str, title: str) -> rrb.TimeSeriesView:
    """A panel of one joint: the series of ``joints/<j>/signals`` tagged ``panel``
    (plus the injected faults in the fault panel)."""
    path = f"joints/{joint}/signals"
    contents = [f"+ /{path}"]
    if panel == "fault":
        contents.append(f"+ /joints/{joint}/injected/**")
    return rrb.TimeSeriesView(
        name=title,
        origin=f"joints/{joint}",
        contents=contents,
        overrides=_only(path, [p == panel for p in panels]),
    )


def residual_view(names: Sequence[str], r: str, where: Mapping[str, str]) -> rrb.TimeSeriesView:
    """A panel of one residual: its series of ``residuals/values`` and its threshold."""
    overrides = _only("residuals/values", [n == r for n in names])
    contents = ["+ /residuals/values"]
    if where[r] == "sparse":
        contents.append(f"+ /residuals/{rr.escape_entity_path_part(r)}/threshold")
    elif where[r] == "dense":
        dense = [n for n in names if where[n] == "dense"]
        contents.append("+ /residuals/thresholds")
        overrides |= _only("residuals/thresholds", [n == r for n in dense])
    return rrb.TimeSeriesView(name=r, origin="residuals", contents=contents, overrides=overrides)


def default_blueprint(
    joints: Mapping[str, Sequence[str]], thresholds: Mapping[str, str]
) -> rrb.Blueprint:
    """The layout for a run.

    Args:
        joints: Joint name → the panel (``position``, ``torque``, ``fault``) of each
            series of its ``joints/<j>/signals`` entity, in order.
        thresholds: Residual name → ``sparse``, ``dense`` or ``none`` (where its
            threshold was logged), in the order of the ``residuals/values`` series.
    """
    arm = rrb.Spatial3DView(
        name="arm", origin="world", contents=["+ $origin/**", "- $origin/**/collision/**"]
    )
    events = rrb.TextLogView(name="events", origin="events")
    position = [joint_view(j, p, "position", f"{j} position") for j, p in joints.items()]
    torque = [joint_view(j, p, "torque", f"{j} τ_cmd vs τ_act") for j, p in joints.items()]
    fault = [joint_view(j, p, "fault", f"{j} f̂ vs fault") for j, p in joints.items()]
    names = list(thresholds)
    resid = [residual_view(names, r, thresholds) for r in names]
    docs = rrb.Tabs(
        rrb.TextDocumentView(name="scenario", origin="scenario/yaml"),
        rrb.TextDocumentView(name="faults", origin="scenario/faults"),
        rrb.TextDocumentView(name="summary", origin="run/summary"),
        name="documents",
    )
    right = rrb.Tabs(
        _grid(resid, "residuals"),
        _grid(torque, "torques"),
        _grid(fault, "fault estimates"),
        docs,
        name="signals",
        active_tab=0,
    )
    layout = rrb.Horizontal(
        rrb.Vertical(arm, events, row_shares=[3, 2], name="arm and events"),
        rrb.Vertical(*position, name="joints"),
        right,
        column_shares=[3, 2, 3],
    )
    return rrb.Blueprint(layout, rrb.TimePanel(state="collapsed"), collapse_panels=True)
