"""A sweep written down: a base scenario, axes over its fields, metrics; expanded to numbered runs.

File format (TOML)::

    name = "pid-gains"
    seed = 2026                 # every run's seed and every random draw come from it
    replicates = 1              # runs per point, differing only in their seed
    samples = 0                 # points drawn for the [[random]] axes (all of them jointly)
    latin_hypercube = false     # stratify the draws (one per stratum and axis)
    metrics = ["speed.itae", "speed.max_settling_time", "final.u"]
    best = "speed.itae"         # the metric the report ranks by
    goal = "min"                # or "max"

    [scenario]                  # the base scenario: a scenario file's tables, or
    base = "speed-steps"        # a built-in scenario or a scenario file (relative to this file),
    duration = 40.0             # with any scenario keys overriding it

    [[grid]]                    # every combination of the grid axes' values
    field = "autopilot.speed_kp"
    values = [150.0, 300.0, 600.0]
    [[grid]]
    field = "environment.wind.speed"
    range = [0.0, 10.0, 2.5]    # start, stop (included), step

    [[random]]
    field = "vessel.scale.x_u"  # a relative factor on the description's coefficient
    distribution = "uniform"    # low, high | "normal": mean, std (low/high clip) | "log-uniform": low, high
    low = 0.8
    high = 1.2

A field is a dotted path into the scenario's tables (``drive.speed``,
``initial.yaw_deg``, ``environment.waves.gain``, ``drive.steps.1.speed``,
``autopilot.heading_kp``, ``vessel.scale.n_dot_r`` ...); every value is
checked by building the run's scenario, so a bad field or value is refused
before anything runs. The runs are numbered in a fixed order (grid points,
then samples, then replicates) and named ``r00000`` …; run k's seed is the
k-th child of ``SeedSequence(seed)``, and the random draws come from a
separate child, so the table is the same wherever and in whatever order the
runs execute.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.io.toml_file import read_toml
from usv_mujoco.runs.scenario import BUILTIN_SCENARIOS, Scenario, builtin_scenario

__all__ = ["DEFAULT_METRICS", "MAX_RUNS", "Axis", "SweepRun", "SweepSpec"]

#: the most runs one sweep expands to
MAX_RUNS = 1_000_000
#: metrics computed from a run's log, not read from its summary.json
SPEED_METRICS = ("speed.itae", "speed.rms_error", "speed.max_settling_time", "speed.max_overshoot")

#: metrics recorded when the spec names none
DEFAULT_METRICS = ("final.u", "final.x", "final.y", "distance_travelled", "speed.itae", "speed.rms_error",
                   "speed.max_settling_time", "speed.max_overshoot")  # fmt: skip
DISTRIBUTIONS = ("uniform", "normal", "log-uniform")
#: the spawn key of the random draws' generator (run seeds use keys 0, 1, ...: a separate stream)
DRAW_STREAM = 2**31


@dataclass(frozen=True)
class Axis:
    """One varied field: grid ``values``, or a random ``distribution`` with its parameters."""

    field: str
    values: tuple[float, ...] = ()
    distribution: str = ""
    low: float = -math.inf
    high: float = math.inf
    mean: float = 0.0
    std: float = 0.0

    @property
    def random(self) -> bool:
        return bool(self.distribution)

    def draw(self, u: np.ndarray) -> np.ndarray:
        """Values for uniform deviates ``u`` in (0, 1) (inverse CDF)."""
        if self.distribution == "uniform":
            return self.low + (self.high - self.low) * u
        if self.distribution == "log-uniform":
            return np.exp(math.log(self.low) + (math.log(self.high) - math.log(self.low)) * u)
        from scipy.special import ndtri

        return np.clip(self.mean + self.std * ndtri(u), self.low, self.high)


@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep: ``id``, its position ``index``, the varied ``values`` by field, its ``seed``, and
    the :class:`Scenario` to run."""

    id: str
    index: int
    values: dict[str, float]
    seed: int
    replicate: int
    scenario: Scenario


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep file (module docstring)."""

    name: str
    base: dict[str, Any]
    grid: tuple[Axis, ...] = ()
    random: tuple[Axis, ...] = ()
    samples: int = 0
    latin_hypercube: bool = False
    replicates: int = 1
    seed: int = 0
    metrics: tuple[str, ...] = DEFAULT_METRICS
    best: str = ""
    goal: str = "min"

    # -------------------------------------------------------------- files
    @classmethod
    def load(cls, path: str | Path) -> SweepSpec:
        path = Path(path)
        data = read_toml(path, "sweep file")
        try:
            return cls.from_dict(data, path.parent)
        except UsvError as exc:
            raise UsvError(f"{path}: {exc}") from None

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], folder: Path = Path(".")) -> SweepSpec:
        """A spec from the TOML layout; a ``scenario.base`` path is relative to ``folder``."""
        valid = ("name", "seed", "replicates", "samples", "latin_hypercube", "metrics", "best", "goal",
                 "scenario", "grid", "random")  # fmt: skip
        unknown = sorted(set(data) - set(valid))
        if unknown:
            raise UsvError(f"sweep: unknown key(s) {', '.join(unknown)}; valid: {', '.join(valid)}")
        if not isinstance(data.get("scenario", {}), Mapping):
            raise UsvError(f"sweep: [scenario] must be a table, got {data['scenario']!r}")
        scenario = dict(data.get("scenario", {}))
        base_name = scenario.pop("base", None)
        if base_name is not None:
            if not isinstance(base_name, str):
                raise UsvError(f"scenario.base must be a built-in scenario or a file, got {base_name!r}")
            if base_name in BUILTIN_SCENARIOS:
                base_scenario = builtin_scenario(base_name)
            else:
                base_scenario = Scenario.load(folder / base_name)
            base = _merge(base_scenario.to_dict(), scenario)
        else:
            base = scenario
        grid = tuple(_axis(a, "grid", i) for i, a in enumerate(_list(data.get("grid", []), "grid")))
        random = tuple(_axis(a, "random", i) for i, a in enumerate(_list(data.get("random", []), "random")))
        names = [a.field for a in grid + random]
        if len(set(names)) != len(names):
            raise UsvError(
                f"sweep: a field is varied twice: {', '.join(sorted({n for n in names if names.count(n) > 1}))}"
            )
        samples = _int(data.get("samples", 0), "samples", 0)
        if random and samples == 0:
            raise UsvError("sweep: [[random]] axes need samples = N (N >= 1 points drawn)")
        if samples and not random:
            raise UsvError("sweep: samples is set but no [[random]] axis is given")
        metrics = data.get("metrics", list(DEFAULT_METRICS))
        if not isinstance(metrics, list) or not metrics or not all(isinstance(m, str) and m for m in metrics):
            raise UsvError(f"sweep: metrics must be a list of names, got {metrics!r}")
        _check_metrics(metrics, names)
        best = data.get("best", metrics[0])
        if best not in metrics:
            raise UsvError(f"sweep: best = {best!r} is not among the metrics ({', '.join(metrics)})")
        goal = data.get("goal", "min")
        if goal not in ("min", "max"):
            raise UsvError(f'sweep: goal must be "min" or "max", got {goal!r}')
        lhs = data.get("latin_hypercube", False)
        if not isinstance(lhs, bool):
            raise UsvError(f"sweep: latin_hypercube must be true or false, got {lhs!r}")
        name = data.get("name", "sweep")
        if not isinstance(name, str):
            raise UsvError(f"sweep: name must be a string, got {name!r}")
        spec = cls(name=name, base=base, grid=grid, random=random, samples=samples, latin_hypercube=lhs,
                   replicates=_int(data.get("replicates", 1), "replicates", 1),
                   seed=_int(data.get("seed", 0), "seed", 0),
                   metrics=tuple(metrics), best=best, goal=goal)  # fmt: skip
        if spec.size > MAX_RUNS:
            raise UsvError(f"sweep: {spec.size} runs; at most {MAX_RUNS} in one sweep")
        spec.base_scenario()
        return spec

    # ------------------------------------------------------------ expansion
    @property
    def size(self) -> int:
        points = math.prod(len(a.values) for a in self.grid) if self.grid else 1
        return points * max(self.samples, 1) * self.replicates

    @property
    def fields(self) -> tuple[str, ...]:
        return tuple(a.field for a in self.grid + self.random)

    def base_scenario(self) -> Scenario:
        try:
            return Scenario.from_dict(self.base)
        except UsvError as exc:
            raise UsvError(f"[scenario]: {exc}") from None

    def fingerprint(self) -> str:
        """A hash of everything that decides the runs and their metrics (a resumed sweep must match it)."""
        text = json.dumps([self.base, [vars(a) for a in self.grid + self.random], self.samples, self.latin_hypercube,
                           self.replicates, self.seed, self.metrics], sort_keys=True, default=repr)  # fmt: skip
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def draws(self) -> np.ndarray:
        """(samples, random axes) values of the random axes."""
        if not self.random:
            return np.zeros((1, 0))
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(DRAW_STREAM,)))
        n, k = self.samples, len(self.random)
        if self.latin_hypercube:
            u = (np.stack([rng.permutation(n) for _ in range(k)], axis=1) + rng.random((n, k))) / n
        else:
            u = rng.random((n, k))
        u = np.clip(u, 1e-12, 1 - 1e-12)
        return np.stack([a.draw(u[:, j]) for j, a in enumerate(self.random)], axis=1)

    def runs(self) -> list[SweepRun]:
        """Every run, in index order (:meth:`iter_runs` as a list)."""
        return list(self.iter_runs())

    def iter_runs(self) -> Iterator[SweepRun]:
        """Every run, in index order, one at a time (a sweep of a million runs is never held in memory at
        once); each scenario is built (and so checked) as it comes. Run k's seed is the k-th child of
        ``SeedSequence(seed)`` (its spawn key (k,)), made when the run is."""
        base = self.base_scenario().to_dict()
        draws = self.draws()
        k = 0
        for point in itertools.product(*[a.values for a in self.grid]):
            for draw in draws:
                values = dict(zip([a.field for a in self.grid], map(float, point)))
                values.update(zip([a.field for a in self.random], map(float, draw)))
                for rep in range(self.replicates):
                    child = np.random.SeedSequence(self.seed, spawn_key=(k,))  # = SeedSequence(seed).spawn(n)[k]
                    seed = int(child.generate_state(1, dtype=np.uint32)[0])
                    d = copy.deepcopy(base)
                    d.setdefault("environment", {})["seed"] = seed
                    try:
                        for path, value in values.items():
                            _set(d, path, value)
                        scenario = Scenario.from_dict(d)
                    except UsvError as exc:
                        shown = ", ".join(f"{f} = {v:g}" for f, v in values.items())
                        raise UsvError(f"run {k} ({shown}): {exc}") from None
                    yield SweepRun(f"r{k:05d}", k, values, seed, rep, scenario)
                    k += 1


# ------------------------------------------------------------------ helpers
def _merge(base: dict[str, Any], changes: Mapping[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for key, value in changes.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _set(d: dict[str, Any], path: str, value: float) -> None:
    """Set a dotted ``path`` in the scenario's nested dict (tables created as needed, list items by index)."""
    parts = path.split(".")
    node: Any = d
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                where = ".".join(parts[:depth])
                raise UsvError(f"field {path}: {where} has {len(node)} items (0 … {len(node) - 1}), not {part!r}")
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            else:
                if node.get(part) is None:  # a table the base scenario leaves out (wind, waves, scale ...)
                    node[part] = {}
                node = node[part]
        else:
            raise UsvError(f"field {path}: {'.'.join(parts[:depth])} is a value, not a table")


def _check_path(path: str, where: str) -> None:
    if not isinstance(path, str) or not path or any(not p for p in path.split(".")):
        raise UsvError(f"{where}: field must be a dotted path into the scenario (like drive.speed), got {path!r}")


def _axis(data: Any, kind: str, i: int) -> Axis:
    where = f"{kind}[{i}]"
    if not isinstance(data, Mapping):
        raise UsvError(f"{where} must be a table with a field")
    d = dict(data)
    field_ = d.pop("field", None)
    _check_path(field_, where)
    where = f"{kind} axis {field_}"
    if kind == "grid":
        allowed = {"values", "range"}
        unknown = sorted(set(d) - allowed)
        if unknown or len(d) != 1:
            raise UsvError(
                f"{where}: give values = [...] or range = [start, stop, step] (got {', '.join(sorted(d)) or 'neither'})"
            )
        if "values" in d:
            values = d["values"]
            if not isinstance(values, list) or not values:
                raise UsvError(f"{where}: values must be a non-empty list of numbers")
        else:
            r = d["range"]
            if not (isinstance(r, list) and len(r) == 3 and all(_is_number(x) and math.isfinite(x) for x in r)) \
                    or r[2] <= 0 or r[1] < r[0]:  # fmt: skip
                raise UsvError(f"{where}: range must be [start, stop, step] of finite numbers with stop >= start and "
                               f"step > 0, got {r!r}")  # fmt: skip
            steps = (r[1] - r[0]) / r[2]
            if not steps < MAX_RUNS:  # before the count becomes an integer (an overflow for a step of 1e-308)
                raise UsvError(f"{where}: range gives over {MAX_RUNS} values; at most {MAX_RUNS}")
            n = int(math.floor(steps + 1e-9)) + 1
            if n > MAX_RUNS:
                raise UsvError(f"{where}: range gives {n} values; at most {MAX_RUNS}")
            values = [r[0] + j * r[2] for j in range(n)]
        if not all(_is_number(v) and math.isfinite(v) for v in values):
            raise UsvError(f"{where}: values must be finite numbers, got {values!r}")
        return Axis(field_, values=tuple(float(v) for v in values))
    dist = d.pop("distribution", "uniform")
    if dist not in DISTRIBUTIONS:
        raise UsvError(f"{where}: distribution must be one of {', '.join(DISTRIBUTIONS)}, got {dist!r}")
    needed = {"uniform": ("low", "high"), "log-uniform": ("low", "high"), "normal": ("mean", "std")}[dist]
    optional = ("low", "high") if dist == "normal" else ()
    unknown = sorted(set(d) - set(needed) - set(optional))
    if unknown:
        raise UsvError(
            f"{where}: unknown key(s) {', '.join(unknown)} for a {dist} draw (it takes {', '.join(needed + optional)})"
        )
    missing = [k for k in needed if k not in d]
    if missing:
        raise UsvError(f"{where}: a {dist} draw needs {', '.join(needed)} (missing {', '.join(missing)})")
    for k, v in d.items():
        if not (_is_number(v) and math.isfinite(v)):
            raise UsvError(f"{where}: {k} must be a finite number, got {v!r}")
    low, high = float(d.get("low", -math.inf)), float(d.get("high", math.inf))
    if dist != "normal" and not low < high:
        raise UsvError(f"{where}: low must be < high, got low = {low:g}, high = {high:g}")
    if dist == "log-uniform" and low <= 0:
        raise UsvError(f"{where}: a log-uniform draw needs low > 0, got {low:g}")
    if dist == "normal" and (d["std"] <= 0 or low >= high):
        raise UsvError(f"{where}: a normal draw needs std > 0 (and low < high), got std = {d['std']:g}")
    return Axis(field_, distribution=dist, low=low, high=high, mean=float(d.get("mean", 0.0)),
                std=float(d.get("std", 0.0)))  # fmt: skip


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _int(v: Any, name: str, low: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < low:
        raise UsvError(f"sweep: {name} must be an integer >= {low}, got {v!r}")
    return v


def _list(v: Any, name: str) -> list:
    if not isinstance(v, list):
        raise UsvError(f"sweep: {name} must be a list of tables ([[{name}]])")
    return v


def _check_metrics(metrics: list[str], fields: list[str]) -> None:
    """Refuse, before any run, a metric given twice, one named like a column of the table (the fixed and
    trailing columns, a varied field) and one that is neither a computed metric nor a summary.json key."""
    from usv_mujoco.runs.summary_units import unit_of
    from usv_mujoco.sweep.store import FIXED_COLUMNS, TRAILING_COLUMNS

    twice = sorted({m for m in metrics if metrics.count(m) > 1})
    if twice:
        raise UsvError(f"sweep: metrics names {', '.join(twice)} twice")
    reserved = [m for m in metrics if m in (*FIXED_COLUMNS, *TRAILING_COLUMNS, *fields)]
    if reserved:
        raise UsvError(f"sweep: metric {reserved[0]!r} is a column of the runs table already (the columns "
                       f"{', '.join((*FIXED_COLUMNS, *TRAILING_COLUMNS))} and the varied fields)")  # fmt: skip
    unknown = [m for m in metrics if m not in SPEED_METRICS and unit_of(m) is None]
    if unknown:
        raise UsvError(f"sweep: metric {unknown[0]!r} is not in a run's summary.json (a typo?); metrics are "
                       f"{', '.join(SPEED_METRICS)} or a summary key such as final.u, max_speed, "
                       "speed_tracking.0.settling_time, thrusters.left.mean_thrust")  # fmt: skip
