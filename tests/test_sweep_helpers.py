"""Test-only stages for the sweep tests (``test_sweep_helpers:Class`` in a scenario).

CrashController kills its own worker process with SIGKILL when its run starts, once
per ``crash_tag`` (a marker file in $ANAT_SWEEP_CRASH_DIR remembers the first
attempt), or on every attempt when ``crash_always`` is true. SleepyController sleeps
in reset(), for the timeout test. Both crash/sleep only in reset(), which runs in the
worker, never during validation in the driver. RaisingController raises in compute()
(a stage bug mid-run), for the batch's fall-back to runs one by one.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

from anat_mj.control.pd import PDController
from anat_mj.model.nominal import NominalModel


class CrashController(PDController):
    def __init__(self, crash_tag: str | None = None, crash_always: bool = False, **kw):
        super().__init__(**kw)
        self.crash_tag, self.crash_always = crash_tag, crash_always

    def reset(self, nominal: NominalModel) -> None:
        if self.crash_tag is not None:
            marker = Path(os.environ["ANAT_SWEEP_CRASH_DIR"]) / self.crash_tag
            first = not marker.exists()
            marker.touch()
            if first or self.crash_always:
                os.kill(os.getpid(), signal.SIGKILL)
        super().reset(nominal)


class SleepyController(PDController):
    def __init__(self, sleep: float = 0.0, **kw):
        super().__init__(**kw)
        self.sleep = sleep

    def reset(self, nominal: NominalModel) -> None:
        time.sleep(self.sleep)
        super().reset(nominal)


class RaisingController(PDController):
    """A PD that raises once its run reaches ``raise_at`` seconds (a stage bug in the
    middle of a run; never during validation, which computes no command)."""

    def __init__(self, raise_at: float = 0.1, **kw):
        super().__init__(**kw)
        self.raise_at = raise_at

    def compute(self, u):
        if u.t >= self.raise_at:
            raise RuntimeError(f"RaisingController: a stage bug at t = {u.t:.3f} s")
        return super().compute(u)
