"""The parsers read every engine's outputs by the output contract: the engine comes from the run
directory (or the caller), its adapter renames the dump columns it cannot choose, and nothing
tells the engines apart by their columns (solver-free)."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import pandas as pd
import pytest

from orchestrator.core.errors import ParseError
from orchestrator.engines import contract, engine
from orchestrator.parse.dumps import DumpParseError
from orchestrator.parse.membrane import read_membrane_table
from orchestrator.parse.outputs import read_engine_dump, run_engine
from orchestrator.parse.table import read_contact_forces, read_contacts, read_particles

ROOT = Path(__file__).resolve().parent.parent
#: the modules that read or write the engines' outputs
MODULES = sorted((ROOT / "orchestrator" / "parse").glob("*.py")) + sorted(
    (ROOT / "orchestrator" / "engines" / "liggghts").glob("*.py")) + [ROOT / "orchestrator" / "run" / "progress.py"]
LIGGGHTS_CONTACT_NAMES = [f"c_pgs[{i}]" for i in range(1, 19)]


def _contact_rows(n_grains: int = 3) -> list[list[float]]:
    """Contacts between grains 1-2 and 2-3, and one grain-membrane contact (id 4 > n_grains)."""
    rows = []
    for k, (a, b) in enumerate([(1, 2), (2, 3), (3, n_grains + 1)]):
        x1, x2 = [0.001 * k, 0.0, 0.002], [0.001 * k + 0.002, 0.0, 0.002]
        rows.append(x1 + x2 + [a, b, 0] + [1.5 + k, -0.5, 0.25] + [1.0 + k, 0.0, 0.0] + [0.5, -0.5, 0.25])
    return rows


def _write_local(path: Path, names: list[str], rows: list[list[float]], steps=(0, 100)) -> Path:
    with open(path, "w") as handle:
        for step in steps:
            handle.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{len(rows)}\n"
                         "ITEM: BOX BOUNDS ff ff ff\n-0.1 0.1\n-0.1 0.1\n0 0.1\n")
            handle.write(f"ITEM: ENTRIES {' '.join(names)}\n")
            for row in rows:
                handle.write(" ".join(repr(float(v)) if not float(v).is_integer() or i not in (6, 7, 8) else
                                      str(int(v)) for i, v in enumerate(row)) + "\n")
    return path


def _write_particles(path: Path) -> Path:
    rows = [[i, 1, 0.001 * i, 0.0, 0.002, 0.001] + [0.0] * 9 for i in (1, 2, 3)]
    with open(path, "w") as handle:
        handle.write("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n"
                     "-0.1 0.1\n-0.1 0.1\n0 0.1\n")
        handle.write(f"ITEM: ATOMS {' '.join(contract.PARTICLE_COLUMNS)}\n")
        for row in rows:
            handle.write(" ".join(str(v) for v in row) + "\n")
    return path


def _run_dir(tmp_path: Path, engine_name: str, contact_names: list[str]) -> Path:
    run = tmp_path / engine_name
    run.mkdir()
    (run / "status.json").write_text(json.dumps({"state": "finished", "engine": engine_name}))
    (run / contract.PLAN_JSON).write_text(json.dumps({"n_particles": 3}))
    _write_local(run / contract.CONTACTS_DUMP, contact_names, _contact_rows())
    force_index = [contract.CONTACT_COLUMNS.index(c) for c in contract.MEMBRANE_FORCE_COLUMNS]
    _write_local(run / contract.CONTACT_FORCES_DUMP, [contact_names[i] for i in force_index],
                 [[row[i] for i in force_index] for row in _contact_rows()])
    _write_particles(run / contract.PARTICLES_DUMP)
    return run


def test_liggghts_renaming_gives_the_contract_names(tmp_path):
    path = _write_local(tmp_path / contract.CONTACTS_DUMP, LIGGGHTS_CONTACT_NAMES, _contact_rows())
    frame = read_engine_dump(path, engine("liggghts"), contract.CONTACT_COLUMNS)
    assert list(frame.columns) == ["step", *contract.CONTACT_COLUMNS]
    assert frame["id1"].dtype.kind == "i" and frame["id2"].dtype.kind == "i"
    assert engine("liggghts").dump_columns == dict(zip(LIGGGHTS_CONTACT_NAMES, contract.CONTACT_COLUMNS))


def test_a_partial_dump_is_renamed_too(tmp_path):
    names = [LIGGGHTS_CONTACT_NAMES[contract.CONTACT_COLUMNS.index(c)] for c in contract.FORCE_COLUMNS]
    path = _write_local(tmp_path / contract.CONTACT_FORCES_DUMP, names, [row[9:12] for row in _contact_rows()])
    frame = read_engine_dump(path, engine("liggghts"), contract.FORCE_COLUMNS)
    assert list(frame.columns) == ["step", *contract.FORCE_COLUMNS]


def test_yade_writes_the_contract_names_and_is_not_renamed(tmp_path):
    assert engine("yade").dump_columns == {}
    path = _write_local(tmp_path / contract.CONTACTS_DUMP, contract.CONTACT_COLUMNS, _contact_rows())
    frame = read_engine_dump(path, engine("yade"), contract.CONTACT_COLUMNS)
    assert list(frame.columns) == ["step", *contract.CONTACT_COLUMNS]


def test_a_dump_without_the_contract_names_is_refused(tmp_path):
    path = _write_local(tmp_path / contract.CONTACTS_DUMP, LIGGGHTS_CONTACT_NAMES, _contact_rows())
    with pytest.raises(DumpParseError, match="lacks the output contract's columns"):
        read_engine_dump(path, engine("yade"), contract.CONTACT_COLUMNS)


def test_both_engines_parse_to_the_same_frames(tmp_path):
    liggghts = _run_dir(tmp_path, "liggghts", LIGGGHTS_CONTACT_NAMES)
    yade = _run_dir(tmp_path, "yade", contract.CONTACT_COLUMNS)
    contacts = read_contacts(liggghts)
    pd.testing.assert_frame_equal(contacts, read_contacts(yade))
    assert set(contacts["id2"]) <= {1, 2, 3}  # the grain-membrane contact is left out
    assert {"lx", "nx", "fnx", "ftz"} <= set(contacts.columns) and "periodic" not in contacts.columns
    pd.testing.assert_frame_equal(read_particles(liggghts), read_particles(yade))
    assert {"wx", "wy", "wz"} <= set(read_particles(yade).columns)
    forces = read_contact_forces(liggghts, n_particles=3)
    pd.testing.assert_frame_equal(forces, read_contact_forces(yade, n_particles=3))
    assert list(forces.columns) == ["step", *contract.FORCE_COLUMNS] and len(forces) == 4  # 2 steps x 2 contacts


def test_an_explicit_engine_overrides_the_run_directory(tmp_path):
    run = _run_dir(tmp_path, "yade", LIGGGHTS_CONTACT_NAMES)  # as a YADE driver before the contract wrote
    with pytest.raises(DumpParseError):
        read_contacts(run)
    assert len(read_contacts(run, engine="liggghts")) == 4
    assert len(read_contacts(run, engine=engine("liggghts"))) == 4


def test_the_engine_comes_from_status_then_spec(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    with pytest.raises(ParseError, match="spec.yaml: missing"):
        run_engine(run)
    (run / "spec.yaml").write_text("name: x\nengine: yade\n")
    assert run_engine(run) is engine("yade")
    (run / "status.json").write_text(json.dumps({"engine": "liggghts"}))
    assert run_engine(run) is engine("liggghts")
    (run / "status.json").write_text(json.dumps({"engine": "fluent"}))
    with pytest.raises(ParseError, match="engine 'fluent'"):
        run_engine(run)


def test_the_membrane_table_is_read_as_the_engine_declares(tmp_path):
    assert engine("yade").membrane_forces_in_table and not engine("liggghts").membrane_forces_in_table
    run = tmp_path / "run"
    run.mkdir()
    (run / contract.TABLE_MEMBRANE).write_text(" ".join(contract.MEMBRANE_TABLE_COLUMNS) + "\n0 -1.5 100\n10 -1.4 100\n")
    assert list(read_membrane_table(run, "liggghts").columns) == contract.MEMBRANE_TABLE_COLUMNS
    with pytest.raises(ParseError, match="lacks the output contract's columns"):
        read_membrane_table(run, "yade")  # not guessed from the columns
    (run / contract.TABLE_MEMBRANE).write_text(" ".join(contract.MEMBRANE_MEASURED_COLUMNS) + "\n0 1 2 3 4 5 6\n")
    assert list(read_membrane_table(run, "yade").columns) == contract.MEMBRANE_MEASURED_COLUMNS


def _string_constants(path: Path) -> set[str]:
    return {node.value for node in ast.walk(ast.parse(path.read_text()))
            if isinstance(node, ast.Constant) and isinstance(node.value, str)}


@pytest.mark.parametrize("path", MODULES, ids=lambda p: p.name)
def test_no_module_spells_the_contract_itself(path):
    strings = _string_constants(path)
    data = contract.as_data()
    assert not strings & set(data["files"].values()), "output file names come from the contract"
    assert not strings & set(data["markers"].values()), "marker lines come from the contract"
    if path.parent.name != "liggghts":  # the adapter maps LIGGGHTS' own names
        assert not any("c_pgs" in s for s in strings)


def test_the_membrane_parser_shares_the_control_rule():
    import orchestrator.parse.membrane as parse_membrane

    assert not hasattr(parse_membrane, "_applied_radial_load")
    assert parse_membrane.radial_pressure_load.__module__ == "orchestrator.control.membrane"
