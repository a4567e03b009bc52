"""The unit of every value summary.json carries (SI; "1" a dimensionless number or a count,
"deg" degrees, "bool" a flag, "text" a name). summary.json writes this table's entries for its
own keys under ``units``, so that a reader needs no documentation to know what a number means;
docs/outputs.md's tables give the same units (tests/test_summary_schema.py compares them)."""

from __future__ import annotations

#: The test's metrics (orchestrator.analysis.curves.summarize and its companions in
#: orchestrator.results, orchestrator.parse.membrane and orchestrator.parse.bonds).
METRIC_UNITS: dict[str, str] = {
    "peak_q": "Pa", "eps_a_at_peak": "1", "stress_ratio_at_peak": "1", "friction_angle_peak_deg": "deg",
    "youngs_modulus_initial": "Pa", "youngs_modulus_e50": "Pa", "poisson_ratio_initial": "1",
    "max_contraction_eps_v": "1", "eps_a_at_max_contraction": "1", "max_dilatancy_rate": "1",
    "max_dilatancy_angle_deg": "deg", "q_final": "Pa", "eps_v_final": "1", "eps_a_final": "1",
    "porosity_initial": "1", "porosity_final": "1", "sigma_r_mean": "Pa", "initial_fit_points": "1",
    "initial_fit_eps_a_min": "1", "initial_fit_eps_a_max": "1",
    "ur_youngs_modulus_secant": "Pa", "ur_poisson_ratio_secant": "1", "ur_youngs_modulus_combined": "Pa",
    "ur_poisson_ratio_combined": "1", "ur_eps_a_top": "1", "ur_eps_a_bottom": "1", "ur_closed": "bool",
    "generation_max_overlap": "1", "generation_mean_overlap": "1", "generation_stress_ratio": "1",
    "bonds_installed": "1", "bonds_broken_before_shear": "1", "bonds_intact": "1", "bonds_broken_tension": "1",
    "bonds_broken_shear": "1",
    "target_axial_strain": "1", "eps_a_reached": "1", "reached_target_strain": "bool",
    "membrane_broken_bonds": "1", "membrane_axial_share_at_peak": "1", "membrane_transmitted_pressure_mean": "Pa",
    "membrane_invaded_spheres_max": "1", "membrane_pressure_error_max": "1", "membrane_pressure_error_rms_mean": "1",
}

#: The test's conditions (summary.json's ``conditions``).
CONDITION_UNITS: dict[str, str] = {
    "sigma3": "Pa", "engine": "text", "solver_version": "text", "ctt_version": "text", "boundary": "text",
    "n_grains": "1", "porosity_initial": "1", "inertia_number": "1", "strain_rate": "1/s",
    "target_axial_strain": "1", "eps_a_reached": "1",
}


#: summary.json's own flag: the shear stage ran to its target strain.
COMPLETE_UNITS: dict[str, str] = {"complete": "bool"}


def units_of(keys) -> dict[str, str]:
    """The units of ``keys`` that this table knows (tests/test_summary_schema.py checks that it
    knows every key a run writes; a run never fails over a missing unit)."""
    table = {**METRIC_UNITS, **CONDITION_UNITS, **COMPLETE_UNITS}
    return {k: table[k] for k in keys if k in table}
