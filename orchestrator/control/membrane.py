"""The membrane's rules, written once for both engines and for the parser.

Standard library only, Python 3.9 syntax: YADE's system Python imports this file from the run
directory, ctt imports it as ``orchestrator.control.membrane``.

- ``radial_pressure_load``: the cell pressure as a radial force per free membrane sphere (the
  approximation both engines apply, seed 000 §3; LIGGGHTS' ``fix addforce v_mfx v_mfy``, YADE's
  ``addF`` each control interval).
- ``pressure_coefficient``: the scalar part of it, 2 sin(π/n), which the LIGGGHTS deck writes out.
- ``membrane_unbalance`` / ``membrane_settled``: the "settled" criterion (spec
  ``boundary.membrane.tolerance``): the free membrane's radial unbalanced force over the
  cell-pressure load on it (LIGGGHTS' ``c_mfr/c_mpr``) below the tolerance.
"""
import math


def pressure_coefficient(n_around):
    """2 sin(π/n): the chord of one sphere's share of a ring of ``n_around`` spheres over its radius."""
    return 2.0 * math.sin(math.pi / n_around)


def radial_pressure_load(inner_rho, n_around, row_rise, sigma3):
    """Inward radial load (N) the cell pressure puts on each free membrane sphere: sigma3 times the
    chord 2 sin(π/n) ρ_inner times the row spacing ``row_rise`` (m).

    ``inner_rho`` is the radius of the membrane's inner surface (sphere centre radius minus half a
    diameter): a float, a numpy array (plain arithmetic, so it broadcasts elementwise) or a list or
    tuple of floats (then a list is returned)."""
    c = sigma3 * pressure_coefficient(n_around) * row_rise
    if isinstance(inner_rho, (list, tuple)):
        return [c * float(r) for r in inner_rho]
    return c * inner_rho


def membrane_unbalance(radial_unbalanced, pressure_load):
    """|net radial force on the free membrane spheres| over the cell-pressure load on them
    (LIGGGHTS ``abs(c_mfr/c_mpr)``); inf when there is no load."""
    if pressure_load == 0.0:
        return float("inf")
    return abs(radial_unbalanced / pressure_load)


def membrane_settled(radial_unbalanced, pressure_load, tolerance):
    """The membrane's "settled" criterion: its radial unbalance ratio below ``tolerance``."""
    return membrane_unbalance(radial_unbalanced, pressure_load) < tolerance
