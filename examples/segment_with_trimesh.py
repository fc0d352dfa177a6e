"""Load a mesh with trimesh, segment it with morphoseg, colour its faces by region, save it.

    python examples/segment_with_trimesh.py testdata/meshes/figure.obj figure-regions.ply

(needs `pip install ./crates/python trimesh`; CI runs it.)
"""

import sys
from typing import cast

import numpy as np
import trimesh

import morphoseg


def main(source: str, target: str) -> None:
    mesh = cast(trimesh.Trimesh, trimesh.load(source, force="mesh", process=False))
    result = morphoseg.segment(mesh, regions=4)  # anything with .vertices and .faces
    print(f"{source}: {result.regions} regions, {len(result.labels)} faces")
    palette = np.random.default_rng(0).integers(64, 256, size=(result.regions, 3))
    colours = palette[result.labels].astype(np.uint8)
    coloured = trimesh.Trimesh(
        vertices=mesh.vertices, faces=mesh.faces, face_colors=colours, process=False
    )
    coloured.export(target)
    print(f"wrote {target}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
