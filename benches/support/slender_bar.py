"""Unstructured Tet10 mesh of a slender steel bar for `cargo bench --bench fe_eigen` (issue 21).

1.0 x 0.1 x 0.1 m (aspect ratio 10), Gmsh's default 3D mesher at one target size, second order;
physical groups `bar` (the solid) and `root` (the face x = 0, clamped by the benchmark).

    python3 benches/support/slender_bar.py SIZE OUT.msh     # SIZE 0.01 m: about 220k DOFs
"""
import sys

import gmsh

size, out = float(sys.argv[1]), sys.argv[2]
gmsh.initialize()
gmsh.option.setNumber("General.Terminal", 0)
gmsh.model.add("slender_bar")
gmsh.model.occ.addBox(0.0, 0.0, 0.0, 1.0, 0.1, 0.1)
gmsh.model.occ.synchronize()
gmsh.option.setNumber("Mesh.MeshSizeMin", size)
gmsh.option.setNumber("Mesh.MeshSizeMax", size)
gmsh.model.addPhysicalGroup(3, [1], name="bar")
root = gmsh.model.getEntitiesInBoundingBox(-1e-6, -1.0, -1.0, 1e-6, 1.0, 1.0, 2)
gmsh.model.addPhysicalGroup(2, [tag for _, tag in root], name="root")
gmsh.model.mesh.generate(3)
gmsh.model.mesh.setOrder(2)
gmsh.write(out)
gmsh.finalize()
