#!/usr/bin/env python3
"""Runs `morphoseg psb` over maps x attributes x curvature methods on a benchmark folder and
prints one markdown table of the overall scores (ByModel k). Used to choose the defaults of
`morphoseg segment`; docs/segmentation.md's sweep summary comes from it.

    python3 scripts/psb-sweep.py --morphoseg target/release/morphoseg --data ../shared/testdata/psb/data
"""

import argparse
import json
import subprocess

MAPS = ["hinv", "d", "m", "h", "k", "k2inv", "negk2", "negk2c"]
ATTRIBUTES = ["area", "depth", "volume"]


def run(binary, data, extra):
    out = subprocess.run([binary, "--quiet", "psb", "--data", data, "--json", *extra],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout)["overall"]["ours"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--morphoseg", default="target/release/morphoseg")
    parser.add_argument("--data", default="../shared/testdata/psb/data")
    parser.add_argument("--methods", default="rusinkiewicz,quadric")
    args = parser.parse_args()
    print("| method | map | smooth | dihedral | attribute | RI error | Hamming (Rm / Rf) | CD | GCE | LCE |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    configs = []
    for method in args.methods.split(","):
        for m in MAPS:
            for a in ATTRIBUTES:
                configs.append((method, m, 0, 0.0, a))
        for smooth in (1, 2, 3):
            for dihedral in (0.0, 0.5, 1.0):
                configs.append((method, "negk2c", smooth, dihedral, "volume"))
        configs.append((method, "hinv", 2, 0.5, "volume"))
        configs.append((method, "k2inv", 2, 0.5, "volume"))
    for method, m, smooth, dihedral, a in configs:
        r = run(args.morphoseg, args.data, ["--method", method, "--map", m, "--smooth", str(smooth),
                                            "--dihedral", str(dihedral), "--attribute", a])
        cd = "–" if r["cut_discrepancy"] is None else f"{r['cut_discrepancy']:.3f}"
        print(f"| {method} | {m} | {smooth} | {dihedral} | {a} | {r['rand_index']:.3f} | "
              f"{r['hamming']:.3f} ({r['hamming_rm']:.3f} / {r['hamming_rf']:.3f}) | {cd} | "
              f"{r['gce']:.3f} | {r['lce']:.3f} |", flush=True)


if __name__ == "__main__":
    main()
