"""The Lamé wall step (seed 000 §2.2; ctt's plan: ``lame_step``, ``lame_integral``,
``max_wall_step``; orchestrator.plan.lame derives the compliance).

Once per control interval the lateral wall's radius changes by

    e      = sigma_r - sigma3                       (mean radial stress over the interval)
    S     += e                                      (the integral term: the sum of the errors)
    dR     = limit(lame_step (e + lame_integral S)) (limited to [lower, upper])

with e the interval's mean radial stress error and S the sum of the accepted errors: the
proportional-integral rule of orchestrator.control.pi with its anti-windup (the sum takes an
error only while the step it gives is within ±max_wall_step, or when the error unwinds it, and
never asks alone for more than that step). An overfilled generation, whose wall runs outwards at
its speed limit, therefore no longer stores an error that would keep the wall running away after
the grains have lost contact with it (issue 19, seed 000 at full scale).

LIGGGHTS re-creates the wall at R + dR at once (the deck evaluates the same rule,
orchestrator.engines.liggghts.context.pi_expressions); YADE moves its panels at the constant
speed that covers dR over the next interval (:func:`step_speed`).
"""


try:
    from orchestrator.control.pi import pi_output
except ImportError:  # pragma: no cover - exercised by the YADE driver
    from ctt_control_pi import pi_output  # type: ignore[no-redef]


def lame_step(error, error_sum, step_gain, integral_gain, max_step):
    """One Lamé update: (dR, the new error sum).

    ``error``: mean radial stress minus sigma3 (Pa); ``error_sum``: the sum of the accepted
    errors; ``step_gain``: m/Pa (the plan's lame_step); ``integral_gain``: weight of the sum (the
    plan's lame_integral); ``max_step``: the limit of |dR| (m; the plan's max_wall_step)."""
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
        """dR for this interval's error (the sum updated by the anti-windup rule)."""
        dr, self.error_sum = lame_step(error, self.error_sum, self.step_gain, self.integral_gain, self.max_step)
        return dr
