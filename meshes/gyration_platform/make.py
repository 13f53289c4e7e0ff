"""EBZ75 gyration platform (study 002), parametric: base (rotary) plate on the slewing bearing,
two outer rib plates (thickness P10), two inner rib plates (P2), the upper ear connecting rib
plate (P5), the cutting-arm pivot ears, the lifting-cylinder ears and the swing-cylinder lugs,
with the bolt holes to the slewing bearing (diameter P11). Q235A is given on flexcut's command
line (--material q235a). Quadratic tetrahedra, MSH 4.1 ASCII.

Sources and assumptions (study 002 prints only the mass, the parameter names and their ranges):
- P10, P2, P5: 25-30 mm (study 002, Fig. 25 and its text); nominal 27.5 mm, the middle.
- P11: 8.1-9.9 mm as printed (study 002); nominal 9.0 mm, the middle. (A slewing-bearing bolt
  of this size is small for a 740 kg platform; the printed range is used as it stands.)
- Every other dimension is assumed (no drawing is published): plan 1.00 x 0.90 m, ribs 1.0 m
  long and 0.30 m high, ears 0.05 m thick with 0.10 m pin bores, 24 bolt holes on a 0.80 m
  circle, a 0.30 m central bore. The base plate thickness is then calibrated so that the nominal
  platform weighs 740.15 kg (study 002's mass) with Q235A's 7850 kg/m^3; changing P10, P2, P5 or
  P11 afterwards changes the mass by exactly their plates' volume change (the plates touch their
  neighbours but do not overlap them, except where the ear plates pass through the P5 plate,
  0.02 m^2 of its area).

Physical groups: "platform" (the solid); surfaces "bearing" (the bolt-hole walls: the slewing
bearing attaches there), "arm_pivot" (both cutting-arm pivot bores), "lift" (both lifting
cylinder ear bores), "swing_l", "swing_r" (the swing-cylinder lug bores).

Regenerate: python3 meshes/gyration_platform/make.py [--p10 M] [--p2 M] [--p5 M] [--p11 M]
[--size M] [--out FILE] (pip install gmsh; lengths in m).
"""
import argparse
import math

import gmsh

ap = argparse.ArgumentParser()
ap.add_argument("--p10", type=float, default=0.0275, help="outer rib plate thickness [m]")
ap.add_argument("--p2", type=float, default=0.0275, help="inner rib plate thickness [m]")
ap.add_argument("--p5", type=float, default=0.0275, help="upper ear connecting rib plate thickness [m]")
ap.add_argument("--p11", type=float, default=0.0090, help="bolt hole diameter [m]")
ap.add_argument("--size", type=float, default=0.045, help="element size away from the holes [m]")
ap.add_argument("--out", default="meshes/gyration_platform/platform.msh")
ap.add_argument("--calibrate", action="store_true", help="print the base plate thickness that gives 740.15 kg and stop")
a = ap.parse_args()

RHO = 7850.0            # Q235A [kg/m^3]
M_TARGET = 740.15       # study 002 [kg]
LX, LY = 1.00, 0.90     # plan of the base plate [m]
RIB_L, RIB_H = 1.00, 0.30
Y_OUT, Y_IN = 0.40, 0.18          # rib centre planes [m]
EAR_T, EAR_X0, EAR_X1, EAR_H, Y_EAR = 0.05, 0.30, 0.70, 0.45, 0.29
PIN_R, PIN_X, PIN_Z = 0.05, 0.60, 0.35
P5_X0, P5_X1 = 0.20, 0.50
N_BOLT, R_BOLT, R_CENTRE = 24, 0.40, 0.15
# swing-cylinder lug bores at A = (-0.556953, +-0.321557) m: OA = 643.113 mm at 150 deg, the
# mechanism of study 002 eqs. 13-17 (see validation/study002_swing_cylinder/swing.urdf)
SWING_A = (-0.5569525550, 0.3215567076)
# base plate thickness [m]: calibrated for the nominal parameters to 740.15 kg (see above);
# `--calibrate` recomputes it
T_BASE = 0.038107


def build(tb, p10, p2, p5, p11):
    occ = gmsh.model.occ
    parts = []
    base = occ.addBox(-LX / 2, -LY / 2, 0, LX, LY, tb)
    holes = [occ.addCylinder(0, 0, -0.01, 0, 0, tb + 0.02, R_CENTRE)]
    for k in range(N_BOLT):
        ph = 2 * math.pi * (k + 0.5) / N_BOLT
        holes.append(occ.addCylinder(R_BOLT * math.cos(ph), R_BOLT * math.sin(ph), -0.01, 0, 0, tb + 0.02, p11 / 2))
    base, _ = occ.cut([(3, base)], [(3, h) for h in holes])
    parts += base
    for y, t in ((Y_OUT, p10), (-Y_OUT, p10), (Y_IN, p2), (-Y_IN, p2)):
        parts.append((3, occ.addBox(-RIB_L / 2, y - t / 2, tb, RIB_L, t, RIB_H)))
    # cutting-arm pivot ears with their bores, protruding beyond the plate's front edge
    for y in (Y_EAR, -Y_EAR):
        ear = occ.addBox(EAR_X0, y - EAR_T / 2, tb, EAR_X1 - EAR_X0, EAR_T, EAR_H)
        bore = occ.addCylinder(PIN_X, y - EAR_T, tb + PIN_Z, 0, 2 * EAR_T, 0, PIN_R)
        ear, _ = occ.cut([(3, ear)], [(3, bore)])
        parts += ear
    # the upper ear connecting rib plate on top of the ribs
    parts.append((3, occ.addBox(P5_X0, -Y_OUT - p10 / 2, tb + RIB_H, P5_X1 - P5_X0, 2 * Y_OUT + p10, p5)))
    # lifting-cylinder ears below the pivot ears (front, outside the outer ribs) and the
    # swing-cylinder lugs at the rear corners, each with a 60 mm bore
    for y in (Y_OUT + p10 / 2 + 0.03, -Y_OUT - p10 / 2 - 0.03):
        lug = occ.addBox(0.25, y - 0.03, tb, 0.25, 0.06, 0.20)
        bore = occ.addCylinder(0.40, y - 0.06, tb + 0.12, 0, 0.12, 0, 0.03)
        lug, _ = occ.cut([(3, lug)], [(3, bore)])
        parts += lug
    for y in (SWING_A[1], -SWING_A[1]):
        lug = occ.addBox(-LX / 2 - 0.10, y - 0.045, 0, 0.10, 0.09, tb)
        bore = occ.addCylinder(SWING_A[0], y, -0.01, 0, 0, tb + 0.02, 0.02)
        lug, _ = occ.cut([(3, lug)], [(3, bore)])
        parts += lug
    whole, _ = occ.fuse(parts[:1], parts[1:])
    occ.synchronize()
    return whole


def mass(tb, p10, p2, p5, p11):
    gmsh.model.add("m")
    w = build(tb, p10, p2, p5, p11)
    m = sum(gmsh.model.occ.getMass(d, t) for d, t in w) * RHO
    gmsh.model.remove()
    return m


gmsh.initialize()
gmsh.option.setNumber("General.Terminal", 0)
nominal = (0.0275, 0.0275, 0.0275, 0.0090)
if a.calibrate:
    m0, m1 = mass(0.04, *nominal), mass(0.05, *nominal)
    tb = 0.04 + (M_TARGET - m0) / ((m1 - m0) / 0.01)
    print(f"T_BASE = {tb:.6f}  # m; nominal mass {mass(tb, *nominal):.3f} kg")
    gmsh.finalize()
    raise SystemExit(0)

gmsh.model.add("gyration_platform")
whole = build(T_BASE, a.p10, a.p2, a.p5, a.p11)
vol = sum(gmsh.model.occ.getMass(d, t) for d, t in whole)
groups = {"bearing": [], "arm_pivot": [], "lift": [], "swing_l": [], "swing_r": []}
for d, t in gmsh.model.getBoundary(whole, oriented=False):
    if gmsh.model.getType(d, t) != "Cylinder":
        continue
    c = gmsh.model.occ.getCenterOfMass(d, t)
    r = math.hypot(c[0], c[1])
    if abs(r - R_BOLT) < 0.01 and c[2] < T_BASE + 1e-6:
        groups["bearing"].append(t)
    elif abs(c[0] - PIN_X) < 0.01 and abs(abs(c[1]) - Y_EAR) < 0.05:
        groups["arm_pivot"].append(t)
    elif abs(c[0] - 0.40) < 0.01:
        groups["lift"].append(t)
    elif c[0] < -LX / 2:
        groups["swing_l" if c[1] > 0 else "swing_r"].append(t)
gmsh.model.addPhysicalGroup(3, [t for _, t in whole], name="platform")
for name, tags in groups.items():
    if not tags:
        raise SystemExit(f"no surface found for the group {name}")
    gmsh.model.addPhysicalGroup(2, tags, name=name)
# finer elements on the bolt holes (about two per half circumference)
gmsh.model.mesh.field.add("Distance", 1)
gmsh.model.mesh.field.setNumbers(1, "SurfacesList", groups["bearing"])
gmsh.model.mesh.field.add("Threshold", 2)
gmsh.model.mesh.field.setNumber(2, "InField", 1)
gmsh.model.mesh.field.setNumber(2, "SizeMin", max(a.p11 * 0.8, 0.006))
gmsh.model.mesh.field.setNumber(2, "SizeMax", a.size)
gmsh.model.mesh.field.setNumber(2, "DistMin", 0.005)
gmsh.model.mesh.field.setNumber(2, "DistMax", 0.08)
gmsh.model.mesh.field.setAsBackgroundMesh(2)
gmsh.option.setNumber("Mesh.MeshSizeMax", a.size)
gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
gmsh.option.setNumber("Mesh.ElementOrder", 2)
# slivers and curved quadratic elements near the small bolt holes can have negative
# Jacobians: optimise the linear mesh (Netgen) and the high-order one (elastic)
gmsh.option.setNumber("Mesh.Optimize", 1)
gmsh.option.setNumber("Mesh.OptimizeNetgen", 1)
gmsh.option.setNumber("Mesh.HighOrderOptimize", 2)
gmsh.model.mesh.generate(3)
gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
gmsh.option.setNumber("Mesh.Binary", 0)
gmsh.write(a.out)
n_tet = len(gmsh.model.mesh.getElementsByType(11)[0])
print(f"wrote {a.out}: {n_tet} Tet10, geometric mass {vol * RHO:.3f} kg (P10 {a.p10} P2 {a.p2} P5 {a.p5} P11 {a.p11} m)")
gmsh.finalize()
