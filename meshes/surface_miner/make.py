"""Tesmec 1150XHD RH surface miner (study 001): the flexible frame, boom, boom-holder bracket and
track frame, parametric.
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

holder.msh: one boom-holder bracket, a tapered plate TH thick (y), 0.6 m wide (x) at the foot,
0.3 m at the top, 1 m high, its foot's centre at the origin. Groups: "holder"; surfaces "base"
(the foot), "top" (the cylinder base).

track_frame.msh: one track frame, a solid beam 2.2 x 0.29 x TFH m below the origin (the centre
of its top face). Groups: "track_frame"; surfaces "top" (the 0.3 m patch bolted to a frame pad),
"roller1", "roller2", "roller3" (0.3 m patches of the bottom face at x = -0.7, 0, 0.7 m, where
the roller axles are tied).

Regenerate: python3 meshes/surface_miner/make.py [--rail-height M] [--holder-thickness M]
[--track-frame-height M] [--size M] [--out-dir DIR]
(pip install gmsh).
"""
import argparse
import os

import gmsh

ap = argparse.ArgumentParser()
ap.add_argument("--rail-width", type=float, default=0.30, help="frame rail width RW [m]")
ap.add_argument("--rail-height", type=float, default=0.30, help="frame rail height RH [m] (calibrated, see the README)")
ap.add_argument("--boom-length", type=float, default=2.4, help="boom length LB, pivot to drum axis [m]")
ap.add_argument("--holder-thickness", type=float, default=0.085, help="boom-holder plate thickness TH [m] (300 kg per bracket)")
ap.add_argument("--track-frame-height", type=float, default=0.5, help="track frame beam height TFH [m]")
ap.add_argument("--size", type=float, default=0.15, help="element size [m]")
ap.add_argument("--out-dir", default="meshes/surface_miner")
a = ap.parse_args()
os.makedirs(a.out_dir, exist_ok=True)

RW, RH, Z0, Y_R = a.rail_width, a.rail_height, 1.0, 0.8
PAD = 0.05


def finish(name, groups, path, size=None):
    occ = gmsh.model.occ
    occ.synchronize()
    vols = gmsh.model.getEntities(3)
    gmsh.model.addPhysicalGroup(3, [t for _, t in vols], name=name)
    for g, box in groups.items():
        tags = [t for _, t in gmsh.model.getEntitiesInBoundingBox(*box, dim=2)]
        if not tags:
            raise SystemExit(f"{path}: no surface for the group {g}")
        gmsh.model.addPhysicalGroup(2, tags, name=g)
    gmsh.option.setNumber("Mesh.MeshSizeMax", size or a.size)
    gmsh.option.setNumber("Mesh.ElementOrder", 2)
    gmsh.option.setNumber("Mesh.Optimize", 1)
    gmsh.option.setNumber("Mesh.HighOrderOptimize", 2)
    gmsh.model.mesh.generate(3)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 0)
    gmsh.write(path)
    n = len(gmsh.model.mesh.getElementsByType(11)[0])
    v = sum(occ.getMass(d, t) for d, t in vols)
    print(f"wrote {path}: {n} Tet10, volume {v:.6f} m^3 ({v * 7850:.2f} kg of steel)")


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
gmsh.model.remove()

# the boom holder: one bracket per boom cylinder, a tapered plate (a welded gusset) standing on
# the frame's cylinder pad, in its own frame (x forward, z up, the foot's centre at the origin)
gmsh.model.add("holder")
occ = gmsh.model.occ
TH, HF, HT, HH = a.holder_thickness, 0.6, 0.3, 1.0
pts = [occ.addPoint(-HF / 2, 0, 0), occ.addPoint(HF / 2, 0, 0), occ.addPoint(HT / 2, 0, HH), occ.addPoint(-HT / 2, 0, HH)]
loop = occ.addCurveLoop([occ.addLine(pts[i], pts[(i + 1) % 4]) for i in range(4)])
face = occ.addPlaneSurface([loop])
occ.extrude([(2, face)], 0, TH, 0)
occ.translate(occ.getEntities(3), 0, -TH / 2, 0)
groups = {
    "base": (-HF / 2 - e, -TH / 2 - e, -e, HF / 2 + e, TH / 2 + e, e),
    "top": (-HT / 2 - e, -TH / 2 - e, HH - e, HT / 2 + e, TH / 2 + e, HH + e),
}
# two elements through the plate at the default size, so that its out-of-plane bending is resolved
finish("holder", groups, f"{a.out_dir}/holder.msh", size=min(a.size, TH / 2))
gmsh.model.remove()

# the undercarriage: one track frame per bogie, a solid beam 2.2 m long under the frame's pad,
# in its own frame (x forward, z up, the top face's centre, bolted to the pad, at the origin);
# the three rollers' axles are tied to patches of its bottom face
gmsh.model.add("track_frame")
occ = gmsh.model.occ
TFL, TFW, TFH = 2.2, 0.29, a.track_frame_height
occ.addBox(-TFL / 2, -TFW / 2, -TFH, TFL, TFW, TFH)
groups = {"top": (-0.15 - e, -TFW / 2 - e, -e, 0.15 + e, TFW / 2 + e, e)}
# the top face is split where the pad ends, so that only the pad's patch carries the bolts
occ.synchronize()
cut = [occ.addBox(-0.15, -TFW / 2, -0.01, 0.30, TFW, 0.01)]
for k, x in enumerate((-0.7, 0.0, 0.7)):
    cut.append(occ.addBox(x - 0.15, -TFW / 2, -TFH, 0.30, TFW, 0.01))
    groups[f"roller{k + 1}"] = (x - 0.15 - e, -TFW / 2 - e, -TFH - e, x + 0.15 + e, TFW / 2 + e, -TFH + e)
occ.fragment([(3, 1)], [(3, c) for c in cut])
finish("track_frame", groups, f"{a.out_dir}/track_frame.msh")
gmsh.finalize()
