"""The whole diagnosis: calibrate the base, rank the candidates, refit, confirm, select, extend.

1. Read the measured tests (each its own σ3 and, when its file states them, sample height and
   diameter) and check every spec of the first points: bad input stops here, before any solver
   starts.
2. One parallel batch: the base spec and one finite-difference point per base parameter, each
   for every measured test (its σ3 and geometry) with K seeds. Their seed groups give the DEM scatter (:mod:`.noise`).
3. Calibrate the base parameters (:func:`.fit.gauss_newton_many`, kernel-regression local models).
4. One probe run per spec candidate at the calibrated base and at the base as given (transform
   candidates need none); rank by the misfit their signature removes beyond the base
   directions (:mod:`.ranking`).
5. Refit the most promising ones jointly with the base parameters, in lockstep, from two starts.
6. Confirm the calibrated base and every refit on fresh seeds; decide with ΔBIC beyond the DEM
   noise and the left-out test (:mod:`.selection`); flag effects the data cannot tell apart;
   optionally try the best pair together (``Options.pairs``).
7. The verdict, the extended spec and the gap numbers (:class:`Diagnosis`). With an effect named,
   the calibrated base and the final model are rerun up to ``Options.gap_seeds`` seeds, so that
   the gaps compare the measured curves with the models' expected curves, not with a few seeds'
   luck (:func:`_gap_means`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np

from orchestrator.core.errors import CttError, SpecError
from orchestrator.analysis.measured import MeasuredData, read_measured, require_sigma3
from orchestrator.spec.model import Spec
from orchestrator.diagnose.effects import LIBRARY, Effect, default_candidates
from orchestrator.diagnose.fit import FitResult, LocalModel, Problem, gauss_newton_many, solve_step, weighted_chi2
from orchestrator.diagnose.noise import (NoiseModel, build_noise, delta_chi2_noise_var, measurement_sigma, paired_correlation,
                    resolution_variance, seed_variance)
from orchestrator.diagnose.observation import Layout, build_layout, measured_curve
from orchestrator.diagnose.parameters import Parameter, base_parameters
from orchestrator.diagnose.ranking import Score, rank, similar_pairs
from orchestrator.diagnose.runs import Condition, Evaluator, Prediction, Theta, scaled_tests
from orchestrator.diagnose.selection import BIC_THRESHOLD, FIT_LIMIT, NOISE_SIGMAS, Decision, bic, decide, fit_limit, loo_chi2

FD_STEP_LOG = {"friction": 0.4, "stiffness": 0.7}
TRUST_LOG = {"friction": 0.6, "stiffness": 0.9}
EFFECT_TRUST = 0.5  # in prior-range units
NULL_TOLERANCE = 0.02  # fitted within 2 % of the prior range of the null value: "off"
AMBIGUOUS_BIC = 2.0  # two accepted effects closer in BIC than this plus 1 sd of DEM noise: not told apart
TIMEOUT_FACTOR = 20.0  # later runs may take this many times the slowest run of the first batch
MIN_TIMEOUT = 60.0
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


@dataclass
class Candidate:
    """One candidate's path through the diagnosis."""

    effect: Effect
    score: Optional[Score] = None
    fit: Optional[FitResult] = None
    decision: Optional[Decision] = None
    value: Optional[float] = None
    stderr: Optional[float] = None
    status: str = "not ranked"
    reasons: list[str] = field(default_factory=list)  # ranking and seeding notes; the decision's are in decision
    similar_to: list[str] = field(default_factory=list)
    noise_correlation: float = 0.0  # of its refit's DEM noise with the base's (same packing seeds)
    bound_notes: list[str] = field(default_factory=list)  # parameters of its refit that end on a prior bound


@dataclass
class Diagnosis:
    """Everything a report needs."""

    base: Spec
    measured: list[MeasuredData]
    layout: Layout
    noise: NoiseModel
    y_meas: np.ndarray
    parameters: dict[str, Parameter]
    theta_start: Theta
    theta_base: Theta
    theta_final: Theta
    base_stderr: dict[str, float]
    predictions: dict[str, Prediction]  # "start", "base", "final"
    vectors: dict[str, np.ndarray]
    chi2: dict[str, float]
    candidates: list[Candidate]
    skipped: dict[str, str]
    accepted: list[str]
    verdict: str
    message: str
    confidence: str
    indistinguishable: list[tuple[str, str, float]]
    runs: dict[str, Any]
    final_stderr: dict[str, float] = field(default_factory=dict)
    pair: Optional[dict[str, Any]] = None
    gap_noise: Optional[NoiseModel] = None  # the noise model of the gaps' K (gap_seeds), when rerun

    @property
    def noise_of_gaps(self) -> NoiseModel:
        return self.gap_noise or self.noise

    @property
    def n_eff(self) -> float:
        return self.noise.n_eff_total


def _vectors(layout: Layout, pred: Prediction) -> tuple[Optional[np.ndarray], Optional[np.ndarray]]:
    """(mean vector, per-seed matrix K × n) of a prediction; (None, None) if a block has no run."""
    if not all(pred.curves):
        return None, None
    per_block = [np.array([layout.block_vector(b, c) for c in curves]) for b, curves in enumerate(pred.curves)]
    mean = np.concatenate([np.nanmean(m, axis=0) for m in per_block])
    k = min(len(m) for m in per_block)
    seeds = np.concatenate([m[:k] for m in per_block], axis=1) if k >= 1 else None
    return mean, seeds


def rms_gap(layout: Layout, y: np.ndarray, y_meas: np.ndarray, kind: str = "q") -> dict[str, float]:
    """RMS of model − measured over the curve rows of one kind, per block and overall."""
    out = {}
    all_rows = layout.mask(kind=kind)
    for b, block in enumerate(layout.blocks):
        m = layout.mask(block=b, kind=kind)
        if m.any():
            out[block.label] = float(np.sqrt(np.nanmean((y[m] - y_meas[m]) ** 2)))
    out["all"] = float(np.sqrt(np.nanmean((y[all_rows] - y_meas[all_rows]) ** 2))) if all_rows.any() else float("nan")
    return out


class _Context:
    """The state shared by the steps: evaluator, layout, parameters, measured vector."""

    def __init__(self, base: Spec, measured: list[MeasuredData], runs_root: Path, options: Options,
                 candidates: list[Effect]):
        self.base = base
        self.measured = measured
        self.options = options
        params = base_parameters(base)
        self.base_params = [p for p, _ in params]
        self.start = {p.name: v for p, v in params}
        self.parameters = {p.name: p for p in self.base_params} | {e.parameter.name: e.parameter for e in candidates}
        self.effects = {e.name: e for e in candidates}
        seeds = [base.seed + i for i in range(options.seeds)]
        self.evaluator = Evaluator(base, [test_condition(m) for m in measured], seeds, runs_root,
                                   {p.name: p for p in self.base_params}, self.effects, workers=options.workers,
                                   dask=options.dask, timeout=options.timeout)
        self.layout: Optional[Layout] = None
        self.y_meas: Optional[np.ndarray] = None
        self.cache: dict[tuple, Prediction] = {}
        self.var_resolution: Optional[np.ndarray] = None  # σ_res² per row (None: not estimated)

    def theta(self, names: Sequence[str], x: np.ndarray, fixed: Optional[Theta] = None) -> Theta:
        out = dict(fixed or {})
        out.update({n: self.parameters[n].from_x(float(v)) for n, v in zip(names, x)})
        return out

    def run(self, thetas: Sequence[Theta], label: str) -> list[Prediction]:
        return self.evaluator.evaluate(thetas, label)

    def evaluate_fn(self, names: Sequence[str], fixed: Theta, label: str, keep: dict[tuple, Prediction]):
        """A callable x-list → mean vectors, for the fit module (keeps the predictions)."""
        def evaluate(xs: Sequence[np.ndarray]) -> list[Optional[np.ndarray]]:
            thetas = [self.theta(names, x, fixed) for x in xs]
            out = []
            for t, pred in zip(thetas, self.run(thetas, label)):
                keep[_key(t)] = pred
                out.append(_vectors(self.layout, pred)[0] if pred.ok else None)  # type: ignore[arg-type]
            return out
        return evaluate


def _key(theta: Theta) -> tuple:
    return tuple(sorted((k, float(f"{v:.9g}")) for k, v in theta.items()))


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


def diagnose(base: Spec, measured_paths: Sequence[str | Path], runs_root: Path,
             options: Optional[Options] = None) -> Diagnosis:
    """Run the whole diagnosis of ``base`` against the measured files."""
    options = options or Options()
    t_start = time.perf_counter()
    measured = read_inputs(measured_paths)
    check_geometry(base, measured)
    if options.seeds < 1:
        raise SpecError([f"ctt diagnose: --seeds = {options.seeds}: allowed: 1 or more (2 or more to measure "
                         f"the DEM scatter)"])
    if options.resolution_scale and not 1.05 <= options.resolution_scale <= 2.0:
        raise SpecError([f"ctt diagnose: --resolution-scale = {options.resolution_scale:g}: allowed: 0 (off) or "
                         f"1.05 to 2"])
    candidates, skipped = select_candidates(base, options)
    ctx = _Context(base, measured, Path(runs_root), options, candidates)
    names = [p.name for p in ctx.base_params]
    x_start = np.array([ctx.parameters[n].to_x(ctx.start[n]) for n in names])
    lo = np.array([ctx.parameters[n].x_bounds[0] for n in names])
    hi = np.array([ctx.parameters[n].x_bounds[1] for n in names])
    steps = np.array([FD_STEP_LOG.get(n, 0.5) for n in names])
    # every spec of the first batch and of the probes is validated before any solver starts
    for t in [ctx.theta(names, x_start)] + [
            {**ctx.start, e.parameter.name: e.probe} for e in candidates if e.kind == "spec"]:
        for c in ctx.evaluator.tests + _resolution_tests(ctx):
            for k in ctx.evaluator.seeds:
                ctx.evaluator.spec(t, c, k)

    # ---- batch 1: base point + finite differences (also the seed-scatter groups)
    fd_points = [x_start] + [x_start + np.eye(len(names))[i] * steps[i] for i in range(len(names))]
    fd_thetas = [ctx.theta(names, x) for x in fd_points]
    first = ctx.run(fd_thetas, "base")
    if not first[0].ok:
        raise CttError(f"the base model failed to run: {', '.join(first[0].failed[:3])} (see the run directories "
                       f"under {runs_root})")
    model_end = min(float(c.eps_a[-1]) for curves in first[0].curves for c in curves)
    ctx.evaluator.timeout = min(options.timeout, max(MIN_TIMEOUT, TIMEOUT_FACTOR * _slowest(first)))
    ctx.layout = layout = build_layout(measured, model_end)
    ctx.y_meas = y_meas = layout.vector([measured_curve(m) for m in measured])
    groups = [seeds for p in first if p.ok and (seeds := _vectors(layout, p)[1]) is not None]
    sigma_meas = measurement_sigma(layout, measured)
    resolution = _resolution(ctx, fd_thetas[0], first[0], groups)
    noise = build_noise(layout, y_meas, sigma_meas, groups, options.seeds, var_resolution=ctx.var_resolution)
    w = noise.weight
    ctx.weight = w  # type: ignore[attr-defined]
    kept: dict[tuple, Prediction] = {}
    for t, p in zip(fd_thetas, first):
        kept[_key(t)] = p
    y_start = _vectors(layout, first[0])[0]
    J = np.zeros((layout.n, len(names)))
    for i, p in enumerate(first[1:]):
        y_i = _vectors(layout, p)[0]
        if y_i is not None:
            J[:, i] = np.nan_to_num((y_i - y_start) / steps[i])
    trust = np.array([TRUST_LOG.get(n, 0.5) for n in names])

    # ---- base calibration
    evaluate_base = ctx.evaluate_fn(names, {}, "calibrate", kept)
    fd_support = [(x, y) for x, p in zip(fd_points[1:], first[1:]) if (y := _vectors(layout, p)[0]) is not None]
    base_fit = gauss_newton_many(lambda items: evaluate_base([x for _, x in items]),
                                 [Problem(LocalModel(x_start, y_start, J), lo, hi, trust, fd_support)], y_meas, w,
                                 options.iterations)[0]
    theta_base = ctx.theta(names, base_fit.x)
    pred_base = kept[_key(theta_base)] if _key(theta_base) in kept else first[0]
    cov = base_fit.covariance(w, noise.n_eff_total)
    base_se = {n: _external_se(ctx.parameters[n], base_fit.x[i], cov[i, i]) for i, n in enumerate(names)}
    r_base = noise.whiten(base_fit.y, y_meas)
    B = base_fit.model.J * w[:, None]

    # ---- probes and ranking
    cands = [Candidate(e) for e in candidates]
    probe_thetas = [{**theta_base, c.effect.parameter.name: c.effect.probe} for c in cands]
    given_thetas = [{**ctx.start, c.effect.parameter.name: c.effect.probe} for c in cands]
    # one batch: the probes at the calibrated base (ranking) and at the base as given (second start)
    all_probes = ctx.run(probe_thetas + given_thetas, "probe") if cands else []
    probes, given_probes = all_probes[: len(cands)], all_probes[len(cands):]
    directions, given_directions = {}, {}
    for c, t, p in zip(cands, given_thetas, given_probes):
        kept[_key(t)] = p
        y_g = _vectors(layout, p)[0] if p.ok else None
        dx = c.effect.parameter.to_x(c.effect.probe) - c.effect.parameter.to_x(c.effect.null_value(base))
        if y_g is not None and dx != 0:
            given_directions[c.effect.name] = np.nan_to_num((y_g - y_start) / dx)
    for c, t, p in zip(cands, probe_thetas, probes):
        kept[_key(t)] = p
        param = c.effect.parameter
        x_null = param.to_x(c.effect.null_value(base))
        dx = param.to_x(c.effect.probe) - x_null
        y_p = _vectors(layout, p)[0] if p.ok else None
        if y_p is None or dx == 0:
            c.status = "probe run failed" if y_p is None else "probe equals the null value"
            continue
        d = np.nan_to_num((y_p - base_fit.y) / dx)
        c.fit = None
        c.value = None
        directions[c.effect.name] = (d * w, min(0.0, x_null) - x_null, max(1.0, x_null) - x_null, d, x_null)
    scores = rank(r_base, B, {k: v[:3] for k, v in directions.items()})
    by_name = {c.effect.name: c for c in cands}
    penalty = math.log(max(noise.n_eff_total, 1.0))
    for s in scores:
        by_name[s.name].score = s
        by_name[s.name].status = "ranked"
    promising = [s for s in scores if s.reduction > penalty and s.identifiability > 0.05][: options.top]
    for s in scores:
        if s not in promising:
            c = by_name[s.name]
            c.status = "not refitted"
            c.reasons.append(f"Δχ² available {s.reduction:.1f} " + (
                f"≤ ln n_eff = {penalty:.1f}" if s.reduction <= penalty else "but not among the top candidates")
                + (f"; identifiability {s.identifiability:.2f} (absorbed by the base parameters)"
                   if s.identifiability <= 0.05 else ""))
    similar = similar_pairs([s for s in scores if s.reduction > penalty])
    for a, b, cos in similar:
        by_name[a].similar_to.append(b)
        by_name[b].similar_to.append(a)

    # ---- joint refits (lockstep, one batch per iteration)
    blocks = [layout.mask(block=b) for b in range(len(layout.blocks))]
    loo_base = loo_chi2(base_fit.model, y_meas, w, blocks, lo, hi)
    problems, refit_names, starts = [], [], []
    for s in promising:
        c = by_name[s.name]
        d, x_null = directions[s.name][3], directions[s.name][4]
        p_names = names + [c.effect.parameter.name]
        model = LocalModel(np.append(base_fit.x, x_null), base_fit.y, np.column_stack([base_fit.model.J, d]))
        prob = Problem(model, np.append(lo, min(0.0, x_null)), np.append(hi, max(1.0, x_null)),
                       np.append(trust, EFFECT_TRUST))
        problems.append((p_names, prob))
        refit_names.append(s.name)
        # three starts: the step from the calibrated base; one from the base as given (the base
        # calibration may have bent the base parameters to mimic the effect); and the effect alone
        # added to the base as given (measured: with hidden rolling resistance μr 0.15 the calibration
        # pushed friction to 1, and both other starts crawled along the friction-rolling valley)
        support = [(np.append(x, x_null), y) for x, y in _points(ctx, kept, names)]
        x_probe = c.effect.parameter.to_x(c.effect.probe)
        support.append((np.append(base_fit.x, x_probe), base_fit.y + d * (x_probe - x_null)))
        d_given = given_directions.get(s.name, d)
        support.append((np.append(x_start, x_probe), y_start + d_given * (x_probe - x_null)))
        prob.support.extend(support)
        from_given = LocalModel(np.append(x_start, x_null), y_start, np.column_stack([J, d_given]))
        effect_only = np.arange(len(p_names)) == len(names)
        starts.append([solve_step(model, y_meas, w, prob.lo, prob.hi, prob.trust),
                       solve_step(from_given, y_meas, w, prob.lo, prob.hi, 2 * prob.trust),
                       solve_step(from_given, y_meas, w, prob.lo, prob.hi, 2 * prob.trust, free=effect_only)])
    results = _lockstep(ctx, problems, kept, options.refit_iterations, "refit", starts)

    # ---- confirmation on fresh seeds: the decisions and the gaps do not reuse the selection's luck
    k_model = options.seeds
    refit_thetas = [ctx.theta(pn, r.x) for (pn, _), r in zip(problems, results)]

    def add_seeds(more: int) -> None:
        """Re-evaluate the base and every refit with ``more`` fresh seeds (all state that depends on K)."""
        nonlocal base_fit, results, noise, w, loo_base, k_model
        new_seeds = [base.seed + k_model + i for i in range(more)]
        k_model += more
        base_fit, results, noise = _confirm(ctx, [theta_base] + refit_thetas, [base_fit] + results, new_seeds,
                                            kept, groups, sigma_meas, k_model)
        w = noise.weight
        loo_base = loo_chi2(base_fit.model, y_meas, w, blocks, lo, hi)

    if options.confirm_seeds > 0:
        add_seeds(options.confirm_seeds)
    accepted = _decide_all(ctx, by_name, refit_names, problems, results, base_fit, theta_base, noise, kept,
                           blocks, loo_base, k_model, len(names))
    # ---- a marginal decision (the evidence is there, the DEM noise margin cannot yet tell) gets more seeds
    more = 0 if accepted else _seeds_needed([by_name[n].decision for n in refit_names], k_model,
                                            options.bic_threshold, options.max_seeds)
    if more:
        for n in refit_names:
            by_name[n].reasons.append(f"marginal at {k_model} seeds: decided again on {k_model + more}")
        add_seeds(more)
        accepted = _decide_all(ctx, by_name, refit_names, problems, results, base_fit, theta_base, noise, kept,
                               blocks, loo_base, k_model, len(names))
    pred_base = kept.get(_key(theta_base), pred_base)
    accepted = prefer_within_priors(accepted, {n: by_name[n].fit.chi2 for n in accepted},  # type: ignore[union-attr]
                                    {n: bool(by_name[n].bound_notes) for n in accepted})
    for n in accepted[1:]:
        if not is_rival(by_name[accepted[0]].bound_notes, by_name[n].bound_notes):
            by_name[n].reasons.append(f"not preferred and no rival: its fit needs a prior bound, "
                                      f"{by_name[accepted[0]].effect.title} fits within its priors")

    # ---- look-alikes among the accepted, and the best pair
    # look-alike signatures (|cos| ≥ 0.9) are reported; accepted effects count as indistinguishable
    # when their refits end closer in BIC than 2 plus one sd of the DEM noise. A runner-up whose
    # fit needs a prior bound is no rival to a first that fits within its priors (measured on the CI
    # case, hidden rolling resistance μr 0.15 with the resolution term: membrane restraint at 2000 N/m
    # with friction 1.0, both on their bounds, ended 10 in BIC below rolling resistance, μ 0.28 and
    # μr 0.11, inside the 2 + 1 sd margin)
    cosines = {frozenset((a, b)): cos for a, b, cos in similar}
    indistinct: list[tuple[str, str, float]] = []
    if len(accepted) >= 2 and is_rival(by_name[accepted[0]].bound_notes, by_name[accepted[1]].bound_notes):
        a, b = accepted[0], accepted[1]
        bic_a = bic(by_name[a].fit.chi2, len(names) + 1, noise.n_eff_total)  # type: ignore[union-attr]
        bic_b = bic(by_name[b].fit.chi2, len(names) + 1, noise.n_eff_total)  # type: ignore[union-attr]
        fit_a, fit_b = by_name[a].fit, by_name[b].fit
        corr_ab = _pairing(layout, kept, ctx.theta(names + [by_name[a].effect.parameter.name], fit_a.x),  # type: ignore[union-attr]
                           ctx.theta(names + [by_name[b].effect.parameter.name], fit_b.x), noise)  # type: ignore[union-attr]
        sd_ab = math.sqrt(delta_chi2_noise_var(noise, noise.whiten(fit_a.y, y_meas),  # type: ignore[union-attr]
                                               noise.whiten(fit_b.y, y_meas), k_model, corr_ab))  # type: ignore[union-attr]
        if abs(bic_a - bic_b) < AMBIGUOUS_BIC + sd_ab:
            indistinct.append((a, b, cosines.get(frozenset((a, b)), float("nan"))))
    pair = None
    theta_final, final_fit, final_names = theta_base, base_fit, list(names)
    if accepted:
        best = by_name[accepted[0]]
        final_fit = best.fit  # type: ignore[assignment]
        final_names = names + [best.effect.parameter.name]
        theta_final = ctx.theta(final_names, final_fit.x)  # type: ignore[union-attr]
        if options.pairs and len(accepted) >= 2 and not indistinct:
            pair = _try_pair(ctx, names, by_name[accepted[0]], by_name[accepted[1]], lo, hi, trust, w, y_meas,
                             noise, kept, blocks, options)
            final_fit = best.fit  # type: ignore[assignment]  # refined by the pair comparison
            theta_final = ctx.theta(final_names, final_fit.x)  # type: ignore[union-attr]
            if pair and pair["accepted"]:
                final_fit, final_names = pair["fit"], pair["names"]
                theta_final = ctx.theta(final_names, final_fit.x)
    pred_final = kept.get(_key(theta_final), pred_base)
    cov_final = final_fit.covariance(w, noise.n_eff_total)  # type: ignore[union-attr]
    final_se = {n: _external_se(ctx.parameters[n], final_fit.x[i], cov_final[i, i])  # type: ignore[union-attr]
                for i, n in enumerate(final_names)}

    # ---- verdict
    limit = options.fit_limit if options.fit_limit is not None else fit_limit(noise.n_eff_total)
    chi2_base_per = base_fit.chi2 / noise.n_eff_total
    chi2_final_per = final_fit.chi2 / noise.n_eff_total  # type: ignore[union-attr]
    if accepted and indistinct:
        names_amb = sorted({n for a, b, _ in indistinct for n in (a, b)})
        verdict, confidence = "ambiguous", "low"
        message = (f"the data cannot tell apart {' and '.join(names_amb)}: each explains the gap about as well; "
                   f"no single effect is named")
    elif accepted:
        chosen = [n for n in (pair["effects"] if pair and pair["accepted"] else [accepted[0]])]
        verdict = "effect"
        pinned = [note.split(" ends on")[0] for n in chosen for note in by_name[n].bound_notes]
        confidence = "high" if chi2_final_per <= limit and not pinned else "low"
        why = []
        if chi2_final_per > limit:
            why.append(f"χ²/n_eff = {chi2_final_per:.2f} after adding it, above {limit:.2f}: it explains part of "
                       f"the gap only")
        if pinned:
            why.append(f"its fit ends on the prior bound of {', '.join(pinned)}: the values are suspect")
        message = (f"missing effect: {' + '.join(LIBRARY[n].title for n in chosen)}"
                   + (f" (low confidence: {'; '.join(why)})" if why else ""))
    elif chi2_base_per <= limit:
        verdict, confidence = "none_needed", "high"
        message = (f"no missing effect is needed: the calibrated base model fits the data within their noise "
                   f"(χ²/n_eff = {chi2_base_per:.2f})")
    else:
        verdict, confidence = "unexplained", "low"
        message = (f"no candidate effect explains the remaining gap (χ²/n_eff = {chi2_base_per:.2f} after "
                   f"calibrating the base); the missing physics is not in the library")
    vectors = {"start": y_start, "base": base_fit.y, "final": final_fit.y}  # type: ignore[union-attr]
    gap_noise, k_gaps = None, k_model
    if verdict == "effect" and options.gap_seeds > k_model:
        pred_base, pred_final, vectors, gap_noise = _gap_means(ctx, theta_base, theta_final, kept, vectors,
                                                               base.seed + k_model, options.gap_seeds - k_model,
                                                               groups, sigma_meas)
        k_gaps = options.gap_seeds
    chi2 = {"start": float(np.sum(noise.whiten(y_start, y_meas) ** 2)), "base": base_fit.chi2,
            "final": final_fit.chi2}  # type: ignore[union-attr]
    stats = ctx.evaluator.stats
    runs = {"started": stats.started, "reused": stats.reused, "failed": stats.failed, "batches": stats.batches,
            "solver_wall_seconds": stats.wall_seconds, "wall_seconds": time.perf_counter() - t_start,
            "seeds": ctx.evaluator.seeds, "confirm_seeds": [base.seed + options.seeds + i for i in range(k_model - options.seeds)],
            "gap_seeds": k_gaps,
            "sigma3": ctx.evaluator.sigma3, "workers": options.workers, "resolution": resolution}
    if any(c.height is not None or c.diameter is not None for c in ctx.evaluator.tests):
        runs["height"] = [c.height for c in ctx.evaluator.tests]
        runs["diameter"] = [c.diameter for c in ctx.evaluator.tests]
    return Diagnosis(base, measured, layout, noise, y_meas, ctx.parameters, ctx.start, theta_base, theta_final,
                     base_se, {"start": first[0], "base": pred_base, "final": pred_final}, vectors, chi2, cands,
                     skipped, [n for n in (pair["effects"] if pair and pair["accepted"] else accepted[:1])]
                     if verdict == "effect" else [], verdict, message, confidence, indistinct, runs, final_se,
                     {k: v for k, v in pair.items() if k != "fit"} if pair else None, gap_noise)


def _resolution_tests(ctx: "_Context") -> list[Condition]:
    """The tests of the resolution runs: the sample scaled up (none when the option is off)."""
    scale = ctx.options.resolution_scale
    return scaled_tests(ctx.base, ctx.evaluator.tests, scale) if scale else []


def _resolution(ctx: "_Context", theta: Theta, at_size: Prediction, groups: list[np.ndarray]) -> Optional[dict]:
    """Run ``theta`` on the scaled-up sample with the same seeds and set ``ctx.var_resolution``
    (σ_res², :func:`.noise.resolution_variance`); returns what the report states about it."""
    tests = _resolution_tests(ctx)
    if not tests:
        return None
    layout = ctx.layout
    large = ctx.evaluator.evaluate([theta], "resolution", tests=tests)[0]
    small_seeds, large_seeds = _vectors(layout, at_size)[1], _vectors(layout, large)[1]  # type: ignore[arg-type]
    if small_seeds is None or large_seeds is None:
        return {"scale": ctx.options.resolution_scale, "estimated": False,
                "why": f"the scaled-up runs failed: {', '.join(large.failed[:3])}"}
    ratio = ctx.options.resolution_scale ** 3
    var_res = resolution_variance(layout, small_seeds, large_seeds,  # type: ignore[arg-type]
                                  seed_variance(layout, groups), ratio)
    ctx.var_resolution = var_res
    q_rows = layout.mask(kind="q")  # type: ignore[union-attr]
    return {"scale": ctx.options.resolution_scale, "grain_ratio": ratio, "estimated": True,
            "seeds": len(large_seeds), "run_dirs": [d for block in large.run_dirs for d in block],
            "rms_q_sigma_res": float(np.sqrt(np.mean(var_res[q_rows]))) if q_rows.any() else None}


def _gap_means(ctx: "_Context", theta_base: Theta, theta_final: Theta, kept: dict[tuple, Prediction],
               vectors: dict[str, np.ndarray], first_seed: int, more: int, groups: list[np.ndarray],
               sigma_meas: np.ndarray) -> tuple[Prediction, Prediction, dict[str, np.ndarray], NoiseModel]:
    """The calibrated base and the final model rerun on ``more`` fresh seeds, for the gaps.

    The gap a user reads is measured minus the model's expected curve; a mean over the decision's few
    seeds adds σ_seed/√K of the model's own scatter to both the base's gap and the final one, which
    hides how much of the gap the effect closes. The decisions are not revisited (their χ² and
    margins stay those of the decision's seeds); only the curves and gaps of the report use these."""
    layout, y_meas = ctx.layout, ctx.y_meas  # type: ignore[attr-defined]
    seeds = [first_seed + i for i in range(more)]
    thetas = [theta_base, theta_final]
    fresh = ctx.evaluator.evaluate(thetas, "gaps", seeds)
    preds = []
    for t, f in zip(thetas, fresh):
        old = kept.get(_key(t))
        preds.append(f if old is None else old.merged(f) if f.ok else old)
    out = dict(vectors)
    for key, pred in zip(("base", "final"), preds):
        y = _vectors(layout, pred)[0]
        if y is not None:
            out[key] = y
    k = min(len(c) for c in preds[0].curves)
    return preds[0], preds[1], out, build_noise(layout, y_meas, sigma_meas, groups, k,
                                                var_resolution=ctx.var_resolution)


def _confirm(ctx: "_Context", thetas: list[Theta], fits: list[FitResult], new_seeds: list[int],
             kept: dict[tuple, Prediction], groups: list[np.ndarray], sigma_meas: np.ndarray,
             n_seeds: int) -> tuple[FitResult, list[FitResult], NoiseModel]:
    """The fits re-evaluated with the runs of ``new_seeds`` added (the first fit is the base's),
    and the noise model for means over ``n_seeds`` seeds."""
    layout, y_meas = ctx.layout, ctx.y_meas  # type: ignore[attr-defined]
    fresh = ctx.evaluator.evaluate(thetas, "confirm", new_seeds)
    noise = build_noise(layout, y_meas, sigma_meas, groups, n_seeds, var_resolution=ctx.var_resolution)
    w = noise.weight
    ctx.weight = w  # type: ignore[attr-defined]
    confirmed = []
    for t, f, fit in zip(thetas, fresh, fits):
        old = kept.get(_key(t))
        merged = old.merged(f) if old is not None and f.ok else old
        y_c = _vectors(layout, merged)[0] if merged is not None and merged.ok else None
        if y_c is None:
            confirmed.append(fit)
            continue
        kept[_key(t)] = merged
        confirmed.append(FitResult(fit.x, y_c, weighted_chi2(y_c, y_meas, w), LocalModel(fit.x, y_c, fit.model.J),
                                   fit.history, fit.evaluations))
    return confirmed[0], confirmed[1:], noise


def _decide_all(ctx: "_Context", by_name: dict[str, Candidate], refit_names: list[str],
                problems: list[tuple[list[str], Problem]], results: list[FitResult], base_fit: FitResult,
                theta_base: Theta, noise: NoiseModel, kept: dict[tuple, Prediction], blocks: list[np.ndarray],
                loo_base: Optional[float], k_model: int, k_base: int) -> list[str]:
    """Decide every refitted candidate (:func:`.selection.decide`); the names of the accepted."""
    layout, y_meas, options = ctx.layout, ctx.y_meas, ctx.options  # type: ignore[attr-defined]
    w = noise.weight
    accepted: list[str] = []
    for name, (p_names, prob), res in zip(refit_names, problems, results):
        c = by_name[name]
        c.fit = res
        param = c.effect.parameter
        x_eff = float(res.x[-1])
        c.value = param.from_x(x_eff)
        cov_c = res.covariance(w, noise.n_eff_total)
        c.stderr = _external_se(param, x_eff, cov_c[-1, -1])
        at_null = abs(x_eff - param.to_x(c.effect.null_value(ctx.base))) < NULL_TOLERANCE
        loo_ext = loo_chi2(res.model, y_meas, w, blocks, prob.lo, prob.hi)
        c.noise_correlation = _pairing(layout, kept, theta_base, ctx.theta(p_names, res.x), noise)
        sd = math.sqrt(delta_chi2_noise_var(noise, noise.whiten(base_fit.y, y_meas), noise.whiten(res.y, y_meas),
                                            k_model, c.noise_correlation))
        c.decision = decide(base_fit.chi2, k_base, res.chi2, len(p_names), noise.n_eff_total, loo_base,
                            loo_ext, at_null, options.bic_threshold, sd, c.noise_correlation)
        c.status = "accepted" if c.decision.accepted else "rejected"
        c.bound_notes = bound_notes(p_names, res.x, prob.lo, prob.hi, ctx.parameters)
        for note in c.bound_notes:
            if note not in c.reasons:  # a marginal decision is made twice
                c.reasons.append(note)
        if c.decision.accepted:
            accepted.append(name)
    return accepted


def prefer_within_priors(accepted: Sequence[str], chi2: dict[str, float], pinned: dict[str, bool]) -> list[str]:
    """The accepted effects, best first: those whose refit ends inside every prior before those that
    end on a prior bound, each group by χ². A fit on a bound says that the data pull the parameter
    past what the prior allows as physical, so its χ² is no fair score against an explanation
    that fits within the priors (measured: hidden rolling resistance was "explained" better by
    membrane restraint, but only with friction at its bound of 1 and E_m t_m at 2000 N/m)."""
    return sorted(accepted, key=lambda n: (pinned.get(n, False), chi2[n]))


def is_rival(first_bounds: Sequence[str], second_bounds: Sequence[str]) -> bool:
    """Whether the runner-up can make the first accepted effect ambiguous: not when only the
    runner-up's fit ends on a prior bound."""
    return not (second_bounds and not first_bounds)


def bound_notes(names: Sequence[str], x: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                parameters: dict[str, Parameter], tol: float = 1e-3) -> list[str]:
    """Notes for a refit that ends on the bound of a prior: the data pull that parameter further
    than the prior allows, so the fitted values (and a decision resting on them) are suspect. The
    last name is the effect's, whose lower bound is its null value (no note there)."""
    out = []
    for i, (n, xi, a, b) in enumerate(zip(names, x, lo, hi)):
        width = tol * (b - a)
        edge = "upper" if xi >= b - width else "lower" if xi <= a + width and i < len(names) - 1 else None
        if edge:
            out.append(f"{n} ends on the {edge} bound of its prior ({parameters[n].from_x(float(xi)):.4g}): "
                       "the data pull it further; the fitted values are suspect")
    return out


def _seeds_needed(decisions: Sequence[Optional[Decision]], k_model: int, threshold: float, max_seeds: int) -> int:
    """Seeds to add when the best candidate fails only the DEM-noise margin of its ΔBIC.

    The noise sd falls as 1/sqrt(K), so K' = K (3 sd / (|ΔBIC| − threshold))² seeds would meet
    the margin if ΔBIC held; one more for safety. 0 when no decision is marginal or K' exceeds
    ``max_seeds``.
    """
    best = 0
    for d in decisions:
        if d is None or d.accepted or d.at_null or d.noise_sd <= 0:
            continue
        if d.loo_base is not None and d.loo_extended is not None and d.loo_extended >= d.loo_base:
            continue
        excess = -d.delta_bic - threshold
        if excess <= 0:
            continue
        k_new = math.ceil(k_model * (NOISE_SIGMAS * d.noise_sd / excess) ** 2) + 1
        if k_new <= max_seeds:
            best = max(best, k_new - k_model)
    return best


def _pairing(layout: Layout, kept: dict[tuple, Prediction], theta_a: Theta, theta_b: Theta,
             noise: NoiseModel) -> float:
    """Correlation of the DEM noise of two points run on the same packing seeds (0: unknown)."""
    pa, pb = kept.get(_key(theta_a)), kept.get(_key(theta_b))
    if pa is None or pb is None or not (pa.ok and pb.ok):
        return 0.0
    return paired_correlation(_vectors(layout, pa)[1], _vectors(layout, pb)[1], noise.sigma_seed)


def _points(ctx: "_Context", kept: dict[tuple, Prediction], names: list[str]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Every evaluated point that sets exactly these parameters, as (x, mean vector)."""
    out = []
    for pred in kept.values():
        if set(pred.theta) != set(names) or not pred.ok:
            continue
        y = _vectors(ctx.layout, pred)[0]  # type: ignore[arg-type]
        if y is not None:
            out.append((np.array([ctx.parameters[n].to_x(pred.theta[n]) for n in names]), y))
    return out


def _slowest(predictions: Sequence[Prediction]) -> float:
    """The longest solver time (s) among the runs of these predictions."""
    import json as _json

    times = [0.0]
    for p in predictions:
        for dirs in p.run_dirs:
            for d in dirs:
                try:
                    status = _json.loads((Path(d) / "status.json").read_text())
                    times.append(float(status.get("solver_seconds") or 0.0))
                except (OSError, ValueError):
                    pass
    return max(times)


def _external_se(param: Parameter, x: float, var: float) -> float:
    sx = math.sqrt(max(var, 0.0))
    return param.from_x(x) * sx if param.log else (param.hi - param.lo) * sx


def _lockstep(ctx: _Context, problems: list[tuple[list[str], Problem]], kept: dict[tuple, Prediction],
              iterations: int, label: str, starts: Optional[list[list[np.ndarray]]] = None) -> list[FitResult]:
    """Gauss-Newton on several fits with their own parameter sets, one solver batch per iteration."""
    if not problems:
        return []

    def evaluate(items: Sequence[tuple[int, np.ndarray]]) -> list[Optional[np.ndarray]]:
        thetas = [ctx.theta(problems[i][0], x) for i, x in items]
        out = []
        for t, pred in zip(thetas, ctx.run(thetas, label)):
            kept[_key(t)] = pred
            out.append(_vectors(ctx.layout, pred)[0] if pred.ok else None)  # type: ignore[arg-type]
        return out

    return gauss_newton_many(evaluate, [p for _, p in problems], ctx.y_meas, _weight(ctx), iterations, starts)


def _weight(ctx: _Context) -> np.ndarray:
    return ctx.weight  # type: ignore[attr-defined]


def _try_pair(ctx: _Context, names: list[str], a: Candidate, b: Candidate, lo: np.ndarray, hi: np.ndarray,
              trust: np.ndarray, w: np.ndarray, y_meas: np.ndarray, noise: NoiseModel,
              kept: dict[tuple, Prediction], blocks: list[np.ndarray], options: Options) -> Optional[dict[str, Any]]:
    """Refit the two best accepted effects together, against the best single effect refined for as
    many more iterations (a fair comparison: the pair must not win by extra optimisation alone)."""
    fa, fb = a.fit, b.fit
    if fa is None or fb is None:
        return None
    single_names = names + [a.effect.parameter.name]
    p_names = single_names + [b.effect.parameter.name]
    lo1, hi1 = np.append(lo, 0.0), np.append(hi, 1.0)
    trust1 = np.append(trust, EFFECT_TRUST)
    pair = Problem(LocalModel(np.append(fa.x, fb.x[-1]), fa.y, np.column_stack([fa.model.J, fb.model.J[:, -1]])),
                   np.append(lo1, 0.0), np.append(hi1, 1.0), np.append(trust1, EFFECT_TRUST))
    single = Problem(fa.model, lo1, hi1, trust1)
    res, res_single = _lockstep(ctx, [(p_names, pair), (single_names, single)], kept, options.refit_iterations,
                                "pair")
    if res_single.chi2 < fa.chi2:
        a.fit = res_single
    ref = a.fit
    loo_single = loo_chi2(ref.model, y_meas, w, blocks, lo1, hi1)
    loo_pair = loo_chi2(res.model, y_meas, w, blocks, pair.lo, pair.hi)
    at_null = abs(float(res.x[-1]) - b.effect.parameter.to_x(b.effect.null_value(ctx.base))) < NULL_TOLERANCE
    decision = decide(ref.chi2, len(single_names), res.chi2, len(p_names), noise.n_eff_total, loo_single, loo_pair,
                      at_null, options.bic_threshold)
    values = {n: ctx.parameters[n].from_x(float(x)) for n, x in zip(p_names, res.x)}
    return {"effects": [a.effect.name, b.effect.name], "names": p_names, "fit": res, "chi2": res.chi2,
            "chi2_single": ref.chi2, "values": values, "accepted": decision.accepted,
            "reasons": list(decision.reasons), "delta_bic": decision.delta_bic}
