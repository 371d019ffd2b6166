"""``anat-mj bench SUITE --method FILE.yaml|module:Class``: score a method on a suite
split and write its scorecard (docs/benchmark.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from anat_mj.cli.common import EXIT_OK

__all__ = ["add_parsers", "cmd_bench"]

EXIT_INTERRUPTED = 130


def cmd_bench(args: argparse.Namespace) -> int:
    """Load the suite and the method, run the split, write the scorecard."""
    from anat_mj.bench.method import load_method
    from anat_mj.bench.runner import BenchOptions, run_bench
    from anat_mj.bench.suite import SPLITS, SuiteError, load_suite, resolve_suite

    try:
        suite = load_suite(resolve_suite(args.suite))
        if args.split not in suite.splits:
            raise SuiteError(f"--split {args.split}: expected one of {list(SPLITS)}")
        method = load_method(args.method, suite.kind)
        out = Path(args.out) if args.out else Path("bench") / suite.label / method.name / args.split
        options = BenchOptions(
            out=out, split=args.split, jobs=args.jobs, scheduler=args.scheduler,
            resume=args.resume, progress=False if args.no_progress else None, batch=args.batch,
        )  # fmt: skip
        n = len(suite.runs(args.split))
        print(f"{suite.label}: {n} runs on the {args.split} split for {method.name}",
              file=sys.stderr)  # fmt: skip
        card = run_bench(suite, method, options)
    except KeyboardInterrupt:
        print("anat-mj: interrupted; finished runs are kept (--resume goes on)", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f"{out}: scorecard.md, scorecard.json; {_headline(card)}", file=sys.stderr)
    return EXIT_OK


def _headline(card: dict[str, Any]) -> str:
    """One line of the scorecard for the terminal."""
    if "false_alarms" in card:  # FDI
        fa = card["false_alarms"]["all_runs"]["per_hour"]
        auc = card["threshold_free"]["all"]["auroc"]
        return (
            f"{card['ok']}/{card['runs']} runs ok, false alarms/h "
            f"{fa if fa is None else round(fa, 3)}, AUROC (per run) "
            f"{auc if auc is None else round(auc, 4)}"
        )
    target = card["abrupt_actuator_target"]
    within = sum(e["within"] for e in target["per_joint"].values())
    runs = sum(e["runs"] for e in target["per_joint"].values())
    return (
        f"{card['runs']} faulty runs, {card['not_ok']} not ok; abrupt actuator faults "
        f"recovered within {target['target_s']:g} s: {within}/{runs}"
    )


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text}")
    return value


def add_parsers(sub: Any) -> None:
    """Add ``bench`` to anat-mj's subcommands."""
    bench = sub.add_parser("bench", help="score a detector or controller on a benchmark suite")
    bench.add_argument("suite", help="suite file or name (suites/, docs/benchmark.md)")
    bench.add_argument("--method", required=True, help="method file (.yaml) or module:Class")
    bench.add_argument("--split", default="test", help="train, validation or test (default)")
    bench.add_argument("--out", help="output folder (default bench/<suite>/<method>/<split>)")
    bench.add_argument("-j", "--jobs", type=_positive_int, help="local worker processes")
    bench.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler, or local:N")
    bench.add_argument("--resume", action="store_true", help="skip runs already finished")
    bench.add_argument("--batch", type=_positive_int, help="runs stepped in lockstep per unit")
    bench.add_argument("--no-progress", action="store_true", help="no progress bar")
    bench.set_defaults(func=cmd_bench)
