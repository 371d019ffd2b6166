"""What a run returns to Python: :class:`RunResult`, with a typed :class:`Summary`.

In the spirit of python-control's ``TimeResponseData``: the recorded columns as a
pyarrow Table (``timeseries``), ``to_pandas()``, per-joint blocks as (T, n) arrays
(``joint("q")``), and the summary as frozen dataclasses. ``save`` writes the run
directory (docs/architecture.md), ``plot`` draws a quick look, ``show`` opens rerun.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["FaultOutcome", "RunResult", "Summary"]


def _optional_bool(value: Any) -> bool | None:
    return None if value is None else bool(value)


def _joint_pair(value: Mapping[str, Any] | None) -> tuple[str, str] | None:
    return None if value is None else (str(value["target"]), str(value["joint"]))


#: FaultOutcome's fault-tolerance fields, as named in ``summary["metrics"][id]``.
_TOLERANCE_KEYS = (
    "peak_deviation",
    "tool_peak_deviation",
    "recovery_time",
    "recovery_status",
    "rmse_after_recovery",
    "control_effort",
)


@dataclass(frozen=True)
class FaultOutcome:
    """One injected fault against its detection and isolation (docs/metrics.md).

    Attributes:
        id: The fault's id.
        target: ``sensor``, ``actuator`` or ``component``.
        joint: The joint it acts on (None for a payload).
        type: Its type (``bias``, ``stuck``, …).
        magnitude: Its magnitude [unit of the type], or None.
        onset: Onset [s]: the actual one of a triggered fault; None where its start
            trigger never fired (the fault was not injected: no detection is due).
        detected: An alarm of its signature row rose at or after the onset (None
            for a fault that never started).
        detection_delay: First such alarm − onset [s], or None.
        isolated_as: ``(target, joint)`` credited to it, or None.
        isolation_correct: Whether that names this fault; None if not isolated.
        isolation_delay: Isolation − onset [s], or None.
        residuals_fired: The residuals in alarm while it was on.
        peak_deviation: Per joint, max |q_ref − q| from the onset to the fault's end
            or the run's [m or rad]; None if the run ended first.
        tool_peak_deviation: Max ‖tool − tool_ref‖ over the same window [m]
            (``tool_path`` runs; else None).
        recovery_time: Delay from the onset [s] to the first tick from which the
            fault's joint stays within the summary's ``recovery_band`` limit for its
            hold (0.5 s); None where ``recovery_status`` says why.
        recovery_status: ``recovered``, ``never_recovered``, ``run_ended``,
            ``fault_ended`` or ``no_band`` (docs/metrics.md, "Fault tolerance").
        rmse_after_recovery: Per joint, RMSE of q_ref − q from the recovery to the
            window's end [m or rad]; None if not recovered.
        control_effort: Per joint, RMS τ_cmd over the window [N·m or N].
    """

    id: str
    target: str
    joint: str | None
    type: str
    magnitude: float | None
    onset: float | None
    detected: bool | None
    detection_delay: float | None
    isolated_as: tuple[str, str] | None
    isolation_correct: bool | None
    isolation_delay: float | None
    residuals_fired: tuple[str, ...]
    peak_deviation: Mapping[str, float] | None = None
    tool_peak_deviation: float | None = None
    recovery_time: float | None = None
    recovery_status: str | None = None
    rmse_after_recovery: Mapping[str, float] | None = None
    control_effort: Mapping[str, float] | None = None


@dataclass(frozen=True, eq=False)
class Summary(Mapping[str, Any]):
    """A run's summary: typed fields, and every summary.json key by item
    (``summary["metrics"]``, ``summary.get("error")``); ``to_dict`` gives the file.
    It compares as that mapping does.

    Attributes:
        scenario: The scenario's name.
        seed: The seed the run used.
        status: ``ok``, ``diverged`` or ``interrupted`` (a stop signal ended the run
            at a control tick; summary.json then has ``interrupted_at``, the time
            reached [s], equal to ``sim_time``).
        sim_time: Simulated time [s]: the time the run reached.
        steps: Control ticks recorded.
        wall_time: Wall-clock time of the loop [s].
        robot: The robot as the scenario named it (anat5), or its module structure's name.
        joints: ``q1..qn``.
        faults: Each injected fault with its outcome.
        false_alarms: Alarm onsets while no fault was active.
        tracking_rmse: Per joint, RMSE of q_ref − q after the settling time [m or rad].
        tracking_rmse_post_fault: Per joint, from the first onset on [m or rad].
        response: The supervisor's mode, ``auto`` or ``none``.
        responses: The supervisor's event log, in order.
        task: The task-space figures of a ``tool_path`` run (docs/task.md), else None.
        recovery_band: The error band the faults' recovery figures used: its
            ``source`` (``pre_fault``, ``reference``, ``fault_free`` or None), window,
            ``band``, ``floor`` and ``limit`` per joint (docs/metrics.md).
    """

    scenario: str
    seed: int
    status: str
    sim_time: float
    steps: int
    wall_time: float
    robot: str
    joints: tuple[str, ...]
    faults: tuple[FaultOutcome, ...]
    false_alarms: int
    tracking_rmse: Mapping[str, float] | None
    tracking_rmse_post_fault: Mapping[str, float] | None
    response: str
    responses: tuple[Mapping[str, Any], ...]
    task: Mapping[str, Any] | None = None
    recovery_band: Mapping[str, Any] | None = None
    _raw: Mapping[str, Any] = field(repr=False, compare=False, default_factory=dict)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Summary:
        """From a summary.json mapping."""
        metrics = data.get("metrics") or {}
        faults = tuple(
            FaultOutcome(
                id=str(f["id"]),
                target=str(f["target"]),
                joint=f.get("joint"),
                type=str(f["type"]),
                magnitude=f.get("magnitude"),
                onset=None if f["onset"] is None else float(f["onset"]),
                detected=_optional_bool(metrics[f["id"]]["detected"]),
                detection_delay=metrics[f["id"]]["detection_delay"],
                isolated_as=_joint_pair(metrics[f["id"]]["isolated_as"]),
                isolation_correct=metrics[f["id"]]["isolation_correct"],
                isolation_delay=metrics[f["id"]]["isolation_delay"],
                residuals_fired=tuple(metrics[f["id"]]["residuals_fired"]),
                # summaries written before these figures existed lack them
                **{k: metrics[f["id"]].get(k) for k in _TOLERANCE_KEYS},
            )
            for f in data.get("faults", [])
        )
        return cls(
            scenario=str(data["scenario"]),
            seed=int(data["seed"]),
            status=str(data["status"]),
            sim_time=float(data["sim_time"]),
            steps=int(data["steps"]),
            wall_time=float(data["wall_time"]),
            robot=str(data["robot"]),
            joints=tuple(data["joints"]),
            faults=faults,
            false_alarms=int(data["false_alarms"]),
            tracking_rmse=data.get("tracking_rmse"),
            tracking_rmse_post_fault=data.get("tracking_rmse_post_fault"),
            response=str(data.get("response", "auto")),
            responses=tuple(data.get("responses", ())),
            task=data.get("task"),
            recovery_band=data.get("recovery_band"),
            _raw=dict(data),
        )

    def __getitem__(self, key: str) -> Any:
        return self._raw[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._raw)

    def __len__(self) -> int:
        return len(self._raw)

    def to_dict(self) -> dict[str, Any]:
        """The summary.json mapping (every key, including those not typed here)."""
        return dict(self._raw)

    def fault(self, fault_id: str) -> FaultOutcome:
        """The outcome of one fault, by id."""
        for f in self.faults:
            if f.id == fault_id:
                return f
        raise KeyError(f"no fault {fault_id!r}; the run has {[f.id for f in self.faults]}")


class RunResult:
    """A finished (or diverged, or interrupted) run: what :func:`anat_mj.run`,
    ``run_scenario`` and ``run_batch`` return, the one result type of the package.

    Attributes:
        summary: The typed summary; it also reads as the summary.json mapping
            (``summary["metrics"]``), and summary.json is written from it.
        columns: The recorded columns, contract names → (T,) arrays.
        model: The plant's MjModel as built (geometry for the recorder).
        run_dir: The run directory once written (``record=True`` or :meth:`save`).
        scenario_yaml: The scenario's text, stored in a recording ("" if unknown).
        body_rate_hz: Rate of the recorded body transforms [Hz].
    """

    def __init__(
        self,
        summary: Mapping[str, Any],
        columns: dict[str, np.ndarray],
        model: Any,
        *,
        scenario_yaml: str = "",
        body_rate_hz: float = 50.0,
    ) -> None:
        self.summary = summary if isinstance(summary, Summary) else Summary.from_dict(summary)
        self.columns = columns
        self.model = model
        self.run_dir: Path | None = None
        self.scenario_yaml = scenario_yaml
        self.body_rate_hz = body_rate_hz

    @property
    def status(self) -> str:
        """``ok``, ``diverged`` or ``interrupted``."""
        return self.summary.status

    @property
    def events(self) -> tuple[Mapping[str, Any], ...]:
        """The supervisor's event log, in order (summary ``responses``)."""
        return self.summary.responses

    @property
    def t(self) -> np.ndarray:
        """(T,) tick times [s]."""
        return self.columns["t"]

    @property
    def timeseries(self) -> Any:
        """The columns as a ``pyarrow.Table`` (the timeseries.parquet schema)."""
        import pyarrow as pa

        return pa.table({name: pa.array(values) for name, values in self.columns.items()})

    def to_pandas(self) -> Any:
        """The columns as a ``pandas.DataFrame`` indexed by ``t`` (needs pandas)."""
        return self.timeseries.to_pandas().set_index("t")

    def joint(self, signal: str) -> np.ndarray:
        """(T, n) block of a per-joint signal: ``q``, ``qd``, ``y``, ``qref``, ``qhat``,
        ``tau_cmd``, ``tau_act`` or ``fhat`` (columns ``<signal>.<joint>``)."""
        names = [f"{signal}.{j}" for j in self.summary.joints]
        if not all(n in self.columns for n in names):
            known = sorted({k.split(".")[0] for k in self.columns if "." in k})
            raise KeyError(f"no per-joint signal {signal!r}; expected one of {known}")
        return np.stack([self.columns[n] for n in names], axis=1)

    def save(self, directory: str | Path, *, record: bool = False) -> Path:
        """Write the run directory (timeseries.parquet, summary.json, and run.rrd when
        ``record``); an existing anat-mj run there is replaced, atomically.

        Returns:
            The run directory, also set as :attr:`run_dir`.
        """
        from anat_mj.record.files import write_run_directory

        def write_rrd(directory: Path) -> None:
            from anat_mj.record.rerun import write_recording

            summary = self.summary.to_dict()
            write_recording(directory, self.model, self.columns, summary, self.scenario_yaml,
                            body_rate_hz=self.body_rate_hz)  # fmt: skip

        self.run_dir = write_run_directory(
            Path(directory), self.columns, self.summary.to_dict(), write_rrd if record else None
        )
        return self.run_dir

    def plot(self, path: str | Path | None = None) -> Any:
        """A matplotlib quick look (:func:`anat_mj.record.plot.quick_look`); with
        ``path``, also saved there as PNG. Returns the Figure."""
        from anat_mj.record.plot import quick_look

        return quick_look(self.columns, self.summary.to_dict(), path)

    def show(self) -> None:
        """Open the run in the rerun viewer: inside Jupyter its notebook viewer, else
        the native viewer on a run.rrd (the run directory's, or a temporary one)."""
        try:
            get_ipython  # type: ignore[name-defined]  # noqa: B018
        except NameError:
            from anat_mj.record.replay import replay

            if self.run_dir is None or not (self.run_dir / "run.rrd").exists():
                import tempfile

                self.save(Path(tempfile.mkdtemp(prefix="anat-mj-")) / "run", record=True)
            replay([self.run_dir])
            return
        import rerun as rr  # pragma: no cover - inside Jupyter

        from anat_mj.record.rerun import APPLICATION_ID, log_run

        rec = rr.RecordingStream(APPLICATION_ID)
        log_run(rec, self.model, self.columns, self.summary.to_dict(), self.scenario_yaml)
        rr.notebook_show(recording=rec)

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"RunResult(scenario={s.scenario!r}, seed={s.seed}, status={s.status!r}, "
            f"steps={s.steps}, faults={[f.id for f in s.faults]})"
        )
