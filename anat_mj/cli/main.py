"""The ``anat-mj`` command line. Exit codes: 0 done, 2 invalid input, 3 diverged,
130 interrupted (Ctrl-C at any phase of any subcommand, or SIGTERM while a run steps:
one line, no traceback; ``anat-mj run`` writes the run so far first)."""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from anat_mj import __version__
from anat_mj.cli.common import (
    EXIT_DIVERGED,
    EXIT_OK,
    add_check_options,
    checks_from,
    clip_line,
    default_out,
    progress_bar,
    run_command,
)
from anat_mj.errors import AnatWarning, ScenarioError, UsageError
from anat_mj.loop.interrupt import RunInterrupted

__all__ = ["build_parser", "main"]

#: Exit status of an interrupted command: 128 + SIGINT, as a shell reports a Ctrl-C.
EXIT_INTERRUPTED = 130


def _model_xml(args: argparse.Namespace) -> str:
    """The MJCF ``anat-mj model`` writes: ``--modules``, or the arm options."""
    if args.modules is None:
        from anat_mj.model import to_xml

        trunk = 3 if args.trunk is None else args.trunk
        return to_xml(trunk=trunk, prismatic=not args.no_prismatic, wrist=not args.no_wrist)
    given = [
        name
        for name, value in (
            ("--trunk", args.trunk is not None),
            ("--no-prismatic", args.no_prismatic),
            ("--no-wrist", args.no_wrist),
        )
        if value
    ]
    if given:
        raise UsageError(
            f"--modules: expected either --modules or {'/'.join(given)}: the module list "
            "already says which modules the robot has"
        )
    from anat_mj.model.chain import ModuleChain
    from anat_mj.model.robot import robot_xml

    return robot_xml(ModuleChain.parse(args.modules, key="--modules"))


def _cmd_model(args: argparse.Namespace) -> int:
    xml = _model_xml(args)
    if args.output is None:
        sys.stdout.write(xml)
        return EXIT_OK
    out = Path(args.output)
    if out.is_dir():
        raise UsageError(f"-o {out}: is a directory, expected a file name")
    if not out.parent.is_dir():
        raise UsageError(f"-o {out}: no such directory {str(out.parent)!r}")
    tmp = out.with_name(out.name + ".tmp")
    try:
        tmp.write_text(xml)
        tmp.replace(out)  # never leave a half-written model behind
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise UsageError(f"-o {out}: cannot write: {exc.strerror or exc}") from None
    print(f"wrote {out}", file=sys.stderr)
    return EXIT_OK


def _run_out(args: argparse.Namespace, name: str, source: str, seed: int) -> Path:
    """Where ``anat-mj run`` writes: ``--out`` (refused if it holds a run, unless
    ``--force``), else a new folder ``runs/<name>/<UTC time>_seed<N>`` (as Hydra does),
    so that no run is ever overwritten."""
    from anat_mj.record.files import SUMMARY

    if args.out:
        out = Path(args.out)
        if (out / SUMMARY).exists() and not args.force:
            raise UsageError(
                f"--out {out}: holds a run already; pass --force to replace it, or leave "
                f"--out out (each run then gets its own folder under runs/{name}/)"
            )
        return out
    root = default_out("runs", name, source)
    stamp = time.strftime("%Y%m%d-%H%M%S", time.gmtime())
    out, k = root / f"{stamp}_seed{seed}", 1
    while out.exists():  # two runs in the same second
        k += 1
        out = root / f"{stamp}_seed{seed}_{k}"
    return out


def _cmd_run(args: argparse.Namespace) -> int:
    from anat_mj.analysis.report import print_run_table
    from anat_mj.loop.runner import native_line, run_to_directory
    from anat_mj.loop.validate import load_scenario

    path = Path(args.scenario)
    scenario = load_scenario(path, checks=checks_from(args))
    if args.seed is not None and args.seed < 0:
        raise ScenarioError(f"--seed: expected an integer >= 0, got {args.seed}")
    seed = scenario.seed if args.seed is None else args.seed
    out = _run_out(args, scenario.name, str(path), seed)
    print(f"anat-mj: {native_line()}", file=sys.stderr)  # once: C or Python, and why
    progress = progress_bar(scenario.name)
    try:
        result = run_to_directory(
            scenario,
            out,
            seed=args.seed,
            rerun=False if args.no_rerun else None,
            scenario_yaml=path.read_text(encoding="utf-8"),
            progress=progress,
        )
    finally:
        if progress is not None:
            progress.close()
    print_run_table(result)
    baseline = scenario.output.baseline if args.baseline is None else args.baseline
    if baseline and result.status == "ok" and scenario.faults:
        from anat_mj.analysis.tolerance import tolerance_block, tolerance_lines

        block = tolerance_block(scenario, result.summary, seed)
        print("\n" + "\n".join(tolerance_lines(block)))
    return EXIT_DIVERGED if result.status == "diverged" else EXIT_OK


def _cmd_plot(args: argparse.Namespace) -> int:
    import json

    from anat_mj.record.files import SUMMARY, TIMESERIES, read_timeseries
    from anat_mj.record.plot import quick_look
    from anat_mj.record.replay import newest_run

    run_dir = newest_run(Path(args.run_dir))
    if not (run_dir / SUMMARY).is_file() or not (run_dir / TIMESERIES).is_file():
        raise UsageError(
            f"{run_dir}: expected a run directory with {SUMMARY} and {TIMESERIES} "
            "(anat-mj run writes one)"
        )
    out = Path(args.output) if args.output else run_dir / "quicklook.png"
    summary = json.loads((run_dir / SUMMARY).read_text(encoding="utf-8"))
    quick_look(read_timeseries(run_dir / TIMESERIES), summary, out)
    print(f"wrote      {out}")
    return EXIT_OK


def _cmd_replay(args: argparse.Namespace) -> int:
    from anat_mj.record.replay import replay

    return replay([Path(p) for p in args.paths], web=args.web, port=args.port)


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from anat_mj.analysis.calibrate import calibrate

    # Checked before any run starts (calibrate_thresholds checks them again at the end).
    if args.runs < 1:
        raise UsageError(f"--runs: expected an integer >= 1, got {args.runs}")
    if args.seed0 < 0:
        raise UsageError(f"--seed0: expected an integer >= 0, got {args.seed0}")
    if not 0 < args.rate < 1:
        raise UsageError(f"--rate: expected a number in (0, 1), got {args.rate}")
    if not (math.isfinite(args.margin) and args.margin >= 1):
        raise UsageError(f"--margin: expected a finite number >= 1, got {args.margin}")
    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"-j/--jobs: expected an integer >= 1, got {args.jobs}")
    out = calibrate(
        args.scenario,
        runs=args.runs,
        seed0=args.seed0,
        target_false_alarm_rate=args.rate,
        margin=args.margin,
        jobs=args.jobs,
        checks=checks_from(args),
    )
    print(f"wrote {out}")
    # the file sits next to the scenario, so its bare name is the key's value
    print(f"put this under the scenario's fdi.detector:\n  calibration: {out.name}")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="anat-mj",
        description="MuJoCo testbench for FDI and FTC of the modular ANAT manipulator.",
    )
    parser.add_argument("--version", action="version", version=f"anat-mj {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    model = sub.add_parser("model", help="write an assembled ANAT robot as MJCF")
    model.add_argument("--trunk", type=int, help="rotary trunk modules, 1..32 (3)")
    model.add_argument("--no-prismatic", action="store_true", help="no lift joint q1")
    model.add_argument("--no-wrist", action="store_true", help="no 3-DOF wrist")
    model.add_argument(
        "--modules",
        metavar="LIST",
        help="the robot as comma-separated modules from the root, NAME*COUNT for copies: "
        "wheeled, rotary, prismatic, wrist (e.g. wheeled*2,prismatic,rotary*4); "
        "instead of --trunk/--no-prismatic/--no-wrist",
    )
    model.add_argument("-o", "--output", help="file to write (default: stdout)")
    model.set_defaults(func=_cmd_model)

    run = sub.add_parser("run", help="run one scenario and write its run directory")
    run.add_argument("scenario", help="scenario YAML file")
    run.add_argument(
        "--out", help="run directory (default: a new runs/<scenario name>/<UTC time>_seed<N>)"
    )
    run.add_argument("--force", action="store_true", help="replace the run already in --out")
    run.add_argument("--seed", type=int, help="override the scenario's seed")
    run.add_argument("--no-rerun", action="store_true", help="do not write run.rrd")
    run.add_argument(
        "--baseline",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="also run response: none and the fault-free run on the same seed, and print "
        "the faulty joints' post-fault tracking of all three (default: output.baseline)",
    )
    add_check_options(run)
    run.set_defaults(func=_cmd_run)

    cal = sub.add_parser("calibrate", help="calibrate detector thresholds on fault-free runs")
    cal.add_argument("scenario", help="scenario YAML with an fdi section")
    cal.add_argument("--runs", type=int, default=20, help="fault-free seeded runs (20)")
    cal.add_argument("--seed0", type=int, default=1000, help="first seed (1000)")
    cal.add_argument(
        "--rate", type=float, default=1e-5, help="target per-sample false-alarm rate (1e-5)"
    )
    cal.add_argument("--margin", type=float, default=1.2, help="margin on the quantile (1.2)")
    cal.add_argument("-j", "--jobs", type=int, help="worker processes (all cores)")
    add_check_options(cal)
    cal.set_defaults(func=_cmd_calibrate)

    plot = sub.add_parser("plot", help="write a run directory's quick-look PNG (no viewer)")
    plot.add_argument("run_dir", metavar="RUN_DIR", help="a run directory")
    plot.add_argument("-o", "--output", help="PNG file (default: RUN_DIR/quicklook.png)")
    plot.set_defaults(func=_cmd_plot)

    replay = sub.add_parser("replay", help="open run directories or .rrd files in rerun")
    replay.add_argument("paths", nargs="+", metavar="RUN_DIR_OR_RRD")
    replay.add_argument("--web", action="store_true", help="serve the web viewer on localhost")
    replay.add_argument("--port", type=int, help="web viewer port (default 9090)")
    replay.set_defaults(func=_cmd_replay)

    from anat_mj.analysis import compare, thesis_fdi
    from anat_mj.cli import bench, sweep

    for module in (sweep, compare, thesis_fdi, bench):  # sweep, report, compare, fdi-tables, bench
        module.add_parsers(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """``anat-mj ARGS``; the exit status (see the module's docstring)."""
    try:
        args = build_parser().parse_args(argv)
        with warnings.catch_warnings():
            warnings.simplefilter("default")  # each distinct warning once
            warnings.showwarning = _show_warning
            return run_command(args)
    except KeyboardInterrupt as exc:
        # any phase (imports, loading, validating, running, writing): a run stopped at
        # a tick says where and what it wrote; anything else just that it stopped
        text = str(exc) if isinstance(exc, RunInterrupted) else "interrupted"
        print(f"anat-mj: {clip_line(text)}", file=sys.stderr)
        return EXIT_INTERRUPTED


def _show_warning(message: Warning | str, category: type[Warning], *args: Any, **kw: Any) -> None:
    """anat-mj's own warnings as ``anat-mj: warning: ...`` lines; others as Python
    prints them (``args`` and ``kw``: the file name, line number, file and line)."""
    if not issubclass(category, AnatWarning):
        _python_showwarning(message, category, *args, **kw)
        return
    for text in str(message).splitlines():
        print(f"anat-mj: warning: {clip_line(text)}", file=sys.stderr)


_python_showwarning: Callable[..., None] = warnings.showwarning


if __name__ == "__main__":
    raise SystemExit(main())
