"""A versioned benchmark suite: a plant and task every run shares, the fault cases, and
seeds split into train, validation and test (docs/benchmark.md, suites/README.md).

A suite file is YAML::

    suite: fdi-anat5          # its name
    version: 1                # changes whenever the content does (the hash is checked)
    kind: fdi                 # fdi: methods are detectors; ftc: controllers
    base: {...}               # the scenario every run starts from (no fdi, no faults)
    joints: [q1, q2, q3, q4, q5]
    onsets: [3.0, 5.0]        # [s]; a case's onset is drawn from these by its seed
    multipliers: [1, 2, 5, 10]
    profiles: {abrupt: {}, incipient: {rate: 2.0}, intermittent: {period: 1.0, duty: 0.5}}
    classes:                  # <target>.<mode>: the fault type, its floor per joint
      sensor.bias: {floor: {q1: 1.0e-4, q2: 1.0e-3, ...}}
      sensor.drift: {type: bias, profile: ramp, ramp_time: 2.0, floor: ...}
      actuator.stuck: {}      # no magnitude
    fault_free: 0.2           # fault-free runs, as a share of the faulty ones
    splits: {train: 1, validation: 1, test: 2}   # seeds per case
    calibration_runs: 20      # fault-free train seeds a detector is calibrated on
    calibration_rate: 1.0e-5  # its per-sample exceedance probability (anat-mj calibrate)

**Seeds.** Every run's seed is derived from the suite's name, version, split, case and
replicate by SHA-256, then placed in its split's own range: train seeds lie in
[2^20, 2^31), validation in [2^31, 2^32), test in [2^32, 2^62). A seed therefore
tells its split, and anything that records the seeds it read (a calibration file, a
training log) shows whether it read a test seed: ``anat-mj bench`` refuses a method
whose calibration did, and the tests check that no committed artefact does.
"""

from __future__ import annotations

import copy
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from anat_mj.config.scenario import read_yaml
from anat_mj.errors import ScenarioError
from anat_mj.faults.spec import MENU, PROFILE_PARAMS

__all__ = [
    "SPLITS",
    "SPLIT_RANGES",
    "Case",
    "Suite",
    "SuiteError",
    "load_suite",
    "resolve_suite",
    "split_of_seed",
    "suites_dir",
]

SPLITS = ("train", "validation", "test")
#: Each split's seed range [lo, hi).
SPLIT_RANGES = {"train": (2**20, 2**31), "validation": (2**31, 2**32), "test": (2**32, 2**62)}
_TOP = {"suite", "version", "kind", "description", "base", "joints", "onsets", "multipliers"}
_TOP |= {"profiles", "classes", "fault_free", "splits", "calibration_runs", "content_hash"}
_TOP |= {"calibration_rate"}
#: Keys of a class entry besides its floor.
_CLASS_KEYS = {"type", "profile", "ramp_time", "floor", "profiles"}


class SuiteError(ScenarioError):
    """An invalid suite file, split or case; the message names the file and the key."""


def suites_dir() -> Path:
    """The folder of the versioned suites: ``anat_mj/_suites`` in a wheel (see
    pyproject.toml), the repository's ``suites/`` in a checkout."""
    package = Path(__file__).resolve().parents[1]
    bundled = package / "_suites"
    return bundled if bundled.is_dir() else package.parent / "suites"


def split_of_seed(seed: int) -> str | None:
    """The split whose range holds ``seed``, or None (a seed of no suite split)."""
    return next((s for s, (lo, hi) in SPLIT_RANGES.items() if lo <= seed < hi), None)


@dataclass(frozen=True)
class Case:
    """One fault case of a suite (or a fault-free one, ``target`` None).

    Attributes:
        id: ``sensor.bias/q3/x2/abrupt``, or ``fault_free/<i>``.
        fault_class: ``<target>.<mode>`` (``sensor.drift``), or ``fault_free``.
        target, type, joint: The fault's, as FaultSpec has them (joint None: payload).
        multiplier: The magnitude in floors (None: a type without magnitude).
        magnitude: In the type's units (docs/faults.md).
        profile: Its profile, and that profile's parameters in ``params``.
    """

    id: str
    fault_class: str
    target: str | None = None
    type: str | None = None
    joint: str | None = None
    multiplier: float | None = None
    magnitude: float | None = None
    profile: str | None = None
    params: dict[str, float] = field(default_factory=dict)

    def fault(self, onset: float) -> dict[str, Any] | None:
        """The scenario's fault mapping at ``onset`` [s] (None when fault-free)."""
        if self.target is None:
            return None
        out: dict[str, Any] = {"id": "fault", "target": self.target, "type": self.type}
        if self.joint is not None:
            out["joint"] = self.joint
        if self.magnitude is not None:
            out["magnitude"] = self.magnitude
        return {**out, "onset": onset, "profile": self.profile, **self.params}


@dataclass(frozen=True)
class Suite:
    """A parsed, checked suite file (:func:`load_suite`)."""

    source: str
    name: str
    version: int
    kind: str
    base: dict[str, Any]
    onsets: tuple[float, ...]
    cases: tuple[Case, ...]
    splits: dict[str, int]
    calibration_runs: int
    content_hash: str
    description: str = ""
    calibration_rate: float = 1e-5

    @property
    def label(self) -> str:
        """``fdi-anat5-v1``."""
        return f"{self.name}-v{self.version}"

    def seed(self, split: str, case: str, replicate: int) -> int:
        """The seed of one run, in its split's range (module docstring)."""
        lo, hi = SPLIT_RANGES[split]
        key = f"{self.label}/{split}/{case}/{replicate}".encode()
        draw = int.from_bytes(hashlib.sha256(key).digest()[:8], "big")
        return lo + draw % (hi - lo)

    def runs(self, split: str) -> list[tuple[Case, int, float]]:
        """Every run of a split: (case, seed, onset [s]), in case order."""
        if split not in self.splits:
            raise SuiteError(f"{self.source}: split {split!r}: expected one of {list(SPLITS)}")
        out = []
        for case in self.cases:
            for rep in range(self.splits[split]):
                seed = self.seed(split, case.id, rep)
                out.append((case, seed, self.onsets[seed % len(self.onsets)]))
        return out

    def calibration_seeds(self) -> list[int]:
        """The fault-free train seeds a detector is calibrated on."""
        free = [c for c in self.cases if c.target is None]
        seeds = [self.seed("train", c.id, rep) for rep in range(self.splits["train"]) for c in free]
        return seeds[: self.calibration_runs]


def load_suite(path: str | Path) -> Suite:
    """Read and check a suite file.

    Raises:
        SuiteError: Naming the file, the key path and what was expected.
    """
    path = Path(path)
    if not path.is_file():
        raise SuiteError(f"{path}: no such suite file")
    try:
        data = read_yaml(path, what="suite")
    except ScenarioError as exc:
        raise SuiteError(str(exc)) from None
    return parse_suite(data, str(path))


def _fail(source: str, key: str, message: str) -> SuiteError:
    return SuiteError(f"{source}: {key}: {message}")


def content_hash(data: dict[str, Any]) -> str:
    """SHA-256 of the suite's content (every key but ``content_hash``), canonical JSON."""
    body = {k: v for k, v in data.items() if k != "content_hash"}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def parse_suite(data: Any, source: str) -> Suite:
    """Check a suite mapping (see the module docstring); SuiteError otherwise."""
    if not isinstance(data, dict):
        raise _fail(source, "(top level)", f"expected a mapping, got {type(data).__name__}")
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise _fail(source, unknown[0], f"unknown suite key; expected some of {sorted(_TOP)}")
    for key in ("suite", "version", "kind", "base", "classes", "splits", "content_hash"):
        if key not in data:
            raise _fail(source, key, "missing")
    digest = content_hash(data)
    if data["content_hash"] != digest:
        raise _fail(
            source,
            "content_hash",
            f"the suite's content changed (its hash is now {digest}): give it a new "
            "version and write that hash here",
        )
    version = data["version"]
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise _fail(source, "version", f"expected an integer >= 1, got {version!r}")
    if data["kind"] not in ("fdi", "ftc"):
        raise _fail(source, "kind", f"expected fdi or ftc, got {data['kind']!r}")
    base = data["base"]
    if not isinstance(base, dict) or "faults" in base or "fdi" in base:
        raise _fail(source, "base", "expected a scenario mapping without faults and fdi")
    joints = _list(source, "joints", data.get("joints", ["q1", "q2", "q3", "q4", "q5"]), str)
    onsets = tuple(_list(source, "onsets", data.get("onsets", [3.0]), (int, float)))
    multipliers = _list(source, "multipliers", data.get("multipliers", [1, 2, 5, 10]), (int, float))
    profiles = _profiles(source, data.get("profiles", {"abrupt": {}}))
    cases = _cases(source, data["classes"], joints, multipliers, profiles)
    share = data.get("fault_free", 0.2)
    if not isinstance(share, (int, float)) or not 0 < share <= 10:
        raise _fail(source, "fault_free", f"expected a share in (0, 10], got {share!r}")
    free = max(1, round(share * len(cases)))
    cases += [Case(id=f"fault_free/{i}", fault_class="fault_free") for i in range(free)]
    splits = _splits(source, data["splits"])
    runs = data.get("calibration_runs", 20)
    if (
        not isinstance(runs, int)
        or isinstance(runs, bool)
        or not 2 <= runs <= free * splits["train"]
    ):
        raise _fail(
            source,
            "calibration_runs",
            f"expected an integer in [2, {free * splits['train']}] (the fault-free train runs), "
            f"got {runs!r}",
        )
    rate = data.get("calibration_rate", 1e-5)
    if not isinstance(rate, float) or not 0 < rate < 1:
        raise _fail(source, "calibration_rate", f"expected a number in (0, 1), got {rate!r}")
    return Suite(
        source, str(data["suite"]), version, data["kind"], copy.deepcopy(base), onsets,
        tuple(cases), splits, runs, digest, str(data.get("description", "")), rate,
    )  # fmt: skip


def _list(source: str, key: str, value: Any, kind: type | tuple[type, ...]) -> list[Any]:
    if (
        not isinstance(value, list)
        or not value
        or not all(isinstance(v, kind) and not isinstance(v, bool) for v in value)
    ):
        raise _fail(source, key, f"expected a non-empty list, got {value!r}")
    return value


def _profiles(source: str, value: Any) -> dict[str, dict[str, float]]:
    if not isinstance(value, dict) or not value:
        raise _fail(source, "profiles", f"expected a mapping profile -> parameters, got {value!r}")
    for name, params in value.items():
        if name not in PROFILE_PARAMS:
            raise _fail(source, f"profiles.{name}", f"expected one of {sorted(PROFILE_PARAMS)}")
        if not isinstance(params, dict) or set(params) != set(PROFILE_PARAMS[name]):
            raise _fail(
                source, f"profiles.{name}", f"expected the parameters {PROFILE_PARAMS[name]}"
            )
    return value


def _splits(source: str, value: Any) -> dict[str, int]:
    if not isinstance(value, dict) or set(value) != set(SPLITS):
        raise _fail(source, "splits", f"expected seeds per case for each of {list(SPLITS)}")
    for name, n in value.items():
        if not isinstance(n, int) or isinstance(n, bool) or n < 1:
            raise _fail(source, f"splits.{name}", f"expected an integer >= 1, got {n!r}")
    return dict(value)


def _cases(
    source: str,
    classes: Any,
    joints: list[str],
    multipliers: list[float],
    profiles: dict[str, dict[str, float]],
) -> list[Case]:
    if not isinstance(classes, dict) or not classes:
        raise _fail(source, "classes", "expected a mapping <target>.<mode> -> its entry")
    out: list[Case] = []
    for name, entry in classes.items():
        key = f"classes.{name}"
        target, _, mode = str(name).partition(".")
        if target not in MENU:
            raise _fail(source, key, f"expected <target>.<mode>, target one of {sorted(MENU)}")
        entry = entry or {}
        if not isinstance(entry, dict) or set(entry) - _CLASS_KEYS:
            raise _fail(source, key, f"expected a mapping of some of {sorted(_CLASS_KEYS)}")
        kind = entry.get("type", mode)
        if kind not in MENU[target]:
            raise _fail(source, f"{key}.type", f"expected one of {sorted(MENU[target])}")
        out += _class_cases(source, key, str(name), target, kind, entry, joints, multipliers,
                            profiles)  # fmt: skip
    return out


def _class_cases(
    source: str,
    key: str,
    name: str,
    target: str,
    kind: str,
    entry: dict[str, Any],
    joints: list[str],
    multipliers: list[float],
    profiles: dict[str, dict[str, float]],
) -> list[Case]:
    """Every case of one class: its joints × multipliers × profiles."""
    if "profile" in entry:  # one fixed profile (a drift is a bias under a ramp)
        fixed = str(entry["profile"])
        params = {p: float(entry[p]) for p in PROFILE_PARAMS.get(fixed, ()) if p in entry}
        if fixed not in PROFILE_PARAMS or set(params) != set(PROFILE_PARAMS[fixed]):
            raise _fail(
                source, f"{key}.profile", f"expected a profile with its parameters {PROFILE_PARAMS}"
            )
        shapes = {fixed: params}
    else:
        wanted = entry.get("profiles", list(profiles))
        shapes = {p: profiles[p] for p in wanted if p in profiles}
    sized = MENU[target][kind] is not None
    floors = entry.get("floor")
    if sized and floors is None:
        raise _fail(source, f"{key}.floor", "required: the magnitude of one floor")
    where = ["tool"] if kind == "payload" else joints
    out = []
    for joint in where:
        floor = floors.get(joint) if isinstance(floors, dict) else floors
        if sized and not isinstance(floor, (int, float)):
            raise _fail(source, f"{key}.floor.{joint}", f"expected a number, got {floor!r}")
        lo, hi = MENU[target][kind] or (0.0, 0.0)
        seen: set[float] = set()
        for mult in multipliers if sized else [None]:
            magnitude = None if mult is None else min(float(floor) * mult, hi)
            if magnitude is not None and (magnitude in seen or magnitude < lo):
                continue  # a magnitude clipped to the type's range is its one case
            if magnitude is not None:
                seen.add(magnitude)
            for profile, params in shapes.items():
                x = "" if mult is None else f"/x{mult:g}"
                out.append(Case(
                    id=f"{name}/{joint}{x}/{profile}", fault_class=name, target=target,
                    type=kind, joint=None if joint == "tool" else joint, multiplier=mult,
                    magnitude=magnitude, profile=profile, params=dict(params),
                ))  # fmt: skip
    return out


def resolve_suite(name: str) -> Path:
    """A suite file: a path, or the name of a suite in the suites folder
    (``fdi-anat5-v1``, with or without ``.yaml``).

    Raises:
        SuiteError: Neither, with the suites there are.
    """
    path = Path(name)
    if path.is_file():
        return path
    folder = suites_dir()
    candidate = folder / (name if name.endswith(".yaml") else f"{name}.yaml")
    if candidate.is_file():
        return candidate
    known = sorted(p.stem for p in folder.glob("*.yaml"))
    raise SuiteError(f"suite {name!r}: no such file or suite; expected a path or one of {known}")
