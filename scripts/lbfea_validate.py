"""Shared code of scripts/validate and scripts/plot-*: the paper-size validation studies of
MacMeccan et al. (J. Fluid Mech. 618, 2009) sections 3.1-3.5 run through `lbfea run`.

What lives here:
  - no reference formulas: every reference (reference, reference_low / reference_high for settling,
    reference_meaning, relative_error, within_bracket) is read from the run's summary.json, where the
    solid writes it under metrics.solid (solid_fea/app/coupled_run.cpp; docs/formulas.md lists them),
  - how one study point becomes one `lbfea run CASE --set ...` and its record (value, reference,
    relative error or bracket, wall seconds, status, message),
  - reading a validate folder (points.json) or a single run folder, and particles.csv,
  - writing the CSV and Markdown tables.

Everything is in lattice units (dx = dt = 1, rho_f = 1): the kinematic viscosity is
nu = (tau - 1/2) / 3 and the dynamic viscosity mu = rho_f nu = nu. Only numpy is needed here;
matplotlib is imported by the plot scripts.
"""

import csv
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
CASES = REPO / "cases"
CASE_NAMES = ("capsule_shear", "inflated_sphere", "settling_sphere", "sphere_stresslet",
              "cubic_array_viscosity", "rbc_wheel_shear")

TAU = 1.0                    # every study runs at the case files' tau = 1
NU = (TAU - 0.5) / 3.0       # lattice kinematic viscosity (docs/formulas.md, Conventions)
MU = NU                      # rho_f = 1
CS2 = 1.0 / 3.0              # lattice sound speed squared


class ValidateError(Exception):
    """The script's own failure (bad option, missing executable): exit status 2."""


# ---------------------------------------------------------------------------------------------
# Study points

def fmt(x):
    """Compact, stable text for a parameter value (also used in point names and --set)."""
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return str(int(x)) if x == int(x) and abs(x) < 1e6 else "%.6g" % x
    if isinstance(x, (list, tuple)):
        return "[" + ",".join(fmt(v) for v in x) + "]"
    return str(x)


def round_steps(n, to=100):
    return int(math.ceil(n / to) * to)


class Point:
    """One `lbfea run`: the case, its --set overrides, the parameters the tables show, and the
    studies (tags) it belongs to; a point shared by several studies runs once."""

    def __init__(self, case, name, params, sets, studies):
        self.case = case
        self.name = name
        self.params = dict(params)
        self.sets = dict(sets)
        self.studies = list(studies)

    def set_args(self):
        """--set arguments in TOML syntax, reals to 12 digits (names and tables use fmt)."""
        def toml(v):
            if isinstance(v, str):
                return '"%s"' % v
            if isinstance(v, (list, tuple)):
                return "[" + ",".join(toml(x) for x in v) + "]"
            if isinstance(v, float):
                return "%.12g" % v
            return fmt(v)
        out = []
        for k, v in self.sets.items():
            out += ["--set", "%s=%s" % (k, toml(v))]
        return out


def add_point(points, p):
    """Adds p to the ordered dict `points` or merges its study tags into the same run."""
    key = (p.case, p.name)
    if key in points:
        q = points[key]
        if q.sets != p.sets:
            raise ValidateError("internal: point %s/%s defined twice with different settings" % key)
        for s in p.studies:
            if s not in q.studies:
                q.studies.append(s)
    else:
        points[key] = p




def capsule_point(d, ca, l_fea=2.0, ny_radii=6.0, spreading="linear", sigma_f=None, studies=(),
                  u_wall=0.02, shear_strain=8.0):
    """Capsule in simple shear between walls at +-u_wall (|u_wall| <= 0.02 keeps Mach <= 0.035), gap
    ny = ny_radii a; periodic x and z with nx = nz = 6 a whatever the gap, so the gap study changes
    only the walls. Steps give gammadot t >= shear_strain (8: steady D and inclination by about 4)."""
    a = d / 2.0
    nx = nz = int(round(6.0 * a))
    ny = int(round(ny_radii * a))
    gdot = 2.0 * u_wall / ny
    steps = round_steps(shear_strain / gdot)
    params = {"D": d, "l_fea": l_fea, "Ca": ca, "ny_over_a": ny_radii, "spreading": spreading,
              "sigma_f": sigma_f if spreading == "gaussian" else "", "box": "%dx%dx%d" % (nx, ny, nz),
              "u_wall": u_wall, "shear_rate": gdot, "Re_p": gdot * a * a / NU, "steps": steps}
    sets = {"run.steps": steps, "output.interval": 0, "fluid.tau": TAU, "fluid.nx": nx, "fluid.ny": ny,
            "fluid.nz": nz, "fluid.y_low_velocity": [-u_wall, 0.0, 0.0], "fluid.y_high_velocity": [u_wall, 0.0, 0.0],
            "solid.capillary_number": ca, "solid.spreading": spreading, "solid.type.radius": a,
            "solid.type.l_fea": l_fea, "solid.particle.position": [nx / 2.0, ny / 2.0, nz / 2.0]}
    if spreading == "gaussian":
        sets["solid.sigma_f"] = sigma_f
    if ca > 0.2:
        # Paper fig. 6 runs the linear model to Ca 0.25, where the body-frame displacement exceeds the
        # default stop of half the radius (D ~ 0.4); the point allows the full radius and says so.
        sets["solid.max_deformation"] = 1.0
        params["max_deformation"] = 1.0
    name = "D%s_l%s_Ca%s_ny%sa_%s" % (fmt(d), fmt(l_fea), fmt(ca), fmt(ny_radii), spreading)
    if spreading == "gaussian":
        name += "%s" % fmt(sigma_f)
    return Point("capsule_shear", name, params, sets, studies)


def settling_point(l, d_over_l, studies=(), re=0.2, rho_s=1.5, l_fea=2.0, viscous_times=2.0, nz_over_l=4):
    """Rigid sphere (rho_s = 1.5) settling on the axis of a square channel of side l, walls on x and
    y, periodic z of length nz_over_l * l. Gravity gives the Reynolds number re = U0 D / nu of the
    unbounded Stokes speed U0; the fluid carries the body force that holds up the sphere's net
    weight, (rho_s - 1) V g / V_fluid, V = 4/3 pi a^3 (the mesh is volume-fitted), so the net flow
    through the periodic channel stays zero. Steps: viscous_times * l^2 / nu."""
    d = d_over_l * l
    a = d / 2.0
    nz = int(nz_over_l * l)
    u0 = re * NU / d
    g = 9.0 * MU * u0 / (2.0 * (rho_s - 1.0) * a * a)
    vol = 4.0 / 3.0 * math.pi * a**3
    v_fluid = l * l * nz - vol
    body = (rho_s - 1.0) * vol * g / v_fluid
    steps = round_steps(viscous_times * l * l / NU)
    params = {"L": l, "D_over_L": d_over_l, "D": d, "l_fea": l_fea, "box": "%dx%dx%d" % (l, l, nz),
              "gravity": g, "U0": u0, "Re": re, "body_force": body, "steps": steps}
    sets = {"run.steps": steps, "output.interval": 0, "fluid.tau": TAU, "fluid.nx": l, "fluid.ny": l,
            "fluid.nz": nz, "fluid.body_force": [0.0, 0.0, body], "solid.gravity": [0.0, 0.0, -g],
            "solid.type.radius": a, "solid.type.rho": rho_s, "solid.type.l_fea": l_fea,
            # start high in the periodic channel: it sinks about 0.5 nz at most in these runs
            "solid.particle.position": [l / 2.0, l / 2.0, 0.75 * nz]}
    name = "L%d_DL%s" % (l, fmt(d_over_l)) + ("" if l_fea == 2.0 else "_l%s" % fmt(l_fea))
    return Point("settling_sphere", name, params, sets, studies)


def stresslet_point(d, l_over_d, studies=(), full=False, re_p=0.075, l_fea=2.0, unbounded=False):
    """Freely rotating rigid sphere between walls a gap L = l_over_d * D apart, periodic x and z.
    Lateral period nx = nz = max(3 D, min(L, 4 D)) (--full: max(3 D, L), the cubic box): between
    walls a force dipole's disturbance decays exponentially sideways over about L/pi, and an image
    3 D or 4 D away changes S12 by the order of its (D/s)^3 = 4 % or 1.6 % share before that
    screening, so the walls, not the images, set fig. 10's trend; the cap saves 2.2x at L/D = 6.
    unbounded: Lees-Edwards y faces instead of walls (paper 2.6) and a cubic box L^3, the periodic
    array of fig. 10's unbounded curve (no screening: every image counts).
    The shear rate keeps the particle Reynolds number gammadot a^2 / nu at re_p (0.075, the case
    file's; inertia raises S12 by about Re^1.5) with |u_wall| <= 0.02. Steps: the longer of
    0.3125 L^2/nu (the case file's 3000 at L = 40) and 3 D^2/nu (unbounded 5 D^2/nu: in 3 D^2/nu
    the L/D = 2 cube still drifts 2.4 % over its averaging window)."""
    ly = int(round(l_over_d * d))
    side = ly if unbounded else (max(3 * d, ly) if full else max(3 * d, min(ly, 4 * d)))
    nx = nz = int(round(side))
    a = d / 2.0
    gdot = re_p * NU / (a * a)
    u_wall = min(0.02, 0.5 * gdot * ly)
    gdot = 2.0 * u_wall / ly
    steps = round_steps(max(0.3125 * ly * ly, (5.0 if unbounded else 3.0) * d * d) / NU)
    params = {"D": d, "L_over_D": l_over_d, "l_fea": l_fea, "box": "%dx%dx%d" % (nx, ly, nz), "u_wall": u_wall,
              "shear_rate": gdot, "Re_p": gdot * a * a / NU, "steps": steps,
              "boundary": "lees_edwards" if unbounded else "walls"}
    sets = {"run.steps": steps, "output.interval": 0, "fluid.tau": TAU, "fluid.nx": nx, "fluid.ny": ly,
            "fluid.nz": nz, "fluid.y_low_velocity": [-u_wall, 0.0, 0.0], "fluid.y_high_velocity": [u_wall, 0.0, 0.0],
            "solid.type.radius": a, "solid.type.l_fea": l_fea, "solid.particle.position": [nx / 2.0, ly / 2.0, nz / 2.0]}
    if unbounded:
        sets.update({"fluid.y_low": "lees_edwards", "fluid.y_high": "lees_edwards", "fluid.shear_rate": gdot,
                     "fluid.initial": "shear", "fluid.y_low_velocity": [0.0, 0.0, 0.0],
                     "fluid.y_high_velocity": [0.0, 0.0, 0.0]})
    name = ("LE_" if unbounded else "") + "D%s_LD%s" % (fmt(d), fmt(l_over_d))
    return Point("sphere_stresslet", name, params, sets, studies)


def inflation_point(box, l_fea, studies=(), r=10.0):
    """Thin shell (R = 10, E = 50, nu = 0.3, t = 0.2, rho = 15) inflated by interior density 1.01
    in a periodic box^3. Steps box^2 (at least 2000): the pressure waves the step change sends
    round the box decay at nu k^2, k = 2 pi / box, so box^2 steps are 6.6 e-folds (64^3 is steady
    to 1e-4 by 3000 steps)."""
    steps = round_steps(max(2000.0, box * box))
    params = {"box": box, "l_fea": l_fea, "R": r, "steps": steps}
    sets = {"run.steps": steps, "output.interval": 0, "fluid.tau": TAU, "fluid.nx": box, "fluid.ny": box,
            "fluid.nz": box, "solid.type.radius": r, "solid.type.l_fea": l_fea,
            "solid.particle.position": [box / 2.0, box / 2.0, box / 2.0]}
    name = "N%d_l%s" % (box, fmt(l_fea))
    return Point("inflated_sphere", name, params, sets, studies)


def cubic_point(phi, cell=20, studies=(), offset=0.0, contact=None, re_p=0.11):
    """The held simple-cubic array (Fig. 11): 2 x 2 x 2 sub-cells of side `cell` between held
    Lees-Edwards faces, one rigid sphere of radius a = cell (3 phi / 4 pi)^(1/3) at each sub-cell's
    centre, all centres moved by `offset` (the sub-lattice position). The near-contact model is on
    where the gap cell - 2 a falls below 1.2 spacings (phi >= 0.45 at cell 20), as the paper's 47 %
    point needs (gap 0.7); `contact` forces it. The shear rate keeps gammadot a^2 / nu at re_p
    (the case file's 0.11 at phi = 0.3; the largest speed, gammadot L / 2, stays below 0.006).
    Steps: mu_r is within 2.5e-8 of its final value by 0.4 cell^2 / nu (1000 steps at cell 20,
    measured over 4000), so max(1000, 0.5 cell^2 / nu) with the last third averaged."""
    a = cell * (3.0 * phi / (4.0 * math.pi)) ** (1.0 / 3.0)
    box = 2 * cell
    gdot = re_p * NU / (a * a)
    steps = round_steps(max(1000.0, 0.5 * cell * cell / NU))
    if contact is None:
        contact = cell - 2.0 * a < 1.2
    params = {"phi": phi, "cell": cell, "a": a, "gap": cell - 2.0 * a, "offset": offset, "contact": contact,
              "box": "%dx%dx%d" % (box, box, box), "shear_rate": gdot, "Re_p": re_p, "steps": steps}
    sets = {"run.steps": steps, "output.interval": 0, "fluid.tau": TAU, "fluid.nx": box, "fluid.ny": box,
            "fluid.nz": box, "fluid.shear_rate": gdot, "solid.average_steps": steps // 3,
            "solid.type.radius": a, "contact.enabled": bool(contact)}
    centres = [[cell * (0.5 + i) + offset, cell * (0.5 + j) + offset, cell * (0.5 + k) + offset]
               for k in (0, 1) for j in (0, 1) for i in (0, 1)]
    for n, c in enumerate(centres):
        sets["solid.particle[%d].position" % n] = c
    name = "phi%s_cell%d" % (fmt(phi), cell) + ("_off%s" % fmt(offset) if offset else "") + \
        ("_contact" if contact else "")
    return Point("cubic_array_viscosity", name, params, sets, studies)


# The paper's red cell (3.6): bending stiffness over G_s a^2, 2.2e-12 dyn cm / (5.7e-3 dyn/cm
# (3.9 um)^2), and the interior over the suspending viscosity, 6 cP / 0.707 cP (Fig. 12's fluids).
RBC_BENDING_OVER_GA2 = 2.2e-12 / (5.7e-3 * (3.9e-4) ** 2)
RBC_VISCOSITY_RATIO = 6.0 / 0.707


def even(x):
    """The even integer nearest x: a box of even sides puts a centred cell's mid-plane on a lattice
    plane (at D = 16 the cell centred between planes, 43 x 64 x 27 with z = 13.5 and two nodes in
    its 1.66 thin dimple, stopped at step 3027 with 'deformation too large' at Ca_G 0.1; on a plane,
    40 x 64 x 24, it ran)."""
    return 2 * int(round(x / 2.0))


def deformation_index(d):
    """DI (3.5) per row of particles.csv's columns (read_particles): (D1 - D2) / (D1 + D2)."""
    return (d["profile_D1"] - d["profile_D2"]) / (d["profile_D1"] + d["profile_D2"])


def rbc_cell(d, ca, tau, gdot, steps, position):
    """The --set keys of the cell both figure-12 studies place: an Evans-Fung cell of diameter d
    (l_FEA = 2, the case's) at `position`, haemoglobin inside at RBC_VISCOSITY_RATIO times the
    suspending viscosity, Ca_G = mu gammadot a / G_s setting G_s at the shear rate gdot, E_B =
    RBC_BENDING_OVER_GA2 G_s a^2; the run's steps, the last quarter averaged. rho stays the case's
    10: at 3 the membrane's coupling with the thin fluid layer in the dimple grows unstable within
    200 steps (D = 16, Ca_G 0.1, even without the contrast), at 10 and 30 it does not."""
    a = d / 2.0
    nu = (tau - 0.5) / 3.0
    gs = nu * gdot * a / ca
    return gs, {"run.steps": steps, "output.interval": 0, "fluid.tau": tau,
                "fluid.interior_tau": 0.5 + RBC_VISCOSITY_RATIO * (tau - 0.5),
                "solid.average_steps": steps // 4, "solid.type.diameter": float(d),
                "solid.type.membrane_shear_modulus": gs,
                "solid.type.bending_stiffness": RBC_BENDING_OVER_GA2 * gs * a * a,
                "solid.particle.position": position}


def rbc_point(d, ca, studies=(), re_p=0.1, tau=0.75, shear_strain=4.0, walls_over_d=4.0):
    """Fig. 12(b): the cell (rbc_cell) in the wheel orientation (axis along z) centred between
    moving walls walls_over_d diameters apart (four), periodic x and z of 8/3 d and 5/3 d; at the
    case's tau = 0.75 the interior is at tau 2.62. gammadot a^2 / nu = re_p fixes the shear rate.
    Steps: gammadot t = shear_strain, the last quarter averaged. DI swings with half a turn of the
    spinning cell (period about 7 in gammadot t, docs/validation/rbc_wheel.md), so the window
    reads one phase of it."""
    a = d / 2.0
    nu = (tau - 0.5) / 3.0
    nx, ny, nz = even(8.0 * d / 3.0), even(walls_over_d * d), even(5.0 * d / 3.0)
    gdot = re_p * nu / (a * a)
    u_wall = 0.5 * gdot * ny
    steps = round_steps(shear_strain / gdot)
    gs, sets = rbc_cell(d, ca, tau, gdot, steps, [nx / 2.0, ny / 2.0, nz / 2.0])
    params = {"D": d, "Ca": ca, "box": "%dx%dx%d" % (nx, ny, nz), "walls_over_D": walls_over_d, "tau": tau,
              "shear_rate": gdot, "Re_p": re_p, "G_s": gs, "steps": steps}
    sets.update({"fluid.nx": nx, "fluid.ny": ny, "fluid.nz": nz, "fluid.y_low_velocity": [-u_wall, 0.0, 0.0],
                 "fluid.y_high_velocity": [u_wall, 0.0, 0.0]})
    name = "D%s_Ca%s" % (fmt(d), fmt(ca))
    return Point("rbc_wheel_shear", name, params, sets, studies)


def rbc_chamber_point(d, ca, studies=(), re_p=0.1, tau=0.75, shear_strain=3.0, lateral=(3.0, 2.0)):
    """Fig. 12(a): the same cell in the flow chamber, a channel 45 um high (45 / 7.8 D) driven by
    a body force G along x, the cell at a quarter of the height, where the shear rate of the
    undisturbed profile, G h / (4 mu), is the mean wall stress of (3.7) over mu. The paper's periodic
    length and width are 90 and 45 um (11.5 D and 5.8 D); lateral = (3, 2) D is ours, to afford
    the points (the paper found three times its size changed nothing: the full size is run once).
    gammadot a^2 / nu = re_p at the cell sets G."""
    a = d / 2.0
    mu = (tau - 0.5) / 3.0  # rho = 1
    ny = 4 * int(round(45.0 / 7.8 * d / 4.0))  # the cell at ny / 4 on a lattice plane
    nx, nz = even(lateral[0] * d), even(lateral[1] * d)
    gdot = re_p * mu / (a * a)
    g = 4.0 * mu * gdot / ny
    steps = round_steps(shear_strain / gdot)
    gs, sets = rbc_cell(d, ca, tau, gdot, steps, [nx / 2.0, ny / 4.0, nz / 2.0])
    params = {"D": d, "Ca": ca, "box": "%dx%dx%d" % (nx, ny, nz), "flow": "chamber", "tau": tau,
              "shear_rate": gdot, "Re_p": re_p, "G_s": gs, "body_force": g, "steps": steps}
    sets.update({"fluid.nx": nx, "fluid.ny": ny, "fluid.nz": nz, "fluid.y_low": "wall", "fluid.y_high": "wall",
                 "fluid.y_low_velocity": [0.0, 0.0, 0.0], "fluid.y_high_velocity": [0.0, 0.0, 0.0],
                 "fluid.body_force": [g, 0.0, 0.0], "fluid.initial": "poiseuille"})
    name = "chamber_D%s_Ca%s" % (fmt(d), fmt(ca)) + ("" if lateral == (3.0, 2.0) else "_paper_box")
    return Point("rbc_wheel_shear", name, params, sets, studies)


def study_points(cases, quick=False, full=False):
    """The ordered study points of the chosen cases (see scripts/validate --help for what each is)."""
    pts = {}
    if "capsule_shear" in cases:
        if quick:
            for ca in (0.05, 0.1):
                add_point(pts, capsule_point(12, ca, studies=["Ca"]))
            add_point(pts, capsule_point(12, 0.05, studies=["gap", "sigma_f", "D", "l_fea"]))
            add_point(pts, capsule_point(12, 0.05, ny_radii=4, studies=["gap"]))
            add_point(pts, capsule_point(12, 0.05, spreading="gaussian", sigma_f=1.0, studies=["sigma_f"]))
            add_point(pts, capsule_point(10, 0.05, studies=["D"]))
            add_point(pts, capsule_point(12, 0.05, l_fea=3.0, studies=["l_fea"]))
        else:
            for ca in (0.01, 0.025, 0.05, 0.1, 0.15, 0.25):
                add_point(pts, capsule_point(20, ca, studies=["Ca"]))
            for ny in (4, 6, 8):
                add_point(pts, capsule_point(20, 0.05, ny_radii=ny, studies=["gap"]))
            add_point(pts, capsule_point(20, 0.05, studies=["sigma_f"]))
            for sf in (0.5, 1.0, 2.0):
                add_point(pts, capsule_point(20, 0.05, spreading="gaussian", sigma_f=sf, studies=["sigma_f"]))
            for d in (10, 16, 20, 24):
                add_point(pts, capsule_point(d, 0.05, studies=["D"]))
            for lf in (1.5, 2.0, 3.0):
                add_point(pts, capsule_point(20, 0.05, l_fea=lf, studies=["l_fea"]))
    if "settling_sphere" in cases:
        if quick:
            for dl in (0.3, 0.5):
                add_point(pts, settling_point(20, dl, studies=["D_over_L"], viscous_times=1.0))
            for l in (16, 20):
                add_point(pts, settling_point(l, 0.4, studies=["resolution"], viscous_times=1.0))
        else:
            for dl in (0.15, 0.25, 0.35, 0.45, 0.55, 0.65):
                add_point(pts, settling_point(32, dl, studies=["D_over_L"]))
            for l in (24, 32, 48):
                add_point(pts, settling_point(l, 0.4, studies=["resolution"]))
            # Speed against error over the mesh size (issue 6): l_FEA 1.5 and 3 beside the 2 above.
            for lf in (1.5, 3.0):
                add_point(pts, settling_point(32, 0.4, l_fea=lf, studies=["l_fea"]))
    if "sphere_stresslet" in cases:
        if quick:
            for ld in (2, 4):
                add_point(pts, stresslet_point(10, ld, studies=["L_over_D"], full=full))
                add_point(pts, stresslet_point(10, ld, studies=["L_over_D"], unbounded=True))
        else:
            for d in (10, 16, 20):
                for ld in (2, 3, 4, 6):
                    add_point(pts, stresslet_point(d, ld, studies=["L_over_D"], full=full))
            for d in (10, 16):
                for ld in (2, 3, 4, 6):
                    add_point(pts, stresslet_point(d, ld, studies=["L_over_D"], unbounded=True))
    if "cubic_array_viscosity" in cases:
        if quick:
            for phi in (0.1, 0.3, 0.45):
                add_point(pts, cubic_point(phi, cell=12, studies=["phi"]))
        else:
            for phi in (0.05, 0.1, 0.2, 0.3, 0.4, 0.45, 0.47, 0.5):
                add_point(pts, cubic_point(phi, studies=["phi"]))
            add_point(pts, cubic_point(0.47, contact=False, studies=["contact"]))
            for cell in (12, 20, 30):
                add_point(pts, cubic_point(0.3, cell=cell, studies=["resolution"]))
                add_point(pts, cubic_point(0.45, cell=cell, studies=["resolution"]))
            for off in (0.25, 0.5):
                add_point(pts, cubic_point(0.3, offset=off, studies=["offset"]))
    if "inflated_sphere" in cases:
        box = 32 if quick else (100 if full else 64)
        for lf in ((2.0, 3.0) if quick else (1.5, 2.0, 3.0)):
            add_point(pts, inflation_point(box, lf, studies=["l_fea"]))
    if "rbc_wheel_shear" in cases:
        if quick:
            for ca in (0.05, 0.1):
                add_point(pts, rbc_point(16, ca, studies=["Ca"], shear_strain=2.0))
        else:
            for ca in (0.05, 0.1, 0.2, 0.4):
                add_point(pts, rbc_point(24, ca, studies=["Ca"]))
            add_point(pts, rbc_point(16, 0.1, studies=["D"]))
            for ca in (0.05, 0.1, 0.2, 0.4):
                add_point(pts, rbc_chamber_point(16, ca, studies=["chamber"]))
            add_point(pts, rbc_chamber_point(16, 0.1, studies=["chamber_size"], lateral=(185 / 16.0, 92 / 16.0)))
    order = {c: i for i, c in enumerate(CASE_NAMES)}
    return sorted(pts.values(), key=lambda p: order[p.case])  # stable: study order kept per case


# ---------------------------------------------------------------------------------------------
# Running

def find_lbfea(path=None):
    """--lbfea PATH, else build/bin/lbfea under the repository (what scripts/setup builds)."""
    if path:
        p = Path(path).resolve()
        if not (p.is_file() and os.access(p, os.X_OK)):
            raise ValidateError("--lbfea %s: not an executable file; build it (scripts/setup) or pass another path" % path)
        return p
    for rel in ("build/bin/lbfea",):
        p = REPO / rel
        if p.is_file() and os.access(p, os.X_OK):
            return p
    raise ValidateError("no lbfea under %s/build/bin: build it with scripts/setup or pass --lbfea PATH" % REPO)


def check_point(lbfea, p):
    """`lbfea check` with the point's overrides: catches a bad key or an lbfea that cannot run
    coupled cases before hours of runs. Returns None or the error text."""
    cmd = [str(lbfea), "check", str(CASES / (p.case + ".toml"))] + p.set_args()
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return None if r.returncode == 0 else (r.stdout.strip() or "exit status %d" % r.returncode)


def error_line(log_text):
    """The most telling line of a failed run's output: the first 'error:' line, else the last line."""
    lines = [ln.strip() for ln in log_text.splitlines() if ln.strip()]
    errors = [ln for ln in lines if "error:" in ln and "lbfea: error" not in ln]
    # The process that failed first says why; its peer only reports that it stopped waiting.
    first = [ln for ln in errors if "waited for" not in ln]
    return (first or errors or lines or [""])[0 if (first or errors) else -1]


def run_point(lbfea, p, runs_root, reuse=False, log=print):
    """Runs one point into runs_root/<case>/<name> (replacing what is there unless reuse finds the
    same settings finished, ok or failed, not interrupted) and returns its record."""
    run_dir = Path(runs_root) / p.case / p.name
    meta = run_dir / "point.json"
    cmd = [str(lbfea), "run", str(CASES / (p.case + ".toml")), "--out", str(run_dir), "--quiet"] + p.set_args()
    reused = False
    if reuse and meta.is_file() and (run_dir / "summary.json").is_file():
        try:
            reused = (json.loads(meta.read_text()).get("sets") == json.loads(json.dumps(p.sets)) and
                      (read_json(run_dir / "summary.json") or {}).get("status") != "interrupted")
        except ValueError:
            reused = False
    if not reused:
        if run_dir.exists():
            shutil.rmtree(run_dir)
        run_dir.parent.mkdir(parents=True, exist_ok=True)
        t0 = time.time()
        with open(str(run_dir) + ".log", "w") as out:
            out.write("$ " + " ".join("'%s'" % c if (" " in c or '"' in c or "[" in c) else c for c in cmd) + "\n")
            out.flush()
            proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT)
            try:
                rc = proc.wait()
            except KeyboardInterrupt:
                # lbfea stops both solvers cleanly on SIGINT (status "interrupted"); wait for it.
                proc.send_signal(signal.SIGINT)
                try:
                    proc.wait(timeout=60)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
                raise
        elapsed = time.time() - t0
        run_dir.mkdir(parents=True, exist_ok=True)
        meta.write_text(json.dumps({"case": p.case, "name": p.name, "sets": p.sets, "command": cmd,
                                    "exit_status": rc, "elapsed_s": elapsed}, indent=1))
    rec = make_record(p, run_dir)
    if reused:
        rec["message"] = ("reused; " + rec["message"]).rstrip("; ")
    return rec


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def make_record(p, run_dir):
    """The table row of one point from its run folder (summary.json, particles.csv, the log)."""
    run_dir = Path(run_dir)
    rec = {"case": p.case, "name": p.name, "studies": list(p.studies), "params": dict(p.params),
           "run_dir": str(run_dir), "value": None, "reference": None, "relative_error": None,
           "reference_low": None, "reference_high": None, "reference_meaning": None, "within_bracket": None,
           "wall_seconds": None, "status": "missing", "message": "", "extra": {}}
    s = read_json(run_dir / "summary.json")
    log_file = Path(str(run_dir) + ".log")
    log_text = log_file.read_text(errors="replace") if log_file.is_file() else ""
    if s is None:
        rec["status"] = "no_summary"
        rec["message"] = error_line(log_text) or "lbfea wrote no summary.json"
        return rec
    rec["status"] = s.get("status", "unknown")
    rec["wall_seconds"] = s.get("wall_seconds")
    if rec["status"] != "ok":
        rec["message"] = error_line(log_text) or s.get("message", "")
        return rec
    m = s.get("metrics", {}).get("solid", {})
    fl = s.get("metrics", {}).get("fluid", {})
    # The reference and its meaning come from the summary (the solid's verification), never from here:
    # value, relative_error, within_bracket and every reference* key (reference, reference_low,
    # reference_high, reference_meaning, ...).
    for k in ("value", "relative_error", "within_bracket"):
        rec[k] = m.get(k)
    for k, v in m.items():
        if k.startswith("reference"):
            rec[k] = v
    ex = rec["extra"]
    links = fl.get("links_range")
    if links:
        ex["links"] = links[-1]
    types = m.get("types", {})
    if types:
        t0 = next(iter(types.values()))
        ex["fea_nodes"] = t0.get("nodes")
        ex["mean_edge"] = t0.get("mean_edge")
    ex["max_mach"] = fl.get("max_mach")
    for k in ("undeformed_diameter_D0", "D1", "D2", "axis_tilt_deg", "deformation_index_elliptic",
              "deformation_index_at_rest", "drift_y", "height_over_chamber"):
        if k in m:
            ex[k] = m[k]
    for k in ("inclination_deg", "capillary_number", "oscillation_period", "breathing_period_in_vacuo",
              "pressure_from_tractions", "normalised_stresslet", "omega_z_over_half_shear", "stokes_velocity",
              "diameter_over_width", "reynolds_number_stokes"):
        if k in m:
            ex[k] = m[k]
    if "mass_bookkeeping_error" in fl:
        ex["mass_bookkeeping_error"] = fl["mass_bookkeeping_error"]
    if "membrane_pressure_jump" in fl:
        ex["membrane_pressure_jump"] = fl["membrane_pressure_jump"][0]
    if "mean_velocity" in fl:
        ex["fluid_mean_velocity_z"] = fl["mean_velocity"][2]
    if p.case == "rbc_wheel_shear" and "flow_chamber_mean_wall_stress" in m and "mean_velocity" in fl:
        # (3.7) as the experiment measures it, 3 Q mu / (h^2 w) = 3 mu <u_x> / h from the run's mean
        # velocity, beside the undisturbed profile's G h / 4 that the study's Ca_G uses.
        mu = (p.params["tau"] - 0.5) / 3.0
        tau_37 = 3.0 * mu * fl["mean_velocity"][0] / resolved_value(run_dir, "fluid", "ny")
        ex["capillary_number_3_7"] = m["capillary_number"] * tau_37 / m["flow_chamber_mean_wall_stress"]
    for k in ("beta_standard_error", "volume_fraction", "volume_fraction_mesh", "dilute_limit",
              "max_force_over_stokes_drag", "max_net_force_over_stokes_drag", "max_torque_over_rotlet", "max_velocity_error_over_gammadot_a",
              "max_spin_error_over_half_shear", "reference_uncertainty"):
        if k in m:
            ex[k] = m[k]
    if p.case == "cubic_array_viscosity":
        try:
            b = np.genfromtxt(run_dir / "solid" / "bulk_stress.csv", delimiter=",", names=True)
            ex["window_drift"] = window_drift(b["step"], b["mu_r"], m.get("average_window"))
            ex["window_spread"] = window_spread(b["step"], b["mu_r"], m.get("average_window"))
        except (OSError, ValueError, KeyError, IndexError):
            ex["window_drift"] = ex["window_spread"] = None
        return rec
    col = {"capsule_shear": "taylor_D", "settling_sphere": "vz", "sphere_stresslet": "S12",
           "inflated_sphere": "mean_radius", "rbc_wheel_shear": "DI"}[p.case]
    try:
        d = read_particles(run_dir)
        if col == "DI":
            d["DI"] = deformation_index(d)
        off = d["mean_radius"][0] if col == "mean_radius" else 0.0
        ex["window_drift"] = window_drift(d["step"], d[col], m.get("average_window"), offset=off)
        ex["window_spread"] = window_spread(d["step"], d[col], m.get("average_window"), offset=off)
    except (OSError, ValueError, KeyError, IndexError):
        ex["window_drift"] = ex["window_spread"] = None
    return rec


def window_drift(step, y, window=None, offset=0.0):
    """How steady a quantity is over the summary's averaging window (default: the last fifth):
    (mean over the window's second half - mean over its first half) / |window mean|, y - offset."""
    step = np.asarray(step, dtype=float)
    y = np.asarray(y, dtype=float) - offset
    lo, hi = (window if window else (step[-1] - 0.2 * (step[-1] - step[0]), step[-1]))
    sel = (step >= lo) & (step <= hi)
    if sel.sum() < 4:
        return None
    ys, ss = y[sel], step[sel]
    mid = 0.5 * (lo + hi)
    a, b = ys[ss < mid].mean(), ys[ss >= mid].mean()
    scale = abs(ys.mean())
    return float((b - a) / scale) if scale > 0 else None


def window_spread(step, y, window=None, offset=0.0):
    """Standard deviation / |mean| of y - offset over the averaging window (fluctuation, not trend)."""
    step = np.asarray(step, dtype=float)
    y = np.asarray(y, dtype=float) - offset
    lo, hi = (window if window else (step[-1] - 0.2 * (step[-1] - step[0]), step[-1]))
    ys = y[(step >= lo) & (step <= hi)]
    if ys.size < 4 or ys.mean() == 0:
        return None
    return float(ys.std() / abs(ys.mean()))


def read_particles(run_dir):
    """particles.csv of a run folder as a dict of numpy columns (particle 0 only)."""
    path = Path(run_dir) / "solid" / "particles.csv"
    arr = np.genfromtxt(str(path), delimiter=",", names=True)
    arr = np.atleast_1d(arr)
    arr = arr[arr["particle"] == 0]
    return {k: np.asarray(arr[k], dtype=float) for k in arr.dtype.names}


# ---------------------------------------------------------------------------------------------
# Reading a validate folder

def load_points(folder):
    """Records of a validate output folder (points.json), or None if folder is a single run."""
    pj = Path(folder) / "points.json"
    if pj.is_file():
        return json.loads(pj.read_text())["points"]
    return None


def single_run_record(run_dir):
    """A record for a single `lbfea run` folder (summary.json and case.resolved.toml)."""
    run_dir = Path(run_dir)
    s = read_json(run_dir / "summary.json")
    if s is None:
        raise ValidateError("%s: neither points.json (a validate folder) nor summary.json (a run folder); "
                            "pass a folder written by scripts/validate or lbfea run --out" % run_dir)
    p = Point(s.get("case", "?"), run_dir.name, {}, {}, [])
    if p.case not in CASE_NAMES:
        study = s.get("metrics", {}).get("solid", {}).get("study")
        p.case = study if study in CASE_NAMES else p.case
    try:
        rec = make_record(p, run_dir)
    except KeyError:
        rec = {"case": p.case, "name": p.name, "status": s.get("status"), "extra": {}, "params": {}}
    rec["summary"] = s
    return rec


def linear_reference_slope(recs, x_key):
    """For a reference linear through the origin in a run's metric x_key (the capsule's (5/4)(2 + nu)/(1 + nu)
    Ca_G: reference_meaning says so), the slope reference / x from the records' summaries; None if the
    records disagree by more than 1e-9 (different nu) or give none."""
    k = [r["reference"] / r["extra"][x_key] for r in recs
         if r.get("reference") is not None and r["extra"].get(x_key)]
    if not k or max(k) - min(k) > 1e-9 * abs(max(k)):
        return None
    return k[0]


def select(recs, case, study=None, ok=True):
    out = [r for r in recs if r["case"] == case and (study is None or study in r["studies"])]
    return [r for r in out if r["status"] == "ok" and r["value"] is not None] if ok else out


def resolved_value(run_dir, section, key):
    """A key of a run's case.resolved.toml (tomllib; Python 3.11+), e.g. ('fluid', 'ny')."""
    import tomllib
    with open(Path(run_dir) / "case.resolved.toml", "rb") as f:
        c = tomllib.load(f)
    v = c
    for part in section.split("."):
        v = v[part]
        if isinstance(v, list):
            v = v[0]
    return v[key]


# ---------------------------------------------------------------------------------------------
# Tables

def num(x, digits=4):
    if x is None or x == "":
        return ""
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, float):
        if x == 0:
            return "0"
        if abs(x) >= 1e4 or abs(x) < 1e-3:
            return "%.*e" % (digits - 1, x)
        return "%.*g" % (digits, x)
    return str(x)


def pct(x):
    return "" if x is None else "%.2f %%" % (100.0 * x)


# Markdown columns per case: (header, function of a record)
def _p(k):
    return lambda r: num(r["params"].get(k))


def _x(k, f=num):
    return lambda r: f(r["extra"].get(k))


COLUMNS = {
    "capsule_shear": [
        ("studies", lambda r: ",".join(r["studies"])), ("D", _p("D")), ("l_FEA", _p("l_fea")), ("Ca_G", _p("Ca")),
        ("gap/a", _p("ny_over_a")), ("spreading", lambda r: r["params"].get("spreading", "") +
                                     (" s=%s" % num(r["params"]["sigma_f"]) if r["params"].get("sigma_f") else "")),
        ("box", _p("box")), ("Re_p", _p("Re_p")), ("steps", _p("steps")),
        ("Taylor D", lambda r: num(r["value"])), ("theory", lambda r: num(r["reference"])),
        ("rel. error", lambda r: pct(r["relative_error"])), ("incl. deg", _x("inclination_deg", lambda v: num(v, 3))),
        ("drift", _x("window_drift", pct)), ("spread", _x("window_spread", pct))],
    "settling_sphere": [
        ("studies", lambda r: ",".join(r["studies"])), ("L", _p("L")), ("D/L", _p("D_over_L")), ("D", _p("D")),
        ("box", _p("box")), ("Re", _x("reynolds_number_stokes", lambda v: num(v, 3))), ("steps", _p("steps")),
        ("U/U0", lambda r: num(r["value"])), ("low (tube L)", lambda r: num(r["reference_low"])),
        ("high (tube sqrt2 L)", lambda r: num(r["reference_high"])), ("in bracket", lambda r: num(r["within_bracket"])),
        ("drift", _x("window_drift", pct)), ("spread", _x("window_spread", pct))],
    "sphere_stresslet": [
        ("D", _p("D")), ("L/D", _p("L_over_D")), ("boundary", lambda r: r["params"].get("boundary", "walls")),
        ("box", _p("box")), ("Re_p", _p("Re_p")), ("steps", _p("steps")),
        ("S12/S12_0", _x("normalised_stresslet")), ("rel. error", lambda r: pct(r["relative_error"])),
        ("omega/(-gd/2)", _x("omega_z_over_half_shear")), ("drift", _x("window_drift", pct)),
        ("spread", _x("window_spread", pct))],
    "cubic_array_viscosity": [
        ("studies", lambda r: ",".join(r["studies"])), ("phi", _p("phi")), ("cell", _p("cell")), ("a", _p("a")),
        ("gap", _p("gap")), ("offset", _p("offset")), ("contact", _p("contact")), ("steps", _p("steps")),
        ("beta", lambda r: num(r["value"])), ("+-", _x("beta_standard_error", lambda v: num(v, 2))),
        ("reference", lambda r: num(r["reference"])), ("ref +-", _x("reference_uncertainty", lambda v: num(v, 2))),
        ("rel. error", lambda r: pct(r["relative_error"])), ("1 + 2.5 phi", _x("dilute_limit")),
        ("|F|/F0", _x("max_force_over_stokes_drag", lambda v: num(v, 2))),
        ("|v-u|/(gd a)", _x("max_velocity_error_over_gammadot_a", lambda v: num(v, 2))),
        ("|w+gd/2|/(gd/2)", _x("max_spin_error_over_half_shear", lambda v: num(v, 2))),
        ("drift", _x("window_drift", pct))],
    "rbc_wheel_shear": [
        ("studies", lambda r: ",".join(r["studies"])), ("flow", lambda r: r["params"].get("flow", "walls")),
        ("D", _p("D")), ("Ca_G", _x("capillary_number", lambda v: num(v, 3))),
        ("Ca_G from (3.7)", _x("capillary_number_3_7", lambda v: num(v, 3))),
        ("box", _p("box")), ("Re_p", _p("Re_p")), ("steps", _p("steps")), ("D0", _x("undeformed_diameter_D0")),
        ("DI at rest", _x("deformation_index_at_rest", lambda v: num(v, 2))),
        ("D1", _x("D1")), ("D2", _x("D2")), ("DI (3.5)", lambda r: num(r["value"])),
        ("DI (3.6)", lambda r: num(r["reference"])), ("(3.5 - 3.6)/3.5", lambda r: pct(r["relative_error"])),
        ("DI / Ca_G", lambda r: num(r["value"] / r["extra"]["capillary_number"])
         if r["value"] is not None and r["extra"].get("capillary_number") else ""),
        ("axis tilt deg", _x("axis_tilt_deg", lambda v: num(v, 2))),
        ("y drift", _x("drift_y", lambda v: num(v, 3))), ("drift", _x("window_drift", pct))],
    "inflated_sphere": [
        ("box", _p("box")), ("l_FEA", _p("l_fea")), ("FEA nodes", _x("fea_nodes")), ("steps", _p("steps")),
        ("Delta R", lambda r: num(r["value"])), ("P R^2(1-nu)/(2Et)", lambda r: num(r["reference"])),
        ("rel. error", lambda r: pct(r["relative_error"])), ("period", _x("oscillation_period")),
        ("in vacuo", _x("breathing_period_in_vacuo")), ("drift", _x("window_drift", pct))],
}
COMMON_TAIL = [("wall s", lambda r: num(r["wall_seconds"], 3)), ("status", lambda r: r["status"]),
               ("message", lambda r: r.get("message", "").replace("|", "/"))]

TITLES = {"capsule_shear": "Capsule in shear (paper 3.2, fig. 6): Taylor D vs (5/4)(2+nu)/(1+nu) Ca_G",
          "settling_sphere": "Settling sphere in a square channel (paper 3.3, fig. 8): U/U0 in the Haberman-Sayre bracket",
          "sphere_stresslet": "Stresslet of a sphere in wall-bounded shear (paper 3.5, fig. 10): S12 / ((5/6) pi mu D^3 E12)",
          "inflated_sphere": "Inflated sphere (paper 3.1, fig. 5): Delta R vs P R^2 (1-nu)/(2 E t)",
          "cubic_array_viscosity": "Simple-cubic array of held rigid spheres in unbounded shear (paper 3.5, fig. 11): beta",
          "rbc_wheel_shear": "Red cell in the wheel orientation in shear and in a flow chamber (paper 3.6, fig. 12): DI (3.5) and (3.6)"}


def markdown_tables(recs):
    out = []
    for case in CASE_NAMES:
        rows = [r for r in recs if r["case"] == case]
        if not rows:
            continue
        cols = COLUMNS[case] + COMMON_TAIL
        out.append("### %s\n" % TITLES[case])
        out.append("| " + " | ".join(h for h, _ in cols) + " |")
        out.append("|" + "|".join(" --- " for _ in cols) + "|")
        for r in rows:
            out.append("| " + " | ".join(f(r) for _, f in cols) + " |")
        out.append("")
        meanings = sorted({r.get("reference_meaning") for r in rows if r.get("reference_meaning")})
        for mtext in meanings:
            out.append("Reference (from summary.json): %s.\n" % mtext)
        if case == "settling_sphere":
            res = sorted([r for r in rows if r["status"] == "ok" and "resolution" in r["studies"]],
                         key=lambda r: r["params"]["L"])
            if len(res) >= 2:
                out.append("Resolution at D/L = %s: U/U0 = %s at L = %s; successive changes %s.\n" % (
                    num(res[0]["params"]["D_over_L"]), ", ".join(num(r["value"]) for r in res),
                    ", ".join(num(r["params"]["L"]) for r in res),
                    ", ".join("%+.2f %%" % (100 * (b["value"] - a["value"]) / b["value"]) for a, b in zip(res, res[1:]))))
        if case == "capsule_shear":
            sp = [r for r in rows if r["status"] == "ok" and ("D" in r["studies"] or "l_fea" in r["studies"])]
            if sp:
                out.append("Speed vs error (Ca_G = 0.05, gap 6 a):\n")
                out.append("| D | l_FEA | FEA nodes | links | box | steps | wall s | rel. error |")
                out.append("| --- | --- | --- | --- | --- | --- | --- | --- |")
                for r in sorted(sp, key=lambda r: r["wall_seconds"] or 0):
                    out.append("| %s | %s | %s | %s | %s | %s | %s | %s |" % (
                        num(r["params"]["D"]), num(r["params"]["l_fea"]), num(r["extra"].get("fea_nodes")),
                        num(r["extra"].get("links")), r["params"]["box"], num(r["params"]["steps"]),
                        num(r["wall_seconds"], 3), pct(r["relative_error"])))
                out.append("")
    out.append("drift: (mean over the second half of the summary's averaging window, the last fifth of the run, "
               "minus the mean over its first half) / mean, of the checked quantity (Taylor D, vz, S12, Delta R, mu_r); "
               "spread: its standard deviation / mean over the window. Re_p = gammadot a^2 / nu; settling "
               "Re = U0 D / nu.")
    return "\n".join(out)


CSV_FIELDS = ["case", "name", "studies", "parameters", "value", "reference", "relative_error", "reference_low",
              "reference_high", "within_bracket", "reference_meaning", "wall_seconds", "status", "message"]


def write_tables(folder, recs, header=""):
    folder = Path(folder)
    extra_keys = []
    for r in recs:
        for k in r.get("extra", {}):
            if k not in extra_keys:
                extra_keys.append(k)
    with open(folder / "table.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CSV_FIELDS + extra_keys)
        for r in recs:
            row = [r["case"], r["name"], ";".join(r["studies"]),
                   ";".join("%s=%s" % (k, fmt(v)) for k, v in r["params"].items()),
                   r["value"], r["reference"], r["relative_error"], r["reference_low"], r["reference_high"],
                   r["within_bracket"], r.get("reference_meaning"), r["wall_seconds"], r["status"], r["message"]]
            w.writerow(["" if v is None else v for v in row] +
                       ["" if r["extra"].get(k) is None else r["extra"][k] for k in extra_keys])
    (folder / "table.md").write_text(header + markdown_tables(recs) + "\n")


def save_points(folder, recs, meta):
    tmp = Path(folder) / "points.json.tmp"
    tmp.write_text(json.dumps({"meta": meta, "points": recs}, indent=1))
    os.replace(tmp, Path(folder) / "points.json")


# ---------------------------------------------------------------------------------------------
# Plot helpers

def plot_setup():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update({"figure.dpi": 110, "savefig.dpi": 130, "font.size": 9, "axes.grid": True,
                         "grid.alpha": 0.3})
    return plt


def plain_log_ticks(ax):
    """Readable ticks on log axes that span less than a decade or two: 1, 2, 5 x 10^k as plain numbers."""
    from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter
    for axis, scale in ((ax.xaxis, ax.get_xscale()), (ax.yaxis, ax.get_yscale())):
        if scale == "log":
            axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
            axis.set_major_formatter(ScalarFormatter())
            axis.set_minor_formatter(NullFormatter())


def folder_arg(argv, prog):
    """The one FOLDER argument of a plot script, with --out DIR (default: FOLDER)."""
    import argparse
    ap = argparse.ArgumentParser(prog=prog)
    ap.add_argument("folder", help="a scripts/validate output folder, or one lbfea run folder")
    ap.add_argument("--out", help="where the PNGs go (default: FOLDER)")
    a = ap.parse_args(argv)
    folder = Path(a.folder)
    if not folder.is_dir():
        print("%s: %s is not a folder; pass a scripts/validate output folder or an lbfea run folder" % (prog, folder),
              file=sys.stderr)
        sys.exit(2)
    out = Path(a.out) if a.out else folder
    out.mkdir(parents=True, exist_ok=True)
    return folder, out


def main_guard(fn, prog):
    """Runs fn(); a ValidateError or a missing file ends with a one-line message and exit 2."""
    try:
        return fn()
    except ValidateError as e:
        print("%s: %s" % (prog, e), file=sys.stderr)
        return 2
