"""When a stage that waits for equilibrium stops (both engines test these after every control
interval, before the boundary update of that interval).

Stresses are the means over the last control interval (Pa); ``unbalanced`` is the seed 002 Eq. 7
estimate (:mod:`.unbalance`) at the end of the interval.
"""


def near(value, target, tolerance):
    """|value / target - 1| < tolerance."""
    return abs(value / target - 1.0) < tolerance


def _value(unbalanced):
    return unbalanced() if callable(unbalanced) else unbalanced


def isotropic_done(stress_top, stress_bottom, stress_radial, sigma3, tolerance, unbalanced, max_unbalanced,
                   height_change=0.0, creep_limit=float("inf")):
    """The isotropic stage is done: both platen stresses and the radial stress within
    ``tolerance`` of sigma3, the sample no longer creeping (its height changed over the last
    control interval by less than ``creep_limit``, the plan's iso_creep_limit) and the
    unbalanced-force estimate below ``max_unbalanced``.

    ``unbalanced`` may be a function returning the estimate: it is then called only when the
    rest passes (it is the costly part). Without the creep test, the PI platen servo (control.
    servo), which holds σ3 on a creeping sample, would end the stage on a sample still
    consolidating faster than it will be sheared."""
    if not all(near(s, sigma3, tolerance) for s in (stress_top, stress_bottom, stress_radial)):
        return False
    if not abs(height_change) < creep_limit:
        return False
    return _value(unbalanced) < max_unbalanced


def membrane_done(stress_top, stress_bottom, sigma3, tolerance, settled, unbalanced, max_unbalanced):
    """The membrane stage is done: the platens' mean stress within ``tolerance`` of sigma3 (the
    symmetric servo holds the mean; the two differ by what the end rows carry), the membrane
    settled (:func:`.membrane.membrane_settled`) and the unbalanced-force estimate below
    ``max_unbalanced`` (a function is called only when the rest passes)."""
    if not (near(0.5 * (stress_top + stress_bottom), sigma3, tolerance) and settled):
        return False
    return _value(unbalanced) < max_unbalanced


def generation_settled(rms_speed, max_speed, overlap, max_overlap):
    """The generated grains are still: their r.m.s. speed (m/s) below ``max_speed`` and the
    largest grain-grain overlap (m) below ``max_overlap`` (a function is called only when the
    speed passes). The LIGGGHTS decks test the same in templates/liggghts/_settle.j2."""
    if not rms_speed < max_speed:
        return False
    return _value(overlap) < max_overlap
