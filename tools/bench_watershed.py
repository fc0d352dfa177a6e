#!/usr/bin/env python3
"""Component tree and watershed timings: morphoseg against Higra on the same graph, same run.

The graph is the guide's benchmark (guides/watershed-and-trees.md §6): the dual graph of the
8-times subdivided icosphere (1,310,720 vertices, 1,966,080 edges) with weights
sin 3x + cos 4y + sin 5z + amp * noise(e). morphoseg runs as the CLI (`graph-watershed`,
stage timings from its --report, peak RSS of the process); Higra runs in this process
(median of 3). Prints both and the ratio.

    tools/.venv/bin/python tools/bench_watershed.py --morphoseg target/release/morphoseg [--subdivisions 8]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import higra as hg
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from curvature_reference import icosphere  # noqa: E402


def splitmix(x: np.ndarray) -> np.ndarray:
    with np.errstate(over="ignore"):
        z = x.astype(np.uint64)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        return z ^ (z >> np.uint64(31))


def benchmark_graph(subdivisions: int, amp: float, seed: int = 12345):
    v, f = icosphere(subdivisions)
    corners = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    faces = np.concatenate([np.arange(len(f))] * 3)
    key = np.minimum(corners[:, 0], corners[:, 1]) * len(v) + np.maximum(corners[:, 0], corners[:, 1])
    order = np.lexsort((faces, key))
    key, faces = key[order], faces[order]
    first = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    assert np.all(np.diff(np.r_[first, len(key)]) == 2), "closed manifold expected"
    s, t = faces[first], faces[first + 1]
    a, b = key[first] // len(v), key[first] % len(v)
    x, y, z = (0.5 * (v[a] + v[b])).T
    with np.errstate(over="ignore"):
        e = np.arange(len(s), dtype=np.uint64) + np.uint64(seed) + np.uint64(0x9E3779B97F4A7C15)
    noise = (splitmix(e) >> np.uint64(11)).astype(np.float64) * 2.0**-53
    w = np.sin(3 * x) + np.cos(4 * y) + np.sin(5 * z) + amp * noise
    return len(f), np.minimum(s, t), np.maximum(s, t), w


def median_seconds(fn, repeats=3):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def run_morphoseg(binary, edges, n, extra, repeats=3):
    reports = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeats):
            report = os.path.join(tmp, "r.json")
            out = subprocess.run(["/usr/bin/time", "-f", "%M", binary, "--quiet", "graph-watershed", edges,
                                  "--vertices", str(n), "--labels", os.path.join(tmp, "l.txt"),
                                  "--report", report, *extra], check=True, capture_output=True, text=True)
            r = json.load(open(report))
            r["peak_rss_mib"] = int(out.stderr.strip().splitlines()[-1]) / 1024
            reports.append(r)
    pick = lambda key: statistics.median(r["timings_ms"][key] for r in reports) / 1e3  # noqa: E731
    return {"tree": pick("tree"), "watershed": pick("watershed"), "regions": reports[0]["counts"]["regions"],
            "peak_rss_mib": max(r["peak_rss_mib"] for r in reports)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--morphoseg", default="target/release/morphoseg")
    parser.add_argument("--subdivisions", type=int, default=8)
    parser.add_argument("--amp", type=float, default=0.1)
    parser.add_argument("--regions", type=int, default=20)
    args = parser.parse_args()

    n, s, t, w = benchmark_graph(args.subdivisions, args.amp)
    print(f"graph: {n} vertices, {len(s)} edges (icosphere {args.subdivisions}, amp {args.amp})")
    with tempfile.TemporaryDirectory() as tmp:
        edges = os.path.join(tmp, "edges.tsv")
        with open(edges, "w") as out:
            out.write("# u v w\n")
            out.write("\n".join(f"{a} {b} {x!r}" for a, b, x in zip(s.tolist(), t.tolist(), w.tolist())))
            out.write("\n")
        plain = run_morphoseg(args.morphoseg, edges, n, [])
        tree_only = run_morphoseg(args.morphoseg, edges, n, ["--export-tree", os.path.join(tmp, "tree.txt")], repeats=1)
        filtered = run_morphoseg(args.morphoseg, edges, n, ["--regions", str(args.regions), "--attribute", "area"])

    graph = hg.UndirectedGraph(n)
    graph.add_edges(s, t)
    bpt_s, _ = median_seconds(lambda: hg.bpt_canonical(graph, w))
    ws_s, labels = median_seconds(lambda: hg.labelisation_watershed(graph, w))

    def area_cut():
        tree, alt = hg.watershed_hierarchy_by_area(graph, w)
        return hg.labelisation_horizontal_cut_from_num_regions(tree, alt, args.regions)

    area_s, area_labels = median_seconds(area_cut)
    higra_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    rows = [
        ("component tree (morphoseg: BPT + canonical + attributes) vs hg.bpt_canonical", tree_only["tree"], bpt_s),
        ("watershed cut vs hg.labelisation_watershed", plain["watershed"], ws_s),
        (f"filter to {args.regions} by area + watershed vs watershed_hierarchy_by_area + cut",
         filtered["tree"] + filtered["watershed"], area_s),
    ]
    for name, ours, theirs in rows:
        print(f"{name}: morphoseg {ours * 1e3:.0f} ms, Higra {theirs * 1e3:.0f} ms, ratio {theirs / ours:.1f}x")
    print(f"regions: morphoseg {plain['regions']} / {filtered['regions']}, Higra {len(np.unique(labels))} / "
          f"{len(np.unique(area_labels))}")
    print(f"peak RSS: morphoseg process {max(plain['peak_rss_mib'], filtered['peak_rss_mib']):.0f} MiB, "
          f"Higra process {higra_rss:.0f} MiB (includes Python and the graph arrays)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
