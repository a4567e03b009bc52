"""Model evaluations through the series machinery: θ → specs (test × seed) → parallel cached runs → curves.

A point θ maps parameter names to values (base parameters and effect parameters). Each point
is run for every measured test - its σ3 and, when its file states them, its sample height and
diameter (:class:`Condition`; otherwise the base spec's geometry) - with the same K packing seeds (common random numbers: the
perturbed runs of a finite difference start from the same packings as the reference). All the
runs of a batch of points go into one :func:`orchestrator.series.sweep.run_series` call, so they run
in parallel, and a run directory named by its spec is never run twice. An effect at its null
value is not applied (the base spec stays as it is).
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from orchestrator.analysis.curves import shear_rows, virgin_mask
from orchestrator.core.errors import CttError, SpecError
from orchestrator.run.rundir import RunDir, run_dir_for
from orchestrator.series.sweep import Member, Series, run_series
from orchestrator.spec.model import Spec
from orchestrator.engines import check_engine
from orchestrator.spec.loading import identity_data, parse_spec, spec_hash, spec_to_dict
from orchestrator.diagnose.effects import Effect
from orchestrator.diagnose.observation import Curve
from orchestrator.diagnose.parameters import Parameter, set_path

Theta = dict[str, float]


@dataclass(frozen=True)
class Condition:
    """What one measured test fixes in the model: σ3 (Pa) and, when stated, the sample's height
    and diameter (m; None: the base spec's)."""

    sigma3: float
    height: Optional[float] = None
    diameter: Optional[float] = None

    @classmethod
    def of(cls, value: "Condition | float") -> "Condition":
        return value if isinstance(value, Condition) else cls(float(value))

    def describe(self) -> str:
        out = f"sigma3 = {self.sigma3:g} Pa"
        if self.height is not None:
            out += f", height = {self.height:g} m"
        if self.diameter is not None:
            out += f", diameter = {self.diameter:g} m"
        return out


@dataclass
class Prediction:
    """The runs of one point θ: per block (measured test), the curves of every finished seed."""

    theta: Theta
    curves: list[list[Curve]]
    run_dirs: list[list[str]]
    failed: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failed and all(self.curves)

    def merged(self, other: "Prediction") -> "Prediction":
        """The same point with the runs of another set of seeds added."""
        return Prediction(self.theta, [a + b for a, b in zip(self.curves, other.curves)],
                          [a + b for a, b in zip(self.run_dirs, other.run_dirs)], self.failed + other.failed)


@dataclass
class RunStats:
    """How many solver runs were started, reused from the cache, and how long it took."""

    started: int = 0
    reused: int = 0
    batches: int = 0
    wall_seconds: float = 0.0
    #: each failed run: its name, point θ, test and packing seed, why it failed and where it stood
    failures: list[dict] = field(default_factory=list)

    @property
    def failed(self) -> int:
        return len(self.failures)


#: the columns of results.csv a curve is read from
CURVE_COLUMNS = ("stage", "eps_a", "q", "eps_v")


def failure_record(name: str, member: dict, where: dict) -> dict:
    """A failed run as the report names it: why (the series member's reason), where it stood
    (its status' last_state, orchestrator.parse.stall) and its parameters."""
    last = None
    if member.get("run_dir"):
        try:
            last = RunDir(Path(member["run_dir"])).read_status().get("last_state")
        except CttError:
            last = None
    return {"name": name, "run_dir": member.get("run_dir"), "reason": member.get("reason") or member.get("state"),
            "last_state": last, **where}


def read_curve(run_dir: Path) -> Curve:
    """The virgin shear curve of a finished run directory (results.csv; ParseError naming it
    when it is missing or damaged)."""
    table = RunDir(Path(run_dir)).results(CURVE_COLUMNS)
    shear = shear_rows(table)
    shear = shear[virgin_mask(shear["eps_a"].to_numpy())]
    return Curve(shear["eps_a"].to_numpy(float), shear["q"].to_numpy(float), shear["eps_v"].to_numpy(float))


def apply_theta(base: Spec, theta: Theta, parameters: dict[str, Parameter], effects: dict[str, Effect]) -> dict:
    """The base spec's mapping with the base parameters and the spec effects of θ written in
    (an effect at its null value is left off)."""
    data = spec_to_dict(base)
    theta = {name: float(f"{value:.9g}") for name, value in theta.items()}  # stable run names
    for name, value in theta.items():
        if name in parameters:
            data = parameters[name].write(data, value, base)
    for effect in effects.values():
        name = effect.parameter.name
        if name in theta and effect.kind == "spec" and not np.isclose(theta[name], effect.null_value(base)):
            data = effect.apply_spec(data, theta[name], base)
    return data


def _digest(data: dict) -> str:
    return hashlib.sha256(json.dumps(identity_data(data), sort_keys=True).encode()).hexdigest()[:10]


class Evaluator:
    """Runs points θ for one base spec, a list of tests (σ3 and geometry) and K seeds; keeps count
    of solver runs. ``tests`` may be plain σ3 values (the base geometry)."""

    def __init__(self, base: Spec, tests: Sequence["Condition | float"], seeds: Sequence[int], runs_root: Path,
                 parameters: dict[str, Parameter], effects: dict[str, Effect], workers: Optional[int] = None,
                 dask: Optional[str] = None, timeout: float = 3600.0, prefix: str = "dg"):
        self.base = base
        self.tests = [Condition.of(t) for t in tests]
        self.sigma3 = [t.sigma3 for t in self.tests]
        self.seeds = [int(s) for s in seeds]
        self.runs_root = Path(runs_root)
        self.parameters = parameters
        self.effects = effects
        self.workers = workers
        self.dask = dask
        self.timeout = timeout
        self.prefix = prefix
        self.stats = RunStats()
        self._done: dict[str, Optional[str]] = {}  # spec hash -> run dir (None: failed)
        self._curves: dict[str, Curve] = {}

    # ------------------------------------------------------------------ specs
    def spec_data(self, theta: Theta, test: "Condition | float", seed: int) -> dict:
        """The spec mapping of one run of one test (validated later)."""
        test = Condition.of(test)
        data = apply_theta(self.base, theta, self.parameters, self.effects)
        data = set_path(data, "stages.isotropic.sigma3", float(test.sigma3))
        if test.height is not None:
            data = set_path(data, "sample.height", float(test.height))
        if test.diameter is not None:
            lateral = "sample.width" if self.base.boundary.type == "periodic" else "sample.diameter"
            data = set_path(data, lateral, float(test.diameter))
        data["seed"] = int(seed)
        data.pop("name", None)
        data["name"] = f"{self.prefix}-{self.base.name[:24]}-{_digest(data)}"
        return data

    def spec(self, theta: Theta, test: "Condition | float", seed: int) -> Spec:
        data = self.spec_data(theta, test, seed)
        label = f"diagnose point {theta} ({Condition.of(test).describe()}, seed {seed})"
        spec = parse_spec(data, label)
        check_engine(spec, label)
        return spec

    # ------------------------------------------------------------------ running
    def evaluate(self, thetas: Sequence[Theta], label: str = "batch", seeds: Optional[Sequence[int]] = None,
                 tests: Optional[Sequence[Condition]] = None) -> list[Prediction]:
        """Run every point (one parallel series for all missing runs) and read their curves
        (``seeds`` and ``tests`` override the evaluator's packing seeds and tests)."""
        start = time.perf_counter()
        seeds = list(seeds) if seeds is not None else self.seeds
        tests = list(tests) if tests is not None else self.tests
        plan: list[list[list[Spec]]] = [[[self.spec(t, c, k) for k in seeds] for c in tests] for t in thetas]
        todo: dict[str, Spec] = {}
        where: dict[str, dict] = {}  # spec hash -> the point, test and seed it runs
        for theta, per_point in zip(thetas, plan):
            for test, per_block in zip(tests, per_point):
                for seed, spec in zip(seeds, per_block):
                    h = spec_hash(spec)
                    if h not in self._done and h not in todo:
                        todo[h] = spec
                        where[h] = {"theta": dict(theta), "test": Condition.of(test).describe(), "seed": seed}
        if todo:
            series = Series(f"{self.prefix}-{label}", "ctt diagnose", {}, "product")
            for i, spec in enumerate(todo.values()):
                if run_dir_for(self.runs_root, spec.name, spec_hash(spec)).is_finished():
                    self.stats.reused += 1
                else:
                    self.stats.started += 1
                series.members.append(Member(i + 1, {"point": spec.name}, spec))
            # no per-run figures: a diagnosis makes hundreds of runs and reports its own figures
            out = run_series(series, self.runs_root, workers=self.workers, dask=self.dask, timeout=self.timeout,
                             quiet=True, figures=False)
            record = json.loads((out / "series.json").read_text())
            for h, member in zip(todo, record["members"]):
                ok = member["state"] == "finished" and member.get("run_dir")
                self._done[h] = member["run_dir"] if ok else None
                if not ok:
                    self.stats.failures.append(failure_record(todo[h].name, member, where[h]))
            self.stats.batches += 1
        predictions = []
        for theta, per_point in zip(thetas, plan):
            curves, dirs, failed = [], [], []
            for per_block in per_point:
                block_curves, block_dirs = [], []
                for spec in per_block:
                    run_dir = self._done.get(spec_hash(spec))
                    if run_dir is None:
                        failed.append(spec.name)
                        continue
                    block_curves.append(self._transformed(run_dir, theta, spec))
                    block_dirs.append(run_dir)
                curves.append(block_curves)
                dirs.append(block_dirs)
            predictions.append(Prediction(dict(theta), curves, dirs, failed))
        self.stats.wall_seconds += time.perf_counter() - start
        return predictions

    def _transformed(self, run_dir: str, theta: Theta, spec: Optional[Spec] = None) -> Curve:
        """The run's curve with the transform effects of θ applied (on the run's own geometry)."""
        if run_dir not in self._curves:
            self._curves[run_dir] = read_curve(Path(run_dir))
        curve = self._curves[run_dir]
        for effect in self.effects.values():
            name = effect.parameter.name
            if effect.kind == "transform" and name in theta:
                curve = effect.apply_curve(curve, theta[name], spec if spec is not None else self.base)
        return curve


def scaled_tests(base: Spec, tests: Sequence[Condition], scale: float) -> list[Condition]:
    """The tests with the sample's height and diameter (stated, or the base spec's) times ``scale``."""
    return [Condition(t.sigma3, float(f"{(t.height or base.sample.height) * scale:.9g}"),
                      float(f"{(t.diameter or base.sample.lateral_size) * scale:.9g}")) for t in tests]


def check_runnable(evaluator: Evaluator, theta: Theta) -> None:
    """Validate every spec of a point before anything runs (one-line SpecError otherwise)."""
    for c in evaluator.tests:
        for k in evaluator.seeds:
            try:
                evaluator.spec(theta, c, k)
            except SpecError:
                raise
            except CttError as exc:  # pragma: no cover - defensive
                raise SpecError([str(exc)]) from None
