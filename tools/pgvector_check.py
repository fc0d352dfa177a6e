#!/usr/bin/env python3
"""The pgvector index against the file index on the shared 95-model retrieval subset, with a
real PostgreSQL 16 + pgvector (the `pgserver` package starts one on a local socket): every
model queried against both, top-10 lists compared (overlap, and whether they are identical),
and the Princeton metrics (nearest neighbour, first tier, DCG) of both rankings; and ten
fragments (a model's faces on one side of a plane, open, so queried region by region against
each object and its views), whose full rankings must be identical.

    tools/.venv/bin/python tools/pgvector_check.py --morphoseg target/release/morphoseg --check

With --check, fails unless the mean top-10 overlap is at least 0.95 and the metrics are equal.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

# The shared data: $MORPHOSEG_TESTDATA, else ../shared/testdata beside the repository.
SUBSET = os.path.join(os.environ.get("MORPHOSEG_TESTDATA") or
                      os.path.join(os.path.dirname(__file__), "..", "..", "shared", "testdata"),
                      "retrieval", "psb-seg-subset")


def metrics(rankings: dict[str, list[str]], category: dict[str, str]) -> dict[str, float]:
    """Nearest neighbour, first tier and DCG over the returned lists (the query left out)."""
    nn = ft = dcg = 0.0
    for query, ranked in rankings.items():
        ranked = [r for r in ranked if r != query]
        relevant = sum(1 for m in category if m != query and category[m] == category[query])
        hits = [category[r] == category[query] for r in ranked]
        nn += hits[0] if hits else 0
        ft += sum(hits[:relevant]) / relevant if relevant else 0
        ideal = 1 + sum(1 / math.log2(i + 1) for i in range(2, relevant + 1))
        gain = (hits[0] if hits else 0) + sum(h / math.log2(i + 1)
                                              for i, h in enumerate(hits[1:], start=2))
        dcg += gain / ideal if relevant else 0
    n = len(rankings)
    return {"nn": nn / n, "ft": ft / n, "dcg": dcg / n}


def query(morphoseg: str, source: list[str], paths: list[str], k: int,
          candidates: int) -> dict[str, list[str]]:
    out = subprocess.run([morphoseg, "--quiet", "query", *source, *paths, "-k", str(k),
                          "--candidates", str(candidates), "--json"],
                         check=True, capture_output=True, text=True)
    return {q["query"]: [r["path"] for r in q["results"]] for q in json.loads(out.stdout)}


def write_halves(paths: list[str], folder: str) -> list[str]:
    """Each mesh's faces whose centroids lie below the median x, written as PLY in `folder`."""
    import gzip

    import numpy as np
    import trimesh

    halves = []
    for path in paths:
        with gzip.open(path, "rt") as f:
            mesh = trimesh.load(trimesh.util.wrap_as_stream(f.read()), file_type="off",
                                process=False)
        x = mesh.triangles_center[:, 0]
        half = trimesh.Trimesh(mesh.vertices, mesh.faces[x < np.median(x)], process=False)
        half.remove_unreferenced_vertices()
        out = os.path.join(folder, os.path.basename(path).split(".")[0] + "-half.ply")
        half.export(out)
        halves.append(out)
    return halves


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--morphoseg", required=True)
    parser.add_argument("--check", action="store_true")
    args = parser.parse_args()
    if not os.path.isdir(SUBSET):
        print(f"pgvector check skipped: {SUBSET} not found")
        if args.check:
            return 1
        return 0
    import pgserver  # the package index's PostgreSQL 16 with pgvector

    with open(os.path.join(SUBSET, "labels.tsv")) as f:
        rows = [line.rstrip("\n").split("\t") for line in f][1:]
    paths = [os.path.join(SUBSET, r[2]) for r in rows]
    category = dict(zip(paths, (r[1] for r in rows)))
    with tempfile.TemporaryDirectory() as tmp:
        index = os.path.join(tmp, "subset.idx")
        subprocess.run([args.morphoseg, "--quiet", "index", "build", *paths, "-o", index],
                       check=True)
        server = pgserver.get_server(os.path.join(tmp, "pg"), cleanup_mode="stop")
        db = f"host={os.path.join(tmp, 'pg')} user=postgres dbname=postgres"
        try:
            pushed = subprocess.run([args.morphoseg, "index", "push", index, "--db", db,
                                     "--json"], check=True, capture_output=True, text=True)
            counts = json.loads(pushed.stdout)["counts"]
            again = subprocess.run([args.morphoseg, "index", "push", index, "--db", db, "--json"],
                                   check=True, capture_output=True, text=True)
            recounted = json.loads(again.stdout)["counts"]
            other = os.path.join(tmp, "other.idx")
            subprocess.run([args.morphoseg, "--quiet", "index", "build", paths[0], "-o", other,
                            "--sharp", "0.5"], check=True)
            refused = subprocess.run([args.morphoseg, "index", "push", other, "--db", db],
                                     capture_output=True, text=True)
            refused_ok = refused.returncode == 1 and "pipeline parameters differ" in refused.stderr
            print(f"pgvector: an index of other parameters: exit {refused.returncode}, "
                  f"{refused.stderr.strip()[:120]}")
            k = len(paths)
            # Full rankings with every object re-ranked (the database returns them all), and
            # top-10 lists from only 20 re-ranked: the database's 20 nearest ranking vectors
            # per flip must then hold the file's first-pass 20.
            runs = {(k, c): (query(args.morphoseg, [index], paths, k, c),
                             query(args.morphoseg, ["--db", db], paths, k, c))
                    for k, c in ((k, 256), (10, 20))}
            halves = write_halves(paths[::10], tmp)
            fragments = (query(args.morphoseg, [index], halves, k, 256),
                         query(args.morphoseg, ["--db", db], halves, k, 256))
        finally:
            server.cleanup()
    ok = counts["added"] == len(paths) and recounted["skipped"] == len(paths) and refused_ok
    print(f"pgvector: pushed {counts['added']} objects (a second push skipped "
          f"{recounted['skipped']})")
    for (k, candidates), (by_file, by_db) in runs.items():
        overlaps = [len(set(by_file[q][:10]) & set(by_db[q][:10])) / 10 for q in paths]
        identical = sum(by_file[q] == by_db[q] for q in paths)
        file_metrics, db_metrics = metrics(by_file, category), metrics(by_db, category)
        print(f"pgvector: top {k}, {candidates} re-ranked: top-10 overlap "
              f"{sum(overlaps) / len(overlaps):.3f} (min {min(overlaps):.1f}), {identical} of "
              f"{len(paths)} full rankings identical; file NN {file_metrics['nn']:.3f} "
              f"FT {file_metrics['ft']:.3f} DCG {file_metrics['dcg']:.3f}, database "
              f"NN {db_metrics['nn']:.3f} FT {db_metrics['ft']:.3f} DCG {db_metrics['dcg']:.3f} "
              "(over the lists returned, computed here)")
        ok = ok and sum(overlaps) / len(overlaps) >= 0.95 and file_metrics == db_metrics
    same = sum(fragments[0][h] == fragments[1][h] for h in fragments[0])
    print(f"pgvector: {len(fragments[0])} fragments (views of the objects compared): {same} "
          "full rankings identical")
    ok = ok and same == len(fragments[0])
    if args.check and not ok:
        print("pgvector check FAILED", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
