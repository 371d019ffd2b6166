"""The chapter-4 FTC comparison: run scenarios, tabulate, check the issue's claims.

``anat-mj compare scenarios/thesis/ch4_ftc_*.yaml -o docs/results/ch4-ftc.md`` runs
every scenario (in parallel), groups the runs by controller and by the joint of their
actuator fault (``free`` when they have none), and writes per joint and controller:
tracking RMSE before and after the fault, max error, chattering index and control
effort, all of the faulty joint; then the three claims of issue 7 per joint:

- (a) STW-SOSM-FTC's chattering ≤ 0.2 × SMC-FTC's;
- (b) STW-SOSM-FTC's post-fault RMSE ≤ 2 × its own fault-free RMSE;
- (c) PD's post-fault RMSE ≥ 5 × its own fault-free RMSE.

"Fault-free RMSE" is the fault-free run's RMSE over the same window (t ≥ onset), so
both sides of (b) and (c) cover the same stretch of the reference.

Rows are grouped by a *label*: the controller type, with the controller's
``fhat_source`` and a non-default ``compensation`` appended (``stw_sosm_ftc, f̂
momentum, isolated``), so the momentum-f̂ variants of the ch4 runs
(``ch4_ftc_*_momentum_*.yaml``) are rows of their own, with their own fault-free
reference and their own (b) column. ``--passive`` reruns each active scenario of the
stw_tosmo f̂ under its passive law (a momentum variant's passive run would be the
same run: the first bank, which gives the velocity, is the same). ``--baseline``
reruns every scenario (passive variants included) with ``supervisor: {response:
none}`` on the same seed (a dict override before parsing, as ``--passive`` does for
the controller type) and puts its post-fault RMSE beside the row's; a scenario that
already states ``response: none`` is its own baseline and is not run twice.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from anat_mj.errors import UsageError

__all__ = [
    "RunFigures",
    "active_passive_table",
    "add_parsers",
    "claims_table",
    "label_of",
    "run_all",
    "run_compare",
    "run_one",
    "tabulate",
    "write_report",
]

#: Claims of issue 7: (a) chattering ratio, (b) and (c) RMSE ratios.
CHATTER_MAX, STW_DEGRADE_MAX, PD_DEGRADE_MIN = 0.2, 2.0, 5.0


@dataclass
class RunFigures:
    """One run's figures, for every joint.

    Attributes:
        path: The scenario file.
        controller: Its controller type.
        case: The joint of its first fault, or ``"free"``.
        onset: The first fault's onset [s], or None.
        status: ``ok`` | ``diverged``.
        t, err, tau: Time [s], tracking error q_ref − q (T, n), commanded torque (T, n).
        joints: The joint names.
        settle: Start of the metric window [s].
        label: The row's label (:func:`label_of`); the controller type when empty.
        response: The run's effective supervisor response (``auto`` | ``none``).
        baseline: True for a ``--baseline`` rerun (response forced to ``none``).
        isolations: The run's isolations (summary ``isolations``).
    """

    path: str
    controller: str
    case: str
    onset: float | None
    status: str
    t: np.ndarray
    err: np.ndarray
    tau: np.ndarray
    joints: tuple[str, ...]
    settle: float
    label: str = ""
    response: str = "auto"
    baseline: bool = False
    isolations: tuple[dict, ...] = ()

    def __post_init__(self) -> None:
        self.label = self.label or self.controller

    def first_isolation(self) -> str:
        """The first isolation at or after the onset: ``q3 (momentum, +41 ms)``."""
        if self.onset is None:
            return "—"
        for iso in self.isolations:
            if iso["time"] >= self.onset:
                bank = str(iso.get("bank") or "").split(".")[0]
                return f"{iso['joint']} ({bank}, +{1e3 * (iso['time'] - self.onset):.0f} ms)"
        return "none"

    def rmse(self, t0: float, t1: float = np.inf) -> np.ndarray:
        w = (self.t >= t0) & (self.t < t1)
        return np.sqrt((self.err[w] ** 2).mean(axis=0))

    def max_error(self) -> np.ndarray:
        return np.abs(self.err[self.t >= self.settle]).max(axis=0)

    def chattering(self) -> np.ndarray:
        return np.abs(np.diff(self.tau[self.t >= self.settle], axis=0)).mean(axis=0)

    def effort(self) -> np.ndarray:
        return np.sqrt((self.tau[self.t >= self.settle] ** 2).mean(axis=0))


#: The passive variant of each active FTC law: the same law without FDI (table 2.1).
PASSIVE = {"smc_ftc": "smc", "stw_sosm_ftc": "stw_sosm"}


def label_of(controller: dict) -> str:
    """A row's label from the scenario's ``controller`` mapping: the type, then
    ``f̂ <fhat_source>`` and a compensation other than ``always`` when given."""
    parts = [str(controller.get("type"))]
    if controller.get("fhat_source"):
        parts.append(f"f̂ {controller['fhat_source']}")
    if controller.get("compensation") not in (None, "always"):
        parts.append(str(controller["compensation"]))
    return ", ".join(parts)


def _states_no_response(data: dict) -> bool:
    sup = data.get("supervisor") or {}
    return sup.get("response") == "none" or sup.get("reconfigure") is False


#: One run: the scenario file, the controller type to run it under (None: its own),
#: and whether it is the ``response: none`` baseline rerun.
Task = tuple[str, str | None, bool]


def run_one(task: str | tuple[str, str | None] | Task) -> RunFigures:
    """Run one scenario file, optionally under another controller type (same
    parameters) and optionally with ``supervisor: {response: none}``, and keep its
    error and torque columns."""
    from anat_mj.config.scenario import read_yaml
    from anat_mj.loop.runner import run_scenario
    from anat_mj.loop.validate import parse_scenario

    if isinstance(task, str):
        task = (task, None)
    path, controller, baseline = (*task, False)[:3]
    data = read_yaml(Path(path))
    if controller is not None:
        data["controller"] = {**data["controller"], "type": controller}
    if baseline:
        sup = {k: v for k, v in (data.get("supervisor") or {}).items() if k != "reconfigure"}
        data["supervisor"] = {**sup, "response": "none"}
    label = label_of(data.get("controller") or {})
    sc = parse_scenario(data, str(path), base_dir=Path(path).parent)
    res = run_scenario(sc)
    joints = tuple(res.summary["joints"])
    c = res.columns
    err = np.stack([c[f"qref.{j}"] - c[f"q.{j}"] for j in joints], axis=1)
    tau = np.stack([c[f"tau_cmd.{j}"] for j in joints], axis=1)
    faults = [f for f in sc.faults if f.target == "actuator"] or list(sc.faults)
    return RunFigures(
        path=str(path),
        controller=sc.controller.type,
        case=str(faults[0].joint) if faults else "free",
        onset=_first_onset(res.summary["faults"]),
        status=res.summary["status"],
        t=np.asarray(c["t"]),
        err=err,
        tau=tau,
        joints=joints,
        settle=sc.output.settling_time,
        label=label,
        response=str(res.summary["response"]),
        baseline=baseline,
        isolations=tuple(res.summary.get("isolations") or ()),
    )


def run_all(
    paths: Sequence[str], jobs: int, passive: bool = False, baseline: bool = False
) -> list[RunFigures]:
    """Run every scenario, ``jobs`` at a time (1: in this process); with ``passive``,
    each active FTC scenario of the default f̂ runs a second time under its passive
    variant; with ``baseline``, every run is repeated with ``response: none`` (unless
    its scenario already states it)."""
    import yaml

    tasks: list[Task] = [(p, None, False) for p in paths]
    data = {p: yaml.safe_load(Path(p).read_text()) or {} for p in paths}
    if passive:
        for p in paths:
            ctrl = data[p].get("controller") or {}
            if ctrl.get("type") in PASSIVE and not ctrl.get("fhat_source"):
                tasks.append((p, PASSIVE[ctrl["type"]], False))
    if baseline:
        tasks += [(p, c, True) for p, c, _ in tasks if not _states_no_response(data[p])]
    if jobs <= 1:
        return [run_one(t) for t in tasks]
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(run_one, tasks))


def _fmt(x: float | None) -> str:
    return "—" if x is None or not np.isfinite(x) else f"{x:.3g}"


def _verdict(ok: bool | None) -> str:
    return "—" if ok is None else ("holds" if ok else "**fails**")


def tabulate(runs: Sequence[RunFigures]) -> str:
    """The markdown report: per-run figures and the claims per joint."""
    by = {(r.label, r.case): r for r in runs if not r.baseline}
    base = {(r.label, r.case): r for r in runs if r.baseline}
    base.update({k: r for k, r in by.items() if r.response == "none" and k not in base})
    with_baseline = any(r.baseline for r in runs)
    onsets = [r.onset for r in runs if r.onset is not None]
    onset = float(np.median(onsets)) if onsets else None
    labels = sorted({r.label for r in runs})
    controllers = {r.controller for r in runs}
    cases = sorted({r.case for r in runs if r.case != "free"})
    none_head, none_sep = (" RMSE post, response: none |", " --- |") if with_baseline else ("", "")
    lines = [
        "| controller | fault on | status | response | RMSE pre [rad·m] | RMSE post |"
        f"{none_head} max error | chattering [N·m·N /tick] | effort [N·m·N] "
        "| RMSE post, fault-free run | first isolation |",
        "| --- | --- | --- | --- | --- | --- |" + none_sep + " --- | --- | --- | --- | --- |",
    ]
    for label in labels:
        free = by.get((label, "free"))
        for case in cases:
            r = by.get((label, case))
            if r is None:
                continue
            j = r.joints.index(case)
            pre = r.rmse(r.settle, r.onset)[j]
            post = r.rmse(r.onset)[j]
            ref = free.rmse(r.onset)[j] if free is not None else None
            none = ""
            if with_baseline:
                b = base.get((label, case))
                none = f" {_fmt(b.rmse(b.onset)[j]) if b is not None else '—'} |"
            lines.append(
                f"| {label} | {case} | {r.status} | {r.response} | {_fmt(pre)} | {_fmt(post)} |"
                f"{none} {_fmt(r.max_error()[j])} | {_fmt(r.chattering()[j])} | "
                f"{_fmt(r.effort()[j])} | {_fmt(ref)} | {r.first_isolation()} |"
            )
    lines += ["", *claims_table(by, cases, onset)]
    if any(c in controllers for c in PASSIVE.values()):
        lines += ["", *active_passive_table(by, cases)]
    return "\n".join(lines)


def active_passive_table(by: dict, cases: Sequence[str]) -> list[str]:
    """Table 2.1's comparison: each active law's post-fault RMSE over its passive
    variant's (below 1: the FDI information helps)."""
    out = [
        "| fault on | "
        + " | ".join(f"{a} / {p} post-fault RMSE" for a, p in PASSIVE.items())
        + " |",
        "| --- |" + " --- |" * len(PASSIVE),
    ]
    for case in cases:
        cells = []
        for active, passive in PASSIVE.items():
            a, p = by.get((active, case)), by.get((passive, case))
            if a is None or p is None:
                cells.append("—")
                continue
            j = a.joints.index(case)
            cells.append(f"{a.rmse(a.onset)[j] / p.rmse(p.onset)[j]:.3g}")
        out.append(f"| {case} | " + " | ".join(cells) + " |")
    return out


def _first_onset(faults: Sequence[Mapping[str, Any]]) -> float | None:
    """The first actual onset [s] of the run's faults (actuator faults first, as the
    comparison's case), None where none started."""
    chosen = [f for f in faults if f["target"] == "actuator"] or list(faults)
    onsets = [f["onset"] for f in chosen if f["onset"] is not None]
    return float(onsets[0]) if onsets else None


def claims_table(by: dict, cases: Sequence[str], onset: float | None) -> list[str]:
    """Rows (a), (b), (c) per joint, with the measured ratios; (b) also for every
    other ``stw_sosm_ftc`` label present (the momentum-f̂ variants)."""
    variants = sorted({label for label, _ in by if label.startswith("stw_sosm_ftc, ")})
    extra = "".join(
        f" (b) {label.removeprefix('stw_sosm_ftc, ')} (≤ {STW_DEGRADE_MAX}) |" for label in variants
    )
    out = [
        f"| fault on | (a) chattering STW / SMC (≤ {CHATTER_MAX}) | "
        f"(b) STW post / fault-free (≤ {STW_DEGRADE_MAX}) | "
        f"(c) PD post / fault-free (≥ {PD_DEGRADE_MIN}) |{extra}",
        "| --- | --- | --- | --- |" + " --- |" * len(variants),
    ]
    for case in cases:
        cells = []
        stw, smc = by.get(("stw_sosm_ftc", case)), by.get(("smc_ftc", case))
        if stw is not None and smc is not None:
            j = stw.joints.index(case)
            ratio = stw.chattering()[j] / smc.chattering()[j]
            cells.append(f"{ratio:.3f} {_verdict(ratio <= CHATTER_MAX)}")
        else:
            cells.append("—")
        for ctrl, bound, low in (
            ("stw_sosm_ftc", STW_DEGRADE_MAX, False),
            ("pd", PD_DEGRADE_MIN, True),
            *((label, STW_DEGRADE_MAX, False) for label in variants),
        ):
            r, free = by.get((ctrl, case)), by.get((ctrl, "free"))
            if r is None or free is None:
                cells.append("—")
                continue
            j = r.joints.index(case)
            ratio = r.rmse(r.onset)[j] / free.rmse(r.onset)[j]
            ok = ratio >= bound if low else ratio <= bound
            cells.append(f"{ratio:.2f} {_verdict(ok)}")
        out.append(f"| {case} | " + " | ".join(cells) + " |")
    return out


def write_report(runs: Sequence[RunFigures], out: Path, command: str) -> str:
    """Write the markdown report to ``out`` and return it."""
    body = tabulate(runs)
    text = (
        "# Chapter 4 FTC: SMC-FTC, STW-SOSM-FTC and PD on the physics plant\n\n"
        "Generated by `anat_mj/analysis/compare.py`; reproduce with\n\n"
        f"    {command}\n\n"
        "Every figure is of the faulty joint, from the true joint positions (ground "
        "truth), with encoder noise and model mismatch on (scenario defaults). RMSE pre: "
        "settling time to onset; post: onset to the end; chattering: mean |Δτ_cmd| per "
        "tick; effort: RMS τ_cmd; units rad and N·m (q1: m and N). response: the "
        "supervisor's (`auto` responds to isolations, `none` detects and logs only; the PD "
        "rows state `none`, the thesis's no-FDI baseline); RMSE post, response: none: the "
        "same scenario and seed rerun with `supervisor: {response: none}`; first "
        "isolation: the first after the onset, its bank and delay. Rows `…, f̂ momentum` "
        "(`ch4_ftc_*_momentum_*.yaml`) add a generalized-momentum bank and take the "
        "controller's f̂ from it (the velocity x̂2 still from stw_tosmo); `…, isolated`: "
        "`compensation: isolated`. The method, ε̄ and the gains, and why a claim fails "
        "where it does: docs/control.md.\n\n"
        f"{body}\n"
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    return text


def add_parsers(sub: Any) -> None:
    """Add the ``compare`` subcommand to the CLI's subparsers."""
    p = sub.add_parser("compare", help="run the chapter-4 FTC comparison and write a report")
    p.add_argument("scenarios", nargs="+", help="scenario files (ch4_ftc_*.yaml)")
    p.add_argument("-o", "--out", default="docs/results/ch4-ftc.md", help="report file")
    p.add_argument("-j", "--jobs", type=int, default=2, help="parallel runs (default 2)")
    p.add_argument(
        "--passive",
        action="store_true",
        help="also run each active FTC scenario under its passive variant (smc, stw_sosm)",
    )
    p.add_argument(
        "--baseline",
        action="store_true",
        help="also run every scenario with supervisor: {response: none} (same seed)",
    )
    p.set_defaults(func=run_compare)


def run_compare(args: argparse.Namespace) -> int:
    """The ``compare`` command: 0 when every run finished (claims may fail), 3 if one
    diverged."""
    if args.jobs < 1:
        raise UsageError(f"-j/--jobs: expected an integer >= 1, got {args.jobs}")
    runs = run_all(sorted(args.scenarios), args.jobs, passive=args.passive, baseline=args.baseline)
    flags = (
        f" -o {args.out}"
        + (" --passive" if args.passive else "")
        + (" --baseline" if args.baseline else "")
        + f" -j {args.jobs}"
    )
    command = "anat-mj compare " + " ".join(sorted(args.scenarios)) + flags
    if len(args.scenarios) > 4 and all("ch4_ftc_" in s for s in args.scenarios):
        command = "anat-mj compare scenarios/thesis/ch4_ftc_*.yaml" + flags
    text = write_report(runs, Path(args.out), command)
    print(text)
    return 3 if any(r.status != "ok" for r in runs) else 0
