"""Imports a .glb into an empty Blender scene and prints what it holds as one JSON line:
`blender -b --python-exit-code 1 -P blender_count.py -- FILE.glb`."""

import json
import sys

import bpy
import numpy

# Debian's Blender 3.4 glTF importer still uses numpy.bool, which its numpy 1.24 no longer has.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

path = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)
meshes = [o for o in bpy.context.scene.objects if o.type == "MESH"]
materials = sorted({m.name for o in meshes for m in o.data.materials})
faces = sum(len(o.data.polygons) for o in meshes)
print("BLENDER " + json.dumps({"objects": len(meshes), "materials": materials, "faces": faces}))
