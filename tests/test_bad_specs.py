"""Malformed specs must be rejected before anything is created or started.

Every file in tests/bad_specs/ is configs/smoke.yaml with exactly one defect (named in
the file name and in its first-line comment). For each we check that

* ``load_spec`` raises :class:`SpecError` whose first line starts with the file path and
  names the offending key;
* ``ctt validate`` exits 2 with one clean line per problem on stderr (no traceback);
* ``ctt run --runs-dir DIR --quiet`` exits 2 and leaves DIR absent or empty. The CLI is
  run with a PATH holding no solver (and no CTT_* variables), so even a wrongly accepted
  spec cannot start LIGGGHTS or YADE.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from orchestrator.core.errors import SpecError
from orchestrator.spec.loading import load_spec

TESTS_DIR = Path(__file__).resolve().parent
ROOT = TESTS_DIR.parent
BAD_DIR = TESTS_DIR / "bad_specs"
SMOKE = ROOT / "configs" / "smoke.yaml"

# file name -> substring expected in the first error line (after the file path): the
# dotted key path of the defect, or the YAML problem for files that are not valid YAML.
EXPECTED_KEY = {
    "bad_boundary_type.yaml": "boundary",
    "bad_engine.yaml": "engine",
    "bad_name_chars.yaml": "name",
    "bool_count.yaml": "particles.count",
    "bool_density.yaml": "particles.density",
    "both_count_and_porosity.yaml": "particles.count",
    "damping_both.yaml": "contact.damping.restitution",
    "duplicate_key.yaml": "duplicate key 'seed'",
    "friction_negative.yaml": "contact.friction",
    "generation_file_missing.yaml": "sample.generation.file",
    "height_infinite.yaml": "sample.height",
    "hertz_without_youngs.yaml": "contact.youngs_modulus",
    "inertia_too_big.yaml": "stages.shear.inertia_number",
    "linear_without_kn.yaml": "contact.kn",
    "missing_contact.yaml": "contact",
    "missing_sigma3.yaml": "stages.isotropic.sigma3",
    "negative_diameter.yaml": "particles.psd[0].diameter",
    "not_a_mapping.yaml": "(top level)",
    "output_interval_too_big.yaml": "stages.shear.output_interval",
    "particle_too_big.yaml": "particles.psd",
    "poisson_too_high.yaml": "boundary.poisson_ratio",
    "porosity_nan.yaml": "particles.porosity",
    "porosity_negative.yaml": "particles.porosity",
    "porosity_one.yaml": "particles.porosity",
    "psd_duplicate_diameter.yaml": "particles.psd",
    "psd_empty.yaml": "particles.psd",
    "psd_fractions_not_one.yaml": "particles.psd",
    "quoted_number_friction.yaml": "contact.friction",
    "relaxation_above_one.yaml": "boundary.relaxation",
    "seed_fractional.yaml": "seed",
    "seed_zero.yaml": "seed",
    "sigma3_negative.yaml": "stages.isotropic.sigma3",
    "sigma3_zero.yaml": "stages.isotropic.sigma3",
    "snapshot_below_output.yaml": "stages.shear.snapshot_interval",
    "strain_target_one.yaml": "stages.shear.target_axial_strain",
    "string_injection_kn.yaml": "contact.kn",
    "thickness_negative.yaml": "boundary.thickness",
    "unknown_law.yaml": "contact.law",
    "unknown_nested_key.yaml": "contact.wall.frictoin",
    "unknown_top_key.yaml": "colour",
    "wall_friction_negative.yaml": "contact.wall.friction",
    "wrong_type_density.yaml": "particles.density",
    "yaml_syntax_error.yaml": "(yaml)",
    "zero_height.yaml": "sample.height",
}

# Defects the current orchestrator/spec/model.py does NOT catch: pydantic runs in lax mode
# (Strict.model_config has strict=False), so a quoted number or a boolean is coerced to a
# number although the Strict docstring promises "no type coercion from str". Strict xfail:
# once spec.py is fixed these XPASS and fail, and the entry should be removed from here.
KNOWN_UNCAUGHT: dict[str, str] = {}

BAD_FILES = sorted(p.name for p in BAD_DIR.glob("*.yaml"))


def _params(*, run: bool = True) -> list:
    out = []
    for name in BAD_FILES:
        marks = []
        if name in KNOWN_UNCAUGHT:
            marks.append(pytest.mark.xfail(strict=True, run=run, reason=KNOWN_UNCAUGHT[name]))
        out.append(pytest.param(name, marks=marks, id=name.removesuffix(".yaml")))
    return out


def _cli_env(tmp_path: Path) -> dict[str, str]:
    """Environment for the CLI: package importable, no solver findable."""
    empty_bin = tmp_path / "empty_bin"
    empty_bin.mkdir(exist_ok=True)
    env = {k: v for k, v in os.environ.items() if not k.startswith("CTT_")}
    env["PATH"] = str(empty_bin)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
    return env


def _ctt(args: list[str], tmp_path: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "orchestrator.cli.main", *args],
        cwd=ROOT, env=_cli_env(tmp_path), capture_output=True, text=True, timeout=120,
    )


def _check_error_lines(stderr: str, path: Path) -> None:
    assert stderr.strip(), "no error message on stderr"
    assert "Traceback" not in stderr, stderr
    for line in stderr.splitlines():
        assert line.startswith(str(path)), f"stderr line does not start with the spec path: {line!r}"


# ---------------------------------------------------------------------------------------
# The collection itself


def test_enough_bad_specs() -> None:
    assert len(BAD_FILES) >= 20


def test_every_bad_spec_has_an_expected_key() -> None:
    assert set(BAD_FILES) == set(EXPECTED_KEY), (
        f"missing from EXPECTED_KEY: {sorted(set(BAD_FILES) - set(EXPECTED_KEY))}; "
        f"no such file: {sorted(set(EXPECTED_KEY) - set(BAD_FILES))}")


@pytest.mark.parametrize("name", BAD_FILES)
def test_bad_spec_has_explaining_comment(name: str) -> None:
    first = (BAD_DIR / name).read_text().splitlines()[0]
    assert first.startswith("#") and len(first) > 10, first


# ---------------------------------------------------------------------------------------
# (a) the loader


@pytest.mark.parametrize("name", _params())
def test_load_rejects_bad_spec(name: str) -> None:
    path = BAD_DIR / name
    with pytest.raises(SpecError) as info:
        load_spec(path)
    lines = info.value.lines
    assert lines, "SpecError without lines"
    for line in lines:
        assert "\n" not in line, f"multi-line error message: {line!r}"
        assert line.startswith(f"{path}: "), line
    assert EXPECTED_KEY[name] in lines[0][len(f"{path}: "):], (
        f"expected {EXPECTED_KEY[name]!r} in the first error line: {lines[0]!r}")


def test_load_accepts_smoke() -> None:
    spec = load_spec(SMOKE)
    assert spec.name == "smoke"


# ---------------------------------------------------------------------------------------
# (b) ctt validate


@pytest.mark.parametrize("name", _params())
def test_validate_rejects_bad_spec(name: str, tmp_path: Path) -> None:
    path = BAD_DIR / name
    proc = _ctt(["validate", str(path)], tmp_path)
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    _check_error_lines(proc.stderr, path)


def test_validate_accepts_smoke(tmp_path: Path) -> None:
    proc = _ctt(["validate", str(SMOKE)], tmp_path)
    assert proc.returncode == 0, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr


# ---------------------------------------------------------------------------------------
# (c) ctt run: rejected before anything is created or started
# (known-uncaught specs are not run at all: they would get as far as looking for a solver)


@pytest.mark.parametrize("name", _params(run=False))
def test_run_rejects_bad_spec(name: str, tmp_path: Path) -> None:
    path = BAD_DIR / name
    runs = tmp_path / "runs"
    proc = _ctt(["run", str(path), "--runs-dir", str(runs), "--quiet"], tmp_path)
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    _check_error_lines(proc.stderr, path)
    with pytest.raises(SpecError) as info:
        load_spec(path)
    for line in info.value.lines:
        assert line in proc.stderr.splitlines(), f"run did not report {line!r}"
    assert not runs.exists() or not any(runs.iterdir()), f"run created {sorted(runs.rglob('*'))}"


@pytest.mark.parametrize("section, typo, meant", [
    ("contact", "fricton", "friction"),                       # a letter dropped
    ("isotropic", "sigma_3", "sigma3"),                       # a separator added
    ("shear", "target_strain", "target_axial_strain"),        # a word left out
    ("shear", "Inertia-Number", "inertia_number"),            # case and separator
])
def test_an_unknown_key_gets_the_closest_allowed_one(section: str, typo: str, meant: str, tmp_path: Path) -> None:
    import yaml

    data = yaml.safe_load(SMOKE.read_text())
    owner = data["contact"] if section == "contact" else data["stages"][section]
    owner[typo] = owner.get(meant, 0.1)
    owner.pop(meant, None)
    path = tmp_path / "typo.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SpecError) as info:
        load_spec(path)
    line = next(m for m in info.value.lines if "unknown key" in m)
    assert f".{typo}: unknown key (did you mean {meant!r}?)" in line


def test_an_unknown_key_far_from_every_allowed_one_gets_no_guess(tmp_path: Path) -> None:
    import yaml

    data = yaml.safe_load(SMOKE.read_text())
    data["contact"]["zzqx"] = 1
    path = tmp_path / "far.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SpecError) as info:
        load_spec(path)
    assert any(m.endswith("allowed keys here: " + ", ".join(
        ["law", "kn", "ks", "youngs_modulus", "poisson_ratio", "friction", "damping", "rolling_friction", "wall",
         "bond"])) and "did you mean" not in m for m in info.value.lines)
