"""The progress poll on every partial state of a live run's files: it never raises, and reports
the stage and, in shear, εa from the last complete numeric row."""

from __future__ import annotations

import pytest

from orchestrator.run.progress import TABLE_COLUMNS, ProgressBar, ProgressReader, last_numeric_row

H0 = 0.024
ROW = "1000 0.0236 0.0 0.006 1.1 1.2 3.3 800 1e-9 2e-8"  # h = 0.0236: εa = 1/60


def _write(path, text: str, mode: str = "w") -> None:
    with open(path, mode) as handle:
        handle.write(text)


def test_no_files_yet(tmp_path):
    assert ProgressReader(tmp_path).read().stage == "starting"


@pytest.mark.parametrize("table", [
    "",                                                  # created, nothing written
    "step z_top z_bottom",                               # header cut mid-line
    "# Fix print output for fix t_shear\n",              # LIGGGHTS' own header line
    "# Fix print output for fix t_shear\nstep z_top z_bottom wall_radius force_top force_bottom force_radial "
    "contact_ends force_sq_sum kinetic_energy\n",       # both headers, no row
    "1000 0.0236 0.0 0.006 1.1",                         # a row cut mid-line
    "1000 0.0236 0.0 0.006 1.1 1.2 3.3 800 1e-9 2e-8",  # a whole row without its newline yet
    "Fix print output 1 2 3 4 5 6 7 8 9\n",             # text with the right number of words
    "1000 nan 0.0 0.006 1.1 1.2 3.3 800 1e-9 2e-8\n",   # not finite
    "\x00\xff\xfe binary \x00\n",                         # garbage
])
def test_shear_without_a_complete_row_is_no_news(tmp_path, table):
    _write(tmp_path / "stdout.txt", f"CTT_STAGE generation\nCTT_STAGE isotropic\nCTT_STAGE shear h0 {H0} R0 0.006\n")
    _write(tmp_path / "table_shear.txt", table)
    progress = ProgressReader(tmp_path).read()
    assert progress.stage == "shear" and progress.eps_a is None


def test_shear_strain_from_the_last_complete_row(tmp_path):
    _write(tmp_path / "stdout.txt", f"CTT_STAGE shear h0 {H0} R0 0.006\n")
    _write(tmp_path / "table_shear.txt", f"# Fix print output for fix t_shear\nstep ...\n{ROW}\n2000 0.0235")
    progress = ProgressReader(tmp_path).read()
    assert progress.step == 1000 and progress.eps_a == pytest.approx((H0 - 0.0236) / H0)


def test_stage_lines_are_read_incrementally_and_cut_lines_wait(tmp_path):
    reader = ProgressReader(tmp_path)
    _write(tmp_path / "stdout.txt", "LIGGGHTS (Version ...)\nCTT_STAGE generation\nCTT_STAGE isot")
    assert reader.read().stage == "generation"  # the cut line is not a stage yet
    _write(tmp_path / "stdout.txt", "ropic\n", mode="a")
    assert reader.read().stage == "isotropic"
    _write(tmp_path / "table_isotropic.txt", f"# Fix print output\n{ROW}\n")
    assert reader.read().step == 1000
    _write(tmp_path / "stdout.txt", "CTT_STAGE shear h0 not-a-number R0 x\n", mode="a")
    progress = reader.read()
    assert progress.stage == "shear" and progress.eps_a is None  # no h0: no strain, no error


def test_a_truncated_stdout_starts_again(tmp_path):
    reader = ProgressReader(tmp_path)
    _write(tmp_path / "stdout.txt", "CTT_STAGE generation\n" + "x" * 1000 + "\n")
    assert reader.read().stage == "generation"
    _write(tmp_path / "stdout.txt", "CTT_STAGE isotropic\n")
    assert reader.read().stage == "isotropic"


def test_a_directory_in_place_of_a_file(tmp_path):
    (tmp_path / "stdout.txt").mkdir()
    assert ProgressReader(tmp_path).read().stage == "starting"


def test_last_numeric_row_in_a_long_file_skips_the_cut_first_line(tmp_path):
    path = tmp_path / "table.txt"
    _write(path, "".join(f"{i} 1 2 3 4 5 6 7 8 9\n" for i in range(5000)) + "5000 1 2")
    assert last_numeric_row(path, TABLE_COLUMNS)[0] == 4999


def test_the_bar_names_the_stage_and_shows_the_strain(tmp_path, capsys):
    bar = ProgressBar("smoke", 0.10, tmp_path)
    bar.poll()
    _write(tmp_path / "stdout.txt", f"CTT_STAGE generation\n")
    bar.poll()
    _write(tmp_path / "stdout.txt", f"CTT_STAGE shear h0 {H0} R0 0.006\n", mode="a")
    _write(tmp_path / "table_shear.txt", f"# Fix print output for fix t_shear\n{ROW}\n")
    bar.poll()
    bar.close()
    drawn = capsys.readouterr().err
    assert "smoke: generation" in drawn and "smoke: shear" in drawn
    assert "generation εa" not in drawn  # the strain is drawn under the shear stage's name only
    assert "εa  1.67 of 10.00 %" in drawn
