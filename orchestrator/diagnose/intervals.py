"""95 % intervals of the fitted parameters from a χ² profile over the runs already made.

The standard errors of :meth:`.fit.FitResult.covariance` come from one local linear model at the
end of a Gauss-Newton walk. Where two parameters trade off (sliding friction against rolling
resistance: both raise the strength) that model says nothing about how far the valley goes, and
a curved valley puts the truth many standard errors away (issue 22: μr 0.043 ± 0.005 for a true
0.12). Here every run the diagnosis made for a model (its points, and the points of smaller
models with the missing effect parameters at their null values) forms a surrogate of the DEM:
a local linear regression centred on the point asked for (:class:`Surrogate`, the same
kernel-weighted regression as the fits' local models, its weights relative to the nearest run
so that it extrapolates linearly from the nearest runs instead of collapsing far from them).
The profile of one parameter minimises the surrogate's χ² over the others at each of its
values; the 95 % interval is where the profile stays within χ²_1(0.95) × s of its minimum, s =
max(1, χ²_min / (n_eff − p)) (the covariance's own scaling). Where the runs do not reach, the
surrogate continues the valley linearly, so an unexplored valley gives a wide interval, never a
narrow one. A pair with |ρ| above :data:`CORRELATED` gets its joint 95 % region (the 2-D profile,
χ²_2(0.95)), and :func:`trade_off` says in words which combination the data pin down, which they
do not, and which extra measurement would separate them, from the surrogate's sensitivities.

Why not a Gaussian process or MCMC (scikit-learn, emcee): the observation vector has hundreds of
correlated rows, the runs number tens, and the fits already trust this regression; the profile
needs no new dependency, and its few extra runs go where it needs them (one batch of 2p + 1
points around the fit, :meth:`Intervals.design_points`; :mod:`.uncertainty`). Its coverage is
tested on analytic models with a known valley (tests/test_diagnose_intervals.py) and measured by
bench/validate_intervals.py.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional, Sequence

import numpy as np
from scipy.stats import chi2 as chi2_dist

from orchestrator.diagnose.fit import RIDGE, LocalModel, solve_step, weighted_chi2
from orchestrator.diagnose.parameters import Parameter

LEVEL = 0.95
CORRELATED = 0.8  # |ρ| beyond which a pair's joint region is shown (issue 22)
GRID_2D = 15  # per axis of a joint region
#: a σ3 trend of the valley's rows counts when they change by this share over the σ3 tested
#: (weaker trends flipped sign between two diagnoses of the same case)
TREND = 0.25
#: a profile point is outside only when its Δχ² exceeds the threshold by this many of its own
#: standard deviations (one-sided 95 %)
SURE = 1.645
#: the pull of the surrogate's curvature towards 0, in the units of RIDGE: as strong as the slope's,
#: since curvature read off runs of a few seeds is mostly their noise (measured on the six stand-in
#: cases of tests/test_diagnose_intervals.py with the current check batches: 17 of 18 truths
#: inside at 0.5, 18 at 0.15, 15 at 0.001; six cases are too few to tune it finer)
CURVATURE_RIDGE = 0.5
KERNEL = 1 / 3  # the surrogate's kernel scale, in units of the fit's trust region
DESIGN_SPAN = 0.15  # internal units: 15 % of a linear prior range, ln(1.16) of a log one


class Surrogate:
    """ŷ(x): a kernel-weighted local quadratic regression of the runs, centred on x.

    Quadratic, so that a curved valley (a saturating response) is followed; weights
    exp(−½ (|Δx/scale|² − min |Δx/scale|²)), relative to the nearest run, so far from the runs
    the nearest ones still carry the model. Ridge terms pull the slope towards ``prior`` and the
    curvature towards 0 where the runs do not span a direction; with the runs' DEM noise the
    regression averages over the neighbours instead of following any one run.
    """

    def __init__(self, points: Sequence[tuple[np.ndarray, np.ndarray]], scale: np.ndarray, prior: np.ndarray,
                 seeds: Optional[Sequence[int]] = None):
        if not points:
            raise ValueError("a surrogate needs at least one run")
        self.X = np.array([np.asarray(x, dtype=float) for x, _ in points])
        self.Y = np.nan_to_num(np.array([np.asarray(y, dtype=float) for _, y in points]))
        self.scale = np.asarray(scale, dtype=float)
        self.prior = np.asarray(prior, dtype=float)
        self.seeds = np.ones(len(self.X)) if seeds is None else np.maximum(1.0, np.asarray(seeds, dtype=float))
        p = self.X.shape[1]
        self.pairs = [(i, j) for i in range(p) for j in range(i, p)]
        self._last: Optional[tuple[bytes, tuple[LocalModel, float, np.ndarray]]] = None

    def model(self, x: np.ndarray) -> LocalModel:
        """The local linear model at ``x`` (intercept: ŷ(x), slope: its sensitivities there)."""
        return self.fit(x)[0]

    def weights(self, x: np.ndarray) -> np.ndarray:
        """a_k: ŷ(x) = Σ_k a_k y_k + prior terms (the smoother's weights of the runs at x)."""
        return self.fit(x)[2]

    def fit(self, x: np.ndarray) -> tuple[LocalModel, float, np.ndarray]:
        """The local model at ``x`` and the variance factor of its intercept, Σ_k a_k² / K_k: ŷ(x) =
        Σ_k a_k y_k + prior terms, y_k the mean of K_k seeds, so the DEM noise of one seed, σ², gives
        ŷ a variance σ² Σ_k a_k² / K_k. The last point's fit is kept: a profile step asks for the
        model, the χ² and the weights at the same point."""
        x = np.asarray(x, dtype=float)
        if self._last is not None and self._last[0] == x.tobytes():
            return self._last[1]
        dX = (self.X - x) / self.scale  # in kernel units
        d2 = np.sum(dX ** 2, axis=1)
        sw = np.sqrt(np.exp(-0.5 * (d2 - d2.min())))[:, None]
        p, q = len(x), len(self.pairs)
        quad = np.column_stack([dX[:, i] * dX[:, j] for i, j in self.pairs]) if q else np.zeros((len(dX), 0))
        D = np.column_stack([np.ones(len(dX)), dX, quad]) * sw
        T = self.Y * sw
        ridge = np.zeros((p + q, 1 + p + q))
        ridge[:, 1:] = np.diag(np.append(np.full(p, np.sqrt(RIDGE)), np.full(q, np.sqrt(CURVATURE_RIDGE))))
        targets = np.zeros((p + q, self.Y.shape[1]))
        targets[:p] = np.sqrt(RIDGE) * (self.prior * self.scale).T  # the prior slope, per kernel unit
        M = np.vstack([D, ridge])
        inv = np.linalg.pinv(M)
        coef = inv @ np.vstack([T, targets])
        a = inv[0, :len(dX)] * sw[:, 0]
        model = LocalModel(x.copy(), coef[0], (coef[1:p + 1] / self.scale[:, None]).T)
        result = (model, float(np.sum(a**2 / self.seeds)), a)
        self._last = (x.tobytes(), result)
        return result

    def predict(self, x: np.ndarray) -> np.ndarray:
        return self.model(x).y0


@dataclass(frozen=True)
class Interval:
    """One parameter's value and 95 % interval (physical units); an end on a prior bound is open."""

    name: str
    value: float
    low: float
    high: float
    low_at_bound: bool
    high_at_bound: bool

    def covers(self, value: float) -> bool:
        return self.low <= value <= self.high

    def text(self, unit: str = "") -> str:
        lo = f"≤ {self.low:.3g}" if self.low_at_bound else f"{self.low:.3g}"
        hi = f"≥ {self.high:.3g}" if self.high_at_bound else f"{self.high:.3g}"
        u = f" {unit}" if unit and unit != "-" else ""
        return f"[{lo}, {hi}]{u}"

    def record(self) -> dict[str, Any]:
        return {"value": self.value, "low": self.low, "high": self.high, "low_at_bound": self.low_at_bound,
                "high_at_bound": self.high_at_bound, "level": LEVEL}


@dataclass
class JointRegion:
    """The 2-D profile of a correlated pair on a grid (internal coordinates) and what it says."""

    names: tuple[str, str]
    rho: float
    grid_a: np.ndarray
    grid_b: np.ndarray
    delta: np.ndarray  # Δχ² / s on the grid (rows: grid_b, columns: grid_a)
    threshold: float  # χ²_2(0.95)
    best: tuple[float, float]
    words: str

    def record(self, parameters: dict[str, Parameter]) -> dict[str, Any]:
        a, b = (parameters[n] for n in self.names)
        inside = self.delta <= self.threshold
        va = [a.from_x(float(v)) for v in self.grid_a]
        vb = [b.from_x(float(v)) for v in self.grid_b]
        return {"names": list(self.names), "rho": self.rho, "level": LEVEL, "words": self.words,
                "grid": {self.names[0]: va, self.names[1]: vb}, "delta_chi2": self.delta.tolist(),
                "threshold": self.threshold, "inside": inside.tolist()}


@dataclass
class Intervals:
    """Every fitted parameter's interval, the correlations and the joint regions of correlated pairs."""

    names: list[str]
    intervals: dict[str, Interval]
    correlation: np.ndarray
    regions: list[JointRegion] = field(default_factory=list)
    chi2_min: float = float("nan")
    scale: float = 1.0
    runs: int = 0
    checks: int = 0  # runs made at the profiles' ends to check the surrogate there
    ends: dict[str, "ProfileEnds"] = field(default_factory=dict, repr=False)
    x_min: Optional[np.ndarray] = field(default=None, repr=False)
    profile: Optional["Profile"] = field(default=None, repr=False)

    def design_points(self, n: int, seed: int = 0) -> list[np.ndarray]:
        """A Latin hypercube of ``n`` points in the box that twice the intervals span around the minimum
        (at least :data:`DESIGN_SPAN` internal units on each side), within the bounds: runs that
        show the surrogate the valley beyond the walk's path."""
        if self.x_min is None or self.profile is None:
            return []
        from scipy.stats import qmc

        lo, hi = self.profile.lo, self.profile.hi
        half = np.array([max(DESIGN_SPAN, e.high - e.low) for e in self.ends.values()])  # twice the half-width
        a, b = np.maximum(lo, self.x_min - half), np.minimum(hi, self.x_min + half)
        u = qmc.LatinHypercube(d=len(half), seed=seed).random(n)
        return [a + row * (b - a) for row in u]

    def check_points(self, reach: float = 2.0) -> list[np.ndarray]:
        """Where a run tests the surrogate most: its minimum, and beyond both ends of every profile
        (``reach`` times as far from the minimum, within the bounds). A run at an end itself could
        only confirm the surrogate there; one beyond tells whether the valley goes on."""
        if self.x_min is None or self.profile is None:
            return []
        lo, hi = self.profile.lo, self.profile.hi
        out: list[np.ndarray] = [self.x_min]
        for e in self.ends.values():
            out += [np.clip(self.x_min + reach * (x - self.x_min), lo, hi) for x in (e.x_low, e.x_high)]
        return out

    def record(self, parameters: dict[str, Parameter]) -> dict[str, Any]:
        return {"method": "profile of χ² through a surrogate of the runs made", "level": LEVEL, "runs": self.runs,
                "checks": self.checks,
                "chi2_min": self.chi2_min, "scale": self.scale,
                "intervals": {n: i.record() for n, i in self.intervals.items()},
                "correlation": {"names": self.names, "matrix": self.correlation.tolist()},
                "regions": [r.record(parameters) for r in self.regions]}


class Profile:
    """χ² of the surrogate, minimised over the parameters that are not held."""

    def __init__(self, surrogate: Surrogate, y_meas: np.ndarray, weight: np.ndarray, lo: np.ndarray,
                 hi: np.ndarray, seed_chi2: float = 0.0, point_var: Optional[np.ndarray] = None):
        self.s = surrogate
        self.point_var = np.zeros(len(surrogate.X)) if point_var is None else np.asarray(point_var, dtype=float)
        self.y_meas = y_meas
        self.w = weight
        self.lo = np.asarray(lo, dtype=float)
        self.hi = np.asarray(hi, dtype=float)
        self.seed_chi2 = seed_chi2

    def chi2(self, x: np.ndarray) -> float:
        """χ² of the surrogate at x less what its own DEM noise adds on average: Σ_r (w_r σ_seed,r)²
        (``seed_chi2``) times the intercept's variance factor. Without it a point run on many seeds
        (the final model's, rerun for the gaps) looks better than its neighbours run on a few, and
        the profile rises around it on noise alone."""
        model, var, _ = self.s.fit(x)
        return weighted_chi2(model.y0, self.y_meas, self.w) - self.seed_chi2 * var

    def delta_sd(self, x: np.ndarray, a_min: np.ndarray) -> float:
        """The standard deviation of χ²(x) − χ²(minimum) that the runs' own DEM noise leaves in the
        surrogate: Σ_k (a_k(x) − a_k(min))² Var(χ²_k), Var(χ²_k) of a mean over K_k seeds
        (:func:`.noise.chi2_noise_var`). Each run's χ² scatters by about as much as the threshold
        itself on a few seeds, so a profile read without it is sure of differences it cannot know."""
        d = self.s.weights(x) - a_min
        return float(np.sqrt(np.sum(d**2 * self.point_var)))

    def minimise_from_around(self, x0: np.ndarray, held: int, spread: np.ndarray) -> tuple[float, np.ndarray]:
        """:meth:`minimise` from x0 and from x0 moved by ± a tenth of ``spread`` along each free
        parameter: the first step of a profile may start on a saddle (a valley that forks
        symmetrically), where the gradient is zero and one start would stay."""
        best = self.minimise(x0, held=[held])
        for j in range(len(x0)):
            if j == held:
                continue
            for sign in (-1.0, 1.0):
                start = np.asarray(x0, dtype=float).copy()
                start[j] += sign * 0.1 * spread[j]
                trial = self.minimise(start, held=[held])
                if trial[0] < best[0]:
                    best = trial
        return best

    def minimise(self, x0: np.ndarray, held: Sequence[int] = (), iterations: int = 8) -> tuple[float, np.ndarray]:
        """The lowest χ² with the parameters ``held`` fixed at their values in ``x0``: Gauss-Newton on
        the surrogate's own local models (bounded linear least squares, a step halved when it does not
        lower χ²), no numerical gradients."""
        x = np.clip(np.asarray(x0, dtype=float), self.lo, self.hi)
        free = np.ones(len(x), dtype=bool)
        free[list(held)] = False
        best = self.chi2(x)
        if not free.any():
            return best, x
        for _ in range(iterations):
            model = self.s.model(x)
            step = solve_step(model, self.y_meas, self.w, self.lo, self.hi, free=free) - x
            for _ in range(4):
                trial = np.clip(x + step, self.lo, self.hi)
                value = self.chi2(trial)
                if value < best:
                    break
                step = step / 2
            else:
                break
            moved = float(np.max(np.abs(trial - x)))
            x, best = trial, value
            if moved < 1e-4:
                break
        return best, x


def chi2_scale(chi2_min: float, n_eff: float, p: int) -> float:
    """s = max(1, χ²_min / (n_eff − p)): a model that does not fit within the noise widens its intervals."""
    return max(1.0, chi2_min / max(1.0, n_eff - p))


@dataclass(frozen=True)
class ProfileEnds:
    """One parameter's profile: its interval ends (internal coordinates), whether each lies on a
    prior bound, the profile's lowest χ², and the whole points x at the two ends (the other
    parameters at their profile values there: where a check run tells most)."""

    low: float
    high: float
    low_at_bound: bool
    high_at_bound: bool
    chi2_min: float
    x_low: np.ndarray
    x_high: np.ndarray


#: the profile's steps from the minimum, in units of the local linear model's standard deviation
STEPS = (0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 13.0, 16.0, 20.0, 25.0,
         32.0, 40.0, 50.0, 64.0)


def profile_interval(profile: Profile, x_min: np.ndarray, chi_min: float, i: int, threshold: float,
                     sd: float) -> ProfileEnds:
    """The 95 % interval of parameter i (internal coordinates) on the profile of χ².

    From the minimum outwards on each side, in steps of the local model's standard deviation
    ``sd`` (:data:`STEPS`), each step starting from the last one's other parameters, until the
    profile rises past the threshold or the prior bound is reached."""
    lo, hi = profile.lo[i], profile.hi[i]
    sd = max(float(sd), 1e-6 * max(1.0, hi - lo))
    a_min = profile.s.weights(x_min)
    out: list[tuple[float, np.ndarray, bool]] = []
    for sign in (-1.0, 1.0):
        x, prev_v, prev_d, end, at_bound = x_min.copy(), float(x_min[i]), 0.0, x_min.copy(), False
        for n, k in enumerate(STEPS):
            v = float(np.clip(x_min[i] + sign * k * sd, lo, hi))
            x[i] = v
            chi, x = profile.minimise(x, held=[i]) if n else profile.minimise_from_around(x, i, profile.s.scale)
            d = chi - chi_min - SURE * profile.delta_sd(x, a_min)  # outside only when the runs are sure of it
            if d > threshold:
                v = _crossing(prev_v, v, prev_d, d, threshold)
                end = x.copy()
                end[i] = v
                break
            prev_v, prev_d, end = v, max(d, 0.0), x.copy()
            if v in (lo, hi):
                at_bound = True
                break
        else:
            at_bound = True  # pragma: no cover - the steps reach every bound of the internal coordinates
        out.append((float(end[i]), end, at_bound))
    (low, x_low, low_b), (high, x_high, high_b) = out
    return ProfileEnds(low, high, low_b, high_b, chi_min, x_low, x_high)


def _crossing(x0: float, x1: float, d0: float, d1: float, threshold: float) -> float:
    """Where the straight line through (x0, d0), (x1, d1) crosses ``threshold``."""
    if not np.isfinite(d0) or not np.isfinite(d1) or d1 == d0:
        return float(x1)
    t = (threshold - d0) / (d1 - d0)
    return float(x0 + min(1.0, max(0.0, t)) * (x1 - x0))


def covariance(model: LocalModel, weight: np.ndarray) -> np.ndarray:
    """The local linear model's covariance of x (internal coordinates, unscaled)."""
    A = np.nan_to_num(model.J * weight[:, None])
    return np.linalg.pinv(A.T @ A)


def correlation(cov: np.ndarray) -> np.ndarray:
    """ρ of a covariance matrix."""
    sd = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
    return np.clip(cov / np.outer(sd, sd), -1.0, 1.0)


def estimate(points: Sequence[tuple[np.ndarray, np.ndarray]], names: Sequence[str],
             parameters: dict[str, Parameter], x_best: np.ndarray, y_meas: np.ndarray, weight: np.ndarray,
             lo: np.ndarray, hi: np.ndarray, scale: np.ndarray, prior: np.ndarray, n_eff: float,
             rows: Optional[Any] = None, seeds: Optional[Sequence[int]] = None,
             sigma_seed: Optional[np.ndarray] = None, point_var: Optional[Sequence[float]] = None) -> Intervals:
    """The intervals of the parameters ``names`` from the runs ``points`` (x, mean vector).

    ``scale``: the kernel scale (the fit's trust region), ``prior``: the fit's Jacobian, ``rows``:
    the observation layout (for the words of a trade-off; None: no words about measurements),
    ``seeds``: the seeds each point's mean is over, ``sigma_seed``: one seed's DEM noise per row,
    ``point_var``: the variance of each point's χ² from its DEM noise.
    """
    surrogate = Surrogate(points, KERNEL * np.asarray(scale, dtype=float), prior, seeds)
    seed_chi2 = 0.0 if sigma_seed is None else float(np.sum(np.nan_to_num(weight * sigma_seed) ** 2))
    profile = Profile(surrogate, y_meas, weight, lo, hi, seed_chi2, None if point_var is None else np.array(point_var))
    chi_min, x_min = profile.minimise(x_best)
    p = len(names)
    s = chi2_scale(chi_min, n_eff, p)
    t1 = float(chi2_dist.ppf(LEVEL, 1)) * s
    local = surrogate.model(x_min)
    cov = covariance(local, weight)
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    out: dict[str, Interval] = {}
    ends: dict[str, ProfileEnds] = {}
    for i, name in enumerate(names):
        e = ends[name] = profile_interval(profile, x_min, chi_min, i, t1, sd[i])
        par = parameters[name]
        # the fit's own point, run on the most seeds, stays inside even where the surrogate disagrees
        low, high = min(e.low, float(x_best[i])), max(e.high, float(x_best[i]))
        out[name] = Interval(name, par.from_x(float(x_min[i])), par.from_x(low), par.from_x(high),
                             e.low_at_bound, e.high_at_bound)
    rho = correlation(cov)
    result = Intervals(list(names), out, rho, chi2_min=chi_min, scale=s, runs=len(points), ends=ends,
                       x_min=x_min, profile=profile)
    for i in range(p):
        for j in range(i + 1, p):
            if abs(rho[i, j]) > CORRELATED:
                result.regions.append(joint_region(profile, x_min, (i, j), names, parameters, rho[i, j], s, local,
                                                   weight, rows, ends))
    return result


def _around(profile: Profile, x_min: np.ndarray, k: int, end: "ProfileEnds") -> np.ndarray:
    """The joint region's grid of parameter k: 1.5 times its 1-D interval around the minimum, within the bounds."""
    lo = max(profile.lo[k], x_min[k] - 1.5 * (x_min[k] - end.low))
    hi = min(profile.hi[k], x_min[k] + 1.5 * (end.high - x_min[k]))
    return np.linspace(lo, hi, GRID_2D) if hi > lo else np.array([x_min[k]])


def joint_region(profile: Profile, x_min: np.ndarray, pair: tuple[int, int], names: Sequence[str],
                 parameters: dict[str, Parameter], rho: float, s: float, local: LocalModel, weight: np.ndarray,
                 rows: Optional[Any], ends: dict[str, "ProfileEnds"]) -> JointRegion:
    """The 2-D profile of a pair around their 1-D intervals and the words about it."""
    i, j = pair
    ga, gb = (_around(profile, x_min, k, ends[names[k]]) for k in (i, j))
    delta = np.empty((len(gb), len(ga)))
    x_row = x_min.copy()
    for bi, vb in enumerate(gb):
        x = x_row.copy()
        for ai, va in enumerate(ga):
            x[i], x[j] = va, vb
            chi, x = profile.minimise(x, held=[i, j])
            delta[bi, ai] = chi
            if ai == 0:
                x_row = x.copy()
    chi_min = min(float(delta.min()), profile.chi2(x_min))
    delta = (delta - chi_min) / s
    threshold = float(chi2_dist.ppf(LEVEL, 2))
    words = trade_off(names[i], names[j], parameters, x_min, local, weight, rows, i, j)
    return JointRegion((names[i], names[j]), float(rho), ga, gb, delta, threshold,
                       (float(x_min[i]), float(x_min[j])), words)


def trade_off(a: str, b: str, parameters: dict[str, Parameter], x: np.ndarray, local: LocalModel,
              weight: np.ndarray, layout: Optional[Any], i: int, j: int) -> str:
    """Which combination of a and b the data pin down, which not, and what would separate them.

    From the local sensitivities: the 2 × 2 information matrix of (a, b) after the other
    parameters are profiled out (the Schur complement) has a stiff and a soft eigenvector. In
    physical units, d(value) = value × dx for a log parameter and (hi − lo) × dx for a linear one.
    The measurement that separates them best is the group of observation rows (a measured test's
    q, its εv, its small or large strains) whose sensitivities point most along the soft
    direction, per unit of noise.
    """
    A = np.nan_to_num(local.J * weight[:, None])
    info = A.T @ A
    keep = [i, j]
    rest = [k for k in range(info.shape[0]) if k not in keep]
    block = info[np.ix_(keep, keep)]
    if rest:
        block = block - info[np.ix_(keep, rest)] @ np.linalg.pinv(info[np.ix_(rest, rest)]) @ info[np.ix_(rest, keep)]
    vals, vecs = np.linalg.eigh(block)
    soft, stiff = vecs[:, 0], vecs[:, 1]
    pa, pb = parameters[a], parameters[b]
    unit = np.array([_dvalue(pa, x[i]), _dvalue(pb, x[j])])  # physical change per unit internal step
    stiff_phys = stiff / unit  # a combination c_a δa + c_b δb: dual vector, divide by the unit
    sd_soft = 1.0 / math.sqrt(max(vals[0], 1e-300))
    sd_stiff = 1.0 / math.sqrt(max(vals[1], 1e-300))
    along = soft * unit  # the physical step along the valley
    k = stiff_phys[1] / stiff_phys[0] if stiff_phys[0] else float("inf")
    slope = along[1] / along[0] if along[0] else float("inf")
    words = (f"{a} and {b} trade off (ρ = {_rho(block):+.2f}): the data pin down {a} {'+' if k > 0 else '−'} "
             f"{abs(k):.3g} × {b} (about {sd_soft / sd_stiff:.0f} times better than the other combination), "
             f"not the two apart: along the valley {b} changes by {slope:+.3g} per unit of {a}.")
    if layout is not None:
        words += " " + separating_measurement(layout, A[:, keep], soft)
    return words


def separating_measurement(layout: Any, A2: np.ndarray, soft: np.ndarray) -> str:
    """The measured rows that move most along the soft direction, per unit of noise, as a test to add."""
    groups: dict[str, np.ndarray] = {}
    names: dict[str, str] = {}
    for r, row in enumerate(layout.rows):
        block = layout.blocks[row.block]
        if row.kind == "feature":
            continue
        part = "εv" if row.kind == "eps_v" else "q"
        end = float(block.grid[-1]) if len(block.grid) else 0.0
        where = "large" if row.eps_a > 0.5 * end else "small"
        key = f"{row.block}:{part}:{where}"
        groups.setdefault(key, np.zeros(0, dtype=int))
        groups[key] = np.append(groups[key], r)
        names[key] = f"{part} at {where} strains of {block.title}"
    if not groups:
        return ""
    scores = {k: float(np.linalg.norm(A2[rows] @ soft)) / math.sqrt(len(rows)) for k, rows in groups.items()}
    best = max(scores, key=scores.get)
    parts = [f"The rows that move most along the valley are {names[best]}"]
    sig = sorted({layout.blocks[r.block].sigma3 for r in layout.rows})
    if len(sig) >= 2:
        per_block = {}
        for k, rows in groups.items():
            b = int(k.split(":")[0])
            per_block[layout.blocks[b].sigma3] = per_block.get(layout.blocks[b].sigma3, 0.0) + scores[k]
        values = [per_block[s] for s in sig]
        trend = np.polyfit(np.log(sig), values, 1)[0]
        change = abs(trend) * math.log(sig[-1] / sig[0]) / max(float(np.mean(values)), 1e-300)
        if change < TREND:
            parts.append(f"and they change little with σ3 (by {100 * change:.0f} % over the σ3 tested), so another σ3 "
                         f"would separate them little")
        elif trend > 0:
            parts.append(f"and they grow with σ3: a test at a σ3 above {max(sig) / 1e3:.4g} kPa would separate them "
                         f"best")
        elif trend < 0:
            parts.append(f"and they grow as σ3 falls: a test at a σ3 below {min(sig) / 1e3:.4g} kPa would separate "
                         f"them best")
    if not any(r.kind == "eps_v" for r in layout.rows):
        parts.append("(the measured tests carry no εv: a volumetric measurement adds rows of another direction)")
    elif "εv" in names[best]:
        parts.append("(the volumetric strain: measure it with a stated uncertainty)")
    elif "large" in best:
        parts.append("(shearing further, to larger axial strain, adds more of them)")
    return " ".join(parts) + "."


def _dvalue(p: Parameter, x: float) -> float:
    return p.from_x(x) if p.log else (p.hi - p.lo)


def _rho(block: np.ndarray) -> float:
    cov = np.linalg.pinv(block)
    return float(cov[0, 1] / math.sqrt(max(cov[0, 0] * cov[1, 1], 1e-300)))
