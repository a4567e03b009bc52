"""The proportional-integral rule of every servo with an integral term (the Lamé wall, the
periodic cell), with its anti-windup.

Once per control interval, with e the interval's mean error and S the sum of the accepted errors:

    u      = gain (e + integral S')                S' = S + e, the sum with this error
    output = limit(u, ±bound)

Anti-windup (conditional integration): the sum takes this interval's error only if the output
it gives is within the bound, or if the error unwinds the sum (e S < 0); and the sum itself never
asks for more than the bound (|gain · integral · S| ≤ bound). A servo that runs at its limit (a
wall or a cell side moving at its speed limit, as after an overfilled generation) does not store
an error that it must later unwind while it overshoots.

The LIGGGHTS decks evaluate this rule in their own language (orchestrator.engines.liggghts.
expressions.pi_expressions, tested against :func:`pi_output`); YADE calls it.
"""


def limit(value, bound):
    """``value`` limited to [-bound, bound]."""
    return max(-bound, min(bound, value))


def pi_output(error, error_sum, gain, integral, bound):
    """(output, the new error sum) for one interval (the rule above)."""
    trial = error_sum + error
    raw = gain * (error + integral * trial)
    if abs(raw) <= bound or error * error_sum < 0:
        error_sum = trial
    if gain * integral > 0:
        error_sum = limit(error_sum, bound / (gain * integral))
    return limit(gain * (error + integral * error_sum), bound), error_sum
