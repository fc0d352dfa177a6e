#!/usr/bin/env python3
"""Differential test of morphoseg's component tree and watershed cuts against Higra.

For random connected graphs (grids and planar-like triangulations, with distinct float weights
or with tied integer weights) and dual graphs of Princeton benchmark meshes, runs
`morphoseg graph-watershed` and compares with higra 0.6.13:

- the watershed cut (no filtering) with `hg.labelisation_watershed`, as partitions (exactly
  when the weights are distinct, since the cut is then unique; with ties only the number of
  regions, because both are valid cuts that break ties differently);
- the component tree with `hg.quasi_flat_zone_hierarchy`, up to isomorphism (every internal
  node as its smallest leaf, leaf count and altitude);
- N-region results by area, depth (dynamics) and volume with the exact-k cut of
  `hg.watershed_hierarchy_by_area / _by_dynamics / _by_volume` (binary hierarchy, merge-rank
  altitudes, cut at num_internal - (k - 1)): identical partitions when the k-th and (k+1)-th
  extinction values differ, the same number of regions otherwise.

    tools/.venv/bin/python tools/higra_reference.py --morphoseg target/release/morphoseg [--graphs 100]

Exits 1 on any mismatch.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import subprocess
import sys
import tempfile

import higra as hg
import numpy as np


def same_partition(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return False
    pairs = np.unique(np.stack([a, b], 1), axis=0)
    return len(pairs) == len(np.unique(a)) == len(np.unique(b))


def grid(rng, rows, cols):
    idx = np.arange(rows * cols).reshape(rows, cols)
    s = np.concatenate([idx[:, :-1].ravel(), idx[:-1, :].ravel()])
    t = np.concatenate([idx[:, 1:].ravel(), idx[1:, :].ravel()])
    return rows * cols, s, t


def planar_like(rng, rows, cols):
    """A triangulated grid with random diagonals and some edges removed (kept connected by a
    spanning comb)."""
    n, s, t = grid(rng, rows, cols)
    idx = np.arange(n).reshape(rows, cols)
    flip = rng.random((rows - 1, cols - 1)) < 0.5
    a = np.where(flip, idx[:-1, :-1], idx[:-1, 1:]).ravel()
    b = np.where(flip, idx[1:, 1:], idx[1:, :-1]).ravel()
    s, t = np.concatenate([s, a]), np.concatenate([t, b])
    comb = np.zeros(len(s), bool)
    comb[: rows * (cols - 1)] = True  # horizontal edges of every row
    vertical = np.arange(rows * (cols - 1), rows * (cols - 1) + (rows - 1) * cols)
    comb[vertical[::cols]] = True  # first column
    keep = comb | (rng.random(len(s)) < 0.8)
    order = rng.permutation(len(s))
    return n, s[order][keep[order]], t[order][keep[order]]


def weights_for(rng, m, tied):
    if tied:
        return rng.integers(0, 5, m).astype(float)
    return rng.random(m)


def run_morphoseg(binary, tmp, n, s, t, w, extra):
    edges = os.path.join(tmp, "edges.tsv")
    labels = os.path.join(tmp, "labels.txt")
    tree = os.path.join(tmp, "tree.txt")
    report = os.path.join(tmp, "report.json")
    with open(edges, "w") as out:
        out.write("# u v w\n")
        for a, b, x in zip(s, t, w):
            out.write(f"{int(a)} {int(b)} {float(x)!r}\n")
    subprocess.run([binary, "--quiet", "graph-watershed", edges, "--vertices", str(n), "--labels", labels,
                    "--report", report, "--export-tree", tree, *extra], check=True)
    parents, altitudes = [], []
    for line in open(tree):
        p, a = line.split()
        parents.append(int(p))
        altitudes.append(float(a))
    return np.loadtxt(labels, dtype=np.int64, ndmin=1), np.array(parents), np.array(altitudes), json.load(open(report))


def signature(parents, altitudes, leaves):
    n = len(parents)
    first = np.full(n, np.iinfo(np.int64).max)
    size = np.zeros(n, np.int64)
    first[:leaves] = np.arange(leaves)
    size[:leaves] = 1
    for node in range(n - 1):
        p = parents[node]
        first[p] = min(first[p], first[node])
        size[p] += size[node]
    return sorted((int(first[i]), int(size[i]), round(float(altitudes[i]), 9)) for i in range(leaves, n))


def exact_k(graph, w, attribute, k):
    fn = {"area": hg.watershed_hierarchy_by_area, "depth": hg.watershed_hierarchy_by_dynamics,
          "volume": hg.watershed_hierarchy_by_volume}[attribute]
    tree, alt = fn(graph, w, canonize_tree=False)
    leaves = tree.num_leaves()
    internal = tree.num_vertices() - leaves
    rank = np.zeros(tree.num_vertices())
    rank[leaves:] = np.arange(1, internal + 1)
    labels = hg.labelisation_horizontal_cut_from_threshold(tree, rank, internal - (k - 1))
    persistence = np.sort(alt[leaves:])[::-1]
    # Unambiguous when the last cut merge and the first kept merge differ in extinction.
    ambiguous = k >= 2 and k - 1 < len(persistence) and persistence[k - 2] == persistence[k - 1]
    return labels, ambiguous


def compare(binary, tmp, name, n, s, t, w, distinct, failures, stats):
    graph = hg.UndirectedGraph(n)
    graph.add_edges(s, t)
    labels, parents, altitudes, report = run_morphoseg(binary, tmp, n, s, t, w, [])
    higra_ws = hg.labelisation_watershed(graph, w)
    minima = len(np.unique(higra_ws))
    stats["watershed"] += 1
    if report["counts"]["regions"] != minima:
        failures.append(f"{name}: {report['counts']['regions']} regions, Higra {minima}")
    elif distinct and not same_partition(labels, higra_ws):
        failures.append(f"{name}: watershed partition differs from hg.labelisation_watershed")
    qfz, qalt = hg.quasi_flat_zone_hierarchy(graph, w)
    stats["tree"] += 1
    if signature(parents, altitudes, n) != signature(qfz.parents(), qalt, n):
        failures.append(f"{name}: component tree is not isomorphic to hg.quasi_flat_zone_hierarchy")
    for attribute in ("area", "depth", "volume"):
        for k in sorted({1, 2, 3, 5, max(1, minima // 3), max(1, minima - 1)}):
            if k > minima:
                continue
            ours, *_ = run_morphoseg(binary, tmp, n, s, t, w, ["--regions", str(k), "--attribute", attribute])
            theirs, ambiguous = exact_k(graph, w, attribute, k)
            stats["exact_k"] += 1
            count = len(np.unique(ours))
            if count != k or len(np.unique(theirs)) != k:
                failures.append(f"{name} {attribute} k={k}: {count} regions, Higra {len(np.unique(theirs))}")
            elif not ambiguous and distinct and not same_partition(ours, theirs):
                failures.append(f"{name} {attribute} k={k}: partition differs from Higra's exact-k cut")
            elif ambiguous or not distinct:
                stats["exact_k_count_only"] += 1


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--morphoseg", default="target/release/morphoseg")
    parser.add_argument("--graphs", type=int, default=40, help="random graphs of each kind")
    parser.add_argument("--psb", default=os.path.join(os.path.dirname(__file__), "../../shared/testdata/psb"),
                        help="Princeton benchmark folder (its meshes' dual graphs are compared too)")
    parser.add_argument("--psb-meshes", type=int, default=4)
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    failures, stats = [], {"watershed": 0, "tree": 0, "exact_k": 0, "exact_k_count_only": 0}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.graphs):
            for kind, make in (("grid", grid), ("planar", planar_like)):
                rows, cols = rng.integers(3, 25, 2)
                n, s, t = make(rng, int(rows), int(cols))
                tied = i % 3 == 2
                w = weights_for(rng, len(s), tied)
                compare(args.morphoseg, tmp, f"{kind}{i} {rows}x{cols}{' tied' if tied else ''}", n, s, t, w,
                        not tied, failures, stats)
        meshes = sorted(glob.glob(os.path.join(args.psb, "**", "*.off"), recursive=True))[: args.psb_meshes]
        for mesh in meshes:
            tsv = os.path.join(tmp, "dual.tsv")
            subprocess.run([args.morphoseg, "--quiet", "graph", mesh, "--map", "hinv", "--smooth", "0",
                            "--dihedral", "0", "--export-tsv", tsv], check=True,
                           capture_output=True)
            data = np.loadtxt(tsv, comments="#")
            s, t, w = data[:, 0].astype(np.int64), data[:, 1].astype(np.int64), data[:, 2]
            n = int(open(tsv).readline().split("(")[1].split()[0])
            distinct = len(np.unique(w)) == len(w)
            compare(args.morphoseg, tmp, f"psb {os.path.basename(mesh)}", n, s, t, w, distinct, failures, stats)
    print(json.dumps(stats))
    if failures:
        print("\n".join(["FAILED:"] + failures[:50]), file=sys.stderr)
        return 1
    print("all comparisons agree with Higra")
    return 0


if __name__ == "__main__":
    sys.exit(main())
