"""Which computed-torque gains and momentum-observer gain recover fastest from abrupt
actuator faults: each configuration scored with ``anat-mj bench`` on the VALIDATION
split of ftc-anat5-v1's abrupt actuator biases on q2..q5 (a sub-suite written here;
the test split is never read). Prints, per configuration, the share recovered within
0.5 s and the median recovery time.

    python benchmarks/ftc_gain_study.py --out /tmp/ftc_study [-j 2]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import yaml

from anat_mj.bench.suite import content_hash, suites_dir

#: (name, computed-torque kp [1/s²], kd [1/s], momentum gain K [1/s], compensation:
#: "loop" = f̂ subtracted after an isolation, "always" = from t = 0, a disturbance observer)
CONFIGS = [
    ("ct100_k10", 100.0, 20.0, 10.0, "loop"),
    ("ct400_k10", 400.0, 40.0, 10.0, "loop"),
    ("ct1600_k10", 1600.0, 80.0, 10.0, "loop"),
    ("ct400_k30", 400.0, 40.0, 30.0, "loop"),
    ("ct1600_k30", 1600.0, 80.0, 30.0, "loop"),
    ("dob_ct400_k30", 400.0, 40.0, 30.0, "always"),
    ("dob_ct1600_k30", 1600.0, 80.0, 30.0, "always"),
    ("dob_ct1600_k60", 1600.0, 80.0, 60.0, "always"),
]


def sub_suite(out: Path) -> Path:
    data = yaml.safe_load((suites_dir() / "ftc-anat5-v1.yaml").read_text())
    data.update(suite="ftc-anat5-study", joints=["q2", "q3", "q4", "q5"], multipliers=[1, 2],
                calibration_runs=12)  # fmt: skip
    data["classes"] = {"actuator.bias": data["classes"]["actuator.bias"]}
    data["fault_free"] = 3.0  # enough fault-free train seeds to calibrate on
    data["content_hash"] = content_hash(data)
    path = out / "study-suite.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("-j", "--jobs", default="2")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    suite = sub_suite(args.out)
    for name, kp, kd, gain, compensation in CONFIGS:
        controller = {"type": "computed_torque", "kp": kp, "kd": kd,
                      "compensation": compensation, "fhat_source": "momentum"}  # fmt: skip
        method = {
            "name": name, "kind": "controller", "controller": controller,
            "fdi": {"observer": {"type": "momentum", "gain": gain},
                    "detector": {"type": "threshold", "persistence": 0.02, "startup": 1.0}},
            "supervisor": {"response": "auto"},
        }  # fmt: skip
        path = args.out / f"{name}.yaml"
        path.write_text(yaml.safe_dump(method))
        subprocess.run(
            [sys.executable, "-m", "anat_mj.cli", "bench", str(suite), "--method", str(path),
             "--split", "validation", "--out", str(args.out / name), "-j", args.jobs,
             "--no-progress", "--resume"],
            check=True,
        )  # fmt: skip
        card = json.loads((args.out / name / "scorecard.json").read_text())
        cells = card["per_class"]["actuator.bias"]
        within = [c["method"]["within_target"] for c in cells.values()]
        times = {j: c["method"]["recovery_time"]["median"] for j, c in cells.items()}
        peaks = {j: c["method"]["peak_deviation"]["max"] for j, c in cells.items()}
        print(f"{name}: within 0.5 s {within}, median recovery {times}, peak {peaks}")


if __name__ == "__main__":
    main()
