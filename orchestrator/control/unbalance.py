"""The stopping estimate of seed 002 Eq. 7 (both engines; the tables' exact Eq. 7 is computed
by ctt from the contact dumps, orchestrator.parse.table).

The RMS of the grains' resultant forces over the mean contact force, the latter estimated as
3 p V / (N_c d) from the mean stress p, the sample volume V, the number of grain-grain contacts
N_c and the mean diameter d (the 0.5 keeps it finite without contacts, the 1e-300 without stress).
"""
import math


def mean_stress(stress_top, stress_bottom, stress_radial):
    """p = (sigma_a + 2 sigma_r) / 3 with sigma_a the mean of the two platen stresses."""
    return (0.5 * (stress_top + stress_bottom) + 2.0 * stress_radial) / 3.0


def unbalanced_estimate(force_sq_sum, n_particles, n_contacts, d_mean, pressure, area, height):
    """sqrt(Σ|F_i|² / N) (N_c + 0.5) d / (3 p A h).

    ``force_sq_sum``: Σ|F_i|² over the grains (N²); ``n_contacts``: grain-grain contacts (pairs);
    ``pressure``: the mean stress (Pa); ``area``, ``height``: the sample's cross-section and height."""
    return math.sqrt(force_sq_sum / n_particles) * (n_contacts + 0.5) * d_mean / (
        3.0 * pressure * area * height + 1.0e-300)
