"""The sensor-fault tolerance table of docs/fault-tolerance.md.

For bias and scale faults on q2–q5 of anat5 at two magnitudes each, runs
``scenarios/examples/sensor_bias.yaml`` with its fault replaced, three ways on the same
seed: with the supervisor's response, with ``supervisor: {response: none}``, and
fault-free; prints the faulty joint's post-fault tracking RMSE [rad] of each, their
ratios, and the supervisor's first response.

    python benchmarks/sensor_tolerance.py --seed 2
    python benchmarks/sensor_tolerance.py --seed 11 --types scale
    python benchmarks/sensor_tolerance.py --seed 2 \
        --scenario scenarios/tolerance/sensor_bias_computed_torque.yaml

``--random N --rng K`` draws N variants instead (fault type, joint, onset in [2, 8] s,
magnitude: bias ±[0.01, 0.08] rad, scale ±[0.05, 0.4]; a seed in [0, 1000)) from
``numpy.random.default_rng(K)``:

    python benchmarks/sensor_tolerance.py --random 30 --rng 0

Both end with the counts. A response worse than none by more than 5 % is counted in
one of two categories: **none beats fault-free** (the faulty run without a response
tracks better than the fault-free one, e.g. a scale > 0 raising the PD's loop gain,
and the response is within 5 % of fault-free: it restored the designed loop) or
**real** (the response itself is off: the excess is not explained by the baseline).
Responses worse than 1.5× fault-free are counted too. The "identified" column is the
supervisor's final correction of the faulty sensor (``bias``, ``scale``, ``refused``,
``-`` when nothing was corrected), with ``?`` where bias and scale were not told apart
and ``→`` where a refinement switched the first identification.
"""

from __future__ import annotations

import argparse
import copy
from pathlib import Path

import numpy as np

from anat_mj.config.scenario import read_yaml
from anat_mj.loop.runner import run_scenario
from anat_mj.loop.validate import parse_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
DEFAULT_SCENARIO = SCENARIOS / "examples" / "sensor_bias.yaml"
MAGNITUDES = {"bias": (0.02, 0.05), "scale": (0.1, 0.3)}
JOINTS = ("q2", "q3", "q4", "q5")


def post_rmse(result, joint: str, onset: float) -> float:
    c = result.columns
    keep = c["t"] >= onset
    return float(np.sqrt(np.mean((c[f"qref.{joint}"][keep] - c[f"q.{joint}"][keep]) ** 2)))


def row(
    kind: str,
    joint: str,
    magnitude: float,
    seed: int,
    onset: float | None = None,
    scenario: Path = DEFAULT_SCENARIO,
) -> tuple[str, dict[str, float]]:
    base = read_yaml(scenario)
    base["output"] = {"rerun": False}
    base["faults"][0].update(type=kind, joint=joint, magnitude=magnitude, id="f")
    if onset is not None:
        base["faults"][0]["onset"] = onset
    onset = base["faults"][0]["onset"]
    rmse, found = {}, "-"
    for mode in ("free", "none", "auto"):
        data = copy.deepcopy(base)
        if mode == "free":
            data["faults"] = []
        data["supervisor"] = {"response": "auto" if mode == "auto" else "none"}
        result = run_scenario(parse_scenario(data, mode, base_dir=scenario.parent), seed=seed)
        rmse[mode] = post_rmse(result, joint, onset)
        if mode == "auto":
            found = identified(result.summary["responses"], joint)
    text = (
        f"| {kind} | {joint} | {magnitude:g} | {rmse['free']:.4f} | {rmse['none']:.4f} | "
        f"{rmse['auto']:.4f} | {rmse['auto'] / rmse['free']:.2f} | "
        f"{rmse['auto'] / rmse['none']:.2f} | {found} | {category(rmse)} |"
    )
    return text, rmse


def identified(events: list[dict], joint: str) -> str:
    """The supervisor's corrections of ``joint``'s sensor, in short."""
    kinds = []
    for event in events:
        action = event["action"]
        if event["joint"] != joint or event["target"] != "sensor":
            continue
        if action.startswith("reading of") or action.startswith("refined:"):
            kind = "scale" if " as a scale" in action else "bias"
            if " as a mix" in action:
                kind = "mix " + action.split("scale weight ")[1][:4]
            kinds.append(kind + ("?" if "not told apart" in action else ""))
        elif "ambiguous" in action and "refused" in action:
            kinds.append("refused?")
        elif action.startswith("guard: response undone"):
            kinds.append("undone")
    return "→".join(kinds) if kinds else "-"


def category(rmse: dict[str, float]) -> str:
    """``ok``, ``none beats fault-free`` or ``real`` (see the module's docstring), and
    ``>1.5×`` where the response is worse than 1.5× fault-free."""
    auto, none, free = rmse["auto"], rmse["none"], rmse["free"]
    tags = []
    if auto > 1.05 * none:
        tags.append("none beats fault-free" if none < free and auto <= 1.05 * free else "real")
    if auto > 1.5 * free:
        tags.append(">1.5×")
    return ", ".join(tags) if tags else "ok"


def counts(rows: list[dict[str, float]]) -> str:
    cats = [category(r) for r in rows]
    worse = sum("real" in c or "none beats" in c for c in cats)
    baseline = sum("none beats" in c for c in cats)
    real = sum("real" in c for c in cats)
    over = sum(">1.5×" in c for c in cats)
    strict = sum(r["auto"] > r["none"] for r in rows)
    return (
        f"\n{len(rows)} variants: worse than none by > 5 %: {worse} "
        f"({baseline} none beats fault-free, {real} real); worse than 1.5× fault-free: "
        f"{over}; worse than none at all: {strict}"
    )


def random_variants(n: int, rng_seed: int, scenario: Path) -> None:
    rng = np.random.default_rng(rng_seed)
    rows = []
    print(
        "| fault | joint | m | onset [s] | seed | fault-free | none | response "
        "| response / fault-free | response / none | identified | category |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for _ in range(n):
        kind = str(rng.choice(["bias", "scale"]))
        joint = str(rng.choice(JOINTS))
        onset = round(float(rng.uniform(2, 8)), 3)
        span = (0.01, 0.08) if kind == "bias" else (0.05, 0.4)
        magnitude = round(float(rng.uniform(*span) * rng.choice([-1, 1])), 4)
        seed = int(rng.integers(0, 1000))
        text, rmse = row(kind, joint, magnitude, seed, onset, scenario)
        cells = text.split(" | ")
        print(" | ".join([*cells[:3], f"{onset:g}", str(seed), *cells[3:]]), flush=True)
        rows.append(rmse)
    print(counts(rows))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=2)
    parser.add_argument("--types", nargs="+", choices=sorted(MAGNITUDES), default=["bias", "scale"])
    parser.add_argument("--onset", type=float, help="fault onset [s] (default: the scenario's)")
    parser.add_argument("--random", type=int, help="draw this many variants instead")
    parser.add_argument("--rng", type=int, default=0, help="seed of the variant draw")
    parser.add_argument(
        "--scenario",
        type=Path,
        default=DEFAULT_SCENARIO,
        help="the scenario whose fault is replaced (default: the README's example, PD)",
    )
    args = parser.parse_args()
    if args.random:
        random_variants(args.random, args.rng, args.scenario)
        return
    print(
        "| fault | joint | m | fault-free | none | response | response / fault-free "
        "| response / none | identified | category |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for kind in args.types:
        for joint in JOINTS:
            for magnitude in MAGNITUDES[kind]:
                text, rmse = row(kind, joint, magnitude, args.seed, args.onset, args.scenario)
                print(text, flush=True)
                rows.append(rmse)
    print(counts(rows))


if __name__ == "__main__":
    main()
