"""The output contract every engine keeps: file names, table columns and marker lines.

Both engines write the same files with the same columns, so that one parser reads both. This
module is the one place that names them: the LIGGGHTS adapter formats them into the deck, and the
YADE driver receives them as data (``params.json`` ``contract``). Where an engine cannot choose a
column's name (LIGGGHTS names a local dump's columns after its compute), its adapter maps its
names onto these (:attr:`orchestrator.engines.base.Engine.dump_columns`).

Units SI; compression positive (stresses and strains).
"""

from __future__ import annotations

from typing import Any

# --- files the solver writes into the run directory ---------------------------------------------
PLAN_JSON = "plan.json"
STDOUT = "stdout.txt"
STDERR = "stderr.txt"
TABLE_ISOTROPIC = "table_isotropic.txt"
TABLE_SHEAR = "table_shear.txt"
TABLE_MEMBRANE = "table_membrane.txt"
#: the bonds between grains (spec contact.bond) at every table row: BOND_TABLE_COLUMNS
TABLE_BONDS = "table_bonds.txt"
#: per-row contact forces of the shear stage (for seed 002 Eq. 7): FORCE_COLUMNS
CONTACT_FORCES_DUMP = "contact_forces.dump"
#: snapshots of every grain-grain contact: CONTACT_COLUMNS
CONTACTS_DUMP = "contacts.dump"
#: snapshots of every grain: PARTICLE_COLUMNS
PARTICLES_DUMP = "particles.dump"
#: the sample at the end of generation and of isotropic compression: STATE_COLUMNS
GENERATED_DUMP = "generated.dump"
ISOTROPIC_DUMP = "isotropic.dump"
#: membrane sphere centres at every table row, and as installed: STATE_COLUMNS
MEMBRANE_DUMP = "membrane.dump"
MEMBRANE_INSTALLED_DUMP = "membrane_installed.dump"

# --- the raw tables (one row per output step, header line first) -------------------------------
#: columns of table_isotropic.txt and table_shear.txt, in order: step; platen positions (m); the
#: lateral wall's radius (m); the grains' force on the top and bottom platen (N, compression
#: positive); their total radial force on the lateral boundary (N); contact ends (2 N_c, grain
#: pairs); Σ|F_i|² of the grains' resultant forces (N²); kinetic energy (J)
RAW_COLUMNS = ["step", "z_top", "z_bottom", "wall_radius", "force_top", "force_bottom", "force_radial",
               "contact_ends", "force_sq_sum", "kinetic_energy"]
#: columns of table_isotropic.txt and table_shear.txt of a periodic cell, in order: step; the
#: cell's sides (m; z is the axis); the Love–Weber stress (1/V) Σ f ⊗ l over the contacts (Pa,
#: compression positive; xx, yy, zz, then the shear components xy, xz, yz); then as RAW_COLUMNS.
#: ctt's parser reads the cell as the cylinder of the same volume: height lz, wall_radius the
#: equivalent radius sqrt(lx ly / π), σa = σzz, σr = (σxx + σyy) / 2
PERIODIC_RAW_COLUMNS = ["step", "lx", "ly", "lz", "sxx", "syy", "szz", "sxy", "sxz", "syz", "contact_ends",
                        "force_sq_sum", "kinetic_energy"]
#: columns of table_membrane.txt: the axial force the membrane carries between the platens (N)
MEMBRANE_TABLE_COLUMNS = ["step", "axial_force", "intact_bonds"]
#: columns of table_membrane.txt of an engine that measures the grains' forces on the membrane
#: in-process (:attr:`orchestrator.engines.base.Engine.membrane_forces_in_table`; YADE):
#: axial_force is then the membrane's own, the end rows' grain load apart (N, pushing the top row
#: up / the bottom row down), the grains' outward radial force on all membrane spheres and on
#: the free rows only (N), the pressure the free rows transmit to the grains (Pa). An engine that cannot (LIGGGHTS) writes
#: MEMBRANE_TABLE_COLUMNS with the end rows' total axial force, and ctt measures the rest from
#: contact_forces.dump, which then has MEMBRANE_FORCE_COLUMNS
MEMBRANE_MEASURED_COLUMNS = ["step", "axial_force", "grain_force_top_row", "grain_force_bottom_row", "radial_force",
                             "radial_force_free", "transmitted_pressure", "intact_bonds"]

#: columns of table_bonds.txt: step; the bonds still intact, and those broken in tension and in
#: shear since installation (counts)
BOND_TABLE_COLUMNS = ["step", "intact", "broken_tension", "broken_shear"]

# --- dumps (LAMMPS text format: ITEM: TIMESTEP / NUMBER OF ... / BOX BOUNDS / ATOMS or ENTRIES) ---
STATE_COLUMNS = ["id", "type", "x", "y", "z", "radius"]
PARTICLE_COLUMNS = ["id", "type", "x", "y", "z", "radius", "vx", "vy", "vz", "fx", "fy", "fz",
                    "omegax", "omegay", "omegaz"]
#: one entry per contact: both centres, both ids, the periodic flag, the force on grain 1 (total,
#: normal, tangential)
CONTACT_COLUMNS = ["x1", "y1", "z1", "x2", "y2", "z2", "id1", "id2", "periodic", "fx", "fy", "fz",
                   "fnx", "fny", "fnz", "ftx", "fty", "ftz"]
FORCE_COLUMNS = ["fx", "fy", "fz"]
#: contact_forces.dump of a membrane run whose engine leaves the membrane's forces to ctt: both
#: centres, both ids, the force on grain 1
MEMBRANE_FORCE_COLUMNS = ["x1", "y1", "z1", "x2", "y2", "z2", "id1", "id2", "fx", "fy", "fz"]

# --- marker lines on the solver's stdout ---------------------------------------------------------
#: ``CTT_STAGE <name>`` at the start of each stage; the shear line carries the reference state:
#: ``CTT_STAGE shear h0 <m> R0 <m>``
STAGE = "CTT_STAGE"
#: the last stage is done (a solver that exits 0 without it stopped early)
DONE = "CTT_DONE"
WARNING = "CTT_WARNING"
ISOTROPIC_DONE = "CTT_ISOTROPIC_DONE"
MEMBRANE_INSTALLED = "CTT_MEMBRANE_INSTALLED"
MEMBRANE_DONE = "CTT_MEMBRANE_DONE"
#: a bond broke: ``CTT_BOND_BROKEN step <n> atoms <id1> <id2> force <N>`` (membrane and grain bonds, LIGGGHTS)
BOND_BROKEN = "CTT_BOND_BROKEN"
#: the isotropic stage ran its step budget without meeting its stop test: the run fails (an ERROR
#: line, so ctt marks it failed; its tables and dumps so far are kept). Each engine appends the
#: last interval's stresses and unbalanced force
ISOTROPIC_FAILED = ("ERROR: isotropic stage did not converge within stages.isotropic.max_steps "
                    "(the stresses or the unbalanced force stayed outside their tolerance)")
#: the generation's grains did not come to rest within their settling budget (plan.settle_max_chunks)
GENERATION_FAILED = ("ERROR: generation did not settle within its step budget (the grains kept moving or "
                     "overlapping beyond the plan's settle_speed or settle_overlap)")
#: the generation settled: ``CTT_GENERATION_SETTLED step <n> rms speed <m/s> largest overlap <m>``
GENERATION_SETTLED = "CTT_GENERATION_SETTLED"
#: wall-clock stamps at stage boundaries (YADE; bench/bench_membrane.py)
CLOCK = "CTT_CLOCK"
#: the stages, in order (membrane only with the membrane boundary)
STAGES = ("generation", "isotropic", "membrane", "shear")

# --- the canonical result table (results.csv; orchestrator.parse.table defines each column) -----
CANONICAL_COLUMNS = ["step", "time", "eps_a", "eps_r", "eps_v", "sigma_a", "sigma_r", "q", "p", "stress_ratio",
                     "porosity", "void_ratio", "coordination", "inertia_number", "unbalanced", "wall_radius",
                     "height", "stage"]


def as_data() -> dict[str, Any]:
    """The contract as plain data, for a driver that cannot import ctt (YADE's Python)."""
    return {
        "files": {"table_isotropic": TABLE_ISOTROPIC, "table_shear": TABLE_SHEAR, "table_membrane": TABLE_MEMBRANE,
                  "table_bonds": TABLE_BONDS,
                  "contact_forces": CONTACT_FORCES_DUMP, "contacts": CONTACTS_DUMP, "particles": PARTICLES_DUMP,
                  "generated": GENERATED_DUMP, "isotropic": ISOTROPIC_DUMP, "membrane": MEMBRANE_DUMP,
                  "membrane_installed": MEMBRANE_INSTALLED_DUMP},
        "raw_columns": RAW_COLUMNS, "periodic_raw_columns": PERIODIC_RAW_COLUMNS,
        "membrane_table_columns": MEMBRANE_TABLE_COLUMNS, "bond_table_columns": BOND_TABLE_COLUMNS,
        "membrane_measured_columns": MEMBRANE_MEASURED_COLUMNS,
        "state_columns": STATE_COLUMNS, "particle_columns": PARTICLE_COLUMNS,
        "contact_columns": CONTACT_COLUMNS, "force_columns": FORCE_COLUMNS,
        "membrane_force_columns": MEMBRANE_FORCE_COLUMNS,
        "markers": {"stage": STAGE, "done": DONE, "warning": WARNING, "isotropic_done": ISOTROPIC_DONE,
                    "membrane_installed": MEMBRANE_INSTALLED, "membrane_done": MEMBRANE_DONE,
                    "bond_broken": BOND_BROKEN, "clock": CLOCK, "isotropic_failed": ISOTROPIC_FAILED,
                    "generation_failed": GENERATION_FAILED, "generation_settled": GENERATION_SETTLED},
    }
