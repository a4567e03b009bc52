"""ctt's conventional triaxial test for YADE (seed 000; the stages of docs/method.md).

This file is package code that ctt copies, unchanged, into every YADE run directory as
``triaxial.py``, next to ``params.json`` and the control rules (``ctt_control_*.py``, copies of
orchestrator/control). Run there with ``yade -n -x triaxial.py``: YADE's own system Python
(3.9 syntax, the standard library, numpy (a dependency of Debian's yade) and yade; it never
imports ctt).

Every number comes from params.json (orchestrator.engines.yade.render.params), the output
contract too (``params["contract"]``, orchestrator.engines.contract.as_data()): file names, raw
table columns, dump column names and marker strings; so the outputs are those of ctt's LIGGGHTS
deck and one parser reads both engines. The control rules (servos, the Lamé wall, stop tests,
Eq. 7, schedules, the membrane's pressure and settled criterion) are the shared functions of
orchestrator/control; this file measures the scene, applies them and writes the outputs.

Stages: generation -> servo-controlled isotropic compression -> (membrane) -> strain-controlled
shear.
"""
import json
import math
import os
import sys
import time
import traceback

import numpy as np

if __name__ == "__main__":  # yade -x triaxial.py: the control rules are files of the run directory
    sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))

from yade import (  # noqa: E402  (O and the classes are builtins under `yade -x`; imported for clarity)
    Bo1_Box_Aabb, Bo1_Sphere_Aabb, Bo1_Wall_Aabb, CohFrictMat, CohFrictPhys, ForceResetter, FrictMat, Ig2_Box_Sphere_ScGeom,
    Ig2_Sphere_Sphere_ScGeom, Ig2_Sphere_Sphere_ScGeom6D, Ig2_Wall_Sphere_ScGeom, InsertionSortCollider,
    InteractionLoop, Ip2_CohFrictMat_CohFrictMat_CohFrictPhys, Ip2_FrictMat_FrictMat_FrictPhys,
    Ip2_FrictMat_FrictMat_MindlinPhys, Ip2_ViscElMat_ViscElMat_ViscElPhys, Law2_ScGeom6D_CohFrictPhys_CohesionMoment,
    Law2_ScGeom_FrictPhys_CundallStrack, Law2_ScGeom_MindlinPhys_Mindlin, Law2_ScGeom_ViscElPhys_Basic,
    FrictViscoMat, Ip2_FrictViscoMat_FrictViscoMat_FrictViscoPhys, Law2_ScGeom_FrictViscoPhys_CundallStrackVisco,
    LinearDragEngine, MatchMaker, Matrix3, NewtonIntegrator, O, PyRunner, Quaternion, Vector3, ViscElMat, utils,
)

import ctt_control_cell as cell  # noqa: E402
import ctt_control_lame as lame  # noqa: E402
import ctt_control_membrane as membrane  # noqa: E402
import ctt_control_schedule as schedule  # noqa: E402
import ctt_control_servo as servo  # noqa: E402
import ctt_control_stop as stop  # noqa: E402
import ctt_control_unbalance as unbalance  # noqa: E402

#: the parameter file (orchestrator.engines.yade.render.PARAMS)
PARAMS = "params.json"


class StageFailed(Exception):
    """A stage that cannot go on (its message is the ERROR line the run ends with)."""


def say(text):
    """A line on stdout; a wall-clock stamp after stage boundaries (bench/bench_membrane.py)."""
    markers = C["markers"]
    print(text)
    if text.startswith((markers["stage"], markers["done"])):
        print("%s step %d wall %.6f" % (markers["clock"], O.iter, time.time()))
    sys.stdout.flush()


# ---------------------------------------------------------------- scene
def setup(path=PARAMS):
    """Read the parameters and build the scene (module globals, used by the functions below)."""
    global P, C, FILES, DT, N, CONTROL, SAMPLE, SIGMA3, PANELS, FACTOR, THICK
    global MATS, BOTTOM, TOP, PANEL_IDS, NORMALS, IP2, NEWTON, SAMPLER, LAME, MEMBRANE, BONDS
    with open(path) as handle:
        P = json.load(handle)
    C = P["contract"]
    FILES = C["files"]
    DT = P["timestep"]
    N = len(P["grains"])
    CONTROL = P["control_interval"]
    SAMPLE = P["sample_every"]
    SIGMA3 = P["sigma3"]
    PANELS = P["wall_panels"]
    FACTOR = P["equal_area_factor"]
    THICK = P["panel_thickness"]
    if P["periodic"]:
        MATS, IP2, NEWTON = build_periodic()
        BOTTOM = TOP = None
        PANEL_IDS, NORMALS = [], []
        SAMPLER = CellSampler()
    else:
        MATS, BOTTOM, TOP, PANEL_IDS, NORMALS, IP2, NEWTON = build()
        SAMPLER = Sampler()
    LAME = LameWall()
    MEMBRANE = MembraneBoundary()
    BONDS = GrainBonds()


def contact_law():
    """The grains' materials (the walls' last) and the contact law's Ip2 and Law2."""
    M = P["membrane"]
    if P["law"] == "linear":  # spring-dashpot (LIGGGHTS hooke/stiffness, absolute damping)
        # young/poisson only matter for grain-membrane contacts (FrictPhys: k = 2 E1R1 E2R2/(E1R1 + E2R2))
        elastic = [dict(young=y, poisson=M["grain_poisson"]) for y in M["grain_young"]] + [{}] if M else \
            [{} for _ in P["materials"]]
        mats = [O.materials.append(ViscElMat(kn=m["kn"], ks=m["ks"], cn=m["cn"], cs=m["cs"], density=P["density"],
                                             frictionAngle=0.0, **e)) for m, e in zip(P["materials"], elastic)]
        ip2 = Ip2_ViscElMat_ViscElMat_ViscElPhys(label="ip2")
        law = Law2_ScGeom_ViscElPhys_Basic()
    else:  # Hertz-Mindlin (LIGGGHTS hertz)
        mats = [O.materials.append(FrictMat(young=m["young"], poisson=m["poisson"], density=P["density"],
                                            frictionAngle=0.0)) for m in P["materials"]]
        ip2 = Ip2_FrictMat_FrictMat_MindlinPhys(label="ip2", betan=P["hertz_damping_ratio"],
                                                betas=P["hertz_damping_ratio"])
        law = Law2_ScGeom_MindlinPhys_Mindlin()
    return mats, ip2, law


def add_grains(mats):
    for x, y, z, r, cls in P["grains"]:
        O.bodies.append(utils.sphere((x, y, z), r, material=mats[cls]))


def build():
    M = P["membrane"]
    mats, ip2, law = contact_law()
    wall_mat = mats[-1]
    add_grains(mats)
    bottom = O.bodies.append(utils.wall((0, 0, 0), axis=2, sense=1, material=wall_mat))
    top = O.bodies.append(utils.wall((0, 0, P["column_height"]), axis=2, sense=-1, material=wall_mat))
    a0 = P["radius0"]
    half_width = a0 * math.tan(math.pi / PANELS) * 1.6  # overlapping panels stay closed as the wall moves out
    zc = P["panel_z0"] + 0.5 * P["panel_height"]
    panels, normals = [], []
    for i in range(PANELS):
        theta = 2 * math.pi * i / PANELS
        n = (math.cos(theta), math.sin(theta))
        centre = ((a0 + 0.5 * THICK) * n[0], (a0 + 0.5 * THICK) * n[1], zc)
        panels.append(O.bodies.append(utils.box(centre, (0.5 * THICK, half_width, 0.5 * P["panel_height"]),
                                                orientation=Quaternion((0, 0, 1), theta), fixed=True,
                                                material=wall_mat)))
        normals.append(n)
    ip2s, laws = [ip2], [law]
    sphere_geom = Ig2_Sphere_Sphere_ScGeom()
    if P["bonds"]:  # bonded grain pairs: CohFrictPhys set by GrainBonds.install (no Ip2 makes them)
        sphere_geom = Ig2_Sphere_Sphere_ScGeom6D()
        # the incremental moments start from zero where the bond is made (no reference rotations)
        laws += [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(useIncrementalForm=True)]
    if M:  # bonded membrane spheres (CohFrictPhys, no moments) and frictionless grain-membrane contacts
        # no law needs the relative rotations unless grain bonds carry moments: not computing them
        # saves 29 % of the interaction loop of the smoke membrane run (O.timingEnabled: 42.1 against 29.7 s)
        sphere_geom = Ig2_Sphere_Sphere_ScGeom6D(updateRotations=bool(P["bonds"]))
        ip2s += [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(), Ip2_FrictMat_FrictMat_FrictPhys()]
        laws += [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(), Law2_ScGeom_FrictPhys_CundallStrack()]
    newton = NewtonIntegrator(damping=P["newton_damping"], label="newton")
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb(), Bo1_Box_Aabb()], verletDist=P["verlet_distance"]),
        InteractionLoop([sphere_geom, Ig2_Wall_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()], ip2s, laws),
        newton,
        PyRunner(iterPeriod=SAMPLE, command="SAMPLER.sample()", label="sampler"),
    ]
    O.dt = DT
    return mats, bottom, top, panels, normals, ip2, newton


def set_friction(pairs):
    """New contacts via the MatchMaker; existing contacts updated in place."""
    IP2.frictAngle = MatchMaker(matches=[(int(i), int(j), float(phi)) for i, j, phi in pairs])
    lookup = {}
    for i, j, phi in pairs:
        lookup[(int(i), int(j))] = lookup[(int(j), int(i))] = math.tan(phi)
    for inter in O.interactions:
        if inter.isReal:
            key = (O.bodies[inter.id1].material.id, O.bodies[inter.id2].material.id)
            inter.phys.tangensOfFrictionAngle = lookup[key]


# ---------------------------------------------------------------- measurements
def apothem():
    p = O.bodies[PANEL_IDS[0]].state.pos
    return p[0] * NORMALS[0][0] + p[1] * NORMALS[0][1] - 0.5 * THICK


def radius():
    """Equal-area radius of the polygonal wall (its volume is pi R^2 h exactly); with the membrane
    installed, the mean inner radius of its spheres at the last control instant (ctt recomputes
    the volume from membrane.dump)."""
    if MEMBRANE.ids:
        return MEMBRANE.inner_radius
    return FACTOR * apothem()


def z_top():
    return O.bodies[TOP].state.pos[2]


def z_bottom():
    return O.bodies[BOTTOM].state.pos[2]


def platen_forces():
    """(force pushing the top platen up, force pushing the bottom platen down), N."""
    return O.forces.f(TOP)[2], -O.forces.f(BOTTOM)[2]


def radial_force():
    if MEMBRANE.ids:
        return MEMBRANE.grain_force()
    total = 0.0
    for body, n in zip(PANEL_IDS, NORMALS):
        f = O.forces.f(body)
        total += f[0] * n[0] + f[1] * n[1]
    return total


def grain_contacts():
    count = 0
    for inter in O.interactions:
        if inter.isReal and inter.id1 < N and inter.id2 < N:
            count += 1
    return count


def force_sq_sum():
    return sum(O.forces.f(i).squaredNorm() for i in range(N))


def kinetic_energy():
    return sum(0.5 * O.bodies[i].state.mass * O.bodies[i].state.vel.squaredNorm() for i in range(N))


def rms_speed(mass):
    """The grains' r.m.s. speed sqrt(2 KE / M) (m/s), ``mass`` their total mass M."""
    return math.sqrt(2 * kinetic_energy() / mass)


def max_overlap():
    """The largest overlap (m) of two touching grains (membrane spheres and walls left out)."""
    deepest = 0.0
    for inter in O.interactions:
        if inter.isReal and inter.id1 < N and inter.id2 < N:
            deepest = max(deepest, inter.geom.penetrationDepth)
    return deepest


def unbalanced_estimate():
    """Stopping estimate of seed 002 Eq. 7 (control.unbalance, as in the LIGGGHTS deck)."""
    r, h = radius(), z_top() - z_bottom()
    area = math.pi * r * r
    ftop, fbot = platen_forces()
    p = unbalance.mean_stress(ftop / area, fbot / area, radial_force() / (2 * math.pi * r * h))
    return unbalance.unbalanced_estimate(force_sq_sum(), N, grain_contacts(), P["d_mean"], p, area, h)


class Sampler(object):
    """Stresses sampled every SAMPLE steps; window means over the last control interval; the
    platen servo (control.servo) applied at every sample while ``servo`` is on."""

    def __init__(self):
        self.window = max(1, CONTROL // SAMPLE)
        self.top, self.bot, self.rad = [], [], []
        self.servo = False
        self.platens = None

    def start_servo(self, mode):
        """Switch the platen servo on (True: independent platens, PI; "symmetric": both by the mean
        error, no axial drift, proportional: the membrane stage, control.servo), its sums at zero."""
        self.servo = mode
        integral = 0.0 if mode == "symmetric" else P["platen_integral"]
        self.platens = servo.PlatenServo(P["platen_gain"], integral, P["max_wall_speed"])

    def end_interval(self):
        """The platen servo's error sums take this control interval's mean errors."""
        self.platens.end_interval(self.mean(self.top), self.mean(self.bot), SIGMA3, self.servo == "symmetric")

    def sample(self):
        r, h = radius(), z_top() - z_bottom()
        area = math.pi * r * r
        ftop, fbot = platen_forces()
        stores = [(self.top, ftop / area), (self.bot, fbot / area)]
        if not MEMBRANE.ids:  # with the membrane the radial force is measured at control instants only
            stores.append((self.rad, radial_force() / (2 * math.pi * r * h)))
        for store, value in stores:
            store.append(value)
            if len(store) > self.window:
                del store[0]
        if self.servo == "symmetric":
            set_platen_velocity(*self.platens.symmetric_velocities(self.mean(self.top), self.mean(self.bot), SIGMA3))
        elif self.servo:
            set_platen_velocity(*self.platens.velocities(self.mean(self.top), self.mean(self.bot), SIGMA3))

    @staticmethod
    def mean(values):
        return sum(values) / len(values) if values else 0.0


def set_platen_velocity(v_top, v_bottom):
    O.bodies[TOP].state.vel = Vector3(0, 0, v_top)
    O.bodies[BOTTOM].state.vel = Vector3(0, 0, v_bottom)
    if MEMBRANE.ids:  # the end rows follow the platens axially (laterally: MEMBRANE.ends_free)
        for body, end in zip(MEMBRANE.ids, P["membrane"]["end"]):
            if end:
                state = O.bodies[body].state
                lateral = (state.vel[0], state.vel[1]) if MEMBRANE.ends_free else (0, 0)
                state.vel = Vector3(lateral[0], lateral[1], v_top if end > 0 else v_bottom)


class LameWall(object):
    """The Lamé rule (control.lame) once per control interval, its radius step applied as a
    constant radial panel speed over the next interval."""

    def __init__(self):
        self.rule = lame.LameIntegrator(P["lame_step"], P["lame_integral"], P["max_wall_step"])

    def update(self):
        step = self.rule.step(SAMPLER.mean(SAMPLER.rad) - SIGMA3)
        self.move(lame.step_speed(step / FACTOR, CONTROL, DT))

    def hold(self):
        """No step over the next interval (a stage ended by its stop test applies no update)."""
        self.move(0.0)

    def move(self, speed):
        for body, n in zip(PANEL_IDS, NORMALS):
            O.bodies[body].state.vel = Vector3(speed * n[0], speed * n[1], 0)


class MembraneBoundary(object):
    """The flexible membrane of seed 000 §3: bonded spheres replacing the rigid wall after the
    isotropic stage, loaded by the cell pressure over the triangles of the current inner surface
    (control.membrane.nodal_pressure_forces; updated every control interval, held as permanent
    forces)."""

    def __init__(self):
        self.ids = []
        self.id_set = set()
        self.free = []
        self.triangles = None
        self.pressure_force_free = 0.0
        self.inner_radius = 0.0  # refreshed by update(), once per control interval
        self.top_row, self.bottom_row = [], []
        self.ends_free = True  # the end rows move radially (settling; in shear with end_rows 'sliding')

    def install(self):
        M = P["membrane"]
        d = M["diameter"]
        centre_radius = radius() + 0.5 * d
        self.inner_radius = centre_radius - 0.5 * d
        zb, zt = z_bottom(), z_top()
        for body in PANEL_IDS:
            O.bodies.erase(body)
        del PANEL_IDS[:]
        mat = O.materials.append(CohFrictMat(young=M["young"], poisson=M["poisson"], density=M["density"],
                                             frictionAngle=0.0, isCohesive=True, momentRotationLaw=False))
        for theta, zeta, end in zip(M["theta"], M["zeta"], M["end"]):
            pos = (centre_radius * math.cos(theta), centre_radius * math.sin(theta), zb + 0.5 * d + zeta * (zt - zb - d))
            body = utils.sphere(pos, 0.5 * d, material=mat)
            if end:  # radially free while the membrane settles; axially the platens' (set_platen_velocity)
                body.state.blockedDOFs = "zXYZ"
            self.ids.append(O.bodies.append(body))
        self.id_set = set(self.ids)
        self.states = [O.bodies[i].state for i in self.ids]  # held: one attribute lookup per position
        self.is_free = np.array([not end for end in M["end"]], dtype=bool)
        self.free = [body for body, end in zip(self.ids, M["end"]) if not end]
        for end, body in zip(M["end"], self.ids):
            (self.top_row if end > 0 else self.bottom_row if end < 0 else []).append(body)
        for i, j in M["bonds"]:
            inter = utils.createInteraction(self.ids[i], self.ids[j])
            ph = inter.phys
            ph.kn, ph.ks = M["bond_kn"], M["bond_ks"]
            ph.normalAdhesion = ph.shearAdhesion = M["bond_force"]
            ph.cohesionBroken, ph.fragile, ph.momentRotationLaw = False, True, False
            ph.unp = inter.geom.penetrationDepth  # the installed distance is the bond's rest length
        self.triangles = np.array(M["triangles"], dtype=int)
        with open(FILES["membrane_installed"], "w") as handle:  # as installed, before any step
            write_membrane(handle)
        O.step()  # lets the force container grow to the new bodies before permanent forces are set
        self.update()
        run_chunk(CONTROL - 1)  # back on the control-interval grid (outputs fall on multiples of it)
        self.update()
        say("%s R %.15g z_bottom %.15g z_top %.15g spheres %d bonds %d" % (
            C["markers"]["membrane_installed"], centre_radius - 0.5 * d, zb, zt, len(self.ids), len(M["bonds"])))

    def positions(self, ids=None):
        return [tuple(O.bodies[i].state.pos) for i in (self.ids if ids is None else ids)]

    def centres(self):
        """(N, 3) array of every membrane sphere's centre, in lattice order."""
        return np.array([(p[0], p[1], p[2]) for p in (s.pos for s in self.states)])

    def end_radius(self):
        """Mean centre radius of the end rows (m)."""
        ends = self.top_row + self.bottom_row
        return sum(membrane.axial_radius(c) for c in self.positions(ends)) / len(ends)

    def hold_ends(self, clamped):
        """From the start of shear: the end rows clamped to the platens (no lateral displacement)
        or still sliding radially (boundary.end_rows)."""
        self.ends_free = not clamped
        for body in self.top_row + self.bottom_row:
            state = O.bodies[body].state
            state.blockedDOFs = "xyzXYZ" if clamped else "zXYZ"
            if clamped:
                state.vel = Vector3(0, 0, state.vel[2])

    def update(self):
        """Pressure forces from the current inner surface; also refreshes inner_radius (the
        sampler reads it every few steps, so the positions are not gathered there)."""
        # the cell pressure acts on the membrane's inner surface (where it meets the grains):
        # the triangles of the centres moved inward by d/2, so the grains feel sigma3 itself
        half = 0.5 * P["membrane"]["diameter"]
        centres = self.centres()
        free = self.is_free
        # the mean over the free spheres, as the LIGGGHTS deck's (c_mrho over m_free)
        self.inner_radius = float(np.hypot(centres[free, 0], centres[free, 1]).mean()) - half
        nodal = membrane.nodal_pressure_forces(membrane.inner_points(centres, half), self.triangles, SIGMA3)
        self.pressure_force_free = float(membrane.radial_components(nodal, centres)[free].sum())
        set_force = O.forces.setPermF
        for body, f in zip(self.ids, nodal.tolist()):
            set_force(body, Vector3(f[0], f[1], f[2]))

    def radial_balance(self, drag):
        """(The free membrane's net outward radial force, the cell-pressure load on it) in N
        (control.membrane; LIGGGHTS' c_mfr and c_mpr), from the forces of the last step, before
        update() sets the next pressure forces: ``drag`` (the settling drag coefficient b of
        F = -b v) is left out of the resultants."""
        forces = [tuple(O.forces.f(i)) for i in self.free]
        velocities = [tuple(O.bodies[i].state.vel) for i in self.free]
        return membrane.radial_unbalance(self.positions(self.free), forces, velocities, drag), self.pressure_force_free

    def grain_force(self, free_only=False):
        """Total outward radial force the grains exert on the membrane (N); ``free_only``: on the
        rows that are free to move (not the end rows held by the platens)."""
        total = 0.0
        ends = P["membrane"]["end"]
        for body, end in zip(self.ids, ends):
            if free_only and end:
                continue
            b = O.bodies[body]
            p = b.state.pos
            r = math.hypot(p[0], p[1])
            for inter in b.intrs():
                other = inter.id1 if inter.id2 == body else inter.id2
                if other >= N or not inter.isReal:
                    continue
                f = inter.phys.normalForce + inter.phys.shearForce  # on id2
                if inter.id1 == body:
                    f = -f
                total += (f[0] * p[0] + f[1] * p[1]) / r
        return total

    def transmitted_pressure(self):
        """The pressure the free membrane transmits to the grains: sigma3 times the ratio of the
        grains' radial force on the free rows to the cell-pressure load on those rows (Pa)."""
        if self.pressure_force_free <= 0:
            return 0.0
        return SIGMA3 * self.grain_force(free_only=True) / self.pressure_force_free

    def end_row_forces(self):
        """The axial forces on the rows fixed to the platens (N, compression positive: pushing
        the top row up, the bottom row down), split by what exerts them: (the membrane's own
        axial force, through its bonds, mean of both ends; the grains' force on the top row; the
        grains' force on the bottom row). The grains' part is sample load on the platens."""
        bonds, grains = [0.0, 0.0], [0.0, 0.0]
        for side, rows in enumerate((self.top_row, self.bottom_row)):
            sign = 1.0 if side == 0 else -1.0
            for body in rows:
                for inter in O.bodies[body].intrs():
                    if not inter.isReal:
                        continue
                    other = inter.id1 if inter.id2 == body else inter.id2
                    f = inter.phys.normalForce + inter.phys.shearForce  # on id2
                    fz = sign * (f[2] if inter.id2 == body else -f[2])
                    if other < N:
                        grains[side] += fz
                    elif other in self.id_set:
                        bonds[side] += fz
        return 0.5 * (bonds[0] + bonds[1]), grains[0], grains[1]

    def intact_bonds(self):
        count = 0
        for i, j in P["membrane"]["bonds"]:
            try:
                inter = O.interactions[self.ids[i], self.ids[j]]
            except IndexError:  # a broken bond whose spheres have since separated
                continue
            if inter.isReal and not inter.phys.cohesionBroken:
                count += 1
        return count


class GrainBonds(object):
    """The bonds between grains (params "bonds", orchestrator.plan.bonds; docs/method.md, bonded
    grains). A bond is a normal spring k_b at the pair's installed distance, in parallel with the
    contact: the pair's interaction gets a CohFrictPhys of kn = kn_c + k_b whose zero-force
    penetration unp = k_b d0 / (kn_c + k_b) (d0 the installed overlap) makes
    F = kn_c d + k_b (d - d0), the contact's force at installation. It breaks (YADE's fragile
    cohesion) when the pair's tension exceeds normal_strength (the interaction is erased: a new
    contact, if any, is the contact law's again) or its shear force exceeds shear_strength plus
    friction (YADE keeps the interaction as a broken cohesive one; check() erases it, so the
    contact law takes the pair over from the next step). With bending or twisting stiffness, the
    bond also resists the pair's relative rotation (moments -k_r θ, -k_t θ, incremental from
    the bond's making), while it holds."""

    INTACT, TENSION, SHEAR = 0, 1, 2

    def __init__(self):
        B = P["bonds"]
        self.pairs = [(int(i), int(j)) for i, j in B["pairs"]] if B else []
        self.state = [self.INTACT] * len(self.pairs)
        self.bonded_kn = [0.0] * len(self.pairs)
        self.handle = None

    def install(self):
        B = P["bonds"]
        kb = B["normal_stiffness"]
        for k, (i, j) in enumerate(self.pairs):
            inter = utils.createInteraction(i, j)  # the contact law's physics (Ip2 of the grains)
            contact = inter.phys
            kn = contact.kn + kb
            moments = bool(B["bending_stiffness"] or B["twisting_stiffness"])
            inter.phys = CohFrictPhys(
                kn=kn, ks=contact.ks, tangensOfFrictionAngle=contact.tangensOfFrictionAngle,
                normalAdhesion=B["normal_strength"], shearAdhesion=B["shear_strength"], cohesionBroken=False,
                fragile=True, unp=kb * inter.geom.penetrationDepth / kn,
                # the bond's moments, elastic while it holds (no moment plasticity: maxRollPl < 0)
                momentRotationLaw=moments, kr=B["bending_stiffness"], ktw=B["twisting_stiffness"],
                maxRollPl=-1.0, maxTwistPl=-1.0)
            self.bonded_kn[k] = kn
        self.handle = open(FILES["table_bonds"], "w", buffering=1)
        self.handle.write(" ".join(C["bond_table_columns"]) + "\n")
        say("CTT_YADE bonds installed %d" % len(self.pairs))

    def check(self):
        """Classify the bonds broken since the last check (once per control interval)."""
        for k, (i, j) in enumerate(self.pairs):
            if self.state[k] != self.INTACT:
                continue
            try:
                inter = O.interactions[i, j]
            except IndexError:
                inter = None
            if inter is None or not inter.isReal or type(inter.phys).__name__ != "CohFrictPhys" \
                    or inter.phys.kn != self.bonded_kn[k]:
                self.state[k] = self.TENSION  # erased by the law (or a new contact since)
            elif inter.phys.cohesionBroken:
                self.state[k] = self.SHEAR
                O.interactions.erase(i, j)

    def row(self):
        if self.handle is None:
            return
        counts = [self.state.count(s) for s in (self.INTACT, self.TENSION, self.SHEAR)]
        self.handle.write("%d %d %d %d\n" % (O.iter, counts[0], counts[1], counts[2]))

    def close(self):
        if self.handle is not None:
            self.handle.close()


# ---------------------------------------------------------------- periodic cell
def build_periodic():
    """A periodic cell (boundary 'periodic'): the grains only; the cell's velocity gradient is set
    by the cell servo (control.cell), and YADE deforms the cell homothetically, moving the grains'
    positions and velocities with it (Cell.homoDeform), so that relative velocities at contacts
    see the whole deformation (the LIGGGHTS deck's streaming field does the same)."""
    mats, ip2, law = periodic_contact_law()
    O.periodic = True
    O.cell.setBox(*P["cell"])
    add_grains(mats)
    newton = NewtonIntegrator(damping=P["newton_damping"], label="newton")
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb()], verletDist=P["verlet_distance"]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [ip2], [law]),
        newton,
        PyRunner(iterPeriod=SAMPLE, command="SAMPLER.sample()", label="sampler"),
    ]
    O.dt = DT
    return mats, ip2, newton


def periodic_contact_law():
    """The contact law in a periodic cell: the Hertz-Mindlin law as elsewhere; the linear law as
    FrictVisco (params "frictvisco", orchestrator.engines.yade.render.frictvisco_params says why:
    ViscElPhys adds the periodic image's shift velocity with the wrong sign)."""
    F = P["frictvisco"]
    if not F:
        return contact_law()
    mats = [O.materials.append(FrictViscoMat(young=1.0, poisson=1.0, betan=F["betan"], density=P["density"],
                                             frictionAngle=0.0)) for _ in P["materials"]]
    ip2 = Ip2_FrictViscoMat_FrictViscoMat_FrictViscoPhys(
        label="ip2", kn=MatchMaker(matches=[(int(i), int(j), float(k)) for i, j, k in F["kn"]]),
        kRatio=MatchMaker(matches=[(int(i), int(j), float(r)) for i, j, r in F["kratio"]]))
    return mats, ip2, Law2_ScGeom_FrictViscoPhys_CundallStrackVisco()


def cell_stress():
    """The Love-Weber stress (1/V) sum f (x) l over the contacts, compression positive (Pa):
    xx, yy, zz, xy, xz, yz (utils.getStress() is tension positive)."""
    s = utils.getStress()
    return [-s[0, 0], -s[1, 1], -s[2, 2], -s[0, 1], -s[0, 2], -s[1, 2]]


class CellSampler(object):
    """The cell's three normal stresses, sampled every SAMPLE steps; their means over the last
    control interval feed the cell servo and its stop test."""

    def __init__(self):
        self.window = max(1, CONTROL // SAMPLE)
        self.values = [[], [], []]

    def sample(self):
        s = cell_stress()
        for axis in range(3):
            store = self.values[axis]
            store.append(s[axis])
            if len(store) > self.window:
                del store[0]

    def means(self):
        return [sum(v) / len(v) if v else 0.0 for v in self.values]


def set_velocity_gradient(rates):
    """The cell's velocity gradient: the three strain rates (1/s, extension positive)."""
    O.cell.velGrad = Matrix3(rates[0], 0, 0, 0, rates[1], 0, 0, 0, rates[2])


def cell_unbalanced():
    """Stopping estimate of seed 002 Eq. 7 (control.unbalance) in the cell."""
    lx, ly, lz = O.cell.size
    s = cell_stress()
    p = (s[0] + s[1] + s[2]) / 3.0
    return unbalance.unbalanced_estimate(force_sq_sum(), N, grain_contacts(), P["d_mean"], p, lx * ly, lz)


def fluctuation_energy():
    """Kinetic energy of the grains' motion relative to the cell's homothetic field (J)."""
    grad = O.cell.velGrad
    total = 0.0
    for i in range(N):
        s = O.bodies[i].state
        total += 0.5 * s.mass * (s.vel - grad * s.pos).squaredNorm()
    return total


class CellTable(object):
    """A periodic cell's raw table (the contract's periodic raw columns), one row per call."""

    def __init__(self, path):
        self.columns = C["periodic_raw_columns"]
        self.handle = open(path, "w", buffering=1)
        self.handle.write(" ".join(self.columns) + "\n")

    def row(self):
        lx, ly, lz = O.cell.size
        s = cell_stress()
        values = {"step": O.iter, "lx": lx, "ly": ly, "lz": lz, "sxx": s[0], "syy": s[1], "szz": s[2],
                  "sxy": s[3], "sxz": s[4], "syz": s[5], "contact_ends": 2 * grain_contacts(),
                  "force_sq_sum": force_sq_sum(), "kinetic_energy": fluctuation_energy()}
        self.handle.write("%d " % values["step"] + " ".join("%.15g" % values[c] for c in self.columns[1:]) + "\n")

    def close(self):
        self.handle.close()


def cell_isotropic():
    """The cell servo on x, y and z to sigma3; after every control interval the stop test
    (control.cell), then, unless it passed, the servo's new rates: the order of the LIGGGHTS deck.
    Returns the servo, whose error sums the shear stage continues."""
    say("%s isotropic" % C["markers"]["stage"])
    table = CellTable(FILES["table_isotropic"])
    rule = cell.CellServo(P["cell_gain"], P["cell_integral"], P["cell_max_rate"])
    converged = False
    for chunk in schedule.stage_chunks(P["iso_max_chunks"], CONTROL):
        run_chunk(chunk)
        if schedule.due(O.iter, P["output_steps"]):
            table.row()
        means = SAMPLER.means()
        if cell.cell_isotropic_done(means, SIGMA3, P["iso_tolerance"], cell_unbalanced, P["iso_max_unbalanced"]):
            converged = True
            break
        set_velocity_gradient(rule.rates(means, SIGMA3))
    if not converged:
        means = SAMPLER.means()
        raise StageFailed("%s: after %d steps: sxx %.9g syy %.9g szz %.9g unbalanced %.9g (sigma3 %.9g)" % (
            C["markers"]["isotropic_failed"], P["iso_max_chunks"] * CONTROL, means[0], means[1], means[2],
            cell_unbalanced(), SIGMA3))
    set_velocity_gradient([0.0, 0.0, 0.0])  # the cell stops (its streaming field leaves the grains)
    set_friction(P["friction"])  # compacted with the preparation friction; the test's from here on
    table.close()
    means = SAMPLER.means()
    say("%s sa %.9g %.9g sr %.9g unbalanced %.9g" % (
        C["markers"]["isotropic_done"], means[2], means[2], 0.5 * (means[0] + means[1]), cell_unbalanced()))
    write_state(FILES["isotropic"])
    return rule


def cell_shear(rule):
    """z shortened at the prescribed engineering rate (control.cell.axial_rate), x and y held at
    sigma3 by the cell servo, which updates after every control interval."""
    lx, ly, h0 = O.cell.size
    say("%s shear h0 %.15g R0 %.15g" % (C["markers"]["stage"], h0, math.sqrt(lx * ly / math.pi)))
    table = CellTable(FILES["table_shear"])
    handles = [open(FILES[name], "w") for name in ("contact_forces", "contacts", "particles")]
    forces, contacts, particles = handles

    shear_start = O.iter

    def outputs(start=False):
        if start or schedule.row_due(O.iter, shear_start, P["output_steps"], P["early_output_steps"],
                                     P["early_chunks"], CONTROL):
            table.row()
            write_contacts(forces, full=False)
        if start or schedule.due(O.iter, P["snapshot_steps"]):
            write_contacts(contacts, full=True)
            write_particles(particles)

    outputs(start=True)
    rates = [0.0, 0.0, 0.0]
    for phase in P["shear_phases"]:
        direction = phase["direction"]
        rates[2] = cell.axial_rate(P["strain_rate"], direction, h0, O.cell.size[2])
        set_velocity_gradient(rates)
        for _ in range(int(phase["chunks"])):
            run_chunk(CONTROL)
            outputs()
            axial = cell.axial_rate(P["strain_rate"], direction, h0, O.cell.size[2])
            rates = rule.rates(SAMPLER.means(), SIGMA3, controlled=(True, True, False), prescribed=(0.0, 0.0, axial))
            set_velocity_gradient(rates)
    for handle in handles:
        handle.close()
    table.close()
    say("%s steps %d" % (C["markers"]["done"], O.iter))


# ---------------------------------------------------------------- outputs
class Table(object):
    """A raw table (the contract's raw columns), one row per call."""

    def __init__(self, path):
        self.handle = open(path, "w", buffering=1)
        self.handle.write(" ".join(C["raw_columns"]) + "\n")

    def row(self):
        ftop, fbot = platen_forces()
        values = {"step": O.iter, "z_top": z_top(), "z_bottom": z_bottom(), "wall_radius": radius(),
                  "force_top": ftop, "force_bottom": fbot, "force_radial": radial_force(),
                  "contact_ends": 2 * grain_contacts(), "force_sq_sum": force_sq_sum(),
                  "kinetic_energy": kinetic_energy()}
        columns = C["raw_columns"]
        self.handle.write("%d " % values[columns[0]] + " ".join("%.15g" % values[c] for c in columns[1:]) + "\n")

    def close(self):
        self.handle.close()


class MembraneTable(object):
    """table_membrane.txt with the contract's in-process measured columns (YADE splits the end
    rows' forces into the membrane's own and the grains' part)."""

    def __init__(self, path):
        self.columns = C["membrane_measured_columns"]
        self.handle = open(path, "w", buffering=1)
        self.handle.write(" ".join(self.columns) + "\n")

    def row(self):
        axial, top_row, bottom_row = MEMBRANE.end_row_forces()
        values = {"step": O.iter, "axial_force": axial, "grain_force_top_row": top_row,
                  "grain_force_bottom_row": bottom_row, "radial_force": radial_force(),
                  "radial_force_free": MEMBRANE.grain_force(free_only=True),
                  "transmitted_pressure": MEMBRANE.transmitted_pressure(), "intact_bonds": MEMBRANE.intact_bonds()}
        self.handle.write(" ".join("%d" % values[c] if c in ("step", "intact_bonds") else "%.15g" % values[c]
                                   for c in self.columns) + "\n")

    def close(self):
        self.handle.close()


def dump_header(handle, count, columns, local=False):
    box = P["box"]
    bounds = "ff ff ff"
    if P["periodic"]:  # the cell as it is now
        size = O.cell.size
        box, bounds = [0.0, size[0], 0.0, size[1], 0.0, size[2]], "pp pp pp"
    handle.write("ITEM: TIMESTEP\n%d\nITEM: NUMBER OF %s\n%d\nITEM: BOX BOUNDS %s\n" %
                 (O.iter, "ENTRIES" if local else "ATOMS", count, bounds))
    handle.write("%.9g %.9g\n%.9g %.9g\n%.9g %.9g\n" % tuple(box))
    handle.write("ITEM: %s %s\n" % ("ENTRIES" if local else "ATOMS", " ".join(columns)))


def write_particles(handle, full=True):
    """Every grain: the contract's particle columns (``full``) or its state columns."""
    columns = C["particle_columns"] if full else C["state_columns"]
    lines = []
    for i in range(N):
        b = O.bodies[i]
        s = b.state
        pos = O.cell.wrap(s.pos) if P["periodic"] else s.pos  # a periodic cell's grains inside it
        values = {"id": i + 1, "type": b.material.id + 1, "x": pos[0], "y": pos[1], "z": pos[2],
                  "radius": b.shape.radius}
        if full:
            f = O.forces.f(i)
            values.update(vx=s.vel[0], vy=s.vel[1], vz=s.vel[2], fx=f[0], fy=f[1], fz=f[2],
                          omegax=s.angVel[0], omegay=s.angVel[1], omegaz=s.angVel[2])
        lines.append(_format(values, columns))
    dump_header(handle, N, columns)
    handle.write("\n".join(lines) + "\n")
    handle.flush()


_INTEGER = ("id", "type", "id1", "id2", "periodic")


def _format(values, columns):
    return " ".join("%d" % values[c] if c in _INTEGER else "%.9g" % values[c] for c in columns)


def write_membrane(handle):
    """Membrane sphere centres (ids after the grains' ids, type = grain types + 2)."""
    lines = []
    kind = len(P["materials"]) + 1
    columns = C["state_columns"]
    for k, body in enumerate(MEMBRANE.ids):
        s = O.bodies[body].state
        values = {"id": k + 1, "type": kind, "x": s.pos[0], "y": s.pos[1], "z": s.pos[2],
                  "radius": 0.5 * P["membrane"]["diameter"]}
        lines.append(" ".join("%d" % values[c] if c in _INTEGER else
                              ("%.9g" if c == "radius" else "%.12g") % values[c] for c in columns))
    dump_header(handle, len(lines), columns)
    handle.write("\n".join(lines) + "\n")
    handle.flush()


def write_state(path):
    with open(path, "w") as handle:
        write_particles(handle, full=False)


def grain_interactions():
    return [i for i in O.interactions if i.isReal and i.id1 < N and i.id2 < N]


def write_contacts(handle, full):
    """Grain-grain contacts, the contract's contact columns (``full``) or its force columns; the
    force is the one on the first grain, as in LIGGGHTS' pair/gran/local."""
    columns = C["contact_columns"] if full else C["force_columns"]
    lines = []
    for inter in grain_interactions():
        fn, fs = inter.phys.normalForce, inter.phys.shearForce
        f = -(fn + fs)
        values = {"fx": f[0], "fy": f[1], "fz": f[2]}
        if full:
            p1, p2 = O.bodies[inter.id1].state.pos, O.bodies[inter.id2].state.pos
            across = 0
            if P["periodic"]:  # grain 1 inside the cell, grain 2 at the image it touches
                shift = O.cell.hSize * Vector3(*[float(k) for k in inter.cellDist])
                across = int(any(inter.cellDist[k] != 0 for k in range(3)))
                wrapped = O.cell.wrap(p1)
                p1, p2 = wrapped, wrapped + (p2 + shift - p1)
            values.update(x1=p1[0], y1=p1[1], z1=p1[2], x2=p2[0], y2=p2[1], z2=p2[2], id1=inter.id1 + 1,
                          id2=inter.id2 + 1, periodic=across, fnx=-fn[0], fny=-fn[1], fnz=-fn[2],
                          ftx=-fs[0], fty=-fs[1], ftz=-fs[2])
        lines.append(_format(values, columns))
    dump_header(handle, len(lines), columns, local=True)
    if lines:
        handle.write("\n".join(lines) + "\n")
    handle.flush()


def run_chunk(steps):
    """Advance by ``steps`` iterations in this thread (O.run(n, True) costs ~40 ms a call here)."""
    step = O.step
    for _ in range(int(steps)):
        step()


# ---------------------------------------------------------------- stages
def settle():
    """Control intervals until the grains are still (control.stop.generation_settled), at most
    settle_max_chunks, under a viscous drag b = m / (4 control intervals) per size class, removed after;
    else the run fails. None for a packing file (settle_max_chunks 0: consolidated already)."""
    if not P["settle_max_chunks"]:
        return
    drags = [LinearDragEngine(ids=[i for i in range(N) if P["grains"][i][4] == k],
                              nu=b / (6 * math.pi * P["class_radii"][k]), label="settle_drag%d" % k)
             for k, b in enumerate(P["settle_drag"])]
    engines = O.engines
    at = engines.index(NEWTON)
    O.engines = engines[:at] + drags + engines[at:]  # forces are summed before the integrator
    try:
        _settle_loop()
    finally:
        O.engines = [e for e in O.engines if e not in drags]


def _settle_loop():
    mass = sum(O.bodies[i].state.mass for i in range(N))
    for chunk in [0] + schedule.stage_chunks(P["settle_max_chunks"], CONTROL):
        run_chunk(chunk)
        speed = rms_speed(mass)
        if stop.generation_settled(speed, P["settle_speed"], max_overlap, P["settle_overlap"]):
            say("%s step %d rms speed %.9g largest overlap %.9g" % (C["markers"]["generation_settled"], O.iter,
                                                                   speed, max_overlap()))
            return
    raise StageFailed("%s: after %d steps: rms speed %.9g m/s, largest overlap %.9g m" % (
        C["markers"]["generation_failed"], P["settle_max_chunks"] * CONTROL, rms_speed(mass), max_overlap()))


def generation():
    say("%s generation" % C["markers"]["stage"])
    set_friction(P["friction_prep"])
    calls = P["growth_calls"]
    if calls:
        scale = P["initial_scale"]
        chunks = schedule.growth_chunks(P["growth_steps"], calls)
        for chunk, target in zip(chunks, schedule.growth_scales(P["initial_scale"], calls)):
            run_chunk(chunk)
            utils.growParticles(target / scale, updateMass=True, dynamicOnly=True)
            scale = target
    if P["gravity"]:
        NEWTON.gravity = Vector3(0, 0, -9.81)
    run_chunk(P["settle_steps"])
    settle()
    NEWTON.gravity = Vector3(0, 0, 0)
    if BONDS.pairs:
        BONDS.check()
    if P["approach_steps"]:
        # the top platen comes down onto the deposit: to the highest centre plus approach_clearance
        top_centre = max(O.bodies[i].state.pos[2] for i in range(N))
        set_platen_velocity(schedule.approach_velocity(z_top(), top_centre, P["approach_clearance"],
                                                       P["approach_steps"], DT), 0.0)
        run_chunk(P["approach_steps"])
        set_platen_velocity(0.0, 0.0)
    write_state(FILES["generated"])


def isotropic():
    """Servo walls to sigma3; after every control interval the stop test (control.stop), then,
    unless it passed, the Lamé update: the order of the LIGGGHTS deck."""
    say("%s isotropic" % C["markers"]["stage"])
    table = Table(FILES["table_isotropic"])
    SAMPLER.start_servo(True)
    converged = False
    height = float("inf")  # after the previous interval (the creep test)
    for chunk in schedule.stage_chunks(P["iso_max_chunks"], CONTROL):
        run_chunk(chunk)
        previous, height = height, z_top() - z_bottom()
        if BONDS.pairs:
            BONDS.check()
        if schedule.due(O.iter, P["output_steps"]):
            table.row()
            BONDS.row()
        if stop.isotropic_done(SAMPLER.mean(SAMPLER.top), SAMPLER.mean(SAMPLER.bot), SAMPLER.mean(SAMPLER.rad),
                               SIGMA3, P["iso_tolerance"], unbalanced_estimate, P["iso_max_unbalanced"],
                               height - previous, P["iso_creep_limit"]):
            converged = True
            LAME.hold()
            break
        SAMPLER.end_interval()
        LAME.update()
    if not converged:
        top, bottom, rad = SAMPLER.mean(SAMPLER.top), SAMPLER.mean(SAMPLER.bot), SAMPLER.mean(SAMPLER.rad)
        raise StageFailed("%s: after %d steps: sa %.9g %.9g sr %.9g unbalanced %.9g (sigma3 %.9g)" % (
            C["markers"]["isotropic_failed"], P["iso_max_chunks"] * CONTROL, top, bottom, rad, unbalanced_estimate(),
            SIGMA3))
    SAMPLER.servo = False
    set_friction(P["friction"])  # compacted with the preparation friction; the test's from here on
    table.close()
    r, h = radius(), z_top() - z_bottom()
    ftop, fbot = platen_forces()
    area = math.pi * r * r
    say("%s sa %.9g %.9g sr %.9g unbalanced %.9g" % (
        C["markers"]["isotropic_done"], ftop / area, fbot / area, radial_force() / (2 * math.pi * r * h),
        unbalanced_estimate()))
    write_state(FILES["isotropic"])


def membrane_stage():
    """Seed 000 §3c-d: replace the rigid wall by the membrane, then let it settle while the
    symmetric platen servo holds sigma3; after every control interval the pressure update and
    the stop test of the LIGGGHTS deck (control.stop.membrane_done: platens' mean stress, the
    membrane's radial unbalance ratio, the grains' unbalanced force)."""
    say("%s membrane" % C["markers"]["stage"])
    MEMBRANE.install()
    # viscous drag on the membrane while it settles, removed before shear (membrane_setup.py):
    # LinearDragEngine applies F = -6 pi nu r v, so nu = b / (6 pi r)
    M = P["membrane"]
    drag = LinearDragEngine(ids=list(MEMBRANE.ids), nu=M["equilibration_drag"] / (6 * math.pi * 0.5 * M["diameter"]),
                            label="membrane_drag")
    engines = O.engines
    at = [i for i, engine in enumerate(engines) if isinstance(engine, NewtonIntegrator)][0]
    O.engines = engines[:at] + [drag] + engines[at:]  # forces are summed before the integrator
    SAMPLER.start_servo("symmetric")  # the drag resists an axial drift, which independent servos can sustain
    settled = False
    ratio = float("inf")
    previous = float("inf")  # the inner radius after the previous interval (the creep test)
    for chunk in schedule.stage_chunks(P["iso_max_chunks"], CONTROL):
        run_chunk(chunk)
        net, load = MEMBRANE.radial_balance(M["equilibration_drag"])
        ratio = membrane.membrane_unbalance(net, load)
        MEMBRANE.update()
        still = membrane.membrane_settled(net, load, M["equilibration_tolerance"],
                                          MEMBRANE.inner_radius - previous, M["creep_limit"])
        previous = MEMBRANE.inner_radius
        if stop.membrane_done(SAMPLER.mean(SAMPLER.top), SAMPLER.mean(SAMPLER.bot), SIGMA3, P["iso_tolerance"],
                              still, unbalanced_estimate, P["iso_max_unbalanced"]):
            settled = True
            break
        SAMPLER.end_interval()
    if not settled:
        say("%s membrane stage reached max_steps without equilibrium" % C["markers"]["warning"])
    SAMPLER.servo = False
    O.engines = [engine for engine in O.engines if engine.label != "membrane_drag"]
    say("%s unbalanced %.9g sr %.9g bonds %d of %d radius_free %.15g radius_ends %.15g" % (
        C["markers"]["membrane_done"], ratio, MEMBRANE.transmitted_pressure(), MEMBRANE.intact_bonds(),
        len(M["bonds"]), MEMBRANE.inner_radius + 0.5 * M["diameter"], MEMBRANE.end_radius()))
    MEMBRANE.hold_ends(M["end_rows"] == "clamped")


def shear():
    h0, r0 = z_top() - z_bottom(), radius()
    say("%s shear h0 %.15g R0 %.15g" % (C["markers"]["stage"], h0, r0))
    table = Table(FILES["table_shear"])
    forces = open(FILES["contact_forces"], "w")
    contacts = open(FILES["contacts"], "w")
    particles = open(FILES["particles"], "w")
    membrane_dump = open(FILES["membrane"], "w") if MEMBRANE.ids else None
    membrane_table = MembraneTable(FILES["table_membrane"]) if MEMBRANE.ids else None

    shear_start = O.iter

    def outputs(start=False):
        if start or schedule.due(O.iter, P["output_steps"]):
            BONDS.row()  # the bond table keeps the output interval (as LIGGGHTS' fix t_bonds)
        if start or schedule.row_due(O.iter, shear_start, P["output_steps"], P["early_output_steps"],
                                     P["early_chunks"], CONTROL):
            table.row()
            write_contacts(forces, full=False)
            if membrane_dump:
                write_membrane(membrane_dump)
                membrane_table.row()
        if start or schedule.due(O.iter, P["snapshot_steps"]):
            write_contacts(contacts, full=True)
            write_particles(particles)

    outputs(start=True)  # the reference row of the shear stage (eps_a = 0)
    # phases of constant platen velocity: loading, or the unloading half of an unload-reload cycle
    for v_top, v_bottom, chunks in schedule.shear_schedule(P["shear_phases"], P["strain_rate"], h0):
        set_platen_velocity(v_top, v_bottom)
        for _ in range(chunks):
            run_chunk(CONTROL)
            if BONDS.pairs:
                BONDS.check()
            outputs()
            if MEMBRANE.ids:
                MEMBRANE.update()
            else:
                LAME.update()
    for handle in (forces, contacts, particles, membrane_dump, membrane_table):
        if handle:
            handle.close()
    table.close()
    BONDS.close()
    say("%s steps %d" % (C["markers"]["done"], O.iter))


def main(path=PARAMS):
    setup(path)
    say("CTT_YADE %s (%s): %d grains, dt %.6g s" % (P["name"], P["spec_hash"], N, DT))
    if BONDS.pairs:
        BONDS.install()
    generation()
    if P["periodic"]:
        cell_shear(cell_isotropic())
        return
    isotropic()
    if P["membrane"]:
        membrane_stage()
    shear()


def run():
    """The entry point under yade -x: any Python error is surfaced like a solver ERROR line."""
    try:
        main()
    except StageFailed as exc:  # a controlled failure: its ERROR line, no traceback
        print(str(exc))
        sys.stdout.flush()
        os._exit(1)
    except Exception as exc:
        traceback.print_exc()
        sys.stderr.flush()
        print("ERROR: YADE script failed: %s: %s" % (type(exc).__name__, exc))
        sys.stdout.flush()
        os._exit(1)
    sys.stdout.flush()
    os._exit(0)


if __name__ == "__main__":
    run()
