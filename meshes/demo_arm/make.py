"""Demo cutting arm for the README's default job (until the machine models of issue 6 land).

A box-section arm, 1.6 m long, 0.30 m wide, 0.25 m high, walls 30 mm, with a pin bore of
radius 40 mm through each end (the pivot on the gyration platform, pin_a, and the cutting
head mount, pin_b). Steel is given on the command line. Quadratic tetrahedra, MSH 4.1 ASCII.
Parameters below; regenerate with `python3 meshes/demo_arm/make.py` (pip install gmsh).
"""
import gmsh

L, W, H, T, R = 1.6, 0.30, 0.25, 0.03, 0.04   # m
SIZE = 0.035                                  # target element size [m]

gmsh.initialize()
gmsh.option.setNumber("General.Terminal", 0)
gmsh.model.add("demo_arm")
occ = gmsh.model.occ
outer = occ.addBox(0, 0, 0, L, W, H)
inner = occ.addBox(0.15, T, T, L - 0.30, W - 2 * T, H - 2 * T)
arm, _ = occ.cut([(3, outer)], [(3, inner)])
bores = []
for x in (0.075, L - 0.075):
    bores.append((3, occ.addCylinder(x, -0.01, H / 2, 0, W + 0.02, 0, R)))
arm, _ = occ.cut(arm, bores)
occ.synchronize()
pin_a, pin_b = [], []
for (d, t) in gmsh.model.getBoundary(arm, oriented=False):
    if gmsh.model.getType(d, t) != "Cylinder":
        continue
    c = occ.getCenterOfMass(d, t)
    (pin_a if c[0] < L / 2 else pin_b).append(t)
gmsh.model.addPhysicalGroup(3, [t for (_, t) in arm], name="arm")
gmsh.model.addPhysicalGroup(2, pin_a, name="pin_a")
gmsh.model.addPhysicalGroup(2, pin_b, name="pin_b")
gmsh.option.setNumber("Mesh.MeshSizeMax", SIZE)
gmsh.option.setNumber("Mesh.ElementOrder", 2)
gmsh.model.mesh.generate(3)
gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
gmsh.option.setNumber("Mesh.Binary", 0)
gmsh.write("arm.msh")
gmsh.finalize()
