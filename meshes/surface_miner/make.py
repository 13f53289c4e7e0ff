"""Tesmec 1150XHD RH surface miner (study 001): the flexible frame and boom, parametric.
Quadratic tetrahedra, MSH 4.1 ASCII; steel is given on flexcut's command line.

Study 001 gives the machine (53 t, 336 kW, rear drum on a boom tilted by two hydraulic
cylinders, frame/undercarriage/boom/boom holder flexible in its ANSYS/Adams model of about
355 000 elements) but no drawing: every dimension here is an assumption, chosen for a 53 t
surface miner, and the rail height of the frame is the parameter calibrated so that the
machine's frame-flexure mode lies near study 001's 10 Hz (models/surface_miner/README.md).

frame.msh: a ladder frame in machine coordinates (x forward, z up, m): two solid rails
x = -4..4 m, RW x RH at y = +-0.8 m from z = 1.0 m up, three cross members (x = -3.6, 0, 3.6 m),
and mounting pads (0.30 x RW x 0.05 m) under the rails for the undercarriage (x = +-3.0 m) and
on top for the boom cylinders (x = -3.0 m) and the engine mounts (x = 2.5 m). Physical groups:
"frame" (the solid); surfaces "uc_fl", "uc_fr", "uc_rl", "uc_rr" (pad bottoms: front/rear,
left/right), "cyl_l", "cyl_r", "engine" (pad tops), "boom_pivot" (the rails' rear end faces),
"deck", "cabin" (pads on the middle and front cross members' tops).

boom.msh: the boom in its own frame (x from the pivot towards the drum, m): two side arms
0.15 x 0.5 m, x = 0..LB, at y = +-0.55 m, joined by a cross member at x = 1.2 m, with pads on top
at x = 0.9 m for the cylinder eyes. Groups: "boom"; surfaces "pivot" (front end faces), "drum"
(rear end faces), "cyl_l", "cyl_r" (pad tops).

Regenerate: python3 meshes/surface_miner/make.py [--rail-height M] [--size M] [--out-dir DIR]
(pip install gmsh).
"""
import argparse

import gmsh

ap = argparse.ArgumentParser()
ap.add_argument("--rail-width", type=float, default=0.30, help="frame rail width RW [m]")
ap.add_argument("--rail-height", type=float, default=0.30, help="frame rail height RH [m] (calibrated, see the README)")
ap.add_argument("--boom-length", type=float, default=2.4, help="boom length LB, pivot to drum axis [m]")
ap.add_argument("--size", type=float, default=0.15, help="element size [m]")
ap.add_argument("--out-dir", default="meshes/surface_miner")
a = ap.parse_args()

RW, RH, Z0, Y_R = a.rail_width, a.rail_height, 1.0, 0.8
PAD = 0.05


def finish(name, groups, path):
    occ = gmsh.model.occ
    occ.synchronize()
    vols = gmsh.model.getEntities(3)
    gmsh.model.addPhysicalGroup(3, [t for _, t in vols], name=name)
    for g, box in groups.items():
        tags = [t for _, t in gmsh.model.getEntitiesInBoundingBox(*box, dim=2)]
        if not tags:
            raise SystemExit(f"{path}: no surface for the group {g}")
        gmsh.model.addPhysicalGroup(2, tags, name=g)
    gmsh.option.setNumber("Mesh.MeshSizeMax", a.size)
    gmsh.option.setNumber("Mesh.ElementOrder", 2)
    gmsh.option.setNumber("Mesh.Optimize", 1)
    gmsh.option.setNumber("Mesh.HighOrderOptimize", 2)
    gmsh.model.mesh.generate(3)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 0)
    gmsh.write(path)
    n = len(gmsh.model.mesh.getElementsByType(11)[0])
    v = sum(occ.getMass(d, t) for d, t in vols)
    print(f"wrote {path}: {n} Tet10, volume {v:.4f} m^3 ({v * 7850:.0f} kg of steel)")


gmsh.initialize()
gmsh.option.setNumber("General.Terminal", 0)
e = 1e-3

# the frame
gmsh.model.add("frame")
occ = gmsh.model.occ
parts = []
for y in (Y_R, -Y_R):
    parts.append(occ.addBox(-4.0, y - RW / 2, Z0, 8.0, RW, RH))
    for x in (3.0, -3.0):
        parts.append(occ.addBox(x - 0.15, y - RW / 2, Z0 - PAD, 0.30, RW, PAD))
    for x in (-3.0, 2.5):
        parts.append(occ.addBox(x - 0.15, y - RW / 2, Z0 + RH, 0.30, RW, PAD))
for x in (-3.6, 0.0, 3.6):
    parts.append(occ.addBox(x - 0.15, -Y_R + RW / 2, Z0, 0.30, 2 * Y_R - RW, RH))
# pads on the middle (deck) and front (cabin) cross members
for x in (0.0, 3.6):
    parts.append(occ.addBox(x - 0.15, -0.2, Z0 + RH, 0.30, 0.4, PAD))
occ.fuse([(3, parts[0])], [(3, p) for p in parts[1:]])
zb, zt = Z0 - PAD, Z0 + RH + PAD
groups = {}
for nm, x, y in (("uc_fl", 3.0, Y_R), ("uc_fr", 3.0, -Y_R), ("uc_rl", -3.0, Y_R), ("uc_rr", -3.0, -Y_R)):
    groups[nm] = (x - 0.15 - e, y - RW / 2 - e, zb - e, x + 0.15 + e, y + RW / 2 + e, zb + e)
for nm, y in (("cyl_l", Y_R), ("cyl_r", -Y_R)):
    groups[nm] = (-3.15 - e, y - RW / 2 - e, zt - e, -2.85 + e, y + RW / 2 + e, zt + e)
groups["engine"] = (2.35 - e, -Y_R - RW / 2 - e, zt - e, 2.65 + e, Y_R + RW / 2 + e, zt + e)
groups["boom_pivot"] = (-4.0 - e, -Y_R - RW / 2 - e, Z0 - e, -4.0 + e, Y_R + RW / 2 + e, Z0 + RH + e)
groups["deck"] = (-0.15 - e, -0.2 - e, zt - e, 0.15 + e, 0.2 + e, zt + e)
groups["cabin"] = (3.45 - e, -0.2 - e, zt - e, 3.75 + e, 0.2 + e, zt + e)
finish("frame", groups, f"{a.out_dir}/frame.msh")
gmsh.model.remove()

# the boom
gmsh.model.add("boom")
occ = gmsh.model.occ
LB = a.boom_length
parts = []
for y in (0.55, -0.55):
    parts.append(occ.addBox(0.0, y - 0.075, -0.25, LB, 0.15, 0.5))
    parts.append(occ.addBox(0.75, y - 0.075, 0.25, 0.30, 0.15, PAD))
parts.append(occ.addBox(1.05, -0.475, -0.15, 0.30, 0.95, 0.30))
occ.fuse([(3, parts[0])], [(3, p) for p in parts[1:]])
groups = {
    "pivot": (-e, -0.63 - e, -0.25 - e, e, 0.63 + e, 0.25 + e),
    "drum": (LB - e, -0.63 - e, -0.25 - e, LB + e, 0.63 + e, 0.25 + e),
    "cyl_l": (0.75 - e, 0.475 - e, 0.3 - e, 1.05 + e, 0.625 + e, 0.3 + e),
    "cyl_r": (0.75 - e, -0.625 - e, 0.3 - e, 1.05 + e, -0.475 + e, 0.3 + e),
}
finish("boom", groups, f"{a.out_dir}/boom.msh")
gmsh.finalize()
