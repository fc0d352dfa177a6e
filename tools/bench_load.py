#!/usr/bin/env python3
"""Load-time comparison on the same files, same run: morphoseg's parse (as timed inside
`morphoseg info --timings`, file already read) and the whole `morphoseg info` process (read +
parse + full topology analysis) against Python's `trimesh.load(..., process=False)` (read +
parse, no analysis).

Usage: bench_load.py MORPHOSEG_BINARY OUT_DIR [extra mesh files...]
Writes the 1,310,720-face icosphere in binary PLY, ASCII OFF and OBJ into OUT_DIR first.
Prints one line per file and tool, best of N runs, and the ratio trimesh / morphoseg.
"""
import json
import os
import subprocess
import sys
import time

import trimesh

RUNS = 5


def best_of(fn, runs=RUNS):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    binary, out_dir = sys.argv[1], sys.argv[2]
    extra = sys.argv[3:]
    os.makedirs(out_dir, exist_ok=True)
    sphere = trimesh.creation.icosphere(subdivisions=8)
    sphere.vertices = sphere.vertices.astype("float32").astype("float64")
    files = []
    for ext in ["ply", "off", "obj"]:
        path = os.path.join(out_dir, f"icosphere8.{ext}")
        if not os.path.exists(path):
            sphere.export(path)
        files.append(path)
    files += extra
    print(f"{'file':22} {'MB':>6} {'parse':>9} {'MB/s':>6} {'info (process)':>15} "
          f"{'trimesh.load':>13} {'MB/s':>6} {'trimesh/parse':>13}")
    for path in files:
        size = os.path.getsize(path) / 1e6
        parse = min(
            json.loads(subprocess.run([binary, "info", "--json", "--timings", path], check=True,
                                      capture_output=True).stdout)["timings_ms"]["parse"]
            for _ in range(RUNS)) / 1000
        whole = best_of(lambda: subprocess.run([binary, "info", "--json", path], check=True, stdout=subprocess.DEVNULL))
        theirs = best_of(lambda: trimesh.load(path, process=False, force="mesh"))
        print(f"{os.path.basename(path):22} {size:6.1f} {parse * 1000:6.1f} ms {size / parse:6.0f} "
              f"{whole * 1000:12.1f} ms {theirs * 1000:10.1f} ms {size / theirs:6.0f} {theirs / parse:12.1f}x")


if __name__ == "__main__":
    main()
