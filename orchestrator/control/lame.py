"""The Lamé wall step (seed 000 §2.2; ctt's plan: ``lame_step``, ``lame_integral``,
``max_wall_step``; orchestrator.plan.lame derives the compliance).

Once per control interval the lateral wall's radius changes by

    e      = sigma_r - sigma3                       (mean radial stress over the interval)
    S     += e                                      (the integral term: the sum of the errors)
    dR     = limit(lame_step (e + lame_integral S)) (limited to [lower, upper])

LIGGGHTS re-creates the wall at R + dR at once; YADE moves its panels at the constant speed that
covers dR over the next interval (:func:`step_speed`). The sum S grows by every error, whether or
not the step was limited: no anti-windup yet. orchestrator.control.pi's rule (the periodic
cell's) removes the runaway of an overfilled seed-000 sample (measured: its isotropic stage then
converges within one output interval, from a wall force of 36 σ3), but it also moves where the
isotropic stage ends, hence the phase of the first shear rows, and the E_i of the smoke tests
(three or four rows) moves with it; it waits for the denser early shear rows of issue 21.
"""


def limit(value, lower, upper):
    """``value`` limited to [lower, upper]."""
    return max(lower, min(upper, value))


def lame_step(error, error_sum, step_gain, integral_gain, lower, upper):
    """One Lamé update: (dR, the new error sum).

    ``error``: mean radial stress minus sigma3 (Pa); ``error_sum``: the sum of the previous
    errors; ``step_gain``: m/Pa (the plan's lame_step); ``integral_gain``: weight of the sum (the
    plan's lame_integral); ``lower``/``upper``: the limits of dR (m; ±max_wall_step today)."""
    error_sum = error_sum + error
    return limit(step_gain * (error + integral_gain * error_sum), lower, upper), error_sum


def step_speed(step, steps, timestep):
    """The constant speed (m/s) that covers ``step`` (m) in ``steps`` time steps."""
    return step / (steps * timestep)


class LameIntegrator(object):
    """The Lamé rule with its state (the error sum), for a driver that loops over intervals."""

    def __init__(self, step_gain, integral_gain, max_step):
        self.step_gain = step_gain
        self.integral_gain = integral_gain
        self.lower, self.upper = -max_step, max_step
        self.error_sum = 0.0

    def step(self, error):
        """dR for this interval's error (and the error added to the sum)."""
        dr, self.error_sum = lame_step(error, self.error_sum, self.step_gain, self.integral_gain,
                                       self.lower, self.upper)
        return dr
