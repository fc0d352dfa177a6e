#!/usr/bin/env python3
"""Writes testdata/meshes/wavy_torus.obj: the README's segmentation sample, a torus whose tube
radius varies three times around the ring (r = 0.4 + 0.08 sin 3u), 48 x 24 quads split into
2,304 triangles. Small, synthetic, closed, genus 1, with clear concave waists to cut at."""

import math
import os

RINGS, SIDES = 48, 24
here = os.path.dirname(os.path.abspath(__file__))
path = os.path.join(here, "..", "testdata", "meshes", "wavy_torus.obj")
lines = ["# wavy torus: scripts/make-sample-mesh.py"]
for i in range(RINGS):
    for j in range(SIDES):
        u = 2 * math.pi * i / RINGS
        v = 2 * math.pi * j / SIDES
        r = 0.4 + 0.08 * math.sin(3 * u)
        rho = 1.0 + r * math.cos(v)
        lines.append(f"v {rho * math.cos(u):.6f} {rho * math.sin(u):.6f} {r * math.sin(v):.6f}")
for i in range(RINGS):
    for j in range(SIDES):
        a = i * SIDES + j + 1
        b = i * SIDES + (j + 1) % SIDES + 1
        c = ((i + 1) % RINGS) * SIDES + j + 1
        d = ((i + 1) % RINGS) * SIDES + (j + 1) % SIDES + 1
        lines.append(f"f {a} {b} {d}")
        lines.append(f"f {a} {d} {c}")
with open(path, "w") as out:
    out.write("\n".join(lines) + "\n")
print(path)
