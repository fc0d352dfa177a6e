#!/usr/bin/env python3
"""End-to-end segmentation speed on a 1.3M-face mesh: morphoseg against the same pipeline built
from the reference libraries, same mesh, same run.

The mesh is the 8-times subdivided icosphere with a bumpy radial displacement
(r = 1 + 0.08 sin 5x sin 6y sin 7z), written as binary PLY. morphoseg runs
`segment MESH --regions 20 -o out.ply --seg out.seg` (file to files, whole process), then a
cached re-run with `--regions 12` and `--work`. The reference pipeline: libigl
`principal_curvature` (radius 2), the edge map negk2c = max(0, -k2) on endpoint-averaged
curvatures scaled by sqrt(area / 4 pi) (numpy), Higra `watershed_hierarchy_by_volume` with face
areas, and the exact-k cut (binary tree, merge-rank threshold).

    tools/.venv/bin/python tools/bench_segment.py --morphoseg target/release/morphoseg

`--versus "OPTIONS"` instead times `segment` with the defaults against `segment OPTIONS` (e.g.
the old defaults), alternating, `--repeat` times each, and prints both medians and their
difference: what a change of defaults costs, measured in one run.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from curvature_reference import icosphere, write_ply  # noqa: E402


def bumpy_sphere(subdivisions: int):
    v, f = icosphere(subdivisions)
    x, y, z = v.T
    r = 1.0 + 0.08 * np.sin(5 * x) * np.sin(6 * y) * np.sin(7 * z)
    return v * r[:, None], f


def timed(cmd):
    start = time.perf_counter()
    out = subprocess.run(["/usr/bin/time", "-f", "%M", *cmd], check=True, capture_output=True, text=True)
    return time.perf_counter() - start, int(out.stderr.strip().splitlines()[-1]) / 1024


def reference_pipeline(v, f, k):
    import higra as hg
    import igl

    stages = {}
    start = time.perf_counter()
    _, _, pv1, pv2, _ = igl.principal_curvature(v, f, 2)
    stages["curvature (libigl, radius 2)"] = time.perf_counter() - start
    start = time.perf_counter()
    kmin = np.minimum(pv1, pv2)
    areas = 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
    length = np.sqrt(areas.sum() / (4 * np.pi))
    corners = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    faces = np.tile(np.arange(len(f)), 3)
    key = np.minimum(corners[:, 0], corners[:, 1]) * len(v) + np.maximum(corners[:, 0], corners[:, 1])
    order = np.lexsort((faces, key))
    key, faces = key[order], faces[order]
    first = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    s, t = faces[first], faces[first + 1]
    a, b = key[first] // len(v), key[first] % len(v)
    w = np.maximum(0.0, -0.5 * length * (kmin[a] + kmin[b]))
    graph = hg.UndirectedGraph(len(f))
    graph.add_edges(s, t)
    stages["dual graph + map (numpy, Higra graph)"] = time.perf_counter() - start
    start = time.perf_counter()
    tree, alt = hg.watershed_hierarchy_by_volume(graph, w, vertex_area=areas, canonize_tree=False)
    leaves = tree.num_leaves()
    internal = tree.num_vertices() - leaves
    rank = np.zeros(tree.num_vertices())
    rank[leaves:] = np.arange(1, internal + 1)
    labels = hg.labelisation_horizontal_cut_from_threshold(tree, rank, internal - (k - 1))
    stages["volume hierarchy + exact-k cut (Higra)"] = time.perf_counter() - start
    return stages, len(np.unique(labels))


def versus(args) -> int:
    v, f = bumpy_sphere(args.subdivisions)
    print(f"mesh: {len(f)} faces, {len(v)} vertices (bumpy icosphere {args.subdivisions})")
    runs = {"defaults": [], args.versus: []}
    with tempfile.TemporaryDirectory() as tmp:
        mesh = os.path.join(tmp, "bumpy.ply")
        write_ply(mesh, v, f)
        for _ in range(args.repeat):
            for label, extra in (("defaults", []), (args.versus, args.versus.split())):
                seconds, rss = timed([args.morphoseg, "--quiet", "segment", mesh, "--regions", "20",
                                      "--seg", os.path.join(tmp, "o.seg"), *extra])
                runs[label].append((seconds, rss))
    medians = {}
    for label, times in runs.items():
        seconds = sorted(t for t, _ in times)
        medians[label] = seconds[len(seconds) // 2]
        print(f"segment {label}: median {medians[label]:.2f} s (min {seconds[0]:.2f}, max {seconds[-1]:.2f}), "
              f"peak RSS {max(r for _, r in times):.0f} MiB, {len(seconds)} runs")
    print(f"defaults minus `{args.versus}`: {medians['defaults'] - medians[args.versus]:+.2f} s")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--morphoseg", default="target/release/morphoseg")
    parser.add_argument("--subdivisions", type=int, default=8)
    parser.add_argument("--skip-reference", action="store_true")
    parser.add_argument("--versus", metavar="OPTIONS", help="time the defaults against these segment options")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    if args.versus is not None:
        return versus(args)
    v, f = bumpy_sphere(args.subdivisions)
    print(f"mesh: {len(f)} faces, {len(v)} vertices (bumpy icosphere {args.subdivisions})")
    with tempfile.TemporaryDirectory() as tmp:
        mesh = os.path.join(tmp, "bumpy.ply")
        write_ply(mesh, v, f)
        out = lambda name: os.path.join(tmp, name)  # noqa: E731
        first, rss = timed([args.morphoseg, "--quiet", "segment", mesh, "--regions", "20", "-o", out("o.ply"),
                            "--seg", out("o.seg")])
        cold, _ = timed([args.morphoseg, "--quiet", "segment", mesh, "--regions", "20", "--seg", out("w.seg"),
                         "--work", out("work")])
        rerun, rss_cached = timed([args.morphoseg, "--quiet", "segment", mesh, "--regions", "12", "--seg",
                                   out("w12.seg"), "--work", out("work")])
    print(f"morphoseg segment, file to .ply + .seg: {first:.2f} s, peak RSS {rss:.0f} MiB")
    print(f"morphoseg segment --work (first run, writes the cache): {cold:.2f} s")
    print(f"morphoseg segment --work, new --regions (cached curvature and graph): {rerun:.2f} s, "
          f"peak RSS {rss_cached:.0f} MiB")
    if not args.skip_reference:
        stages, regions = reference_pipeline(v, f, 20)
        total = sum(stages.values())
        for name, seconds in stages.items():
            print(f"reference {name}: {seconds:.2f} s")
        print(f"reference pipeline (in memory, no file IO): {total:.2f} s, {regions} regions; "
              f"ratio {total / first:.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
