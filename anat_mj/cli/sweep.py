"""``anat-mj sweep`` and ``anat-mj report``: wired into anat_mj.cli.main by
:func:`add_parsers`. Also runnable alone: ``python -m anat_mj.cli.sweep sweep ...``.

Exit codes: 0 done (whatever the runs' statuses), 2 invalid input (nothing ran),
130 interrupted by Ctrl-C (finished rows kept; ``--resume`` continues).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from anat_mj.cli.common import add_check_options, checks_from, default_out, run_command
from anat_mj.sweeps.spec import SweepError
from anat_mj.sweeps.worker import DEFAULT_BATCH, KEEP_CHOICES

EXIT_INTERRUPTED = 130
#: --max-runs' default: a sweep file that expands to more is refused (exit 2).
DEFAULT_MAX_RUNS = 100_000


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text}")
    return value


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text}")
    return value


def _group_by(text: str | None) -> list[str] | None:
    return None if text is None else [k.strip() for k in text.split(",") if k.strip()]


def check_out(out: Path, name: str, resume: bool) -> None:
    """Refuse an ``--out`` whose files are not this sweep's to add to or replace.

    A sweep directory of another sweep (its ``sweep.json`` names another sweep) is
    refused with ``--resume``, which would mix its rows in and replace its manifest;
    an existing, non-empty folder that is no sweep directory is always refused.

    Raises:
        SweepError: Naming ``--out`` and what it holds.
    """
    from anat_mj.sweeps.results import JOURNAL, MANIFEST, read_manifest

    if not out.is_dir():
        return  # missing: created; a file: refused by the driver
    if (out / MANIFEST).is_file():
        try:
            other = read_manifest(out).get("name")
        except (OSError, ValueError, AttributeError):
            other = None
        if resume and other != name:
            raise SweepError(
                f"--out {out}: holds sweep {other!r}, not {name!r}; --resume continues "
                "only the same sweep: choose another --out"
            )
    elif not (out / JOURNAL).exists() and any(out.iterdir()):
        raise SweepError(
            f"--out {out}: exists and is not a sweep directory; refusing to write into it"
        )


class _Phase:
    """What ``anat-mj sweep`` is doing, for the line a Ctrl-C prints."""

    def __init__(self) -> None:
        self.name = "reading the sweep file"
        self.out: Path | None = None

    def interrupted(self) -> str:
        """The one line that a Ctrl-C in this phase prints."""
        if self.name == "running" and self.out is not None:
            return f"finished rows are in {self.out}; --resume continues"
        return "nothing ran"


def cmd_sweep(args: argparse.Namespace) -> int:
    """Count, expand, validate every run, execute, and print the summary.

    A Ctrl-C in any phase exits 130 with one line on stderr: before the runs start,
    nothing was written; while they run, the finished rows are kept for ``--resume``.
    """
    phase = _Phase()
    try:
        return _sweep(args, phase)
    except KeyboardInterrupt:
        print(f"anat-mj: interrupted while {phase.name}: {phase.interrupted()}", file=sys.stderr)
        return EXIT_INTERRUPTED


def _bar(args: argparse.Namespace, total: int, what: str, unit: str = "run") -> Any:
    """A tqdm bar on stderr, shown as the runs' bar is (on a terminal, without
    --no-progress), and cleared when done."""
    from tqdm import tqdm

    disable = True if args.no_progress else None  # None: only on a terminal
    return tqdm(
        total=total, desc=what, unit=unit, file=sys.stderr, disable=disable, leave=False,
        dynamic_ncols=True, mininterval=0.2,
    )  # fmt: skip


def _count(sweep: Any, max_runs: int) -> None:
    """Refuse a sweep of more than ``max_runs`` runs before any is expanded; print the
    count on a terminal (elsewhere the line after validation gives it, and bad input
    gets only its error lines). A sweep whose count needs its expansion (overlapping
    key paths) is judged by its count before duplicates are dropped."""
    from anat_mj.sweeps.spec import max_runs as bound
    from anat_mj.sweeps.spec import quick_count

    count = quick_count(sweep)
    exact = count is not None
    count = count if exact else bound(sweep)
    what = f"{count} runs" if exact else f"at most {count} runs (duplicates dropped when expanded)"
    if count > max_runs:
        raise SweepError(
            f"{sweep.source}: expands to {what}, more than --max-runs {max_runs}; "
            "shrink the sweep, or pass a larger --max-runs"
        )
    if sys.stderr.isatty():
        print(f"{sweep.source}: {what}", file=sys.stderr, flush=True)


def _sweep(args: argparse.Namespace, phase: _Phase) -> int:
    from anat_mj.sweeps.driver import SweepOptions, run_sweep
    from anat_mj.sweeps.spec import combination_count, expand, load_sweep
    from anat_mj.sweeps.validate import validate_points

    sweep = load_sweep(args.sweep)
    by = _group_by(args.group_by) or sweep.default_group_by
    sweep.check_group_by(by, "--group-by")
    out = Path(args.out) if args.out else default_out("sweeps", sweep.name, sweep.source)
    if not args.dry_run:
        check_out(out, sweep.name, args.resume)
    phase.name = "counting the runs"
    _count(sweep, args.max_runs)
    phase.name = "expanding the sweep"
    # one tick per point of the axes; the seeds of a point come with it
    with _bar(args, combination_count(sweep), "expanding", "point") as bar:
        points, dropped = expand(sweep, progress=bar.update)
    phase.name = "validating the runs"
    with _bar(args, len(points), "validating") as bar:
        stats = validate_points(points, sweep.source, checks_from(args), progress=bar.update)
    print(
        f"{sweep.source}: {len(points)} runs ({stats.distinct} distinct scenarios) "
        f"validated in {stats.seconds:.2f} s"
        + (f"; {dropped} duplicate run(s) dropped" if dropped else ""),
        file=sys.stderr,
    )
    if args.dry_run:
        return 0
    keep = KEEP_CHOICES[max(KEEP_CHOICES.index(args.keep_runs), KEEP_CHOICES.index(args.rerun))]
    options = SweepOptions(
        out=out, jobs=args.jobs, scheduler=args.scheduler, resume=args.resume,
        retry_failed=args.retry_failed, timeout=args.timeout, keep_runs=keep,
        rerun=args.rerun, progress=False if args.no_progress else None, batch=args.batch,
    )  # fmt: skip
    phase.name, phase.out = "running", out
    report = run_sweep(sweep, points, options)
    if report.interrupted:
        raise KeyboardInterrupt  # the one line of cmd_sweep, not a summary of a part
    phase.name = "printing the summary"
    _print_summary(out, by)
    print(
        f"{out}: {report.ok} ok, {report.failed} failed, {report.skipped} skipped (resumed), "
        f"{report.retried} retried after a crash, in {report.wall_time:.1f} s",
        file=sys.stderr,
    )
    return 0


def _print_summary(out: Path, by: list[str]) -> None:
    """The summary table, the confusion matrix and the signature tables on stdout."""
    from anat_mj.sweeps.results import read_results
    from anat_mj.sweeps.summary import format_confusion, format_table, group_table, signature_tables

    rows = read_results(out)
    print(format_table(group_table(rows, by)))
    print("\nisolation (true fault down, isolated as across):")
    print(format_confusion(rows))
    for family, table in signature_tables(rows).items():
        print(f"\nmeasured signature table, {family} (share of runs each residual fired):")
        print(format_table(table))


def cmd_report(args: argparse.Namespace) -> int:
    """Markdown tables and PNG plots of a sweep directory."""
    from anat_mj.sweeps.report import write_report

    sweep_dir = Path(args.sweep_dir)
    out = Path(args.out) if args.out else None
    if out is not None and out.exists() and not out.is_dir():
        raise SweepError(f"--out {out}: exists and is not a directory")
    if sweep_dir.is_dir():
        _check_sweep_files(sweep_dir)
    path = write_report(sweep_dir, out=out, group_by=_group_by(args.group_by))
    print(f"wrote {path}", file=sys.stderr)
    return 0


def _check_sweep_files(sweep_dir: Path) -> None:
    """The results table and manifest of a sweep directory are readable, or SweepError."""
    from anat_mj.sweeps.results import MANIFEST, TABLE, read_manifest, read_results

    try:
        read_results(sweep_dir)
    except (OSError, ValueError) as exc:  # pyarrow's ArrowInvalid is a ValueError
        raise SweepError(
            f"{sweep_dir / TABLE}: expected a results table written by anat-mj sweep ({exc})"
        ) from None
    try:
        manifest = read_manifest(sweep_dir)
    except (OSError, ValueError) as exc:
        raise SweepError(f"{sweep_dir / MANIFEST}: expected a JSON object ({exc})") from None
    if not isinstance(manifest, dict):
        raise SweepError(f"{sweep_dir / MANIFEST}: expected a JSON object, got {manifest!r}")


def add_parsers(sub: Any) -> None:
    """Add ``sweep`` and ``report`` to anat-mj's subcommands."""
    sweep = sub.add_parser("sweep", help="run a batch of scenarios from a sweep file")
    sweep.add_argument("sweep", help="sweep YAML file (docs/sweeps.md)")
    sweep.add_argument("--out", help="sweep directory (default: sweeps/<sweep name>)")
    sweep.add_argument(
        "-j", "--jobs", type=_positive_int, help="local worker processes (default: every core)"
    )
    sweep.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on Dask: a scheduler address, or local:N for a LocalCluster",
    )
    sweep.add_argument("--resume", action="store_true", help="skip runs already finished")
    sweep.add_argument(
        "--max-runs",
        type=_positive_int,
        default=DEFAULT_MAX_RUNS,
        metavar="N",
        help=f"refuse a sweep of more than N runs, counted before it expands "
        f"(default {DEFAULT_MAX_RUNS:,})",
    )
    sweep.add_argument(
        "--retry-failed", action="store_true", help="with --resume, run failed runs again too"
    )
    sweep.add_argument(
        "--timeout",
        type=_positive_float,
        default=3600.0,
        metavar="S",
        help="seconds per run before it is stopped (default 3600)",
    )
    sweep.add_argument(
        "--batch",
        type=_positive_int,
        default=DEFAULT_BATCH,
        metavar="N",
        help=(
            "step up to N compatible runs (one control period, one robot) in lockstep "
            "in one worker; a batch's timeout is --timeout times its runs, and a "
            "crashed or timed-out batch is retried run by run; --batch 1 runs each "
            "alone. Default 32, lowered so that every worker gets a batch; the results "
            "are the same whatever N (docs/sweeps.md)"
        ),
    )
    for flag, what in (  # the same choices: none, failed or all runs
        ("--keep-runs", "write per-run directories under OUT/runs (default none)"),
        ("--rerun", "record run.rrd for these runs (implies keeping them)"),
    ):
        sweep.add_argument(flag, choices=KEEP_CHOICES, default="none", help=what)
    sweep.add_argument(
        "--group-by", metavar="KEY,...", help="summary grouping columns (default: the grid axes)"
    )
    sweep.add_argument("--no-progress", action="store_true", help="no progress bar")
    sweep.add_argument(
        "--dry-run", action="store_true", help="expand and validate only; run nothing"
    )
    add_check_options(sweep)
    sweep.set_defaults(func=cmd_sweep)

    report = sub.add_parser("report", help="markdown tables and PNG plots of a sweep")
    report.add_argument("sweep_dir", help="a sweep directory (holding results.parquet)")
    report.add_argument("--out", help="report directory (default: SWEEP_DIR/report)")
    report.add_argument(
        "--group-by", metavar="KEY,...", help="summary grouping columns (default: the sweep's)"
    )
    report.set_defaults(func=cmd_report)


def main(argv: Sequence[str] | None = None) -> int:
    """Stand-alone entry point with anat-mj's error handling (exit 2 on AnatError)."""
    parser = argparse.ArgumentParser(prog="anat-mj")
    add_parsers(parser.add_subparsers(dest="command", required=True))
    return run_command(parser.parse_args(argv))


__all__ = ["SweepError", "add_parsers", "cmd_report", "cmd_sweep", "main"]

if __name__ == "__main__":
    raise SystemExit(main())
