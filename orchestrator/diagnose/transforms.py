"""Post-processing transforms of a result table: effects of the apparatus, not of the grains.

They act on a shear curve (εa, q, εv) after the run, so their sensitivities cost no solver
run. Compression positive, SI units.

- Membrane restraint of a rigid-wall model (Henkel & Gilbert 1952): a membrane of modulus
  E_m and thickness t_m on a sample of diameter D carries an axial stress 4 E_m t_m εa / D,
  which a laboratory measurement includes. The model, seen as the lab would see it, is
  ``q + 4 E_m t_m εa / D`` (the "corrected" lab value is the measured q minus that term).
- Apparatus compliance: a measured axial strain includes the deformation of the loading
  train, proportional to the change of load: ``εa_measured = εa + c (q − q0)``, with c in
  1/Pa (q0 the deviator at the start of shear). Points where εa would not increase (a
  sharp drop of q after the peak) are dropped.
"""

from __future__ import annotations

import numpy as np

from orchestrator.diagnose.observation import Curve


def membrane_restraint(curve: Curve, em_tm: float, diameter: float) -> Curve:
    """q + 4 E_m t_m εa / D (em_tm = E_m t_m in N/m, diameter in m)."""
    return Curve(curve.eps_a, curve.q + 4.0 * em_tm * curve.eps_a / diameter, curve.eps_v)


def apparatus_compliance(curve: Curve, compliance: float) -> Curve:
    """εa + c (q − q0), keeping only points where the new εa still increases."""
    eps = curve.eps_a + compliance * (curve.q - curve.q[0])
    keep = np.ones(len(eps), dtype=bool)
    top = -np.inf
    for i, e in enumerate(eps):
        keep[i] = e > top
        top = max(top, e)
    return Curve(eps[keep], curve.q[keep], None if curve.eps_v is None else curve.eps_v[keep])
