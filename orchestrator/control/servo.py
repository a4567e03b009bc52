"""The platen servo (seed 000 §2.3; ctt's plan: ``platen_gain``, ``platen_integral``,
``max_wall_speed``).

Each platen moves at the speed of orchestrator.control.pi's proportional-integral rule:

    e      = its stress (mean over the last control interval) - the target
    v      = limit(gain (e + platen_integral S), ±max_speed)    positive: the platen backs off

with S the sum of the accepted interval errors and pi's anti-windup (the sum takes an interval's
error only while the speed stays within its limit, or when the error unwinds it). The integral
term removes the lag of a proportional servo behind a sample that keeps compacting under the
load: with P alone a creeping seed-000 sample held its platens 3-7 % below σ3 for 1.4 M steps.
The membrane stage's symmetric servo stays proportional (integral 0): there an integral term,
wound up over the membrane's first settling, kept the platens receding at its own speed while the
membrane squeezed the sample longer, so the settling's no-creep test never passed (YADE,
configs/smoke_membrane.yaml with seed 8: mean stress at σ3 within 0.1 %, still creeping after
40 000 steps, where P alone settles).

The speed is evaluated at every sample (LIGGGHTS every step, equal-style ``v_vtop``/``v_vbot``;
YADE every ``sample_every`` steps); the sum is updated once per control interval
(:meth:`PlatenServo.end_interval`, the deck's ``platen_update``). Velocities are along +z: the top
platen moves down (negative) to compress, the bottom one up.
"""

try:
    from orchestrator.control.pi import limit, pi_output
except ImportError:  # pragma: no cover - exercised by the YADE driver
    from ctt_control_pi import limit, pi_output  # type: ignore[no-redef]


def platen_speed(stress, target, gain, max_speed, integral=0.0, error_sum=0.0):
    """Speed of one platen along its outward normal (m/s): gain (stress - target + integral S),
    limited to ±max_speed. A platen whose stress is above the target backs off."""
    return limit(gain * (stress - target + integral * error_sum), max_speed)


class PlatenServo(object):
    """The two platens' PI servo with its state: one error sum per platen (the isotropic stage's
    independent servos) and one for their mean (the symmetric servo of the membrane stage, whose
    platens both move by the mean error so that the sample cannot drift axially)."""

    def __init__(self, gain, integral, max_speed):
        self.gain, self.integral, self.max_speed = gain, integral, max_speed
        self.sums = {"top": 0.0, "bottom": 0.0, "mean": 0.0}

    def velocities(self, stress_top, stress_bottom, target):
        """(v_top, v_bottom) along +z of the independent servos."""
        return (self._speed(stress_top, target, "top"), -self._speed(stress_bottom, target, "bottom"))

    def symmetric_velocities(self, stress_top, stress_bottom, target):
        """(v_top, v_bottom) of the symmetric servo: both by the error of the mean stress."""
        v = self._speed(0.5 * (stress_top + stress_bottom), target, "mean")
        return v, -v

    def end_interval(self, stress_top, stress_bottom, target, symmetric=False):
        """Add this interval's mean errors to the sums (pi's anti-windup decides)."""
        errors = {"mean": 0.5 * (stress_top + stress_bottom) - target} if symmetric else \
            {"top": stress_top - target, "bottom": stress_bottom - target}
        for key, error in errors.items():
            self.sums[key] = pi_output(error, self.sums[key], self.gain, self.integral, self.max_speed)[1]

    def _speed(self, stress, target, key):
        return platen_speed(stress, target, self.gain, self.max_speed, self.integral, self.sums[key])

