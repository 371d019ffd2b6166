"""The default blueprint sent with every recording.

Layout: left column the 3D arm over the events log; centre one time-series panel per
joint (true, measured, reference and estimate together); right a tab set whose first
tab shows one panel per residual with its threshold, then torques (τ_cmd vs τ_act),
fault estimates (f̂ vs the injected fault) and the scenario/summary documents.
"""

from __future__ import annotations

from collections.abc import Sequence

import rerun.blueprint as rrb


def _grid(views: list[rrb.View], name: str) -> rrb.Grid:
    return rrb.Grid(*views, name=name, grid_columns=1 if len(views) <= 3 else 2)


def default_blueprint(joints: Sequence[str], residuals: Sequence[str]) -> rrb.Blueprint:
    """The layout for a run with these joints and (escaped) residual entity names."""
    arm = rrb.Spatial3DView(
        name="arm", origin="world", contents=["+ $origin/**", "- $origin/**/collision/**"]
    )
    events = rrb.TextLogView(name="events", origin="events")
    position = [
        rrb.TimeSeriesView(name=f"{j} position", origin=f"joints/{j}/position") for j in joints
    ]
    torque = [rrb.TimeSeriesView(name=f"{j} torque", origin=f"joints/{j}/torque") for j in joints]
    fault = [rrb.TimeSeriesView(name=f"{j} f̂ vs fault", origin=f"joints/{j}/fault") for j in joints]
    resid = [rrb.TimeSeriesView(name=r, origin=f"residuals/{r}") for r in residuals]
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
