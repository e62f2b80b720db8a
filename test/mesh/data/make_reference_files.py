#!/usr/bin/env python3
"""Writes the third-party reference meshes that test/mesh/reference_files_test.cpp reads.

Made once with the PyPI packages gmsh 4.15.2 and meshio 5.3.5 (not project dependencies; the files are
committed):  python3 -m venv /tmp/v && /tmp/v/bin/pip install gmsh==4.15.2 meshio==5.3.5 &&
             /tmp/v/bin/python make_reference_files.py

Geometry: two boxes [0, 0.02] x [0, 0.01] x [0, 0.01] m and [0.02, 0.03] x [0, 0.01] x [0, 0.01] m
sharing the face x = 0.02 (fragmented, so the mesh conforms there), physical volumes 3 ("left") and
4 ("right"), physical surface 7 on the left box's x = 0 face (lower-dimensional elements the
readers must skip).
"""
import gmsh
import meshio

gmsh.initialize()
gmsh.option.setNumber("General.Terminal", 0)
gmsh.model.add("two_boxes")
left = gmsh.model.occ.addBox(0, 0, 0, 0.02, 0.01, 0.01)
right = gmsh.model.occ.addBox(0.02, 0, 0, 0.01, 0.01, 0.01)
gmsh.model.occ.fragment([(3, left)], [(3, right)])
gmsh.model.occ.synchronize()
volumes = sorted(gmsh.model.getEntities(3), key=lambda e: gmsh.model.occ.getCenterOfMass(*e)[0])
gmsh.model.addPhysicalGroup(3, [volumes[0][1]], 3, "left")
gmsh.model.addPhysicalGroup(3, [volumes[1][1]], 4, "right")
x0 = [s for s in gmsh.model.getEntities(2) if abs(gmsh.model.occ.getCenterOfMass(*s)[0]) < 1e-12]
gmsh.model.addPhysicalGroup(2, [x0[0][1]], 7, "clamp")
gmsh.option.setNumber("Mesh.MeshSizeMax", 0.004)
gmsh.model.mesh.generate(3)
gmsh.option.setNumber("Mesh.Binary", 0)
gmsh.option.setNumber("Mesh.MshFileVersion", 2.2)
gmsh.write("gmsh_two_boxes_v22.msh")
gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
gmsh.write("gmsh_two_boxes_v41.msh")
gmsh.finalize()

m = meshio.read("gmsh_two_boxes_v41.msh")
tets = meshio.Mesh(m.points, [("tetra", m.cells_dict["tetra"])])
meshio.write("meshio_two_boxes_v42.vtk", tets, file_format="vtk42", binary=False)
print(len(m.points), "nodes", len(m.cells_dict["tetra"]), "tets")
