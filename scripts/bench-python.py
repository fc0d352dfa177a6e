"""Times the Python package against the CLI and Higra in one run (issue 22's speed targets).

    python scripts/bench-python.py --morphoseg target/release/morphoseg [--mesh BUMPY.ply]

- call overhead: `segment` on a 1,000-face mesh in memory, wall time minus the report's
  stage total (median of 50);
- `segment` of a mesh from numpy arrays against `morphoseg segment`'s own stage total (the
  report's `timings_ms`), same mesh, alternating, median of 5;
- `graph_watershed` on the mesh's dual graph against `higra.labelisation_watershed` on the
  same arrays (median of 5);
- two threads segmenting two meshes against one after the other.
"""

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

import morphoseg as ms


def median_time(f, rounds):
    times = []
    for _ in range(rounds):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--morphoseg", required=True)
    parser.add_argument("--mesh", help="a big mesh (default: an icosphere of 1.31M faces)")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    tmp = Path(tempfile.mkdtemp())

    small = ms.segment(ms.Mesh(*icosphere(3))).mesh  # 1,280 faces
    overheads = []
    for _ in range(50):
        t = time.perf_counter()
        r = ms.segment(small)
        wall = (time.perf_counter() - t) * 1e3
        stages = sum(v for k, v in r.report["timings_ms"].items() if k != "total")
        overheads.append(wall - stages)
    print(f"call overhead at {len(small.faces)} faces: median {statistics.median(overheads):.3f} ms")

    if args.mesh:
        big = ms.load(args.mesh)
        path = Path(args.mesh)
    else:
        big = ms.Mesh(*icosphere(8))
        path = tmp / "sphere.ply"
        ms.save(big, path)
    vertices, faces = big.vertices, big.faces
    cli_ms, py_ms, py_wall = [], [], []
    for _ in range(args.rounds):
        report = tmp / "r.json"
        subprocess.run([args.morphoseg, "--quiet", "segment", str(path), "--report", str(report)],
                       check=True)
        cli_ms.append(sum(v for k, v in json.loads(report.read_text())["timings_ms"].items()
                          if k not in ("total", "write", "load")))
        t = time.perf_counter()
        r = ms.segment(ms.Mesh(vertices, faces))
        py_wall.append((time.perf_counter() - t) * 1e3)
        py_ms.append(sum(v for k, v in r.report["timings_ms"].items() if k not in ("total", "load")))
    print(f"segment {len(faces)} faces: CLI stages {statistics.median(cli_ms):.0f} ms, "
          f"Python from numpy {statistics.median(py_wall):.0f} ms wall "
          f"({statistics.median(py_ms):.0f} ms in stages): "
          f"{statistics.median(py_wall) / statistics.median(cli_ms):.3f}x")

    edges, weights = r.graph
    ours = median_time(lambda: ms.graph_watershed(edges, weights), args.rounds)
    try:
        import higra as hg
        graph = hg.UndirectedGraph(int(edges.max()) + 1)
        graph.add_edges(edges[:, 0], edges[:, 1])
        theirs = median_time(lambda: hg.labelisation_watershed(graph, weights), args.rounds)
        print(f"graph_watershed on {len(edges)} edges: {ours * 1e3:.0f} ms, "
              f"Higra {theirs * 1e3:.0f} ms: {theirs / ours:.2f}x")
    except ImportError:
        print(f"graph_watershed on {len(edges)} edges: {ours * 1e3:.0f} ms (no higra)")

    medium = ms.Mesh(*icosphere(6))
    one = median_time(lambda: (ms.segment(medium), ms.segment(medium)), 3)

    def two_threads() -> None:
        threads = [threading.Thread(target=ms.segment, args=(medium,)) for _ in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()

    both = median_time(two_threads, 3)
    print(f"two segmentations of {len(medium.faces)} faces: sequential {one:.2f} s, "
          f"two threads {both:.2f} s: {one / both:.2f}x")


def icosphere(subdivisions):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "crates" / "python" / "tests"))
    from test_morphoseg import sphere
    return sphere(subdivisions)


if __name__ == "__main__":
    main()
