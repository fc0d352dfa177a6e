#!/usr/bin/env python3
"""Boundary precision and recall against sharp edges on CAD-like meshes.

A sharp edge is an edge whose two faces meet at more than 30° (angle between the normals); a
boundary edge one whose two faces got different labels. Precision is the share of boundary
edges that are sharp, recall the share of sharp edges that are boundaries. The meshes: axis
cubes with each face an n × n grid (n = 1, 4, 16: 12, 192 and 3,072 faces) and a 2 × 1 × 0.3
slab (8 × 8 grids), written here, and `models/fandisk.obj` and `models/plate_holes.stl` from
the shared test data. Each is segmented with `--regions 6` and `--regions auto` for every
configuration given (default: `--sharp 0`, the defaults, `--sharp 4`).

    python3 scripts/cad-boundaries.py --morphoseg target/release/morphoseg ["--sharp 0" ...]
"""

import argparse
import math
import os
import shlex
import subprocess
import tempfile
from collections import defaultdict


def write_off(path, vertices, faces):
    with open(path, "w") as out:
        out.write(f"OFF\n{len(vertices)} {len(faces)} 0\n")
        out.writelines("%r %r %r\n" % v for v in vertices)
        out.writelines("3 %d %d %d\n" % f for f in faces)


def box(n, size=(1.0, 1.0, 1.0)):
    """An axis box whose six faces are n × n grids, welded and oriented outwards."""
    vertices, faces, index = [], [], {}

    def vertex(p):
        if p not in index:
            index[p] = len(vertices)
            vertices.append(p)
        return index[p]

    for axis in range(3):
        u, w = [a for a in range(3) if a != axis]
        for side in (0, 1):
            def corner(i, j):
                p = [0.0, 0.0, 0.0]
                p[axis], p[u], p[w] = float(side), i / n, j / n
                return vertex(tuple(c * s for c, s in zip(p, size)))
            # (u, w, axis) is right-handed for axes 0 and 2, left-handed for 1.
            inward = (side == 0) != (axis == 1)
            for i in range(n):
                for j in range(n):
                    a, b, c, d = corner(i, j), corner(i + 1, j), corner(i + 1, j + 1), corner(i, j + 1)
                    faces += [(a, c, b), (a, d, c)] if inward else [(a, b, c), (a, c, d)]
    return vertices, faces


def read_off(path):
    tokens = open(path).read().split()
    nv, nf = int(tokens[1]), int(tokens[2])
    at = 4
    vertices = [tuple(map(float, tokens[at + 3 * k:at + 3 * k + 3])) for k in range(nv)]
    at += 3 * nv
    faces = []
    for _ in range(nf):
        n = int(tokens[at])
        faces.append(tuple(int(x) for x in tokens[at + 1:at + 1 + n]))
        at += 1 + n
    return vertices, faces


def precision_recall(vertices, faces, labels):
    def normal(f):
        a, b, c = (vertices[v] for v in faces[f])
        u = [b[i] - a[i] for i in range(3)]
        w = [c[i] - a[i] for i in range(3)]
        n = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]]
        length = math.sqrt(sum(x * x for x in n)) or 1.0
        return [x / length for x in n]

    sides = defaultdict(list)
    for f, face in enumerate(faces):
        for k in range(3):
            a, b = face[k], face[(k + 1) % 3]
            sides[(min(a, b), max(a, b))].append(f)
    sharp = boundary = both = 0
    threshold = math.cos(math.radians(30))
    for fs in sides.values():
        if len(fs) != 2:
            continue
        f, g = fs
        is_sharp = sum(x * y for x, y in zip(normal(f), normal(g))) < threshold
        is_boundary = labels[f] != labels[g]
        sharp += is_sharp
        boundary += is_boundary
        both += is_sharp and is_boundary
    precision = both / boundary if boundary else math.nan
    recall = both / sharp if sharp else math.nan
    return precision, recall


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("configs", nargs="*", default=["--sharp 0", "", "--sharp 4"])
    parser.add_argument("--morphoseg", default="target/release/morphoseg")
    parser.add_argument("--shared", default="../shared/testdata")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        meshes = {}
        for n in (1, 4, 16):
            meshes[f"cube {n}x{n}"] = os.path.join(tmp, f"cube{n}.off")
            write_off(meshes[f"cube {n}x{n}"], *box(n))
        meshes["slab"] = os.path.join(tmp, "slab.off")
        write_off(meshes["slab"], *box(8, (2.0, 1.0, 0.3)))
        for name in ("models/fandisk.obj", "models/plate_holes.stl"):
            source = os.path.join(args.shared, name)
            if os.path.exists(source):
                meshes[name] = os.path.join(tmp, os.path.basename(name) + ".off")
                subprocess.run([args.morphoseg, "--quiet", "convert", source, meshes[name]], check=True)
        seg = os.path.join(tmp, "out.seg")
        for name, path in meshes.items():
            vertices, faces = read_off(path)
            for regions in ("6", "auto"):
                cells = []
                for config in args.configs:
                    subprocess.run([args.morphoseg, "--quiet", "segment", path, "--regions", regions,
                                    "--seg", seg, *shlex.split(config)], check=True)
                    labels = [int(x) for x in open(seg).read().split()]
                    p, r = precision_recall(vertices, faces, labels)
                    cells.append(f"[{config or 'defaults'}] {len(set(labels))} regions, "
                                 f"{p:.2f} / {r:.2f}")
                print(f"{name} ({len(faces)} faces), --regions {regions}: " + "; ".join(cells),
                      flush=True)


if __name__ == "__main__":
    main()
