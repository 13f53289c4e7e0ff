"""Regenerates the Gmsh test meshes (pip install gmsh; tested with gmsh 4.15.2).

plate_hole_tet10.msh / _bin.msh: 0.2 x 0.1 x 0.02 m plate with a through hole of radius
15 mm at (0.15, 0.05), quadratic tetrahedra, MSH 4.1 ASCII and binary. Physical groups:
volume "plate", surfaces "hole" (the bore) and "fixed" (the face x = 0).
beam_hex20.msh: 1 x 0.1 x 0.05 m box, 20 x 2 x 1 transfinite 20-node hexahedra (serendipity).
"""
import gmsh

def plate(binary, name):
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("plate")
    occ = gmsh.model.occ
    box = occ.addBox(0, 0, 0, 0.2, 0.1, 0.02)
    cyl = occ.addCylinder(0.15, 0.05, -0.01, 0, 0, 0.04, 0.015)
    out, _ = occ.cut([(3, box)], [(3, cyl)])
    occ.synchronize()
    vol = out[0][1]
    hole, fixed = [], []
    for (d, t) in gmsh.model.getBoundary(out, oriented=False):
        com = occ.getCenterOfMass(d, t)
        if abs(com[0]) < 1e-9:
            fixed.append(t)
        elif abs(com[0] - 0.15) < 1e-6 and abs(com[1] - 0.05) < 1e-6:
            hole.append(t)
    gmsh.model.addPhysicalGroup(3, [vol], name="plate")
    gmsh.model.addPhysicalGroup(2, hole, name="hole")
    gmsh.model.addPhysicalGroup(2, fixed, name="fixed")
    gmsh.option.setNumber("Mesh.MeshSizeMax", 0.012)
    gmsh.option.setNumber("Mesh.ElementOrder", 2)
    gmsh.model.mesh.generate(3)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 1 if binary else 0)
    gmsh.write(name)
    gmsh.finalize()

def beam():
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("beam")
    occ = gmsh.model.occ
    b = occ.addBox(0, 0, 0, 1.0, 0.1, 0.05)
    occ.synchronize()
    for (d, t) in gmsh.model.getEntities(1):
        lo = gmsh.model.getBoundingBox(d, t)
        dx, dy, dz = lo[3] - lo[0], lo[4] - lo[1], lo[5] - lo[2]
        n = 21 if dx > 0.5 else (3 if dy > 0.05 else 2)
        gmsh.model.mesh.setTransfiniteCurve(t, n)
    for (d, t) in gmsh.model.getEntities(2):
        gmsh.model.mesh.setTransfiniteSurface(t)
        gmsh.model.mesh.setRecombine(d, t)
    gmsh.model.mesh.setTransfiniteVolume(b)
    xmin = [t for (d, t) in gmsh.model.getEntities(2) if abs(occ.getCenterOfMass(d, t)[0]) < 1e-9]
    gmsh.model.addPhysicalGroup(3, [b], name="beam")
    gmsh.model.addPhysicalGroup(2, xmin, name="xmin")
    gmsh.option.setNumber("Mesh.ElementOrder", 2)
    gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 1)
    gmsh.model.mesh.generate(3)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 0)
    gmsh.write("beam_hex20.msh")
    gmsh.finalize()

plate(False, "plate_hole_tet10.msh")
plate(True, "plate_hole_tet10_bin.msh")
beam()
