"""What every ``anat-mj`` subcommand shares: exit codes, the progress bar, the
validation-limit options, the default output folder and the error printer."""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

from anat_mj.config.limits import MAX_STEPS, Checks
from anat_mj.errors import AnatError, UsageError

__all__ = [
    "EXIT_DIVERGED",
    "EXIT_INVALID",
    "EXIT_OK",
    "ProgressBar",
    "add_check_options",
    "checks_from",
    "clip_line",
    "default_out",
    "print_error",
    "progress_bar",
    "run_command",
]

EXIT_OK = 0
EXIT_INVALID = 2
EXIT_DIVERGED = 3


#: A run's progress bar appears once it has taken this long [s]: short runs stay quiet.
PROGRESS_AFTER = 2.0


class ProgressBar:
    """A one-line progress bar with an ETA on stderr, for a run past
    :data:`PROGRESS_AFTER` seconds; see :func:`progress_bar` for when there is one."""

    def __init__(self, label: str, stream: Any = None, after: float = PROGRESS_AFTER) -> None:
        self.label = label
        self.stream = stream or sys.stderr
        self.after = after
        self.start = time.monotonic()
        self.shown = False
        self._last = 0.0

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        elapsed = now - self.start
        # redraw at most 10 times a second: the runner calls every 1000 ticks
        if elapsed < self.after or (now - self._last < 0.1 and done < total):
            return
        self._last = now
        fraction = min(done / max(total, 1), 1.0)
        eta = elapsed * (1 - fraction) / fraction if fraction > 0 else float("nan")
        width = 30
        filled = int(width * fraction)
        self.stream.write(
            f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {100 * fraction:3.0f}% "
            f"{_clock(elapsed)} elapsed, ETA {_clock(eta)} "
        )
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        """End the bar's line, if it was drawn."""
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()


def _clock(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "--:--"
    minutes, sec = divmod(int(seconds + 0.5), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{sec:02d}" if hours else f"{minutes:02d}:{sec:02d}"


def progress_bar(label: str) -> ProgressBar | None:
    """A progress bar when stderr is a terminal; None (nothing written) otherwise."""
    return ProgressBar(label) if sys.stderr.isatty() else None


def checks_from(args: argparse.Namespace) -> Checks:
    """The validation limits that ``--max-steps`` and ``--allow-stale-calibration`` ask
    for (see add_check_options)."""
    max_steps = getattr(args, "max_steps", MAX_STEPS)
    if max_steps is not None and max_steps < 0:
        raise UsageError(f"--max-steps: expected an integer >= 0 (0: no limit), got {max_steps}")
    stale = "warn" if getattr(args, "allow_stale_calibration", False) else "refuse"
    return Checks(max_steps=max_steps or None, stale_calibration=stale)


def add_check_options(parser: argparse.ArgumentParser) -> None:
    """``--max-steps`` and ``--allow-stale-calibration`` (docs/scenarios.md, Limits)."""
    parser.add_argument(
        "--max-steps",
        type=int,
        default=MAX_STEPS,
        metavar="N",
        help=f"refuse runs of more than N physics steps ({MAX_STEPS:.0e}; 0: no limit)",
    )
    parser.add_argument(
        "--allow-stale-calibration",
        action="store_true",
        help="run with a calibration made for another scenario (a warning, not an error)",
    )


def default_out(root: str, name: str, source: str) -> Path:
    """``<root>/<name>``, the default output folder, for a name that is one plain folder
    name (not ``../x`` or ``a/b``, which would write outside ``root``).

    Raises:
        UsageError: Naming ``source`` and its ``name`` key.
    """
    if Path(name).name != name or name in (".", "..") or "\\" in name:
        raise UsageError(
            f"{source}: name: expected a plain folder name for the default output "
            f"{root}/<name>, got {name!r}; rename it or pass --out"
        )
    return Path(root) / name


#: Longest line of an error message [characters]; a quoted value past it is cut.
LINE_LIMIT = 1000


def clip_line(line: str) -> str:
    """``line`` cut to LINE_LIMIT characters, saying how many were left out."""
    if len(line) <= LINE_LIMIT:
        return line
    return f"{line[:LINE_LIMIT]}... ({len(line) - LINE_LIMIT} more characters)"


def print_error(exc: AnatError) -> None:
    """``anat-mj: error: <file>: <key>: ...`` on stderr, one such line per problem."""
    for line in str(exc).splitlines() or [""]:
        print(f"anat-mj: error: {clip_line(line)}", file=sys.stderr)


def run_command(args: argparse.Namespace) -> int:
    """Run the parsed subcommand ``args.func``; an AnatError is printed (exit 2)."""
    try:
        return int(args.func(args))
    except AnatError as exc:
        print_error(exc)
        return EXIT_INVALID
