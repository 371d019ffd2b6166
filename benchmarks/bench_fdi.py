"""Per-tick cost of the ch4 FDI stack (GOS bank of 5 STW-TOSM observers + threshold
detector) and of the whole ch4 closed loop (``run_scenario``) against raw ``mj_step``
on anat5, in one run, with a breakdown by layer. Target: closed loop / raw <= 10.

    python benchmarks/bench_fdi.py [--scenario FILE] [--duration S] [--repeats R] [--profile]
                                   [--momentum]

``--momentum`` also times the same ch4 loop with its FDI replaced by a
generalized-momentum bank (``momentum``, the ch3_momentum thresholds) and by two banks
(``stw_tosmo`` DOS with the fault residual, then ``momentum``; the PD's
``fhat_source: momentum``), each against raw ``mj_step`` on its own τ_cmd in the same
repeat (issue 12: the ch4 loop with the momentum bank stays <= 10x raw).

The stages are timed alone on the y and τ_cmd columns of one closed-loop run of the
scenario (so they see realistic inputs); "runner" is the closed loop minus the sum of
the layers (reference, supervisor, clipping, recording, metrics and set-up).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from anat_mj.config.scenario import read_yaml  # noqa: E402
from anat_mj.loop.build import BuiltRun, build_run, encoder_config, resolved_faults  # noqa: E402
from anat_mj.loop.reference import bind_reference  # noqa: E402
from anat_mj.loop.registry import instantiate_stages  # noqa: E402
from anat_mj.loop.runner import run_scenario  # noqa: E402
from anat_mj.loop.validate import parse_scenario  # noqa: E402
from anat_mj.model.nominal import NominalModel  # noqa: E402

try:  # the stage contract's world axis (issue 24); absent in older trees
    from anat_mj.model.nominal import NominalStack
except ImportError:
    NominalStack = None
from anat_mj.plant.plant import Plant  # noqa: E402
from anat_mj.stages import ControlInput, ObserverOutput, ReferenceSample  # noqa: E402

SCENARIO = ROOT / "scenarios" / "thesis" / "ch4_gos_sensor_q3.yaml"
MOMENTUM_CALIBRATION = ROOT / "scenarios" / "thesis" / "ch3_momentum_fault_free.calibration.json"
#: The STW-TOSMO DOS fault residual's thresholds of the ch4 FTC scenarios (N, N·m).
TOSMO_FAULT_THRESHOLDS = [30.0, 1.5, 1.5, 1.5, 1.5]


def _us(fn, steps: int) -> float:
    t0 = time.perf_counter()
    fn()
    return (time.perf_counter() - t0) / steps * 1e6


def raw(model: mujoco.MjModel, tau: np.ndarray) -> float:
    """µs per ``ctrl = τ_k; mj_step`` on the unmodified plant model."""
    d = mujoco.MjData(model)
    d.qpos[:] = model.key("home").qpos

    def go() -> None:
        for row in tau:
            d.ctrl[:] = row
            mujoco.mj_step(model, d)

    return _us(go, len(tau))


def plant(scenario, loop: BuiltRun, tau: np.ndarray) -> float:
    """µs per ``Plant.step``: default encoder noise and the scenario's fault."""
    enc = encoder_config(scenario, loop.joints)
    with Plant(loop.model, resolved_faults(scenario), enc, rng=np.random.default_rng(0)) as p:
        p.reset(loop.model.key("home").qpos.copy())

        def go() -> None:
            for row in tau:
                p.step(row)

        return _us(go, len(tau))


def _world_axis(nominal: NominalModel, *columns: np.ndarray):
    """One world's stack and a (1, n) buffer per column: the stages are fed as the loop
    feeds them (the same arrays every tick, rows copied in), where the stages have a
    world axis; the (n,) rows themselves where they have none (older trees)."""
    if NominalStack is None:
        return nominal, [lambda k, c=c: c[k] for c in columns]
    feeds = []
    for c in columns:
        buf = np.zeros((1, c.shape[1]))

        def feed(k: int, c: np.ndarray = c, buf: np.ndarray = buf) -> np.ndarray:
            buf[0] = c[k]
            return buf

        feeds.append(feed)
    return NominalStack([nominal]), feeds


def stages(scenario, loop: BuiltRun, cols: dict) -> dict[str, float]:
    """µs per observer.update, detector.update and controller.compute, alone."""
    joints = loop.joints
    y = np.stack([cols[f"y.{j}"] for j in joints], axis=1)
    tau = np.stack([cols[f"tau_cmd.{j}"] for j in joints], axis=1)
    t = cols["t"]
    nominal, (y_at, tau_at) = _world_axis(NominalModel(loop.nominal.model, loop.period), y, tau)
    st = instantiate_stages(scenario, scenario.name, nominal)
    obs, det, ctl = st.observer, st.detector, st.controller
    det.reset(nominal, obs.reset(nominal, y_at(0), tau_at(0)))
    ctl.reset(nominal)
    outs: list[ObserverOutput] = []

    def run_obs() -> None:
        for k in range(len(t)):
            o = obs.update(t[k], y_at(k), tau_at(k))
            outs.append(ObserverOutput(o.qhat.copy(), o.qdhat.copy(), o.fhat, o.residuals.copy()))

    out = {"observer": _us(run_obs, len(t))}

    def run_det() -> None:
        for k in range(len(t)):
            det.update(t[k], outs[k])

    out["detector"] = _us(run_det, len(t))
    shape = y_at(0).shape
    ref = ReferenceSample(np.zeros(shape), np.zeros(shape), np.zeros(shape))
    traj = bind_reference(scenario.reference, joints, y[0])
    ok = np.ones(shape, dtype=bool)
    one = ReferenceSample(ref.q.reshape(-1), ref.qd.reshape(-1), ref.qdd.reshape(-1))

    def run_ctl() -> None:
        for k in range(len(t)):
            traj.sample(t[k], one)
            u = ControlInput(t[k], y_at(k), outs[k].qdhat, outs[k].fhat, ref, ok, ~ok)
            ctl.compute(u)

    out["controller+reference"] = _us(run_ctl, len(t))
    return out


def _shortened(path: Path, duration: float):
    """The scenario cut to ``duration`` s, its faults at half of it; a fixed threshold
    stands in when the calibration file is not there yet (the cost is the same)."""
    data = read_yaml(path)
    data["duration"] = duration
    for f in data.get("faults", []):
        f["onset"] = min(duration / 2, f["onset"])
    det = data["fdi"]["detector"]
    if "calibration" in det:
        det["calibration"] = str(path.parent / det["calibration"])
    if "calibration" in det and not Path(det["calibration"]).exists():
        del det["calibration"]
        det["threshold"] = 2e-3
    return parse_scenario(data, str(path))


def _momentum_detector(det: dict) -> dict:
    """The scenario's detector with the ch3_momentum thresholds, as numbers (that
    calibration's fingerprint is of the ch3 scenario; the cost is the same)."""
    from anat_mj.fdi.thresholds import load_calibration

    names = [f"momentum.tau{j}" for j in range(1, 6)]
    out = {k: v for k, v in det.items() if k not in ("calibration", "threshold")}
    out["threshold"] = load_calibration(MOMENTUM_CALIBRATION, names).tolist()
    out["persistence"] = 0.02
    return out


def momentum_variants(path: Path, duration: float) -> dict[str, object]:
    """The ch4 loop of ``path`` with a momentum bank, and with [stw_tosmo DOS fault,
    momentum] and the PD's f̂ from momentum (module docstring)."""
    data = read_yaml(path)
    data["duration"] = duration
    for f in data.get("faults", []):
        f["onset"] = min(duration / 2, f["onset"])
    det = _momentum_detector(data["fdi"]["detector"])
    single = {**data, "fdi": {"observer": {"type": "momentum"}, "detector": det}}
    tosmo = {"type": "stw_tosmo", "scheme": "dos", "residual": "fault"}
    tosmo_det = {"type": "threshold", "threshold": TOSMO_FAULT_THRESHOLDS}
    tosmo_det.update(persistence=0.02, startup=det.get("startup", 1.0))
    two = {
        **data,
        "fdi": {"observer": [tosmo, {"type": "momentum"}], "detector": [tosmo_det, det]},
        "controller": {**data["controller"], "fhat_source": "momentum"},
    }
    return {
        "momentum": parse_scenario(single, str(path)),
        "stw_tosmo dos + momentum": parse_scenario(two, str(path)),
    }


def fdi_stack(scenario, loop: BuiltRun, cols: dict) -> float:
    """µs per tick of every bank's observer.update + detector.update, alone."""
    joints = loop.joints
    y = np.stack([cols[f"y.{j}"] for j in joints], axis=1)
    tau = np.stack([cols[f"tau_cmd.{j}"] for j in joints], axis=1)
    t = cols["t"]
    nominal, (y_at, tau_at) = _world_axis(NominalModel(loop.nominal.model, loop.period), y, tau)
    banks = instantiate_stages(scenario, scenario.name, nominal).banks
    for b in banks:
        b.detector.reset(nominal, b.observer.reset(nominal, y_at(0), tau_at(0)))

    def go() -> None:
        for k in range(len(t)):
            yk, tauk = y_at(k), tau_at(k)
            for b in banks:
                b.detector.update(t[k], b.observer.update(t[k], yk, tauk))

    return _us(go, len(t))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=SCENARIO)
    parser.add_argument(
        "--duration", type=float, default=40.0, help="simulated s per run (the ch4 scenario: 40)"
    )
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--profile", action="store_true", help="cProfile one closed loop")
    parser.add_argument(
        "--momentum", action="store_true", help="also time the loop with momentum banks"
    )
    args = parser.parse_args()
    scenario = _shortened(args.scenario, args.duration)
    loop = build_run(scenario, 0)
    steps = scenario.steps
    best: dict[str, float] = {}
    variants = momentum_variants(args.scenario, args.duration) if args.momentum else {}
    vloops = {k: build_run(v, 0) for k, v in variants.items()}
    vbest: dict[str, dict[str, float]] = {k: {} for k in variants}

    def keep(name: str, value: float) -> None:
        best[name] = min(best.get(name, np.inf), value)

    for _ in range(args.repeats):  # interleaved, best of: robust to a noisy machine
        t0 = time.perf_counter()
        res = run_scenario(scenario, seed=0)
        keep("closed loop (run_scenario)", (time.perf_counter() - t0) / steps * 1e6)
        tau = np.stack([res.columns[f"tau_cmd.{j}"] for j in loop.joints], axis=1)
        keep("raw mj_step", raw(loop.model, tau))
        keep("plant (noise + fault)", plant(scenario, loop, tau))
        for k, v in stages(scenario, loop, res.columns).items():
            keep(k, v)
        for name, sc in variants.items():  # same repeat, raw on the variant's own τ
            b = vbest[name]
            t0 = time.perf_counter()
            vres = run_scenario(sc, seed=0)
            wall = (time.perf_counter() - t0) / sc.steps * 1e6
            vtau = np.stack([vres.columns[f"tau_cmd.{j}"] for j in loop.joints], axis=1)
            vraw = raw(loop.model, vtau)
            stack = fdi_stack(sc, vloops[name], vres.columns)
            for key, v in (("loop", wall), ("raw", vraw), ("stack", stack)):
                b[key] = min(b.get(key, np.inf), v)
            b.setdefault("ratios", []).append(wall / vraw)
    r = best["raw mj_step"]
    layers = ("plant (noise + fault)", "observer", "detector", "controller+reference")
    best["runner + recording (rest)"] = best["closed loop (run_scenario)"] - sum(
        best[k] for k in layers
    )
    obs = instantiate_stages(scenario, scenario.name, loop.nominal).observer
    print(f"{args.scenario.name}: {args.duration:g} s = {steps} ticks, best of {args.repeats}")
    print(f"observer: {obs.name} {obs.scheme} model_eval={obs.model_eval}")
    print(f"mujoco {mujoco.__version__}, numpy {np.__version__}")
    for k in ("raw mj_step", *layers, "runner + recording (rest)", "closed loop (run_scenario)"):
        print(f"{k:28s} {best[k]:8.2f} us/tick  {best[k] / r:6.2f}x raw")
    stack = best["observer"] + best["detector"]
    print(f"{'ch4 stack (bank+detector)':28s} {stack:8.2f} us/tick  {stack / r:6.2f}x raw")
    ratio = best["closed loop (run_scenario)"] / r
    print(f"closed loop / raw mj_step = {ratio:.2f}x (target <= 10x)")
    for name, b in vbest.items():
        per = ", ".join(f"{x:.2f}" for x in b["ratios"])
        print(
            f"[{name}] closed loop {b['loop']:.2f} us/tick, raw mj_step {b['raw']:.2f}, "
            f"FDI stack {b['stack']:.2f}: best/best {b['loop'] / b['raw']:.2f}x raw "
            f"(per repeat: {per}; target <= 10x)"
        )
    if args.profile:
        prof = cProfile.Profile()
        prof.runcall(run_scenario, scenario, 0)
        pstats.Stats(prof).sort_stats("tottime").print_stats(25)


if __name__ == "__main__":
    main()
