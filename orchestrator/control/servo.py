"""The platen servo step (seed 000 §2.3; ctt's plan: ``platen_gain``, ``max_wall_speed``).

Once per evaluation the platen moves towards the sample at a speed proportional to the error
between its stress (mean over the last control interval) and the target, limited to
±max_speed. LIGGGHTS evaluates it every step (equal-style ``v_vtop``/``v_vbot``), YADE every
``sample_every`` steps; the rule is the same.

Velocities are along +z: the top platen moves down (negative) to compress, the bottom one up.
"""


def clamp(value, limit):
    """``value`` limited to [-limit, limit]."""
    return max(-limit, min(limit, value))


def platen_speed(stress, target, gain, max_speed):
    """Speed of one platen towards the sample (m/s, positive compresses): gain (stress - target),
    limited to ±max_speed. A platen whose stress is above the target backs off."""
    return clamp(gain * (stress - target), max_speed)


def platen_velocities(stress_top, stress_bottom, target, gain, max_speed):
    """(v_top, v_bottom) along +z of two independent servos (the isotropic stage)."""
    return (platen_speed(stress_top, target, gain, max_speed),
            -platen_speed(stress_bottom, target, gain, max_speed))


def symmetric_platen_velocities(stress_top, stress_bottom, target, gain, max_speed):
    """(v_top, v_bottom) of the symmetric servo (the membrane stage): both platens move by the
    error of their mean stress, so the sample cannot drift axially."""
    v = platen_speed(0.5 * (stress_top + stress_bottom), target, gain, max_speed)
    return v, -v
