"""Stopping a run at a control tick on Ctrl-C (SIGINT) or SIGTERM, keeping what ran.

While a single run steps (:func:`anat_mj.loop.runner.run_scenario`), SIGINT and
SIGTERM only set a flag (:func:`stop_on_signals`), which the loop reads once per tick
(:meth:`anat_mj.loop.lockstep.Lockstep.run`): the tick under way finishes, every live
world ends with status ``interrupted`` and the rows it reached, and the runner raises
:class:`RunInterrupted`, a :class:`KeyboardInterrupt` that carries the partial
:class:`~anat_mj.loop.result.RunResult`. Whoever was asked to write a run directory
(``run_to_directory``, ``anat_mj.run(record=...)``, ``anat-mj run``) writes it first.

The handlers are installed only in the main thread, and only over the default
dispositions: a program that ignores these signals, or handles them itself (a sweep
worker, a GUI), keeps its own handling. A second signal while the flag is set raises
a plain KeyboardInterrupt at once (a tick that hangs can still be left), and the
previous handlers are back as soon as the loop stops, so a Ctrl-C while the partial
run is written interrupts the writing (which leaves nothing half-written).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from types import FrameType
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from anat_mj.loop.result import RunResult

__all__ = ["STOP_SIGNALS", "RunInterrupted", "StopFlag", "signal_name", "stop_on_signals"]

#: The signals that stop a run at its next control tick.
STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)


def signal_name(signum: int) -> str:
    """``SIGINT``, ``SIGTERM``, … (the number as text for an unknown signal)."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


class StopFlag:
    """What the loop reads once per tick: ``signum`` is None until a stop signal came.

    Attributes
    ----------
    signum : int or None
        The first stop signal received, or None.
    """

    __slots__ = ("signum",)

    def __init__(self) -> None:
        self.signum: int | None = None


class RunInterrupted(KeyboardInterrupt):
    """A run stopped by a signal at a control tick; ``result`` holds what it ran.

    It is a :class:`KeyboardInterrupt`, so code that stops on Ctrl-C keeps doing so;
    catch it to get the partial run.

    Parameters
    ----------
    result : RunResult
        The run up to the tick reached: status ``interrupted``, its columns ending at
        that tick, its metrics computed over them. ``result.run_dir`` is set once a
        run directory was written.
    signum : int
        The signal that stopped it (SIGINT or SIGTERM).
    """

    def __init__(self, result: RunResult, signum: int) -> None:
        super().__init__(result, signum)
        self.result = result
        self.signum = signum

    @property
    def signal(self) -> str:
        """The signal's name: ``SIGINT`` or ``SIGTERM``."""
        return signal_name(self.signum)

    def __str__(self) -> str:
        s = self.result.summary
        text = s.get("error") or f"interrupted by {self.signal} at t = {s.sim_time:.6g} s"
        run_dir = self.result.run_dir
        return text if run_dir is None else f"{text}; wrote {run_dir} (status {s.status})"


def _defaults(sig: signal.Signals) -> tuple[Any, ...]:
    """The dispositions a stop handler may replace: Python's own, or the system's."""
    if sig == signal.SIGINT:
        return (signal.default_int_handler, signal.SIG_DFL)
    return (signal.SIG_DFL,)


@contextmanager
def stop_on_signals(signals: Sequence[signal.Signals] = STOP_SIGNALS) -> Iterator[StopFlag]:
    """Within the block, the first of ``signals`` only sets the flag it yields.

    Parameters
    ----------
    signals : sequence of signal.Signals
        The signals to catch (SIGINT and SIGTERM).

    Yields
    ------
    StopFlag
        Never set outside the main thread, nor for a signal whose handler was not
        the default one when the block began; the previous handlers are restored
        when it ends.
    """
    flag = StopFlag()
    if threading.current_thread() is not threading.main_thread():
        yield flag  # signal.signal works in the main thread only
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        if flag.signum is not None:  # a second signal: stop now, nothing kept
            raise KeyboardInterrupt
        flag.signum = signum

    previous = {}
    for sig in signals:
        if signal.getsignal(sig) in _defaults(sig):
            previous[sig] = signal.signal(sig, handler)
    try:
        yield flag
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
