"""Reproduction of the thesis's FDI signature tables on the MuJoCo plant
(``anat-mj fdi-tables``).

For each scheme (ch3 HGO, ch3 HGO + PD, ch3 exponential HGO, ch3 STW-UIO at two filter
constants, the generalized-momentum observer on the same actuator scenarios, which must
give table 3.2's identity too, and ch4 GOS STW-TOSMO) it runs the five fault scenarios
of ``scenarios/thesis/`` and measures the 5×5 matrix S[i, j] = "residual j alarmed at
some tick t ≥ onset" for the fault on joint i. It compares S with thesis table 3.1,
3.2 or 4.1, counts the false alarms of 20 seeded fault-free 40 s runs (seeds 0–19,
apart from the calibration seeds 1000–1019) with the committed calibration, and
writes the detection/isolation delays and, for actuator faults, the reconstruction
RMSE of Δτ̂ − Δτ (Δτ = τ_act − τ_cmd) from 0.5 s after onset, over |Δτ|.
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from anat_mj.config.scenario import read_yaml
from anat_mj.errors import UsageError
from anat_mj.loop.validate import parse_scenario

__all__ = ["Scheme", "add_parsers", "measure", "report", "run_one", "scaled"]

#: The thesis scenarios in a source checkout.
THESIS_DIR = Path(__file__).resolve().parents[2] / "scenarios" / "thesis"
JOINTS = ("q1", "q2", "q3", "q4", "q5")
#: Seconds after onset before the reconstruction error counts (issue 6).
RECONSTRUCTION_SETTLE = 0.5


@dataclass(frozen=True)
class Scheme:
    """One thesis FDI scheme: its scenarios and the table it must give."""

    key: str
    title: str
    kind: str  # "sensor" | "actuator"
    table: str
    expected: tuple[tuple[int, ...], ...]
    #: Scenario keys overridden for this variant (e.g. the supervisor's reconfiguration).
    overrides: tuple[tuple[str, Any], ...] = ()
    #: The scenario files' prefix, when the key names a variant of another scheme.
    files: str = ""

    def fault_scenarios(self, root: Path = THESIS_DIR) -> list[Path]:
        return [root / f"{self.files or self.key}_{self.kind}_{j}.yaml" for j in JOINTS]

    def fault_free(self, root: Path = THESIS_DIR) -> Path:
        return root / f"{self.files or self.key}_fault_free.yaml"


_EYE = tuple(tuple(int(i == j) for j in range(5)) for i in range(5))
_GOS = tuple(tuple(int(i != j) for j in range(5)) for i in range(5))
SCHEMES = (
    Scheme("ch3_hgo", "HGO, DOS, zero initial conditions (§3.1.4)", "sensor", "3.1", _EYE),
    Scheme("ch3_hgo_pd", "HGO + PD, §3.1.4.1 initial conditions", "sensor", "3.1", _EYE),
    Scheme("ch3_hgo_exp", "Exponential HGO (S_θ, eqs. 3.32–3.35), DOS", "sensor", "3.1", _EYE),
    Scheme("ch3_stw_uio", "STW-UIO, DOS, actuator faults (§3.3)", "actuator", "3.2", _EYE),
    Scheme(
        "ch3_stw_uio_p05",
        "STW-UIO, DOS, actuator faults, filter p = 0.5 s (eq. 3.61)",
        "actuator",
        "3.2",
        _EYE,
    ),
    Scheme(
        "ch3_momentum",
        "Generalized-momentum observer (De Luca & Mattone 2003), actuator faults",
        "actuator",
        "3.2",
        _EYE,
    ),
    Scheme("ch4_gos", "STW-TOSMO, GOS, sensor faults (§4.5)", "sensor", "4.1", _GOS),
    Scheme(
        "ch4_gos_reconfigured",
        "STW-TOSMO, GOS, sensor faults, with the supervisor's reconfiguration",
        "sensor",
        "4.1",
        _GOS,
        overrides=(("supervisor", {"reconfigure": True}),),
        files="ch4_gos",
    ),
)


def scaled(path: Path, duration: float | None = None, onset: float | None = None) -> dict:
    """The scenario mapping, optionally with its duration and fault onsets replaced
    (tests run the thesis scenarios shortened; noise, mismatch and calibration stay)."""
    data = read_yaml(path)
    det = data.get("fdi", {}).get("detector", {})
    if isinstance(det.get("calibration"), str):  # relative to the scenario file
        det["calibration"] = str(Path(path).parent / det["calibration"])
    if duration is not None:
        data["duration"] = duration
    if onset is not None:
        for f in data.get("faults", []):
            f["onset"] = onset
    return data


def _alarm_names(columns: dict[str, np.ndarray]) -> list[str]:
    names = [k for k in columns if k.startswith("alarm.")]
    return sorted(names, key=lambda k: int("".join(c for c in k.rsplit(".", 1)[1] if c.isdigit())))


def run_one(task: tuple[str, dict, int | None]) -> dict[str, Any]:
    """Run one scenario mapping; return its compact figures (picklable).

    Args:
        task: (source path, scenario mapping, seed or None).
    """
    from anat_mj.loop.runner import run_scenario

    source, data, seed = task
    scenario = parse_scenario(data, source)
    t0 = time.perf_counter()
    res = run_scenario(scenario, seed=seed)
    cols, summ = res.columns, res.summary
    out: dict[str, Any] = {
        "source": Path(source).name,
        "status": res.status,
        "seed": summ["seed"],
        "false_alarms": summ["false_alarms"],
        "wall": time.perf_counter() - t0,
        "steps": summ["steps"],
    }
    t = cols["t"]
    alarms = np.stack([cols[k] for k in _alarm_names(cols)], axis=1).astype(bool)
    faults = summ["faults"]
    if not faults:
        return out
    f = faults[0]
    after = t >= f["onset"]
    out["fired"] = alarms[after].any(axis=0).astype(int).tolist()
    out["alarm_before_onset"] = bool(alarms[~after].any())
    out["fault"] = {k: f[k] for k in ("id", "target", "joint", "magnitude", "onset")}
    out["metrics"] = summ["metrics"][f["id"]]
    if f["target"] == "actuator":
        j = f["joint"]
        sl = t >= f["onset"] + RECONSTRUCTION_SETTLE
        dtau = cols[f"tau_act.{j}"][sl] - cols[f"tau_cmd.{j}"][sl]
        err = cols[f"fhat.{j}"][sl] - dtau
        mag = abs(float(f["magnitude"]))
        out["rmse_ratio"] = float(np.sqrt(np.mean(err**2)) / mag)
        out["mean_error_ratio"] = float(np.mean(err) / mag)
    return out


def _tasks(scheme: Scheme, runs: int, duration: float | None, onset: float | None):
    def mapping(path: Path, onset: float | None) -> dict:
        return {**scaled(path, duration, onset), **dict(scheme.overrides)}

    faulty = [(str(p), mapping(p, onset), None) for p in scheme.fault_scenarios()]
    ff = scheme.fault_free()
    free = [(str(ff), mapping(ff, None), s) for s in range(runs)]
    return faulty, free


def measure(
    schemes: tuple[Scheme, ...] = SCHEMES,
    *,
    runs: int = 20,
    jobs: int | None = None,
    duration: float | None = None,
    onset: float | None = None,
) -> dict[str, dict[str, Any]]:
    """Run every scheme's fault scenarios and ``runs`` fault-free seeds (0 … runs − 1).

    Returns:
        Per scheme key: ``matrix`` (5×5 list), ``equal`` (bool), ``faults`` (per-joint
        figures from :func:`run_one`), ``free`` (fault-free runs).
    """
    plan = {s.key: _tasks(s, runs, duration, onset) for s in schemes}
    flat = [t for f, g in plan.values() for t in (*f, *g)]
    with ProcessPoolExecutor(max_workers=jobs or os.cpu_count() or 1) as pool:
        done = iter(pool.map(run_one, flat))
    out: dict[str, dict[str, Any]] = {}
    for s in schemes:
        faulty, free = plan[s.key]
        rf = [next(done) for _ in faulty]
        rg = [next(done) for _ in free]
        matrix = [r["fired"] for r in rf]
        out[s.key] = {
            "matrix": matrix,
            "equal": matrix == [list(row) for row in s.expected],
            "faults": rf,
            "free": rg,
        }
    return out


# ------------------------------------------------------------------ report
def _mat(m: list[list[int]], expected: tuple[tuple[int, ...], ...]) -> list[str]:
    head = "| fault \\ residual | " + " | ".join(f"r{j + 1}" for j in range(5)) + " |"
    lines = [head, "|---|" + "---|" * 5]
    for i, row in enumerate(m):
        cells = [f"**{v}**" if v != expected[i][j] else str(v) for j, v in enumerate(row)]
        lines.append(f"| d{i + 1} ({JOINTS[i]}) | " + " | ".join(cells) + " |")
    return lines


def _fmt(x: Any, unit: str = "s") -> str:
    return "—" if x is None else f"{x:.3f} {unit}".strip()


def report(results: dict[str, dict[str, Any]], command: str, runs: int) -> str:
    """The markdown page (docs/results/fdi.md)."""
    lines = [
        "# FDI on the MuJoCo plant: measured signatures vs thesis tables 3.1, 3.2, 4.1",
        "",
        "Generated by `anat_mj/analysis/thesis_fdi.py`; do not edit by hand. Command:",
        "",
        f"    {command}",
        "",
        "Scenarios: `scenarios/thesis/` (anat5, default encoder noise and model mismatch),",
        "thresholds from the committed `<scheme>_fault_free.calibration.json` (20 fault-free",
        "runs, seeds 1000–1019, p = 1e-5, margin 1.2). Matrix entry (i, j) = 1 when",
        "residual r_j alarmed at some tick t ≥ onset with the fault on joint i; **bold** =",
        "differs from the thesis table. Physics behind the figures: docs/thesis-notes.md.",
        "",
        "## Summary",
        "",
        "| scheme | table | measured = table | false alarms, "
        f"{runs} fault-free seeds (0–{runs - 1}) | runs with an alarm | detected |",
        "|---|---|---|---|---|---|",
    ]
    by = {s.key: s for s in SCHEMES}
    for key, r in results.items():
        s = by[key]
        fa = sum(x["false_alarms"] for x in r["free"])
        bad = sum(x["false_alarms"] > 0 for x in r["free"])
        det = sum(bool(f["metrics"]["detected"]) for f in r["faults"])
        lines.append(
            f"| {s.title} (`{key}`) | {s.table} | {'yes' if r['equal'] else '**no**'} "
            f"| {fa} | {bad}/{len(r['free'])} | {det}/5 |"
        )
    for key, r in results.items():
        s = by[key]
        lines += ["", f"## {s.title}: `{s.files or key}_{s.kind}_q*.yaml` vs table {s.table}", ""]
        lines += _mat(r["matrix"], s.expected)
        lines += [
            "",
            "| fault | magnitude | detection delay | isolated as | isolation delay "
            "| alarm before onset |"
            + (" RMSE(Δτ̂ − Δτ)/\\|Δτ\\| | mean error/\\|Δτ\\| |" if s.kind == "actuator" else ""),
        ]
        lines.append("|---|---|---|---|---|---|" + ("---|---|" if s.kind == "actuator" else ""))
        for f in r["faults"]:
            m, fl = f["metrics"], f["fault"]
            iso = m["isolated_as"]
            iso_s = "—" if iso is None else f"{iso['target']} {iso['joint']}"
            row = (
                f"| {fl['target']} {fl['joint']} | {fl['magnitude']:g} "
                f"| {_fmt(m['detection_delay'])} | {iso_s} | {_fmt(m['isolation_delay'])} "
                f"| {'yes' if f['alarm_before_onset'] else 'no'} |"
            )
            if s.kind == "actuator":
                row += f" {f['rmse_ratio']:.3f} | {f['mean_error_ratio']:+.3f} |"
            lines.append(row)
    wall = sum(x["wall"] for r in results.values() for x in (*r["faults"], *r["free"]))
    steps = sum(x["steps"] for r in results.values() for x in (*r["faults"], *r["free"]))
    lines += [
        "",
        f"{steps} ticks simulated in {wall:.0f} s of worker time "
        f"({wall / steps * 1e6:.0f} µs/tick, whole closed loop incl. set-up).",
        "",
    ]
    return "\n".join(lines)


def _cmd(args: argparse.Namespace) -> int:
    if args.runs < 1:
        raise UsageError(f"--runs: expected an integer >= 1, got {args.runs}")
    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"-j/--jobs: expected an integer >= 1, got {args.jobs}")
    schemes = tuple(s for s in SCHEMES if not args.scheme or s.key in args.scheme)
    results = measure(schemes, runs=args.runs, jobs=args.jobs)
    command = f"anat-mj fdi-tables --runs {args.runs} -j {args.jobs or os.cpu_count()}"
    if args.scheme:
        command += "".join(f" --scheme {k}" for k in args.scheme)
    text = report(results, command + f" -o {args.output}", args.runs)
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    Path(args.output).write_text(text)
    print(text)
    return 0  # done, whether or not the tables are reproduced (the report says)


def add_parsers(sub: Any) -> None:
    """Add ``fdi-tables`` to the ``anat-mj`` subcommands (``sub`` from add_subparsers)."""
    p = sub.add_parser(
        "fdi-tables",
        help="reproduce thesis tables 3.1/3.2/4.1 on the MuJoCo plant (docs/results/fdi.md)",
    )
    p.add_argument("--runs", type=int, default=20, help="fault-free seeds 0..runs-1")
    p.add_argument("-j", "--jobs", type=int, default=None, help="worker processes")
    p.add_argument("-o", "--output", default="docs/results/fdi.md")
    p.add_argument("--scheme", action="append", choices=[s.key for s in SCHEMES])
    p.set_defaults(func=_cmd)
