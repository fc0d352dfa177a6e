"""Imports a .glb or .ply into an empty Blender scene and prints what it holds as one JSON
line: `blender -b --python-exit-code 1 -P blender_count.py -- FILE.glb|FILE.ply`. For a PLY,
also the distinct colours of its colour attribute (what Blender shows)."""

import json
import sys

import bpy
import numpy

# Debian's Blender 3.4 glTF importer still uses numpy.bool, which its numpy 1.24 no longer has.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

path = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
if path.endswith(".ply"):
    # Blender 4 has the new importer; Debian's 3.4 the add-on.
    if bpy.app.version >= (4, 0, 0):
        bpy.ops.wm.ply_import(filepath=path)
    else:
        bpy.ops.import_mesh.ply(filepath=path)
else:
    bpy.ops.import_scene.gltf(filepath=path)
meshes = [o for o in bpy.context.scene.objects if o.type == "MESH"]
materials = sorted({m.name for o in meshes for m in o.data.materials})
faces = sum(len(o.data.polygons) for o in meshes)
counted = {"objects": len(meshes), "materials": materials, "faces": faces}
if path.endswith(".ply"):
    colours = set()
    for o in meshes:
        for attribute in o.data.color_attributes:
            colours.update(tuple(round(c, 3) for c in d.color[:3]) for d in attribute.data)
    counted["colours"] = len(colours)
print("BLENDER " + json.dumps(counted))
