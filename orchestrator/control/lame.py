"""The Lamé wall step (seed 000 §2.2; ctt's plan: ``lame_step``, ``lame_integral``,
``max_wall_step``; orchestrator.plan.lame derives the compliance).

Once per control interval the lateral wall's radius changes by

    e      = sigma_r - sigma3                        (mean radial stress over the interval)
    dR     = limit(lame_step (e + lame_integral S'), ±max_wall_step)

S' the sum of the errors with this one: orchestrator.control.pi's rule, whose anti-windup keeps
the sum from growing while the wall runs at its limit (an overfilled sample pushing the wall out
at its speed limit no longer stores an error that keeps the wall running long after the grains
have let go of it). LIGGGHTS re-creates the wall at R + dR at once; YADE moves its panels at the
constant speed that covers dR over the next interval (:func:`step_speed`).
"""

try:  # the package's shared PI rule, or its copy beside this one in a YADE run directory
    from orchestrator.control.pi import limit as _limit, pi_output
except ImportError:  # pragma: no cover - exercised by the YADE driver
    from ctt_control_pi import limit as _limit, pi_output  # type: ignore[no-redef]


def lame_step(error, error_sum, step_gain, integral_gain, max_step):
    """One Lamé update: (dR, the new error sum).

    ``error``: mean radial stress minus sigma3 (Pa); ``error_sum``: the sum of the accepted
    errors; ``step_gain``: m/Pa (the plan's lame_step); ``integral_gain``: weight of the sum (the
    plan's lame_integral); ``max_step``: the limit of |dR| (m, the plan's max_wall_step)."""
    return pi_output(error, error_sum, step_gain, integral_gain, max_step)


def step_speed(step, steps, timestep):
    """The constant speed (m/s) that covers ``step`` (m) in ``steps`` time steps."""
    return step / (steps * timestep)


class LameIntegrator(object):
    """The Lamé rule with its state (the error sum), for a driver that loops over intervals."""

    def __init__(self, step_gain, integral_gain, max_step):
        self.step_gain = step_gain
        self.integral_gain = integral_gain
        self.max_step = max_step
        self.error_sum = 0.0

    def step(self, error):
        """dR for this interval's error (and the error added to the sum where accepted)."""
        dr, self.error_sum = lame_step(error, self.error_sum, self.step_gain, self.integral_gain, self.max_step)
        return dr
