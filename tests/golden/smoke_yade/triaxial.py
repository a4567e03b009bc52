# ctt smoke (8e076aef): conventional triaxial test for YADE, rendered by ctt -- re-render, do not edit.
# Run with: yade -n -x triaxial.py   (YADE's own Python; every number is read from params.json).
# Stages: generation -> servo-controlled isotropic compression -> strain-controlled shear.
# Outputs use the file formats of ctt's LIGGGHTS deck, so one parser reads both engines:
# table_isotropic.txt / table_shear.txt (raw forces and geometry), LAMMPS-style dumps, CTT_* markers.
import json
import math
import os
import sys
import traceback
import time

from yade import *  # noqa: F401,F403  (O, engines, utils are also builtins under `yade -x`)
from yade import utils

RAW_COLUMNS = "step z_top z_bottom wall_radius force_top force_bottom force_radial contact_ends force_sq_sum kinetic_energy"
PARTICLE_HEADER = "id type x y z radius vx vy vz fx fy fz omegax omegay omegaz"
CONTACT_HEADER = " ".join("c_pgs[%d]" % i for i in range(1, 19))
FORCE_HEADER = "c_pgs[10] c_pgs[11] c_pgs[12]"


def say(text):
    print(text)
    if text.startswith(("CTT_STAGE", "CTT_DONE")):  # wall clock at stage boundaries (bench/bench_membrane.py)
        print("CTT_CLOCK step %d wall %.6f" % (O.iter, time.time()))
    sys.stdout.flush()


# ---------------------------------------------------------------- scene
def setup():
    """Read the parameters and build the scene (module globals, used by the functions below)."""
    global P, DT, N, CONTROL, SAMPLE, SIGMA3, PANELS, FACTOR, THICK
    global MATS, BOTTOM, TOP, PANEL_IDS, NORMALS, SAMPLER, LAME, MEMBRANE
    P = json.load(open("params.json"))
    DT = P["timestep"]
    N = len(P["grains"])
    CONTROL = P["control_interval"]
    SAMPLE = P["sample_every"]
    SIGMA3 = P["sigma3"]
    PANELS = P["wall_panels"]
    FACTOR = P["equal_area_factor"]
    THICK = P["panel_thickness"]
    MATS, BOTTOM, TOP, PANEL_IDS, NORMALS = build()
    SAMPLER = Sampler()
    LAME = LameWall()
    MEMBRANE = MembraneBoundary()


def build():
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
    wall_mat = mats[-1]
    for x, y, z, r, cls in P["grains"]:
        O.bodies.append(utils.sphere((x, y, z), r, material=mats[cls]))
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
    if M:  # bonded membrane spheres (CohFrictPhys, no moments) and frictionless grain-membrane contacts
        sphere_geom = Ig2_Sphere_Sphere_ScGeom6D()
        ip2s += [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(), Ip2_FrictMat_FrictMat_FrictPhys()]
        laws += [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(), Law2_ScGeom_FrictPhys_CundallStrack()]
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb(), Bo1_Box_Aabb()], verletDist=P["verlet_distance"]),
        InteractionLoop([sphere_geom, Ig2_Wall_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()], ip2s, laws),
        NewtonIntegrator(damping=P["newton_damping"], label="newton"),
        PyRunner(iterPeriod=SAMPLE, command="SAMPLER.sample()", label="sampler"),
    ]
    O.dt = DT
    return mats, bottom, top, panels, normals



def set_friction(pairs):
    """New contacts via the MatchMaker; existing contacts updated in place."""
    ip2.frictAngle = MatchMaker(matches=[(int(i), int(j), float(phi)) for i, j, phi in pairs])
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


class Sampler(object):
    """Forces sampled every SAMPLE steps; window means over the last control interval."""

    def __init__(self):
        self.window = max(1, CONTROL // SAMPLE)
        self.top, self.bot, self.rad = [], [], []
        self.servo = False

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
        if self.servo == "symmetric":  # both platens by the mean error: no axial drift (membrane stage)
            v = clamp(P["platen_gain"] * (0.5 * (self.mean(self.top) + self.mean(self.bot)) - SIGMA3),
                      P["max_wall_speed"])
            set_platen_velocity(v, -v)
        elif self.servo:
            set_platen_velocity(clamp(P["platen_gain"] * (self.mean(self.top) - SIGMA3), P["max_wall_speed"]),
                                -clamp(P["platen_gain"] * (self.mean(self.bot) - SIGMA3), P["max_wall_speed"]))

    @staticmethod
    def mean(values):
        return sum(values) / len(values) if values else 0.0



def clamp(value, cap):
    return max(-cap, min(cap, value))


def set_platen_velocity(v_top, v_bottom):
    O.bodies[TOP].state.vel = Vector3(0, 0, v_top)
    O.bodies[BOTTOM].state.vel = Vector3(0, 0, v_bottom)
    if MEMBRANE.ids:  # the end rows follow the platens axially, with no lateral displacement
        for body, end in zip(MEMBRANE.ids, P["membrane"]["end"]):
            if end:
                O.bodies[body].state.vel = Vector3(0, 0, v_top if end > 0 else v_bottom)


class LameWall(object):
    """The Lamé rule of ctt's plan: dR = clamp(lame_step (perr + lame_integral sum perr), max_wall_step)
    per control interval, applied as a constant radial panel speed over the next interval."""

    def __init__(self):
        self.error_sum = 0.0

    def update(self):
        error = SAMPLER.mean(SAMPLER.rad) - SIGMA3
        self.error_sum += error
        step = clamp(P["lame_step"] * (error + P["lame_integral"] * self.error_sum), P["max_wall_step"])
        speed = step / FACTOR / (CONTROL * DT)
        for body, n in zip(PANEL_IDS, NORMALS):
            O.bodies[body].state.vel = Vector3(speed * n[0], speed * n[1], 0)



class MembraneBoundary(object):
    """The flexible membrane of seed 000 §3: bonded spheres replacing the rigid wall after the
    isotropic stage, loaded by the cell pressure over the triangles of the current surface,
    F_i = -sigma3 sum_j n_j A_j / 3 (seed 000 Eq. 1 with the 1/3; updated every control interval,
    held as permanent forces)."""

    def __init__(self):
        self.ids = []
        self.id_set = set()
        self.triangles = None
        self.pressure_force_free = 0.0
        self.inner_radius = 0.0  # refreshed by update(), once per control interval
        self.top_row, self.bottom_row = [], []

    def install(self):
        import numpy as np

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
            if end:
                body.state.blockedDOFs = "xyzXYZ"
            self.ids.append(O.bodies.append(body))
        self.id_set = set(self.ids)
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
        with open("membrane_installed.dump", "w") as handle:  # as installed, before any step
            write_membrane(handle)
        O.step()  # lets the force container grow to the new bodies before permanent forces are set
        self.update()
        run_chunk(CONTROL - 1)  # back on the control-interval grid (outputs fall on multiples of it)
        self.update()
        say("CTT_MEMBRANE_INSTALLED R %.15g z_bottom %.15g z_top %.15g spheres %d bonds %d" % (
            centre_radius - 0.5 * d, zb, zt, len(self.ids), len(M["bonds"])))

    def positions(self):
        import numpy as np

        return np.array([tuple(O.bodies[i].state.pos) for i in self.ids])

    def update(self):
        """Pressure forces from the current inner surface; also refreshes inner_radius (the
        sampler reads it every few steps, so the positions are not gathered there)."""
        import numpy as np

        # the cell pressure acts on the membrane's inner surface (where it meets the grains):
        # the triangles of the centres moved inward by d/2, so the grains feel sigma3 itself
        centres = self.positions()
        rho = np.hypot(centres[:, 0], centres[:, 1])[:, None]
        self.inner_radius = float(rho.mean()) - 0.5 * P["membrane"]["diameter"]
        pos = centres.copy()
        pos[:, :2] -= 0.5 * P["membrane"]["diameter"] * centres[:, :2] / rho
        t = self.triangles
        doubled_area_normals = np.cross(pos[t[:, 1]] - pos[t[:, 0]], pos[t[:, 2]] - pos[t[:, 0]])
        nodal = np.zeros_like(pos)
        for k in range(3):
            np.add.at(nodal, t[:, k], doubled_area_normals)
        nodal *= -SIGMA3 / 6.0  # (2 A n) / 2 per triangle, a third to each vertex, inward
        free = np.array(P["membrane"]["end"]) == 0
        radial = -(nodal[:, 0] * centres[:, 0] + nodal[:, 1] * centres[:, 1]) / rho[:, 0]  # along the unit radius
        self.pressure_force_free = float(radial[free].sum())  # inward radial load on the free rows
        for body, f in zip(self.ids, nodal):
            O.forces.setPermF(body, Vector3(float(f[0]), float(f[1]), float(f[2])))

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


# ---------------------------------------------------------------- outputs
class Table(object):
    def __init__(self, path):
        self.handle = open(path, "w", buffering=1)
        self.handle.write(RAW_COLUMNS + "\n")

    def row(self):
        ftop, fbot = platen_forces()
        values = [O.iter, z_top(), z_bottom(), radius(), ftop, fbot, radial_force(), 2 * grain_contacts(),
                  force_sq_sum(), kinetic_energy()]
        self.handle.write("%d " % values[0] + " ".join("%.15g" % v for v in values[1:]) + "\n")

    def close(self):
        self.handle.close()


def dump_header(handle, count, columns, local=False):
    box = P["box"]
    handle.write("ITEM: TIMESTEP\n%d\nITEM: NUMBER OF %s\n%d\nITEM: BOX BOUNDS ff ff ff\n" %
                 (O.iter, "ENTRIES" if local else "ATOMS", count))
    handle.write("%.9g %.9g\n%.9g %.9g\n%.9g %.9g\n" % tuple(box))
    handle.write("ITEM: %s %s\n" % ("ENTRIES" if local else "ATOMS", columns))


def write_particles(handle, columns="full"):
    lines = []
    for i in range(N):
        b = O.bodies[i]
        s = b.state
        cls = b.material.id + 1
        if columns == "full":
            f = O.forces.f(i)
            values = (s.pos[0], s.pos[1], s.pos[2], b.shape.radius, s.vel[0], s.vel[1], s.vel[2], f[0], f[1], f[2],
                      s.angVel[0], s.angVel[1], s.angVel[2])
        else:
            values = (s.pos[0], s.pos[1], s.pos[2], b.shape.radius)
        lines.append("%d %d " % (i + 1, cls) + " ".join("%.9g" % v for v in values))
    dump_header(handle, N, PARTICLE_HEADER if columns == "full" else "id type x y z radius")
    handle.write("\n".join(lines) + "\n")
    handle.flush()


def write_membrane(handle):
    """Membrane sphere centres (ids after the grains' ids, type = grain types + 2)."""
    lines = []
    kind = len(P["materials"]) + 1
    for k, body in enumerate(MEMBRANE.ids):
        s = O.bodies[body].state
        lines.append("%d %d %.12g %.12g %.12g %.9g" % (k + 1, kind, s.pos[0], s.pos[1], s.pos[2],
                                                     0.5 * P["membrane"]["diameter"]))
    dump_header(handle, len(lines), "id type x y z radius")
    handle.write("\n".join(lines) + "\n")
    handle.flush()


def write_state(path):
    with open(path, "w") as handle:
        write_particles(handle, columns="positions")


def grain_interactions():
    return [i for i in O.interactions if i.isReal and i.id1 < N and i.id2 < N]


def write_contacts(handle, full):
    """Grain-grain contacts; the force is the one on the first grain, as in LIGGGHTS' pair/gran/local."""
    lines = []
    for inter in grain_interactions():
        fn, fs = inter.phys.normalForce, inter.phys.shearForce
        f = -(fn + fs)
        if full:
            p1, p2 = O.bodies[inter.id1].state.pos, O.bodies[inter.id2].state.pos
            values = (p1[0], p1[1], p1[2], p2[0], p2[1], p2[2])
            text = " ".join("%.9g" % v for v in values) + " %d %d 0 " % (inter.id1 + 1, inter.id2 + 1)
            text += " ".join("%.9g" % v for v in (f[0], f[1], f[2], -fn[0], -fn[1], -fn[2], -fs[0], -fs[1], -fs[2]))
        else:
            text = "%.9g %.9g %.9g" % (f[0], f[1], f[2])
        lines.append(text)
    dump_header(handle, len(lines), CONTACT_HEADER if full else FORCE_HEADER, local=True)
    if lines:
        handle.write("\n".join(lines) + "\n")
    handle.flush()


def run_chunk(steps):
    """Advance by ``steps`` iterations in this thread (O.run(n, True) costs ~40 ms a call here)."""
    step = O.step
    for _ in range(int(steps)):
        step()


# ---------------------------------------------------------------- stages
def generation():
    say("CTT_STAGE generation")
    set_friction(P["friction_prep"])
    calls, steps = P["growth_calls"], P["growth_steps"]
    if calls:
        scale = P["initial_scale"]
        done = 0
        for k in range(calls):
            chunk = (steps * (k + 1)) // calls - done
            run_chunk(chunk)
            done += chunk
            target = P["initial_scale"] + (1 - P["initial_scale"]) * (k + 1) / calls
            utils.growParticles(target / scale, updateMass=True, dynamicOnly=True)
            scale = target
    if P["gravity"]:
        newton.gravity = Vector3(0, 0, -9.81)
    run_chunk(P["settle_steps"])
    newton.gravity = Vector3(0, 0, 0)
    if P["approach_steps"]:
        # the top platen comes down onto the deposit: to the highest centre plus approach_clearance
        top_centre = max(O.bodies[i].state.pos[2] for i in range(N))
        gap = z_top() - top_centre - P["approach_clearance"]
        set_platen_velocity(-gap / (P["approach_steps"] * DT), 0.0)
        run_chunk(P["approach_steps"])
        set_platen_velocity(0.0, 0.0)
    write_state("generated.dump")


def unbalanced_estimate():
    """Stopping estimate of seed 002 Eq. 7 (same formula as the LIGGGHTS deck)."""
    r, h = radius(), z_top() - z_bottom()
    area = math.pi * r * r
    ftop, fbot = platen_forces()
    p = (0.5 * (ftop + fbot) / area + 2 * radial_force() / (2 * math.pi * r * h)) / 3.0
    return math.sqrt(force_sq_sum() / N) * (grain_contacts() + 0.5) * P["d_mean"] / (3.0 * p * area * h + 1e-300)


def isotropic():
    say("CTT_STAGE isotropic")
    set_friction(P["friction"])
    table = Table("table_isotropic.txt")
    SAMPLER.servo = True
    tol = P["iso_tolerance"]
    converged = False
    for _ in range(P["iso_max_chunks"]):
        run_chunk(CONTROL)
        if O.iter % P["output_steps"] == 0:
            table.row()
        stresses = (SAMPLER.mean(SAMPLER.top), SAMPLER.mean(SAMPLER.bot), SAMPLER.mean(SAMPLER.rad))
        close = all(abs(s / SIGMA3 - 1.0) < tol for s in stresses)
        LAME.update()
        if close and unbalanced_estimate() < P["iso_max_unbalanced"]:
            converged = True
            break
    if not converged:
        say("CTT_WARNING isotropic stage reached max_steps without converging")
    SAMPLER.servo = False
    table.close()
    r, h = radius(), z_top() - z_bottom()
    ftop, fbot = platen_forces()
    area = math.pi * r * r
    say("CTT_ISOTROPIC_DONE sa %.9g %.9g sr %.9g unbalanced %.9g" % (
        ftop / area, fbot / area, radial_force() / (2 * math.pi * r * h), unbalanced_estimate()))
    write_state("isotropic.dump")


def membrane_stage():
    """Seed 000 §3c-d: replace the rigid wall by the membrane, then let the radial stress on the
    grains converge to the cell pressure while the platen servo holds sigma3."""
    say("CTT_STAGE membrane")
    MEMBRANE.install()
    # viscous drag on the free membrane while it settles, removed before shear (membrane_setup.py):
    # LinearDragEngine applies F = -6 pi nu r v, so nu = b / (6 pi r)
    M = P["membrane"]
    free = [body for body, end in zip(MEMBRANE.ids, M["end"]) if not end]
    drag = LinearDragEngine(ids=free, nu=M["equilibration_drag"] / (6 * math.pi * 0.5 * M["diameter"]),
                            label="membrane_drag")
    engines = O.engines
    at = [i for i, engine in enumerate(engines) if isinstance(engine, NewtonIntegrator)][0]
    O.engines = engines[:at] + [drag] + engines[at:]  # forces are summed before the integrator
    SAMPLER.servo = "symmetric"  # the drag resists an axial drift, which independent servos can sustain
    tol = P["membrane"]["equilibration_tolerance"]
    settled = False
    for _ in range(P["iso_max_chunks"]):
        run_chunk(CONTROL)
        MEMBRANE.update()
        sigma_r = MEMBRANE.transmitted_pressure()
        platens = (SAMPLER.mean(SAMPLER.top), SAMPLER.mean(SAMPLER.bot))
        # the symmetric servo holds the platens' mean stress; the two differ by what the end rows carry
        if abs(sigma_r / SIGMA3 - 1) < tol and abs(0.5 * sum(platens) / SIGMA3 - 1) < P["iso_tolerance"]:
            settled = True
            break
    if not settled:
        say("CTT_WARNING membrane stage reached max_steps without the radial stress converging")
    SAMPLER.servo = False
    O.engines = [engine for engine in O.engines if engine.label != "membrane_drag"]
    say("CTT_MEMBRANE_DONE sr %.9g bonds %d of %d" % (sigma_r, MEMBRANE.intact_bonds(), len(P["membrane"]["bonds"])))


def shear():
    h0, r0 = z_top() - z_bottom(), radius()
    say("CTT_STAGE shear h0 %.15g R0 %.15g" % (h0, r0))
    rate = P["strain_rate"]
    table = Table("table_shear.txt")
    forces = open("contact_forces.dump", "w")
    contacts = open("contacts.dump", "w")
    particles = open("particles.dump", "w")
    membrane = open("membrane.dump", "w") if MEMBRANE.ids else None
    membrane_table = open("table_membrane.txt", "w", buffering=1) if MEMBRANE.ids else None
    if membrane_table:
        membrane_table.write("step axial_force grain_force_top_row grain_force_bottom_row radial_force "
                             "transmitted_pressure intact_bonds\n")

    def outputs(start=False):
        if start or O.iter % P["output_steps"] == 0:
            table.row()
            write_contacts(forces, full=False)
            if membrane:
                write_membrane(membrane)
                membrane_table.write("%d %.15g %.15g %.15g %.15g %.15g %d\n" % (
                    (O.iter,) + MEMBRANE.end_row_forces() + (radial_force(), MEMBRANE.transmitted_pressure(),
                                                             MEMBRANE.intact_bonds())))
        if start or O.iter % P["snapshot_steps"] == 0:
            write_contacts(contacts, full=True)
            write_particles(particles)

    outputs(start=True)  # the reference row of the shear stage (eps_a = 0)
    for phase in P["shear_phases"]:  # loading (+1), or the unloading half of an unload-reload cycle (-1)
        v = phase["direction"] * 0.5 * rate * h0
        set_platen_velocity(-v, v)
        for _ in range(phase["chunks"]):
            run_chunk(CONTROL)
            outputs()
            if MEMBRANE.ids:
                MEMBRANE.update()
            else:
                LAME.update()
    for handle in (forces, contacts, particles, membrane, membrane_table):
        if handle:
            handle.close()
    table.close()
    say("CTT_DONE steps %d" % O.iter)


def main():
    setup()
    say("CTT_YADE %s (%s): %d grains, dt %.6g s" % (P["name"], P["spec_hash"], N, DT))
    generation()
    isotropic()
    if P["membrane"]:
        membrane_stage()
    shear()


try:
    main()
except Exception as exc:  # surface any Python error exactly like a solver ERROR line
    traceback.print_exc()
    sys.stderr.flush()
    say("ERROR: YADE script failed: %s: %s" % (type(exc).__name__, exc))
    os._exit(1)
sys.stdout.flush()
os._exit(0)
