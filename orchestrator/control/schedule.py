"""The phases of a run in time steps, from the plan's step counts (orchestrator.plan.build):
growth, settling, the platen's approach, the isotropic and membrane chunks, the shear phases.

A chunk is a run of whole control intervals between two boundary updates; the plan makes every
stage a whole number of them, so outputs (every ``output_steps``, a multiple of the interval)
fall at chunk ends.
"""


def sample_period(control_interval, preferred):
    """Steps between two force samples of the servos' window means: ``preferred`` when it
    divides the control interval, else every step."""
    return preferred if control_interval % preferred == 0 else 1


def growth_calls(growth_steps, max_calls, sample_every):
    """YADE: the number of multiplicative radius steps (utils.growParticles) of the growth:
    at most ``max_calls``, at least ``sample_every`` time steps apart; 0 without growth."""
    if not growth_steps:
        return 0
    return max(1, min(max_calls, growth_steps // sample_every))


def growth_chunks(growth_steps, calls):
    """YADE: the time steps before each of the ``calls`` radius steps (they sum to growth_steps)."""
    chunks, done = [], 0
    for k in range(calls):
        chunk = (growth_steps * (k + 1)) // calls - done
        chunks.append(chunk)
        done += chunk
    return chunks


def growth_scales(initial_scale, calls):
    """YADE: the radius scale reached after each radius step, linear from initial_scale to 1."""
    return [initial_scale + (1 - initial_scale) * (k + 1) / calls for k in range(calls)]


def liggghts_growth(growth_steps, control_interval, max_chunks):
    """LIGGGHTS: (runs, steps per run, settle-run steps added) of the growth, grown in at most
    ``max_chunks`` equal runs of whole control intervals where possible; the runs' rounding
    remainder is settled at full size, so that the isotropic stage starts on the control grid."""
    runs = max(1, min(max_chunks, growth_steps // control_interval))
    per_run = max(1, growth_steps // runs // control_interval) * control_interval
    return runs, per_run, growth_steps - runs * per_run


def approach_velocity(z_top, top_centre, clearance, steps, timestep):
    """The top platen's constant velocity (along +z) that brings it in ``steps`` steps down to
    the highest grain centre plus ``clearance``."""
    gap = z_top - top_centre - clearance
    return -gap / (steps * timestep)


def stage_chunks(max_chunks, control_interval):
    """A stage that waits for equilibrium (isotropic, membrane): at most ``max_chunks`` runs of
    one control interval, each followed by the stop test and the boundary update."""
    return [control_interval] * max_chunks


def shear_platen_velocity(direction, strain_rate, height0):
    """Speed v of each platen in a shear phase (m/s): half the axial strain rate times h0, each
    platen moving towards the sample when loading (direction +1), away when unloading (-1).
    The top platen moves at -v, the bottom one at +v."""
    return direction * 0.5 * strain_rate * height0


def shear_schedule(phases, strain_rate, height0):
    """[(v_top, v_bottom, chunks), ...] for the plan's ``shear_phases`` ({direction, chunks})."""
    out = []
    for phase in phases:
        v = shear_platen_velocity(phase["direction"], strain_rate, height0)
        out.append((-v, v, int(phase["chunks"])))
    return out


def due(step, every):
    """An output falls on this step (every ``every`` steps, counted from step 0)."""
    return step % every == 0


def row_due(step, shear_start, output_steps, early_output_steps, early_chunks, control_interval):
    """A shear-stage row (table, contact forces, membrane) falls on this step: every
    ``early_output_steps`` steps up to the end of the dense first rows (``shear_start`` plus
    ``early_chunks`` control intervals), then every ``output_steps`` (both counted from step 0,
    as LIGGGHTS' fix print counts)."""
    if early_chunks and step <= shear_start + early_chunks * control_interval:
        return step % early_output_steps == 0
    return step % output_steps == 0
