"""Synthetic triaxial curves with known features, and an analytic stand-in for the DEM, for the
solver-free diagnose tests."""

from __future__ import annotations

import zlib
from pathlib import Path
from typing import Optional

import numpy as np

from orchestrator.analysis.measured import MeasuredData
from orchestrator.diagnose.noise import correlated_noise
from orchestrator.diagnose.observation import Curve
from orchestrator.diagnose.runs import Evaluator, Prediction
from orchestrator.diagnose.synth import write_measured
from orchestrator.spec.loading import spec_hash
from orchestrator.spec.model import Spec


def peaked_curve(q_peak: float = 150e3, eps_peak: float = 0.03, c: float = 0.2, d: float = 4.0,
                 eps_end: float = 0.1, n: int = 51) -> Curve:
    """q = q_peak 2x/(1 + x²), x = εa/εpeak (peak q_peak at εpeak); εv = c εa − d εa²."""
    eps = np.linspace(0.0, eps_end, n)
    x = eps / eps_peak
    return Curve(eps, q_peak * 2 * x / (1 + x**2), c * eps - d * eps**2)


def measured(curve: Curve, sigma3: float = 100e3, q_err: Optional[float] = None,
             eps_v_err: Optional[float] = None, name: str = "test") -> MeasuredData:
    n = len(curve.eps_a)
    return MeasuredData(path=Path(f"{name}.csv"), eps_a=curve.eps_a, q=curve.q, eps_v=curve.eps_v,
                        sigma3=np.full(n, sigma3),
                        q_err=None if q_err is None else np.full(n, q_err),
                        eps_v_err=None if eps_v_err is None else np.full(n, eps_v_err))


EPS = np.linspace(0.0, 0.1, 51)


def analytic_curve(spec: Spec, noise: float = 1.0) -> Curve:
    """A triaxial-like response: friction raises the peak and dilation (saturating), kn and
    ks/kn the modulus, rolling resistance mostly the large-strain strength."""
    c = spec.contact
    s3 = spec.stages.isotropic.sigma3
    mu, mur = c.friction, c.rolling_friction or 0.0
    e_mod = 15e6 * (c.kn / 1e5) ** 0.5 * (c.ks / c.kn) ** 0.4 * (s3 / 1e5) ** 0.5
    q_peak = s3 * (0.6 + 1.4 * mu / (0.3 + mu))
    q_res = s3 * (0.6 + 0.4 * mu / (0.3 + mu) + 1.2 * mur / (0.05 + mur))
    q = np.tanh(e_mod * EPS / q_peak) * (q_res + (q_peak - q_res) * np.exp(-EPS / 0.04))
    dil = 0.1 + 0.3 * mu / (0.3 + mu) + 0.1 * mur / (0.05 + mur)
    eps_v = 0.4 * EPS * np.exp(-EPS / 0.01) - dil * EPS
    rng = np.random.default_rng(zlib.crc32(spec_hash(spec).encode()))  # chaotic: every spec its own noise
    q = q + noise * correlated_noise(EPS, 0.08 * s3, 0.01, rng)
    eps_v = eps_v + noise * correlated_noise(EPS, 1e-3, 0.01, rng)
    return Curve(EPS.copy(), q, eps_v)


class AnalyticEvaluator(Evaluator):
    """The Evaluator with the solver replaced by :func:`analytic_curve` (no run directories)."""

    def evaluate(self, thetas, label="batch", seeds=None, tests=None):
        seeds = list(seeds) if seeds is not None else self.seeds
        out = []
        for theta in thetas:
            curves = []
            for test in tests if tests is not None else self.tests:
                block = []
                for k in seeds:
                    curve = analytic_curve(self.spec(theta, test, k))
                    for effect in self.effects.values():
                        name = effect.parameter.name
                        if effect.kind == "transform" and name in theta:
                            curve = effect.apply_curve(curve, theta[name], self.base)
                    block.append(curve)
                    self.stats.started += 1
                curves.append(block)
            out.append(Prediction(dict(theta), curves, [[] for _ in curves]))
        self.stats.batches += 1
        return out


def measured_files(tmp_path: Path, base: Spec, rolling: float, friction: Optional[float] = None,
                   seed: int = 999) -> list[str]:
    """Three "measured" tests (σ3 60, 100, 140 kPa) of the analytic truth: the base with rolling
    resistance ``rolling`` (and sliding friction ``friction`` when given) on another packing
    (``seed``: its noise)."""
    files = []
    contact = {"rolling_friction": rolling or None} | ({} if friction is None else {"friction": friction})
    for s3 in (60e3, 100e3, 140e3):
        truth = base.model_copy(update={"seed": seed, "contact": base.contact.model_copy(update=contact),
            "stages": base.stages.model_copy(update={"isotropic": base.stages.isotropic.model_copy(
                update={"sigma3": s3})})})
        curve = analytic_curve(truth, noise=0.7)
        path = tmp_path / f"m{int(s3 / 1e3)}.csv"
        write_measured(path, curve, s3, 0.005 * s3, 1e-4, "analytic truth")
        files.append(str(path))
    return files
