"""Step 1, the inputs: the measured tests, the options, the candidates and the base parameters.

Every check that can fail on the user's input runs here, before any solver starts: a measured
file without σ3 (:func:`read_inputs`), a stated sample height or diameter below
``MIN_GRAINS_ACROSS`` of the base spec's largest grains (:func:`check_geometry`), fewer than one
seed or a resolution scale outside 1.05-2 (:func:`check_options`), an unknown effect name
(:func:`select_candidates`), and every spec of the first batch and of the probes
(:func:`check_specs`). Each stops the command with one line (:class:`SpecError`).

The base parameters (:func:`.parameters.base_parameters`) are fitted in internal coordinates
(:class:`BaseSpace`): their start, prior bounds, finite-difference steps (``FD_STEP_LOG``, in ln
units) and trust region (``TRUST_LOG``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from orchestrator.analysis.measured import MeasuredData, read_measured, require_sigma3
from orchestrator.core.errors import SpecError
from orchestrator.diagnose.effects import LIBRARY, Effect, default_candidates
from orchestrator.diagnose.parameters import Parameter, base_parameters
from orchestrator.diagnose.points import theta_at
from orchestrator.diagnose.runs import Condition, Evaluator, Theta, scaled_tests
from orchestrator.diagnose.selection import BIC_THRESHOLD, FIT_LIMIT
from orchestrator.spec.model import Spec

FD_STEP_LOG = {"friction": 0.4, "stiffness": 0.7}
TRUST_LOG = {"friction": 0.6, "stiffness": 0.9}
RESOLUTION_SCALE = 1.26  # the base is also run with its sample this much larger (twice the grains): σ_res
MIN_GRAINS_ACROSS = 3  # a stated sample height or diameter must hold at least this many of the largest grains


@dataclass
class Options:
    """How a diagnosis runs."""

    seeds: int = 2
    iterations: int = 2
    refit_iterations: int = 3
    pairs: bool = False  # also refit the two best accepted effects together
    confirm_seeds: int = 2  # fresh seeds added to the final points before deciding
    max_seeds: int = 10  # a marginal decision may add fresh seeds up to this many per point (0: never)
    gap_seeds: int = 12  # with an effect named, the base and the final model are rerun up to this many seeds for the gaps
    interval_checks: int = 2  # batches of check runs for the 95 % intervals (uncertainty.py; 0: none)
    top: int = 2
    effects: Optional[Sequence[str]] = None  # None: every usable library entry
    exclude: Sequence[str] = ()
    include_expensive: bool = False
    bic_threshold: float = BIC_THRESHOLD
    fit_limit: Optional[float] = FIT_LIMIT  # None: 1 + 2 sqrt(2/n_eff)
    workers: Optional[int] = None
    dask: Optional[str] = None
    timeout: float = 3600.0
    resolution_scale: float = RESOLUTION_SCALE  # 0: no resolution discrepancy in the noise


@dataclass(frozen=True)
class BaseSpace:
    """The base parameters in internal coordinates: their names (the order of x), the start (the
    base as given), the prior bounds, the finite-difference steps and the trust region."""

    names: list[str]
    x_start: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    steps: np.ndarray
    trust: np.ndarray


@dataclass
class Inputs:
    """What the diagnosis works with, checked."""

    base: Spec
    measured: list[MeasuredData]
    options: Options
    candidates: list[Effect]
    skipped: dict[str, str]  # library entries left out, and why
    base_parameters: list[Parameter]
    start: Theta  # the base parameters as given
    parameters: dict[str, Parameter]  # the base's and every candidate's, by name
    space: BaseSpace

    @property
    def tests(self) -> list[Condition]:
        return [test_condition(m) for m in self.measured]

    @property
    def seeds(self) -> list[int]:
        """The packing seeds of every point (the first K)."""
        return [self.base.seed + i for i in range(self.options.seeds)]

    @property
    def effects(self) -> dict[str, Effect]:
        return {e.name: e for e in self.candidates}

    def resolution_tests(self) -> list[Condition]:
        """The tests of the resolution runs: the sample scaled up (none when the option is off)."""
        scale = self.options.resolution_scale
        return scaled_tests(self.base, self.tests, scale) if scale else []

    def evaluator(self, runs_root: Path, kind: type[Evaluator] = Evaluator) -> Evaluator:
        """The evaluator of every run of this diagnosis (``kind``: a stand-in for the solver)."""
        return kind(self.base, self.tests, self.seeds, runs_root, {p.name: p for p in self.base_parameters},
                    self.effects, workers=self.options.workers, dask=self.options.dask,
                    timeout=self.options.timeout)


def test_condition(data: MeasuredData) -> Condition:
    """What a measured test fixes in the model: its σ3 and the geometry its file states."""
    return Condition(require_sigma3(data), data.height, data.diameter)


def read_inputs(measured_paths: Sequence[str | Path]) -> list[MeasuredData]:
    """Read every measured file and its σ3 (one-line errors); at least one file."""
    if not measured_paths:
        raise SpecError(["ctt diagnose: --measured: no file; allowed: one or more measured-data CSV files"])
    measured = [read_measured(p) for p in measured_paths]
    for m in measured:
        require_sigma3(m)
    return measured


def check_geometry(base: Spec, measured: Sequence[MeasuredData]) -> None:
    """A stated sample height or diameter must hold several grains (one-line error naming the file)."""
    d_max = max(p.diameter for p in base.particles.psd)
    for m in measured:
        for name, value in (("height", m.height), ("diameter", m.diameter)):
            if value is not None and value < MIN_GRAINS_ACROSS * d_max:
                raise SpecError([f"{m.path}: {name} = {value * 1e3:.4g} mm: allowed: at least {MIN_GRAINS_ACROSS} "
                                 f"grain diameters of the base spec ({MIN_GRAINS_ACROSS * d_max * 1e3:.4g} mm)"])


def check_options(options: Options) -> None:
    """The options a diagnosis cannot run with (one-line errors)."""
    if options.seeds < 1:
        raise SpecError([f"ctt diagnose: --seeds = {options.seeds}: allowed: 1 or more (2 or more to measure "
                         f"the DEM scatter)"])
    if options.resolution_scale and not 1.05 <= options.resolution_scale <= 2.0:
        raise SpecError([f"ctt diagnose: --resolution-scale = {options.resolution_scale:g}: allowed: 0 (off) or "
                         f"1.05 to 2"])


def select_candidates(base: Spec, options: Options) -> tuple[list[Effect], dict[str, str]]:
    """The candidates to test and why the others are left out (unknown names are errors)."""
    usable, skipped = default_candidates(base, options.include_expensive)
    names = list(options.effects) if options.effects else None
    for name in list(names or []) + list(options.exclude):
        if name not in LIBRARY:
            raise SpecError([f"ctt diagnose: --effects/--exclude {name!r}: unknown effect; allowed: "
                             f"{', '.join(LIBRARY)}"])
    if names is not None:
        for name in names:
            if name in skipped and LIBRARY[name].expensive and LIBRARY[name].available(base) is None:
                skipped.pop(name)
                usable.append(LIBRARY[name])
        usable = [e for e in usable if e.name in names]
        skipped = {k: v for k, v in skipped.items() if k in names} | {
            e: "not requested" for e in LIBRARY if e not in names and e not in skipped}
    for name in options.exclude:
        usable = [e for e in usable if e.name != name]
        skipped[name] = "excluded (--exclude)"
    return usable, skipped


def base_space(params: Sequence[tuple[Parameter, float]]) -> BaseSpace:
    """The base parameters' internal coordinates, from (parameter, value as given)."""
    names = [p.name for p, _ in params]
    return BaseSpace(names, np.array([p.to_x(v) for p, v in params]),
                     np.array([p.x_bounds[0] for p, _ in params]), np.array([p.x_bounds[1] for p, _ in params]),
                     np.array([FD_STEP_LOG.get(n, 0.5) for n in names]),
                     np.array([TRUST_LOG.get(n, 0.5) for n in names]))


def prepare(base: Spec, measured_paths: Sequence[str | Path], options: Options) -> Inputs:
    """Read and check the measured files and the options; choose the candidates."""
    measured = read_inputs(measured_paths)
    check_geometry(base, measured)
    check_options(options)
    candidates, skipped = select_candidates(base, options)
    params = base_parameters(base)
    own = [p for p, _ in params]
    return Inputs(base, measured, options, candidates, skipped, own, {p.name: v for p, v in params},
                  {p.name: p for p in own} | {e.parameter.name: e.parameter for e in candidates}, base_space(params))


def check_specs(inputs: Inputs, evaluator: Evaluator) -> None:
    """Validate every spec of the first batch (with the resolution runs) and of the probes before any
    solver starts (one-line SpecError)."""
    space = inputs.space
    points = [theta_at(inputs.parameters, space.names, space.x_start)] + [
        {**inputs.start, e.parameter.name: e.probe} for e in inputs.candidates if e.kind == "spec"]
    for theta in points:
        for c in evaluator.tests + inputs.resolution_tests():
            for k in evaluator.seeds:
                evaluator.spec(theta, c, k)
