"""``ctt synth``: hidden-effect "measured" curves from a truth spec, with correlated noise.

The truth is the given spec with library effects switched on (``--effect NAME=VALUE``), run
with a different packing seed (default: the spec's seed + 1000) and a different particle
count (the sample's diameter and height scaled by ``--scale``, default 1.26, at the same
porosity: twice the grains, so the truth is less noisy than one model run) at every σ3. Each run's shear curve (transform effects
applied on the nominal sample, :func:`apparatus_effects`) is sampled every ``every``-th output row, and Gaussian noise correlated along the
strain (exp(−|Δεa|/corr)) is added to q and εv. The files are in the measured-data format
(:mod:`orchestrator.analysis.measured`) with ``# sigma3 = ... kPa`` and the stated uncertainty in
``q_err`` and ``eps_v_err``. The truth (spec, effects, seed, counts, noise) goes to a separate
``truth.json`` that ``ctt diagnose`` never reads.

Heights (``--height``, m): without them every file is a test of the spec's sample and states no
geometry (as before). With them, the tests are the cross product σ3 × height, and each file
states its nominal height (``# height = 12 mm``, the model's scale). Only the height changes:
the grain size, the diameter and everything else stay the spec's; the truth's sample is then
scaled by ``--scale`` as always (height × scale, diameter × scale: the same slenderness H/D as
the nominal test, twice the grains). Files are ``synth_060kPa_h12mm.csv``.

Specimens (``--specimens R``, default 1): each test is run on R truth packings (seeds seed, seed + 1,
…, seed + R − 1: replicate specimens) and its file holds their mean curve and says so
(``# specimens = R``), as a laboratory's mean of replicate tests would; the noise is added
once, to the mean. A mean of R specimens scatters by packing √R times less than one, which
``ctt diagnose`` takes into account (:mod:`.noise`).

Noise: ``q=1%`` (of each curve's peak q) or ``q=2000`` (Pa), ``eps_v=1e-4`` (strain),
``corr=0.01`` (correlation length in strain), comma-separated.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from orchestrator.core.errors import CttError, SpecError
from orchestrator.series.sweep import Member, Scalar, Series, run_series
from orchestrator.spec.model import Spec
from orchestrator.spec.loading import parse_spec, spec_to_dict
from orchestrator.diagnose.effects import LIBRARY
from orchestrator.diagnose.noise import correlated_noise
from orchestrator.diagnose.observation import Curve, mean_curve
from orchestrator.diagnose.parameters import set_path
from orchestrator.diagnose.runs import read_curve
from orchestrator.run.rundir import RunDir

DEFAULT_NOISE = "q=1%,eps_v=1e-4,corr=0.01"
DEFAULT_SCALE = 1.26  # the truth's sample size factor: twice the grains at the same porosity
MAX_SPECIMENS = 16


@dataclass(frozen=True)
class Noise:
    """Noise of the synthetic data: q (absolute Pa, or relative to the peak), εv, correlation length."""

    q: float = 0.01
    q_relative: bool = True
    eps_v: float = 1e-4
    corr: float = 0.01

    def q_sigma(self, peak: float) -> float:
        return self.q * abs(peak) if self.q_relative else self.q


def parse_noise(text: str) -> Noise:
    """``q=1%,eps_v=1e-4,corr=0.01`` → :class:`Noise` (one-line SpecError otherwise)."""
    values = asdict(Noise())
    for item in filter(None, (t.strip() for t in text.split(","))):
        key, sep, raw = item.partition("=")
        key = key.strip()
        allowed = "q=<Pa or %>, eps_v=<strain>, corr=<strain> (comma-separated)"
        if not sep or key not in ("q", "eps_v", "corr"):
            raise SpecError([f"--noise {text!r}: {item!r}: allowed: {allowed}"])
        relative = raw.strip().endswith("%")
        try:
            number = float(raw.strip().rstrip("%"))
        except ValueError:
            raise SpecError([f"--noise {text!r}: {key} = {raw!r}: allowed: a number >= 0"]) from None
        if number < 0 or not np.isfinite(number) or (relative and key != "q"):
            raise SpecError([f"--noise {text!r}: {key} = {raw!r}: allowed: a number >= 0 (% only for q)"])
        if key == "q":
            values["q"], values["q_relative"] = (number / 100 if relative else number), relative
        else:
            values[key] = number
    return Noise(**values)


def parse_effects(items: Sequence[str], base: Spec) -> dict[str, float]:
    """``NAME=VALUE`` items → {effect name: value}, checked against the library and the spec."""
    out = {}
    for item in items:
        name, sep, raw = item.partition("=")
        name = name.strip()
        if name not in LIBRARY or not sep:
            raise SpecError([f"--effect {item!r}: allowed: NAME=VALUE with NAME one of {', '.join(LIBRARY)}"])
        effect = LIBRARY[name]
        reason = effect.available(base)
        if reason:
            raise SpecError([f"--effect {name}: not available with this spec: {reason}"])
        try:
            value = float(raw)
        except ValueError:
            raise SpecError([f"--effect {name} = {raw!r}: allowed: a number"]) from None
        p = effect.parameter
        if not p.lo <= value <= p.hi:
            raise SpecError([f"--effect {name} = {value:g}: allowed: the prior range [{p.lo:g}, {p.hi:g}] {p.unit}"])
        out[name] = value
    return out


def _mm(height: float) -> str:
    return f"{height * 1e3:.4g}".replace(".", "p")


def synth_conditions(sigma3: Sequence[float], heights: Optional[Sequence[float]] = None
                    ) -> list[tuple[float, Optional[float]]]:
    """The (σ3, nominal height or None) of every synthetic test: σ3 × heights, σ3 first."""
    if not heights:
        return [(float(s), None) for s in sigma3]
    for h in heights:
        if not (np.isfinite(h) and h > 0):
            raise SpecError([f"ctt synth: --height {h:g}: allowed: positive sample heights in m"])
    return [(float(s), float(h)) for s in sigma3 for h in heights]


def truth_specs(base: Spec, effects: dict[str, float], sigma3: Sequence[float], seed: int,
                scale: float, heights: Optional[Sequence[float]] = None, specimen: int = 0) -> list[Spec]:
    """The truth spec of each test, σ3 × heights (validated; effects, seed, height and scale
    applied), for replicate specimen number ``specimen`` (packing seed ``seed + specimen``)."""
    data = spec_to_dict(base)
    data["seed"] = int(seed) + int(specimen)
    lateral = "sample.width" if base.boundary.type == "periodic" else "sample.diameter"
    data = set_path(data, lateral, base.sample.lateral_size * scale)
    data = set_path(data, "sample.height", base.sample.height * scale)
    for name, value in effects.items():
        effect = LIBRARY[name]
        if effect.kind == "spec":
            data = effect.apply_spec(data, value, base)
    specs = []
    for s, h in synth_conditions(sigma3, heights):
        member = set_path(data, "stages.isotropic.sigma3", float(s))
        member["name"] = f"synth-{base.name[:32]}-{int(round(s / 1e3))}kPa"
        where = f"sigma3 = {s:g} Pa"
        if h is not None:
            member = set_path(member, "sample.height", float(f"{h * scale:.9g}"))
            member["name"] += f"-h{_mm(h)}mm"
            where += f", height = {h:g} m"
        if specimen:
            member["name"] += f"-s{specimen}"
            where += f", specimen {specimen + 1}"
        specs.append(parse_spec(member, f"ctt synth truth ({where})"))
    return specs


def apparatus_effects(curve: Curve, effects: dict[str, float], nominal: Spec) -> Curve:
    """The truth's curve as the apparatus would measure it: the transform effects applied on the
    nominal sample that the measured file describes (the membrane correction 4 E_m t_m εa / D with
    the nominal D, not the truth's D × scale), so a model of the nominal sample can recover the
    hidden value itself."""
    for name, value in effects.items():
        if LIBRARY[name].kind == "transform":
            curve = LIBRARY[name].apply_curve(curve, value, nominal)
    return curve


def sample_curve(curve: Curve, every: int) -> Curve:
    """Every ``every``-th point (the first at εa = 0 exactly)."""
    idx = np.arange(0, len(curve.eps_a), max(1, every))
    eps = curve.eps_a[idx].copy()
    eps[0] = 0.0
    return Curve(eps, curve.q[idx], None if curve.eps_v is None else curve.eps_v[idx])


def write_measured(path: Path, curve: Curve, sigma3: float, q_err: float, v_err: float, note: str,
                   height: Optional[float] = None, specimens: int = 1) -> None:
    """One file in the measured-data format (%, kPa), uncertainty columns included (and the
    sample height in mm when given, and the number of specimens averaged when more than one)."""
    lines = [f"# {note}", f"# sigma3 = {sigma3 / 1e3:.6g} kPa"]
    if height is not None:
        lines.append(f"# height = {height * 1e3:.6g} mm")
    if specimens > 1:
        lines.append(f"# specimens = {specimens} (the curve is their mean)")
    lines.append("eps_a [%], q [kPa], eps_v [%], q_err [kPa], eps_v_err [%]")
    if curve.eps_v is None:
        raise ValueError(f"{path}: the curve has no eps_v (the measured-data format has the column)")
    for e, q, v in zip(curve.eps_a, curve.q, curve.eps_v):
        lines.append(f"{100 * e:.6f}, {q / 1e3:.6f}, {100 * v:.6f}, {q_err / 1e3:.6f}, {100 * v_err:.6f}")
    path.write_text("\n".join(lines) + "\n")


def _member_values(sigma3: float, height: Optional[float], specimen: Optional[int]) -> dict[str, Scalar]:
    """A truth run's values in the series record: σ3, and its height and specimen when it has them."""
    values: dict[str, Scalar] = {"sigma3": sigma3}
    if height is not None:
        values["height"] = height
    if specimen is not None:
        values["specimen"] = specimen
    return values


def synth(base: Spec, effects: dict[str, float], sigma3: Sequence[float], out: Path, runs_root: Path,
          noise: Noise = Noise(), seed: Optional[int] = None, scale: Optional[float] = None, every: int = 2,
          rng_seed: int = 0, workers: Optional[int] = None, truth_path: Optional[Path] = None,
          heights: Optional[Sequence[float]] = None, specimens: int = 1) -> dict:
    """Run the truth (``specimens`` packings per test), write one measured file per test (σ3, or
    σ3 × heights: the specimens' mean curve) and the separate truth file; returns the truth."""
    if not sigma3:
        raise SpecError(["ctt synth: --sigma3: no value; allowed: one or more confining pressures in Pa"])
    scale = DEFAULT_SCALE if scale is None else scale
    if not 0.5 <= scale <= 2.0:
        raise SpecError([f"ctt synth: --scale = {scale:g}: allowed: 0.5 to 2"])
    if not (isinstance(specimens, int) and 1 <= specimens <= MAX_SPECIMENS):
        raise SpecError([f"ctt synth: --specimens = {specimens!r}: allowed: a whole number from 1 to {MAX_SPECIMENS}"])
    seed = base.seed + 1000 if seed is None else seed
    conditions = synth_conditions(sigma3, heights)
    by_specimen = [truth_specs(base, effects, sigma3, seed, scale, heights, r) for r in range(specimens)]
    specs = by_specimen[0]
    members = [Member(len(conditions) * r + i + 1, _member_values(s, h, r + 1 if specimens > 1 else None), spec)
               for r, row in enumerate(by_specimen) for i, ((s, h), spec) in enumerate(zip(conditions, row))]
    series = Series(f"synth-{base.name[:40]}", "ctt synth", {}, "product", members)
    record_dir = run_series(series, Path(runs_root), workers=workers, quiet=True, figures=False)
    record = json.loads((record_dir / "series.json").read_text())
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(rng_seed)
    files, counts = [], []
    for i, (s, h) in enumerate(conditions):
        runs = [record["members"][len(conditions) * r + i] for r in range(specimens)]
        for member in runs:
            if member["state"] != "finished":
                raise CttError(f"ctt synth: the truth run at sigma3 = {s:g} Pa"
                               + ("" if h is None else f", height = {h:g} m")
                               + (f", specimen {member['values']['specimen']}" if specimens > 1 else "")
                               + f" failed: {member.get('reason')}")
        run_dir = Path(runs[0]["run_dir"])
        truth_curve = mean_curve([read_curve(Path(m["run_dir"])) for m in runs])
        curve = sample_curve(apparatus_effects(truth_curve, effects, base), every)
        q_sigma = noise.q_sigma(float(np.max(curve.q)))
        q = curve.q + correlated_noise(curve.eps_a, q_sigma, noise.corr, rng)
        if curve.eps_v is None:
            raise CttError(f"ctt synth: the truth run at sigma3 = {s:g} Pa has no eps_v")
        v = curve.eps_v + correlated_noise(curve.eps_a, noise.eps_v, noise.corr, rng)
        path = out / (f"synth_{int(round(s / 1e3)):03d}kPa" + ("" if h is None else f"_h{_mm(h)}mm") + ".csv")
        write_measured(path, Curve(curve.eps_a, q, v), s, q_sigma, noise.eps_v,
                       "ctt synth: hidden-effect test data (the truth is stored apart; ctt diagnose never reads it)",
                       height=h, specimens=specimens)
        files.append(str(path))
        plan = RunDir(run_dir).plan()
        counts.append(plan.get("n_particles"))
    truth = {"note": "the truth behind the synthetic measured files; ctt diagnose never reads this file",
             "effects": effects, "seed": seed, "scale": scale, "particle_counts": counts, "sigma3": list(sigma3),
             "specimens": specimens, "seeds": [seed + r for r in range(specimens)],
             **({"heights": list(heights), "tests": [{"sigma3": s, "height": h} for s, h in conditions]}
                if heights else {}),
             "noise": asdict(noise), "rng_seed": rng_seed, "files": files, "base_name": base.name,
             "base_seed": base.seed, "truth_spec": spec_to_dict(specs[0]),
             "run_dirs": [m["run_dir"] for m in record["members"]]}
    target = truth_path or out / "truth.json"
    Path(target).write_text(json.dumps(truth, indent=2, default=str) + "\n")
    return truth
