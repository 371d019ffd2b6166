"""The benchmark (anat_mj/bench, `anat-mj bench`, docs/benchmark.md): suites and their
seed splits, the scorecard's figures against the per-run rows, determinism, and bad
input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

from anat_mj.bench.fdi_card import auprc, auroc
from anat_mj.bench.suite import SPLIT_RANGES, SuiteError, content_hash, load_suite, split_of_seed

ROOT = Path(__file__).resolve().parents[1]
SUITES = ROOT / "suites"
MOMENTUM = SUITES / "methods" / "momentum.yaml"
#: Each committed suite's content hash: a suite whose content changes must change its
#: version (a new file), never this hash.
COMMITTED = {
    "fdi-anat5-v1": "09add783d3435319fe45e3e2952f19b2ab2295ea3a4bbc7f6cf020de79062f94",
    "ftc-anat5-v1": "9c458bd243e42baf24048ff0fcdfcf97947d92a450223f12dcbb25c82265248e",
}


def bench(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "anat_mj.cli", "bench", *args, "--no-progress"],
        capture_output=True, text=True, timeout=600, cwd=cwd,
    )  # fmt: skip


def write_suite(path: Path, **changes) -> Path:
    """A small suite from fdi-anat5-v1: 4 s runs, two actuator-bias cases per joint
    pair, stuck sensors and as many fault-free runs, calibrated on 3 train seeds."""
    data = yaml.safe_load((SUITES / "fdi-anat5-v1.yaml").read_text())
    data.update(suite="tiny", onsets=[2.5], multipliers=[1, 10], joints=["q2", "q3"],
                profiles={"abrupt": {}}, fault_free=1.0, calibration_runs=3,
                calibration_rate=1.0e-3)  # fmt: skip
    data["base"]["duration"] = 4.0
    data["classes"] = {"actuator.bias": data["classes"]["actuator.bias"], "sensor.stuck": {}}
    data.update(changes)
    data["content_hash"] = content_hash(data)
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_committed_suite_has_the_cases_its_file_describes():
    suite = load_suite(SUITES / "fdi-anat5-v1.yaml")
    by_class: dict[str, int] = {}
    for case in suite.cases:
        by_class[case.fault_class] = by_class.get(case.fault_class, 0) + 1
    # 5 joints × 4 multipliers × 3 profiles; drift has one profile (ramp); magnitude-free
    # types have no multiplier; loss of effectiveness is clipped at 1 (14 magnitudes)
    assert by_class == {
        "sensor.bias": 60, "sensor.scale": 60, "sensor.drift": 20, "sensor.stuck": 15,
        "sensor.noise": 60, "actuator.bias": 60, "actuator.loss_of_effectiveness": 42,
        "actuator.stuck": 15, "actuator.float": 15, "component.payload": 12,
        "component.friction": 60, "fault_free": 251,
    }  # fmt: skip
    assert len(suite.runs("test")) == 670 >= 500
    assert max(c.magnitude or 0 for c in suite.cases if c.type == "loss_of_effectiveness") == 1.0


def test_seeds_lie_in_their_split_range_are_stable_and_never_shared():
    suite = load_suite(SUITES / "fdi-anat5-v1.yaml")
    seen: dict[str, set[int]] = {}
    for split, (lo, hi) in SPLIT_RANGES.items():
        seeds = [seed for _, seed, _ in suite.runs(split)]
        assert all(lo <= s < hi and split_of_seed(s) == split for s in seeds)
        assert len(set(seeds)) == len(seeds)
        seen[split] = set(seeds)
    assert not (seen["train"] & seen["test"]) and not (seen["validation"] & seen["test"])
    assert set(suite.calibration_seeds()) <= seen["train"]
    # derived from the suite's name, version, split and case: the same on every load
    assert suite.runs("test") == load_suite(SUITES / "fdi-anat5-v1.yaml").runs("test")
    assert suite.seed("test", "fault_free/0", 0) == 2**32 + int.from_bytes(
        __import__("hashlib").sha256(b"fdi-anat5-v1/test/fault_free/0/0").digest()[:8], "big"
    ) % (2**62 - 2**32)


def test_a_committed_suite_keeps_its_content_for_its_version():
    for path in sorted(SUITES.glob("*.yaml")):
        data = yaml.safe_load(path.read_text())
        label = f"{data['suite']}-v{data['version']}"
        assert path.stem == label
        assert COMMITTED[label] == data["content_hash"], (
            f"{path}: a new content needs a new version"
        )
        assert load_suite(path).content_hash == data["content_hash"]


def test_an_edited_suite_without_a_new_hash_is_refused(tmp_path):
    path = write_suite(tmp_path / "tiny.yaml")
    text = path.read_text().replace("multipliers:\n- 1\n- 10", "multipliers:\n- 1\n- 20")
    path.write_text(text)
    with pytest.raises(SuiteError, match=r"content_hash: the suite's content changed"):
        load_suite(path)


def test_auroc_and_auprc_against_hand_computed_values():
    assert auroc([3, 4], [1, 2]) == 1.0 and auroc([1, 2], [3, 4]) == 0.0
    assert auroc([2], [2]) == 0.5
    assert auroc([1, 3], [2]) == 0.5  # one pair won, one lost
    assert auprc([3, 4], [1, 2]) == 1.0
    # scores 4 (pos), 3 (neg), 2 (pos): precision 1 at recall 1/2, 2/3 at recall 1
    assert auprc([4, 2], [3]) == pytest.approx(0.5 * 1 + 0.5 * 2 / 3)
    assert auroc([], [1]) is None and auprc([], [1]) is None


@pytest.fixture(scope="module")
def tiny_bench(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bench")
    suite = write_suite(tmp / "tiny.yaml")
    runs = []
    for jobs in ("1", "2"):
        out = tmp / f"out_j{jobs}"
        proc = bench(str(suite), "--method", str(MOMENTUM), "--out", str(out), "-j", jobs)
        assert proc.returncode == 0, proc.stderr
        runs.append(out)
    return suite, runs


def test_two_runs_give_the_same_scorecard_whatever_the_workers(tiny_bench):
    _, (one, two) = tiny_bench
    assert (one / "scorecard.json").read_bytes() == (two / "scorecard.json").read_bytes()
    for name in ("scorecard.md", "detection.png", "roc.png"):
        assert (one / name).is_file()
    assert len(list(one.glob("calibration-*.json"))) == 1


def test_the_scorecard_counts_equal_the_per_run_rows(tiny_bench):
    suite_path, (out, _) = tiny_bench
    card = json.loads((out / "scorecard.json").read_text())
    rows = pq.read_table(out / "runs" / "results.parquet").to_pylist()
    suite = load_suite(suite_path)
    assert card["runs"] == len(rows) == len(suite.runs("test"))
    faulty = [r for r in rows if not r["name"].startswith("fault_free")]
    bias_x10 = [
        r for r in faulty if r["name"].startswith("actuator.bias/") and "/x10/" in r["name"]
    ]
    cell = card["detection"]["actuator.bias"]["x10"]
    assert cell["runs"] == len(bias_x10) == 2
    assert cell["detection_rate"] == np.mean([bool(r["fault0.detected"]) for r in bias_x10])
    alarms = sum(r["fault_free_alarms"] for r in rows)
    hours = sum(r["fault_free_time"] for r in rows) / 3600
    assert card["false_alarms"]["all_runs"]["false_alarms"] == alarms
    assert card["false_alarms"]["all_runs"]["fault_free_hours"] == pytest.approx(hours)
    # the fault-free time of a faulty run is its time before the onset, after startup
    fault_run = next(r for r in faulty if r["fault0.onset"] is not None)
    assert fault_run["fault_free_time"] == pytest.approx(2.5 - 1.0)
    # a fault-free run is scored from its drawn onset, as long a window as a faulty run's
    free = [r for r in rows if r["name"].startswith("fault_free")]
    assert {r["output.score_from"] for r in free} == {2.5}
    pos = [r["fault0.detection_score"] or 0.0 for r in faulty]
    neg = [r["fault_free_peak_score"] or 0.0 for r in rows if r["name"].startswith("fault_free")]
    assert card["threshold_free"]["all"]["auroc"] == auroc(pos, neg)
    truth = {f"actuator/{j}": f"actuator/{j}" for j in ("q2", "q3")}
    for true, isolated in truth.items():  # the momentum bank isolates actuator bias
        assert card["isolation"]["confusion"][true].get(isolated) == 2


def test_the_calibration_reads_only_train_seeds(tiny_bench):
    _, (out, _) = tiny_bench
    (path,) = out.glob("calibration-*.json")
    seeds = json.loads(path.read_text())["provenance"]["seeds"]
    assert len(seeds) == 3 and all(split_of_seed(s) == "train" for s in seeds)


def test_no_committed_calibration_reads_a_test_seed():
    files = [*ROOT.glob("scenarios/**/*.calibration.json"), *ROOT.glob("suites/**/*.json"),
             *ROOT.glob("docs/results/benchmark/**/*.json")]  # fmt: skip
    assert files
    for path in files:
        seeds = json.loads(path.read_text()).get("provenance", {}).get("seeds", [])
        assert not [s for s in seeds if split_of_seed(int(s)) == "test"], path


def test_a_method_calibrated_on_test_seeds_is_refused(tmp_path, tiny_bench):
    suite_path, (out, _) = tiny_bench
    (path,) = out.glob("calibration-*.json")
    calibration = json.loads(path.read_text())
    calibration["provenance"]["seeds"][0] = 2**32 + 5  # a test-split seed
    (tmp_path / "tuned.calibration.json").write_text(json.dumps(calibration))
    method = yaml.safe_load(MOMENTUM.read_text())
    method["fdi"]["detector"]["calibration"] = "tuned.calibration.json"
    (tmp_path / "tuned.yaml").write_text(yaml.safe_dump(method))
    proc = bench(str(suite_path), "--method", str(tmp_path / "tuned.yaml"), "--out",
                 str(tmp_path / "o"))  # fmt: skip
    assert proc.returncode == 2
    assert "read test-split seeds" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (["no-such-suite", "--method", str(MOMENTUM)], "expected a path or one of ['fdi-anat5-v1'"),
        (["fdi-anat5-v1", "--method", str(MOMENTUM), "--split", "holdout"],
         "--split holdout: expected one of ['train', 'validation', 'test']"),
        (["fdi-anat5-v1", "--method", "collections:OrderedDict"],
         "is not a detector or a controller"),
        (["fdi-anat5-v1", "--method", "anat_mj.control.pd:PDController"],
         "a controller does not fit a fdi suite; expected a detector"),
        (["fdi-anat5-v1", "--method", "nothing"], "expected a method file (.yaml) or module:Class"),
    ],
)  # fmt: skip
def test_bad_input_exits_2_with_the_choices(args, text, tmp_path):
    proc = bench(*args, "--out", str(tmp_path / "o"))
    assert proc.returncode == 2, proc.stderr
    assert text in proc.stderr and "Traceback" not in proc.stderr


def write_ftc_suite(path: Path) -> Path:
    """A small FTC suite from ftc-anat5-v1: 5 s runs, a 2 N*m actuator bias and a
    0.01 rad sensor bias on q3, calibrated on 3 train seeds."""
    data = yaml.safe_load((SUITES / "ftc-anat5-v1.yaml").read_text())
    data.update(suite="tinyftc", joints=["q3"], multipliers=[1], onsets=[2.5], fault_free=2.0,
                calibration_runs=3, calibration_rate=1.0e-3,
                splits={"train": 2, "validation": 1, "test": 1})  # fmt: skip
    data["base"]["duration"] = 5.0
    data["classes"] = {"actuator.bias": {"floor": {"q3": 2.0}},
                       "sensor.bias": {"floor": {"q3": 0.01}}}  # fmt: skip
    data["content_hash"] = content_hash(data)
    path.write_text(yaml.safe_dump(data))
    return path


def test_an_ftc_bench_judges_each_run_on_its_fault_free_twin(tmp_path):
    suite = write_ftc_suite(tmp_path / "tinyftc.yaml")
    method = SUITES / "methods" / "ftc_computed_torque.yaml"
    proc = bench(str(suite), "--method", str(method), "--out", str(tmp_path / "o"), "-j", "2")
    assert proc.returncode == 0, proc.stderr
    card = json.loads((tmp_path / "o" / "scorecard.json").read_text())
    free = pq.read_table(tmp_path / "o" / "fault_free" / "results.parquet").to_pylist()
    rows = pq.read_table(tmp_path / "o" / "runs" / "results.parquet").to_pylist()
    assert len(free) == 2 and len(rows) == 4  # two cases: a twin, the method and none
    twins = {(r["name"].removesuffix("#free"), r["seed"]): r for r in free}
    for r in rows:
        case, _, variant = r["name"].partition("#")
        twin = twins[case, r["seed"]]
        assert r["supervisor.response"] == ("auto" if variant == "method" else "none")
        assert r["recovery_band.source"] == "reference"
        assert r["recovery_band.band.q3"] == twin["recovery_band.band.q3"]
    cell = card["per_class"]["actuator.bias"]["q3"]
    none = next(r for r in rows if r["name"] == "actuator.bias/q3/x1/abrupt#none")
    auto = next(r for r in rows if r["name"] == "actuator.bias/q3/x1/abrupt#method")
    assert cell["none"]["peak_deviation"]["max"] == none["fault0.peak_deviation.q3"]
    assert cell["method"]["peak_deviation"]["max"] == auto["fault0.peak_deviation.q3"]
    # the momentum f-hat compensation pulls the arm back: a smaller peak than none's
    assert auto["fault0.peak_deviation.q3"] < none["fault0.peak_deviation.q3"]
    target = card["abrupt_actuator_target"]["per_joint"]["q3"]
    assert target["runs"] == 1 and target["within"] + sum(target["misses"].values()) == 1
