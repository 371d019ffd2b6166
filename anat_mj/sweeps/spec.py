"""The sweep file and its expansion into concrete, identified runs.

Shape (every key but ``base`` optional; docs/sweeps.md has the details)::

    name: my_sweep                  # default: the file's stem
    base: ../examples/sensor_bias.yaml   # a path relative to this file, a list of
                                    # paths (an implicit axis ``base``), or a mapping
    set: {duration: 1.0}            # constant overrides, applied before the axes
    grid: {faults[0].joint: [q2, q3]}          # every combination
    zip: {a: [1, 2], b: [3, 4]}                # equal-length lists, advanced together
    random:                                    # ``count`` draws, crossed with the rest
      count: 20
      faults[0].magnitude: {uniform: [0.01, 0.1]}
    seeds: 1                        # replicates per point: N (seeds s..s+N-1) or a list
    seed: 0                         # seeds the generator of the random draws
    group_by: [faults[0].joint]     # default grouping of the summary table

Runs are ordered base × grid × zip × random × seeds. The random draws are made once
and shared by every grid/zip point (common random numbers: comparisons across grid
points are paired). A run's id is a hash of its resolved scenario mapping and seed.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from anat_mj.config.scenario import read_yaml, resolve_relative_files
from anat_mj.config.suggest import did_you_mean
from anat_mj.errors import ScenarioError
from anat_mj.sweeps.keypath import KeyPathError, parse_key_path, set_path

__all__ = [
    "RandomAxis",
    "RunPoint",
    "Sweep",
    "SweepError",
    "canonical_json",
    "combination_count",
    "count_runs",
    "expand",
    "is_int",
    "load_sweep",
    "max_runs",
    "parse_sweep",
    "quick_count",
    "run_id_of",
]

_TOP_KEYS = {"name", "description", "base", "set", "grid", "zip", "random", "seeds", "seed"}
_TOP_KEYS |= {"group_by"}
DISTRIBUTIONS = ("uniform", "loguniform", "normal", "integers", "choice")


class SweepError(ScenarioError):
    """An invalid sweep file; the message names the file and the key."""


@dataclass(frozen=True)
class RandomAxis:
    """One randomly drawn axis: ``{uniform: [lo, hi]}`` and friends."""

    key: str
    dist: str
    args: tuple[Any, ...]

    def draw(self, rng: np.random.Generator) -> Any:
        """One value, as a plain Python scalar."""
        if self.dist == "uniform":
            return float(rng.uniform(*self.args))
        if self.dist == "loguniform":
            lo, hi = np.log(self.args[0]), np.log(self.args[1])
            return float(np.exp(rng.uniform(lo, hi)))
        if self.dist == "normal":
            return float(rng.normal(*self.args))
        if self.dist == "integers":
            return int(rng.integers(self.args[0], self.args[1], endpoint=True))
        return copy.deepcopy(self.args[int(rng.integers(len(self.args)))])


@dataclass(frozen=True)
class RunPoint:
    """One concrete run of a sweep.

    Attributes:
        run_id: 16 hex digits of SHA-256 over the canonical JSON of the resolved
            scenario mapping and the seed.
        index: Position in expansion order.
        values: The swept values, by axis key path (``seed`` included).
        scenario: The resolved scenario mapping (its ``seed`` key set).
        seed: The run's seed.
        changed: The key paths the sweep file sets or sweeps over the base (a
            calibration that differs from the run only in those is a warning).
    """

    run_id: str
    index: int
    values: dict[str, Any]
    scenario: dict[str, Any]
    seed: int
    changed: tuple[str, ...] = ()

    def label(self) -> str:
        """``run <id> (key=value, ...)`` for messages."""
        inner = ", ".join(f"{k}={v!r}" for k, v in self.values.items())
        return f"run {self.run_id} ({inner})"


@dataclass
class Sweep:
    """A parsed sweep file."""

    source: str
    name: str
    bases: list[tuple[str | None, dict[str, Any]]]
    overrides: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, list[Any]] = field(default_factory=dict)
    zipped: dict[str, list[Any]] = field(default_factory=dict)
    random: list[RandomAxis] = field(default_factory=list)
    count: int = 0
    seeds: list[int] | int = 1
    seed: int = 0
    group_by: list[str] | None = None
    description: str = ""
    #: The sweep file's folder: run ids name calibration files relative to it.
    root: Path | None = None

    @property
    def axes(self) -> list[str]:
        """Every swept key path, in column order (``seed`` last)."""
        names = ["base"] if len(self.bases) > 1 else []
        names += [*self.grid, *self.zipped, *(a.key for a in self.random)]
        return [*names, "seed"] if "seed" not in names else names

    @property
    def changed(self) -> tuple[str, ...]:
        """Every scenario key path the sweep file sets (``set:``) or sweeps."""
        swept = (a for a in self.axes if a not in ("base", "seed"))
        return tuple(dict.fromkeys([*self.overrides, *swept]))

    @property
    def groupable(self) -> list[str]:
        """The columns every row has before any run ends, so a summary may group by
        them: the swept axes, the run id, the scenario and observer names, the status
        and the attempts. Metrics are not: a group per metric value is no summary."""
        return ["run_id", *self.axes, "scenario", "observer", "status", "attempts"]

    def check_group_by(self, by: list[str], where: str) -> None:
        """Raise SweepError for a column outside :attr:`groupable`.

        Args:
            by: The grouping columns.
            where: Where they came from, for the message: ``--group-by``, or
                ``FILE: group_by`` (then the entry's index is named too).
        """
        groupable = self.groupable
        for i, key in enumerate(by):
            if key not in groupable:
                at = where if where.startswith("--") else f"{where}[{i}]"
                raise SweepError(f"{at}: cannot group by {key!r}; expected some of {groupable}")

    @property
    def default_group_by(self) -> list[str]:
        """``group_by`` from the file, else the grid axes (and ``base``)."""
        if self.group_by is not None:
            return list(self.group_by)
        names = ["base"] if len(self.bases) > 1 else []
        return names + [k for k in self.grid if k != "seed"]


def canonical_json(value: Any) -> str:
    """Sorted-key, compact JSON: the text a run id hashes."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def run_id_of(scenario: dict[str, Any], seed: int) -> str:
    """The stable id of a run: SHA-256 of ``{"scenario": ..., "seed": ...}``."""
    text = canonical_json({"scenario": scenario, "seed": seed})
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _identity(
    scenario: dict[str, Any], root: Path | None, named: dict[str, dict[str, str]]
) -> dict:
    """What a run id hashes: ``scenario`` with its calibration file (an absolute path once
    resolved against its base) named by its path relative to the sweep file and the
    SHA-256 of its bytes. Ids then survive moving the checkout, and change when the file
    is recalibrated. ``named`` caches each file's entry (its digest, and the relative
    path, which took a third of an expanded point's time)."""
    fdi = scenario.get("fdi")
    detector = fdi.get("detector") if isinstance(fdi, dict) else None
    path = detector.get("calibration") if isinstance(detector, dict) else None
    if not isinstance(path, str) or root is None or not os.path.isabs(path):
        return scenario
    if path not in named:
        try:
            digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
        except OSError:
            digest = "missing"  # validation names the file
        named[path] = {"path": os.path.relpath(path, root), "sha256": digest}
    entry = named[path]
    return {**scenario, "fdi": {**fdi, "detector": {**detector, "calibration": entry}}}


def is_int(value: Any, least: int) -> bool:
    """``value`` is an integer (a bool is not) and at least ``least``."""
    return isinstance(value, int) and not isinstance(value, bool) and value >= least


def _fail(source: str, key: str, message: str) -> SweepError:
    return SweepError(f"{source}: {key}: {message}")


def _check_path(source: str, section: str, key: Any) -> str:
    if not isinstance(key, str):
        raise _fail(source, section, f"axis keys must be key path strings, got {key!r}")
    try:
        parse_key_path(key)
    except KeyPathError as exc:
        raise _fail(source, f"{section}.{key}", str(exc)) from None
    return key


def _check_json(source: str, where: str, value: Any) -> None:
    """A swept or set value goes into a run id's JSON: no NaN, no infinity, no dates."""
    try:
        canonical_json(value)
    except (TypeError, ValueError) as exc:
        raise _fail(
            source, where, f"expected finite numbers, strings, lists or mappings: {exc}"
        ) from None


def _value_lists(source: str, section: str, data: Any) -> dict[str, list[Any]]:
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise _fail(source, section, f"expected a mapping of key path → list, got {data!r}")
    for key, values in data.items():
        _check_path(source, section, key)
        if not isinstance(values, list) or not values:
            raise _fail(source, f"{section}.{key}", f"expected a non-empty list, got {values!r}")
        _check_json(source, f"{section}.{key}", values)
    return dict(data)


def _parse_bases(source: str, data: Any, here: Path) -> list[tuple[str | None, dict[str, Any]]]:
    if isinstance(data, dict):
        return [(None, data)]
    items = data if isinstance(data, list) else [data]
    if not items or not all(isinstance(p, str) for p in items):
        raise _fail(
            source, "base", f"expected a scenario path, a list of paths or a mapping, got {data!r}"
        )
    bases = []
    for rel in items:
        try:
            data = read_yaml(here / rel)
        except ScenarioError as exc:
            raise _fail(source, "base", str(exc)) from None
        # As anat-mj run does: files the scenario names are relative to it.
        resolve_relative_files(data, (here / rel).parent)
        bases.append((rel, data))
    return bases


def _parse_distribution(source: str, key: str, spec: Any) -> RandomAxis:
    where = f"random.{key}"
    if not isinstance(spec, dict) or len(spec) != 1:
        raise _fail(
            source, where, f"expected one of {{{'|'.join(DISTRIBUTIONS)}: [...]}}, got {spec!r}"
        )
    ((dist, args),) = spec.items()
    if dist not in DISTRIBUTIONS:
        raise _fail(
            source, where, f"unknown distribution {dist!r}; expected one of {list(DISTRIBUTIONS)}"
        )
    if not isinstance(args, list) or not args:
        raise _fail(source, f"{where}.{dist}", f"expected a list, got {args!r}")
    if dist == "choice":
        _check_json(source, f"{where}.{dist}", args)
        return RandomAxis(key, dist, tuple(args))
    numeric = all(isinstance(a, int | float) and not isinstance(a, bool) for a in args)
    if len(args) != 2 or not numeric or not all(math.isfinite(a) for a in args):
        raise _fail(source, f"{where}.{dist}", f"expected two finite numbers, got {args!r}")
    a, b = args
    if dist == "normal" and b < 0:
        raise _fail(source, f"{where}.{dist}", f"standard deviation must be >= 0, got {b}")
    if dist in ("uniform", "loguniform", "integers") and not a <= b:
        raise _fail(source, f"{where}.{dist}", f"expected lo <= hi, got {args!r}")
    if dist == "loguniform" and a <= 0:
        raise _fail(source, f"{where}.{dist}", f"expected 0 < lo, got {args!r}")
    if dist == "integers" and not all(isinstance(x, int) for x in args):
        raise _fail(source, f"{where}.{dist}", f"expected two integers, got {args!r}")
    return RandomAxis(key, dist, (a, b))


def _parse_random(source: str, data: Any) -> tuple[list[RandomAxis], int]:
    if not data:
        return [], 0
    if not isinstance(data, dict):
        raise _fail(source, "random", f"expected a mapping with count and axes, got {data!r}")
    data = dict(data)
    count = data.pop("count", None)
    if not is_int(count, 1):
        raise _fail(source, "random.count", f"expected an integer >= 1, got {count!r}")
    if not data:
        raise _fail(source, "random", "expected at least one axis besides count")
    axes = [
        _parse_distribution(source, _check_path(source, "random", k), v) for k, v in data.items()
    ]
    return axes, count


def _parse_seeds(source: str, data: Any) -> list[int] | int:
    if is_int(data, 1):
        return data
    if isinstance(data, list) and data and all(is_int(x, 0) for x in data):
        return list(data)
    raise _fail(source, "seeds", f"expected an integer >= 1 or a list of seeds >= 0, got {data!r}")


def parse_sweep(data: dict[str, Any], source: str, here: Path) -> Sweep:
    """Check a sweep mapping's shape; ``here`` resolves relative base paths.

    Raises:
        SweepError: Naming ``source`` and the offending key.
    """
    unknown = sorted(set(data) - _TOP_KEYS)
    if unknown:
        hint = did_you_mean(unknown[0], _TOP_KEYS) or ";"
        expected = f"expected some of {sorted(_TOP_KEYS)}"
        raise _fail(source, unknown[0], f"unknown sweep key{hint} {expected}")
    if "base" not in data:
        raise _fail(source, "base", "missing: a base scenario (path or mapping) is required")
    overrides = data.get("set") or {}
    if not isinstance(overrides, dict):
        raise _fail(source, "set", f"expected a mapping of key path → value, got {overrides!r}")
    for key, value in overrides.items():
        _check_path(source, "set", key)
        _check_json(source, f"set.{key}", value)
    grid = _value_lists(source, "grid", data.get("grid"))
    zipped = _value_lists(source, "zip", data.get("zip"))
    lengths = {k: len(v) for k, v in zipped.items()}
    if len(set(lengths.values())) > 1:
        raise _fail(source, "zip", f"lists must have equal lengths, got {lengths}")
    random, count = _parse_random(source, data.get("random"))
    names = [*grid, *zipped, *(a.key for a in random)]
    dupes = sorted({k for k in names if names.count(k) > 1})
    if dupes:
        raise _fail(source, dupes[0], "the same key is swept in more than one section")
    seeds = _parse_seeds(source, data.get("seeds", 1))
    if "seed" in names and seeds != 1:
        raise _fail(source, "seeds", "seed is itself an axis: leave seeds out (or 1)")
    seed = data.get("seed", 0)
    if not is_int(seed, 0):
        raise _fail(source, "seed", f"expected an integer >= 0 (the sweep's seed), got {seed!r}")
    for key in ("name", "description"):
        if data.get(key) is not None and not isinstance(data[key], str):
            raise _fail(source, key, f"expected a string, got {data[key]!r}")
    group_by = data.get("group_by")
    if group_by is not None and not (
        isinstance(group_by, list) and all(isinstance(g, str) for g in group_by)
    ):
        raise _fail(source, "group_by", f"expected a list of key paths, got {group_by!r}")
    sweep = Sweep(
        source=source,
        name=str(data.get("name") or Path(source).stem),
        description=str(data.get("description") or ""),
        bases=_parse_bases(source, data["base"], here),
        overrides=overrides,
        grid=grid,
        zipped=zipped,
        random=random,
        count=count,
        seeds=seeds,
        seed=seed,
        group_by=group_by,
        root=here,
    )
    if group_by is not None:
        sweep.check_group_by(group_by, f"{source}: group_by")
    return sweep


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep file (not yet expanded or validated)."""
    path = Path(path)
    try:
        data = read_yaml(path, what="sweep")
    except ScenarioError as exc:
        raise SweepError(str(exc)) from None
    return parse_sweep(data, str(path), path.parent)


def _combinations(sweep: Sweep) -> Iterator[tuple[int, dict[str, Any]]]:
    """(base index, axis values) for every point, in expansion order, one at a time
    (a list of a million points' values would be built before the first is used)."""
    rng = np.random.default_rng(sweep.seed)
    draws = [{a.key: a.draw(rng) for a in sweep.random} for _ in range(sweep.count)] or [{}]
    columns = zip(*sweep.zipped.values(), strict=True)
    zip_rows = [dict(zip(sweep.zipped, row, strict=True)) for row in columns] or [{}]
    products = itertools.product(*sweep.grid.values())
    grid_rows = [dict(zip(sweep.grid, row, strict=True)) for row in products]
    return (
        (b, {**({"base": rel} if len(sweep.bases) > 1 else {}), **g, **z, **d})
        for b, (rel, _) in enumerate(sweep.bases)
        for g, z, d in itertools.product(grid_rows, zip_rows, draws)
    )


def _section_of(sweep: Sweep, key: str) -> str:
    sections = {"grid": sweep.grid, "zip": sweep.zipped, "random": [a.key for a in sweep.random]}
    return next((name for name, keys in sections.items() if key in keys), "set")


def _resolve(sweep: Sweep, base_index: int, values: dict[str, Any]) -> dict[str, Any]:
    rel, base = sweep.bases[base_index]
    mapping = copy.deepcopy(base)
    items = [*sweep.overrides.items(), *((k, v) for k, v in values.items() if k != "base")]
    for key, value in items:
        try:
            set_path(mapping, key, copy.deepcopy(value))
        except KeyPathError as exc:
            where = f"{_section_of(sweep, key) if key in values else 'set'}.{key}"
            on = f" (base {rel})" if rel and len(sweep.bases) > 1 else ""
            raise _fail(sweep.source, where, f"{exc}{on}") from None
    return mapping


def _shares_containers(value: Any) -> bool:
    """Some dict or list appears twice inside ``value`` (a YAML alias): a write
    through one appearance then shows through the other, which only a deep copy of
    the whole keeps."""
    seen: set[int] = set()
    stack = [value]
    while stack:
        node = stack.pop()
        if isinstance(node, dict | list):
            if id(node) in seen:
                return True
            seen.add(id(node))
            stack.extend(node.values() if isinstance(node, dict) else node)
    return False


class _Resolver:
    """``_resolve`` without a deep copy per point: each base is resolved with the
    ``set:`` overrides once, and a point copies only the dicts and lists along its
    axes' key paths, sharing the rest with the other points (as seed replicates
    already share their mapping). The result equals ``_resolve``'s, so run ids are
    unchanged; a base or value holding a YAML alias goes through ``_resolve``.
    Nothing downstream modifies a point's scenario (parse_scenario copies before it
    resolves files; workers get pickled copies)."""

    def __init__(self, sweep: Sweep) -> None:
        self.sweep = sweep
        self.bases: dict[int, dict[str, Any] | None] = {}
        values = [*sweep.grid.values(), *sweep.zipped.values()]
        values += [list(a.args) for a in sweep.random]
        self.aliased = any(_shares_containers(v) for v in values)
        self.paths = {k: parse_key_path(k) for k in [*sweep.grid, *sweep.zipped]}
        self.paths |= {a.key: parse_key_path(a.key) for a in sweep.random}

    def _base(self, b: int) -> dict[str, Any] | None:
        if b not in self.bases:
            resolved = _resolve(self.sweep, b, {})
            self.bases[b] = None if _shares_containers(resolved) else resolved
        return self.bases[b]

    def __call__(self, b: int, values: dict[str, Any]) -> dict[str, Any]:
        base = None if self.aliased else self._base(b)
        if base is None:
            return _resolve(self.sweep, b, values)
        mapping = dict(base)
        for key, value in values.items():
            if key == "base":
                continue
            node = _copy_along(mapping, self.paths[key])
            last = self.paths[key][-1]
            if _fits(node, last, new=True):
                node[last] = value
            else:  # a missing level to create, or a misfit: set_path names it
                try:
                    set_path(mapping, key, value)
                except KeyPathError:
                    return _resolve(self.sweep, b, values)  # raises with the key
        return mapping


def _fits(node: Any, part: str | int, new: bool) -> bool:
    """``node[part]`` is a key of a dict (``new``: or may become one) or an index of
    a list."""
    if isinstance(node, dict):
        return isinstance(part, str) and (new or part in node)
    return isinstance(node, list) and isinstance(part, int) and part < len(node)


def _copy_along(mapping: dict[str, Any], parts: tuple[str | int, ...]) -> Any:
    """Replace each dict or list on the way to ``parts[-1]`` by a shallow copy (in
    place, from ``mapping`` down) and return the last one; None where a level is
    missing or of another type (the caller then lets set_path create or refuse)."""
    node: Any = mapping
    for part in parts[:-1]:
        if not _fits(node, part, new=False):
            return None
        child = node[part]
        if isinstance(child, dict):
            child = dict(child)
        elif isinstance(child, list):
            child = list(child)
        else:
            return None
        node[part] = child
        node = child
    return node


def _replicate_seeds(sweep: Sweep, mapping: dict[str, Any]) -> list[Any]:
    if isinstance(sweep.seeds, list):
        return list(sweep.seeds)
    first = mapping.get("seed", 0)
    if not isinstance(first, int) or isinstance(first, bool):
        return [first]  # let validation name it
    return [first + i for i in range(sweep.seeds)]


#: Points between two calls of ``expand``'s progress callback.
PROGRESS_EVERY = 1000


def expand(
    sweep: Sweep, progress: Callable[[int], None] | None = None
) -> tuple[list[RunPoint], int]:
    """Every concrete run, in order; duplicates (same scenario and seed) dropped.

    Args:
        sweep: The parsed sweep.
        progress: Called with the number of combinations resolved since its last
            call, every :data:`PROGRESS_EVERY` combinations and once at the end
            (a progress bar's ``update``); None for none.

    Returns:
        The run points, and how many duplicates were dropped.

    Raises:
        SweepError: An axis key path that does not fit the base.
    """
    points: list[RunPoint] = []
    seen: set[str] = set()
    digests: dict[str, dict[str, str]] = {}
    changed = sweep.changed  # a property: computed once, not per point
    dropped = 0
    step = 0
    resolve = _Resolver(sweep)
    for b, values in _combinations(sweep):
        mapping = resolve(b, values)
        for seed in _replicate_seeds(sweep, mapping):
            scenario = {**mapping, "seed": seed}
            try:
                rid = run_id_of(_identity(scenario, sweep.root, digests), seed)
            except (TypeError, ValueError) as exc:
                raise _fail(sweep.source, "(values)", f"not representable as JSON: {exc}") from None
            if rid in seen:
                dropped += 1
                continue
            seen.add(rid)
            point_values = {**values, "seed": seed}
            points.append(RunPoint(rid, len(points), point_values, scenario, seed, changed))
        step += 1
        if progress is not None and step == PROGRESS_EVERY:
            progress(step)
            step = 0
    if progress is not None and step:
        progress(step)
    return points, dropped


def combination_count(sweep: Sweep) -> int:
    """How many base × grid × zip × random points the sweep has (seeds left out):
    the length of ``expand``'s loop, for its progress bar."""
    grid = math.prod(len(v) for v in sweep.grid.values())
    zipped = len(next(iter(sweep.zipped.values()))) if sweep.zipped else 1
    return len(sweep.bases) * grid * zipped * max(sweep.count, 1)


def max_runs(sweep: Sweep) -> int:
    """How many runs the sweep expands to before duplicates are dropped: the
    combinations times the seeds per point (a bound on ``len(expand(sweep)[0])``)."""
    seeds = len(sweep.seeds) if isinstance(sweep.seeds, list) else sweep.seeds
    return combination_count(sweep) * seeds


def _overlapping(paths: list[tuple[str | int, ...]]) -> bool:
    """Some path is a prefix of another (or equal): one axis then writes inside
    another's value, and only the resolved scenarios tell duplicates apart."""
    ordered = sorted(paths, key=len)
    return any(q[: len(p)] == p for i, p in enumerate(ordered) for q in ordered[i + 1 :])


def quick_count(sweep: Sweep) -> int | None:
    """``len(expand(sweep)[0])`` without expanding: the distinct values of each
    section multiplied, the bases that resolve to the same scenario counted once.

    Exact whenever no axis key path is a prefix of another and none writes the
    detector's calibration (whose id names the file by path and digest): every axis
    then sets its own part of the scenario, so two points are the same run exactly
    when their values are (compared as the JSON a run id hashes). Such a sweep
    costs one resolved scenario per base and one draw per random point.

    Returns:
        The count, or None for a sweep outside that case (:func:`count_runs`
        expands it).

    Raises:
        SweepError: An axis key path that does not fit a base.
    """
    axes = [*sweep.grid, *sweep.zipped, *(a.key for a in sweep.random)]
    paths = [parse_key_path(k) for k in axes]
    calibration = ("fdi", "detector", "calibration")
    touches = any(p[:3] == calibration[: len(p)] for p in paths)
    if _overlapping(paths) or touches:
        return None
    grid = math.prod(len({canonical_json(v) for v in values}) for values in sweep.grid.values())
    zipped = len({canonical_json(row) for row in zip(*sweep.zipped.values(), strict=True)} or {""})
    rng = np.random.default_rng(sweep.seed)
    draws = {canonical_json([a.draw(rng) for a in sweep.random]) for _ in range(sweep.count)}
    return _distinct_bases(sweep) * grid * zipped * max(len(draws), 1)


def _distinct_bases(sweep: Sweep) -> int:
    """The bases' share of :func:`quick_count`: each class of bases whose scenarios
    (resolved at the first point, seed aside) are equal counts the seeds of its
    members once. With independent key paths, bases equal at one point are equal at
    every point: the axes overwrite the same places in both."""
    values = _first_values(sweep)
    digests: dict[str, dict[str, str]] = {}
    seeds_by_class: dict[str, set[str]] = {}
    for b in range(len(sweep.bases)):
        mapping = _resolve(sweep, b, values)
        seeds = _replicate_seeds(sweep, mapping)
        if "seed" in values:  # the seed is an axis: one seed per point, counted there
            seeds = [None]
        rest = {k: v for k, v in mapping.items() if k != "seed"}
        key = canonical_json(_identity(rest, sweep.root, digests))
        seeds_by_class.setdefault(key, set()).update(canonical_json(s) for s in seeds)
    return sum(len(s) for s in seeds_by_class.values())


def _first_values(sweep: Sweep) -> dict[str, Any]:
    """The axis values of the sweep's first point (the base axis left out)."""
    rng = np.random.default_rng(sweep.seed)
    values = {k: v[0] for k, v in sweep.grid.items()}
    values |= {k: v[0] for k, v in sweep.zipped.items()}
    if sweep.count:
        values |= {a.key: a.draw(rng) for a in sweep.random}
    return values


def count_runs(sweep: Sweep) -> int:
    """``len(expand(sweep)[0])``: :func:`quick_count`, or the expansion itself for
    a sweep outside its case."""
    count = quick_count(sweep)
    return len(expand(sweep)[0]) if count is None else count
