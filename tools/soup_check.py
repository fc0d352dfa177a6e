#!/usr/bin/env python3
"""Reliability check (issue 20, case 14): `segment` on a 2M-triangle unwelded soup (a 100 MB
binary STL) finishes within 2 GiB of memory, and well within its time bound. Two soups: 2M
small random triangles in a cube (every one its own shell), and a 1000 x 1000 torus grid whose
2M triangles were pulled apart by 1e-5 (no two share a vertex) and shuffled.

    tools/.venv/bin/python tools/soup_check.py --morphoseg target/release/morphoseg

Memory is the gate (it does not depend on the machine's load); the time is printed and only a
runaway (over 120 s) fails, since a shared CI machine's speed varies.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

MAX_RSS_BYTES = 2 * 1024**3
MAX_SECONDS = 120.0


def write_stl(path: str, triangles: np.ndarray) -> None:
    records = np.zeros(len(triangles), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    records["v"] = triangles
    with open(path, "wb") as out:
        out.write(b"\0" * 80)
        out.write(np.uint32(len(triangles)).tobytes())
        out.write(records.tobytes())


def random_soup(n: int, rng: np.random.Generator) -> np.ndarray:
    centres = rng.random((n, 3))
    return centres[:, None, :] + rng.normal(scale=0.004, size=(n, 3, 3))


def torn_torus(n: int, rng: np.random.Generator) -> np.ndarray:
    u = np.linspace(0, 2 * np.pi, n, endpoint=False)
    uu, vv = np.meshgrid(u, u, indexing="ij")
    p = np.stack([(1 + 0.35 * np.cos(vv)) * np.cos(uu), (1 + 0.35 * np.cos(vv)) * np.sin(uu),
                  0.35 * np.sin(vv)], -1)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    a, b, c, d = p[i, j], p[(i + 1) % n, j], p[(i + 1) % n, (j + 1) % n], p[i, (j + 1) % n]
    triangles = np.concatenate([np.stack([a, b, c], 2).reshape(-1, 3, 3),
                                np.stack([a, c, d], 2).reshape(-1, 3, 3)])
    triangles += rng.normal(scale=1e-5, size=triangles.shape)
    return triangles[rng.permutation(len(triangles))]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--morphoseg", required=True)
    args = parser.parse_args()
    rng = np.random.default_rng(14)
    failed = False
    with tempfile.TemporaryDirectory() as tmp:
        for name, triangles in [("random soup", random_soup(2_000_000, rng)),
                                ("torn torus", torn_torus(1000, rng))]:
            path = os.path.join(tmp, "soup.stl")
            write_stl(path, triangles.astype("<f4"))
            del triangles
            started = time.perf_counter()
            errors = open(os.path.join(tmp, "stderr.txt"), "w+b")
            child = subprocess.Popen([args.morphoseg, "--quiet", "segment", path, "--seg",
                                      os.path.join(tmp, "soup.seg")], stderr=errors)
            # wait4 gives this child's own peak resident set (KiB on Linux).
            _, status, usage = os.wait4(child.pid, 0)
            seconds = time.perf_counter() - started
            code = os.waitstatus_to_exitcode(status)
            rss = usage.ru_maxrss * 1024
            ok = code == 0 and rss <= MAX_RSS_BYTES and seconds <= MAX_SECONDS
            print(f"soup: {name}, 2,000,000 triangles: {seconds:.1f} s, peak RSS "
                  f"{rss / 1024**3:.2f} GiB, exit {code}: {'ok' if ok else 'FAILED'}")
            if code != 0:
                errors.seek(0)
                print(errors.read().decode(errors="replace"), file=sys.stderr)
            errors.close()
            failed = failed or not ok
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
