"""A plug-in observer in a batch against the built-in momentum observer, in one run.

    python benchmarks/bench_plugin.py [--worlds 32] [--duration 2.0] [--repeats 3]

The plug-in is docs/examples/first_order_momentum.py (written against the public stage
contract, docs/extending.md); the built-in is ``momentum`` (second-order velocity,
matched filter). Both run the chapter-3 momentum scenario (an actuator bias, PD, fixed
thresholds) as one ``run_batch`` of W worlds, seeds 0…W−1, interleaved rounds, best of
each kept (this host's speed drifts by tens of percent within minutes). Issue 24's
target: the plug-in costs at most 1.2x the built-in per world-step.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tests"))

from test_plugin_batch import plugin_scenarios  # noqa: E402

from anat_mj.loop.batch import run_batch  # noqa: E402


def builtin(scenarios: list) -> list:
    """The same worlds with the built-in ``momentum`` observer."""
    return [s.model_copy(update={"fdi": _momentum(s.fdi)}) for s in scenarios]


def _momentum(fdi):  # the bank's observer swapped, the detector kept
    observer = fdi.observer.model_copy(update={"type": "momentum"})
    return fdi.model_copy(update={"observer": observer})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=32)
    parser.add_argument("--duration", type=float, default=2.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    plugin = plugin_scenarios(args.worlds, duration=args.duration, onset=args.duration / 2)
    variants = {"plug-in (first_order_momentum)": plugin, "built-in momentum": builtin(plugin)}
    steps = args.worlds * plugin[0].steps
    best = {name: float("inf") for name in variants}
    for _ in range(args.repeats):
        for name, scenarios in variants.items():
            t0 = time.perf_counter()
            run_batch(scenarios)
            best[name] = min(best[name], (time.perf_counter() - t0) / steps * 1e6)
    for name, us in best.items():
        print(f"{name:32s} {us:7.2f} us per world-step ({args.worlds} worlds)")
    plug, base = best.values()
    print(f"plug-in / built-in = {plug / base:.2f}x (target <= 1.2x)")


if __name__ == "__main__":
    main()
