"""The periodic cell's stress servo (seed 002; ctt's plan: ``cell_gain``, ``cell_integral``,
``cell_max_rate``; orchestrator.plan.gains derives them).

Once per control interval each servo-controlled side of the cell gets the strain rate
(extension positive, 1/s: the velocity gradient of that axis)

    e      = sigma - sigma3                        (its mean stress over the interval, compression positive)
    u      = gain (e + integral S')                S' = S + e, the error sum with this error
    rate   = limit(u, ±max_rate)

A side under too much stress (e > 0) extends, one under too little shortens. The rule and its
anti-windup are orchestrator.control.pi's: a side that runs at its limit, as in the loose start
of the isotropic stage, does not store an error that it must later unwind.

The isotropic stage ends when the three stresses are within the tolerance of sigma3 and the
unbalanced-force estimate is below its limit (:func:`cell_isotropic_done`).

LIGGGHTS evaluates this rule in its deck (the expressions of
orchestrator.engines.liggghts.periodic, tested against these functions); YADE calls it.
"""


try:  # the package's shared PI rule, or its copy beside this one in a YADE run directory
    from orchestrator.control.pi import limit, pi_output
except ImportError:  # pragma: no cover - exercised by the YADE driver
    from ctt_control_pi import limit, pi_output  # type: ignore[no-redef]


def pi_rate(error, error_sum, gain, integral, max_rate):
    """(rate, the new error sum) of one side for one interval (orchestrator.control.pi)."""
    return pi_output(error, error_sum, gain, integral, max_rate)


class CellServo(object):
    """The rule with its state (the three error sums), for a driver that loops over intervals."""

    def __init__(self, gain, integral, max_rate):
        self.gain, self.integral, self.max_rate = gain, integral, max_rate
        self.sums = [0.0, 0.0, 0.0]

    def rates(self, stresses, target, controlled=(True, True, True), prescribed=(0.0, 0.0, 0.0)):
        """The three strain rates: the servo's for each ``controlled`` axis, ``prescribed`` for
        the others (whose sums are left alone)."""
        out = []
        for axis in range(3):
            if controlled[axis]:
                rate, self.sums[axis] = pi_rate(stresses[axis] - target, self.sums[axis], self.gain, self.integral,
                                                self.max_rate)
                out.append(rate)
            else:
                out.append(prescribed[axis])
        return out


def cell_isotropic_done(stresses, sigma3, tolerance, unbalanced, max_unbalanced):
    """The three mean stresses within ``tolerance`` of sigma3 and the unbalanced-force estimate
    below ``max_unbalanced`` (a function is called only when the stresses pass)."""
    if not all(abs(s / sigma3 - 1.0) < tolerance for s in stresses):
        return False
    value = unbalanced() if callable(unbalanced) else unbalanced
    return value < max_unbalanced


def axial_rate(strain_rate, direction, height0, height):
    """The axial side's velocity gradient in shear (1/s, extension positive) that shortens the
    cell at the constant engineering rate strain_rate (dh/dt = -direction strain_rate h0)."""
    return -direction * strain_rate * height0 / height
