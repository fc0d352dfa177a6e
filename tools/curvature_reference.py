#!/usr/bin/env python3
"""Curvature accuracy and speed: morphoseg against libigl and pymeshlab on analytic surfaces.

Generates irregularly sampled meshes whose true principal curvatures are known (sphere,
ellipsoid, torus, open cylinder; ~5k and ~100k faces; clean and with Gaussian noise along the
true normal of 0.02 and 0.1 x mean edge length), runs every estimator on the same files and
scores H = (k1 + k2)/2 and K = k1 k2 against the analytic values at the un-noised points
(RMS and max error; the cylinder only on |z| < 0.6, away from its open ends).

Estimators: morphoseg `rusinkiewicz` and `quadric` (default rings) through the CLI
(`--export-tsv`), libigl `principal_curvature` at radius 2 and 5 (5 is libigl's default),
pymeshlab's `Quadric Fitting` principal-direction filter and its discrete (Meyer) operators.

    tools/.venv/bin/python tools/curvature_reference.py --morphoseg target/release/morphoseg
    ... --sizes small --check      # what CI runs: small meshes, fails on a regression

--check fails when morphoseg's quadric fit at 5 rings has a larger H RMS error than libigl's
default (radius 5) on any mesh by more than 10 %. (`morphoseg_quadric` is the default,
6 rings; `morphoseg_quadric5` the comparison at libigl's support.)
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

import numpy as np

SEED = 20261214


# ---------------------------------------------------------------- meshes


def icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    t = (1.0 + math.sqrt(5.0)) / 2.0
    v = np.array(
        [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
         (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)],
        dtype=float,
    )
    f = np.array(
        [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)],
        dtype=np.int64,
    )
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    for _ in range(subdivisions):
        edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        keys = np.minimum(edges[:, 0], edges[:, 1]) * len(v) + np.maximum(edges[:, 0], edges[:, 1])
        unique, inverse = np.unique(keys, return_inverse=True)
        a, b = unique // len(v), unique % len(v)
        mid = v[a] + v[b]
        mid /= np.linalg.norm(mid, axis=1, keepdims=True)
        ids = len(v) + inverse.reshape(3, -1)
        ab, bc, ca = ids[0], ids[1], ids[2]
        f = np.concatenate([
            np.stack([f[:, 0], ab, ca], 1), np.stack([f[:, 1], bc, ab], 1),
            np.stack([f[:, 2], ca, bc], 1), np.stack([ab, bc, ca], 1)])
        v = np.concatenate([v, mid])
    return v, f


def mean_edge(v: np.ndarray, f: np.ndarray) -> float:
    e = np.concatenate([v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 1]], v[f[:, 0]] - v[f[:, 2]]])
    return float(np.linalg.norm(e, axis=1).mean())


def grid_faces(rings: int, sides: int, wrap_rings: bool) -> np.ndarray:
    faces = []
    last = rings if wrap_rings else rings - 1
    for i in range(last):
        for j in range(sides):
            a = i * sides + j
            b = i * sides + (j + 1) % sides
            c = ((i + 1) % rings) * sides + j
            d = ((i + 1) % rings) * sides + (j + 1) % sides
            faces += [(a, b, d), (a, d, c)]
    return np.array(faces, dtype=np.int64)


@dataclass
class Surface:
    name: str
    v: np.ndarray  # vertices exactly on the surface
    f: np.ndarray
    normal: np.ndarray  # true unit normals
    k1: np.ndarray  # true signed max curvature
    k2: np.ndarray
    scored: np.ndarray  # boolean mask of the vertices that count


def sphere_like(subdivisions: int, axes: tuple[float, float, float], name: str, rng) -> Surface:
    v, f = icosphere(subdivisions)
    # Tangential jitter of up to 0.25 mean edge, then back onto the sphere: irregular sampling.
    h = mean_edge(v, f)
    step = rng.uniform(-1.0, 1.0, v.shape) * 0.25 * h / math.sqrt(3.0)
    step -= (step * v).sum(1, keepdims=True) * v
    v = v + step
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    a, b, c = axes
    p = v * np.array(axes)
    grad = p / np.array(axes) ** 2
    s = (grad**2).sum(1)
    n = grad / np.sqrt(s)[:, None]
    K = 1.0 / (a * a * b * b * c * c * s * s)
    H = (a * a + b * b + c * c - (p**2).sum(1)) / (2.0 * a * a * b * b * c * c * s**1.5)
    gap = np.sqrt(np.maximum(H * H - K, 0.0))
    return Surface(name, p, f, n, H + gap, H - gap, np.ones(len(p), bool))


def torus(rings: int, sides: int, rng, big_r=1.0, r=0.4) -> Surface:
    i, j = np.meshgrid(np.arange(rings), np.arange(sides), indexing="ij")
    u = 2 * math.pi * (i + rng.uniform(-0.25, 0.25, i.shape)) / rings
    w = 2 * math.pi * (j + rng.uniform(-0.25, 0.25, j.shape)) / sides
    u, w = u.ravel(), w.ravel()
    rho = big_r + r * np.cos(w)
    p = np.stack([rho * np.cos(u), rho * np.sin(u), r * np.sin(w)], 1)
    n = np.stack([np.cos(w) * np.cos(u), np.cos(w) * np.sin(u), np.sin(w)], 1)
    k_tube = np.full(len(p), 1.0 / r)
    k_ring = np.cos(w) / rho
    f = grid_faces(rings, sides, wrap_rings=True)[:, [0, 2, 1]]  # outward
    return Surface(f"torus{len(f)}", p, f, n, np.maximum(k_tube, k_ring),
                   np.minimum(k_tube, k_ring), np.ones(len(p), bool))


def cylinder(rings: int, sides: int, rng, r=0.5, length=2.0) -> Surface:
    i, j = np.meshgrid(np.arange(rings), np.arange(sides), indexing="ij")
    di = rng.uniform(-0.25, 0.25, i.shape)
    di[0, :] = di[-1, :] = 0.0
    z = length * ((i + di) / (rings - 1) - 0.5)
    a = 2 * math.pi * (j + rng.uniform(-0.25, 0.25, j.shape)) / sides
    z, a = z.ravel(), a.ravel()
    p = np.stack([r * np.cos(a), r * np.sin(a), z], 1)
    n = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], 1)
    f = grid_faces(rings, sides, wrap_rings=False)
    return Surface(f"cylinder{len(f)}", p, f, n, np.full(len(p), 1.0 / r), np.zeros(len(p)),
                   np.abs(z) < 0.6)


def surfaces(size: str, rng) -> list[Surface]:
    if size == "small":
        return [
            sphere_like(4, (1, 1, 1), "sphere5120", rng),
            sphere_like(4, (1, 0.7, 0.5), "ellipsoid5120", rng),
            torus(78, 32, rng),
            cylinder(40, 64, rng),
        ]
    return [
        sphere_like(6, (1, 1, 1), "sphere81920", rng),
        sphere_like(6, (1, 0.7, 0.5), "ellipsoid81920", rng),
        torus(355, 141, rng),
        cylinder(178, 282, rng),
    ]


def write_ply(path: str, v: np.ndarray, f: np.ndarray) -> None:
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {len(v)}\nproperty double x\nproperty double y\nproperty double z\n"
        f"element face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    faces = np.zeros(len(f), dtype=[("n", "u1"), ("i", "<i4", 3)])
    faces["n"] = 3
    faces["i"] = f
    with open(path, "wb") as out:
        out.write(header.encode())
        out.write(np.ascontiguousarray(v, dtype="<f8").tobytes())
        out.write(faces.tobytes())


# ---------------------------------------------------------------- estimators


def run_morphoseg(binary: str, mesh_path: str, method: str, tmp: str, extra=()):
    tsv = os.path.join(tmp, "curv.tsv")
    out = subprocess.run(
        [binary, "--quiet", "curvature", mesh_path, "--method", method, *extra, "--export-tsv", tsv,
         "--json"], check=True, capture_output=True, text=True)
    seconds = json.loads(out.stdout)["timings_ms"]["curvature"] / 1e3
    data = np.loadtxt(tsv, skiprows=1, usecols=(0, 1))
    return data[:, 0], data[:, 1], seconds


def run_igl(v, f, radius):
    import igl

    start = time.perf_counter()
    result = igl.principal_curvature(v, f, radius)
    seconds = time.perf_counter() - start
    pv1, pv2 = np.asarray(result[2]), np.asarray(result[3])
    return np.maximum(pv1, pv2), np.minimum(pv1, pv2), seconds


def run_pymeshlab_quadric(v, f):
    import pymeshlab

    values, seconds = [], 0.0
    for colour in ("Max Curvature", "Min Curvature"):
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(vertex_matrix=v, face_matrix=f.astype(np.int32)))
        start = time.perf_counter()
        ms.compute_curvature_principal_directions_per_vertex(
            method="Quadric Fitting", curvcolormethod=colour)
        seconds += time.perf_counter() - start
        values.append(ms.current_mesh().vertex_scalar_array().copy())
    a, b = values
    return np.maximum(a, b), np.minimum(a, b), seconds


def run_pymeshlab_discrete(v, f):
    import pymeshlab

    values, seconds = [], 0.0
    for kind in ("Mean Curvature", "Gaussian Curvature"):
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(vertex_matrix=v, face_matrix=f.astype(np.int32)))
        start = time.perf_counter()
        ms.compute_scalar_by_discrete_curvature_per_vertex(curvaturetype=kind)
        seconds += time.perf_counter() - start
        values.append(ms.current_mesh().vertex_scalar_array().copy())
    h, k = values
    gap = np.sqrt(np.maximum(h * h - k, 0.0))
    return h + gap, h - gap, seconds


# ---------------------------------------------------------------- scoring


def score(surface: Surface, kmax, kmin):
    mask = surface.scored
    h_true = 0.5 * (surface.k1 + surface.k2)[mask]
    k_true = (surface.k1 * surface.k2)[mask]
    h = 0.5 * (kmax + kmin)[mask]
    k = (kmax * kmin)[mask]
    dh, dk = h - h_true, k - k_true
    return {
        "h_rms": float(np.sqrt(np.mean(dh * dh))), "h_max": float(np.abs(dh).max()),
        "k_rms": float(np.sqrt(np.mean(dk * dk))), "k_max": float(np.abs(dk).max()),
    }


def speed(binary: str) -> int:
    """Seconds per estimator on the regular 8-times subdivided icosphere, same run."""
    v, f = icosphere(8)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "icosphere8.ply")
        write_ply(path, v, f)
        rows = []
        for rings in (5, 6):
            ours = min(run_morphoseg_timed(binary, path, ["--method", "quadric", "--rings", str(rings)])
                       for _ in range(3))
            theirs = run_igl(v, f, rings)[2]
            rows.append((f"quadric rings {rings}", ours, f"libigl principal_curvature radius {rings}", theirs))
        rusink = min(run_morphoseg_timed(binary, path, ["--method", "rusinkiewicz"]) for _ in range(3))
    print(f"icosphere: {len(f)} faces, {len(v)} vertices")
    for name, ours, reference, theirs in rows:
        print(f"morphoseg {name}: {ours:.3f} s (best of 3) | {reference}: {theirs:.2f} s | ratio {theirs / ours:.1f}x")
    print(f"morphoseg rusinkiewicz: {rusink:.3f} s (best of 3)")
    return 0


def run_morphoseg_timed(binary: str, mesh_path: str, method_args: list[str]) -> float:
    out = subprocess.run([binary, "--quiet", "curvature", mesh_path, *method_args, "--json"],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout)["timings_ms"]["curvature"] / 1e3


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--morphoseg", default="target/release/morphoseg")
    parser.add_argument("--sizes", default="small,large", help="small, large or both")
    parser.add_argument("--noise", default="0,0.02,0.1")
    parser.add_argument("--json", help="write all scores here")
    parser.add_argument("--check", action="store_true", help="fail on an accuracy regression")
    parser.add_argument("--speed", action="store_true",
                        help="only time the estimators on the 1,310,720-face unit icosphere")
    args = parser.parse_args()
    if args.speed:
        return speed(args.morphoseg)

    rng = np.random.default_rng(SEED)
    noises = [float(x) for x in args.noise.split(",")]
    rows, failures = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for size in args.sizes.split(","):
            for surface in surfaces(size, rng):
                h = mean_edge(surface.v, surface.f)
                for noise in noises:
                    v = surface.v + surface.normal * (rng.normal(size=(len(surface.v), 1)) * noise * h)
                    path = os.path.join(tmp, "mesh.ply")
                    write_ply(path, v, surface.f)
                    estimators = {
                        "morphoseg_rusinkiewicz": lambda: run_morphoseg(args.morphoseg, path, "rusinkiewicz", tmp),
                        "morphoseg_quadric": lambda: run_morphoseg(args.morphoseg, path, "quadric", tmp),
                        "morphoseg_quadric5": lambda: run_morphoseg(args.morphoseg, path, "quadric", tmp,
                                                                    ("--rings", "5")),
                        "igl_k2": lambda: run_igl(v, surface.f, 2),
                        "igl_k5": lambda: run_igl(v, surface.f, 5),
                        "ml_quadric": lambda: run_pymeshlab_quadric(v, surface.f),
                        "ml_discrete": lambda: run_pymeshlab_discrete(v, surface.f),
                    }
                    result = {"mesh": surface.name, "faces": len(surface.f), "noise": noise}
                    for name, estimate in estimators.items():
                        kmax, kmin, seconds = estimate()
                        result[name] = score(surface, kmax, kmin) | {"seconds": seconds}
                    rows.append(result)
                    # Same support as libigl's default: 5 rings.
                    ours, igl5 = result["morphoseg_quadric5"]["h_rms"], result["igl_k5"]["h_rms"]
                    if ours > 1.1 * igl5:
                        failures.append(f"{surface.name} noise {noise}: quadric H rms {ours:.4g} > 1.1 x libigl {igl5:.4g}")
                    print(f"{surface.name:>15} n{noise:<4} " + "  ".join(
                        f"{name} {result[name]['h_rms']:.3g}/{result[name]['k_rms']:.3g} ({result[name]['seconds']:.2f}s)"
                        for name in estimators), flush=True)

    print()
    names = [k for k in rows[0] if k not in ("mesh", "faces", "noise")]
    print("| mesh | noise | " + " | ".join(names) + " |")
    print("|---|---|" + "---|" * len(names))
    for row in rows:
        print(f"| {row['mesh']} | {row['noise']} | " + " | ".join(
            f"{row[n]['h_rms']:.3g} / {row[n]['k_rms']:.3g}" for n in names) + " |")
    print("\n(H rms / K rms; seconds per estimator in the JSON)")
    if args.json:
        with open(args.json, "w") as out:
            json.dump(rows, out, indent=1)
    if args.check and failures:
        print("\n".join(["FAILED:"] + failures), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
