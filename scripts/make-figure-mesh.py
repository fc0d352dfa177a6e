#!/usr/bin/env python3
"""Writes testdata/meshes/figure.obj: the README's quick-start sample, a body sphere (r 1) with
a head sphere (r 0.6) and two thin arms (cylinders, r 0.16) joined by manifold3d's union, so
every part meets the body along a concave crease and the arms are much thinner than what they
join. 3,360 triangles, closed, oriented. Needs the reference venv (`bash tools/setup-venv.sh`):

    tools/.venv/bin/python scripts/make-figure-mesh.py
"""

import os

import manifold3d as m3d
import numpy as np

body = m3d.Manifold.sphere(1.0, 64)
head = m3d.Manifold.sphere(0.6, 48).translate([0, 0, 1.35])
arm = m3d.Manifold.cylinder(1.3, 0.16, 0.16, 24).rotate([0, 90, 0])
arms = arm.translate([0.2, 0, 0.15]) + arm.rotate([0, 0, 180]).translate([-0.2, 0, 0.15])
mesh = (body + head + arms).to_mesh()
vertices = np.asarray(mesh.vert_properties)[:, :3]
faces = np.asarray(mesh.tri_verts)
here = os.path.dirname(os.path.abspath(__file__))
path = os.path.join(here, "..", "testdata", "meshes", "figure.obj")
with open(path, "w") as out:
    out.write("# figure: scripts/make-figure-mesh.py\n")
    out.writelines(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in vertices)
    out.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces)
print(path, len(vertices), "vertices", len(faces), "faces")
