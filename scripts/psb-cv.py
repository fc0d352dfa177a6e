#!/usr/bin/env python3
"""Two-fold cross-validation of segmentation parameters on the shared Princeton subset.

Each category has two models there; fold A holds the lower id of each category, fold B the
higher (guides/segmentation-cues.md). For every configuration (a list of `morphoseg psb`
options) this runs `psb --json` once, then reports each configuration's mean RI on all 38
(in sample), on A and on B, and the cross-validated RI: the configuration best on A scored on
B, the one best on B scored on A, the mean of the two held-out scores. A configuration file
has one configuration per line (options as on the command line; `#` starts a comment).

    python3 scripts/psb-cv.py configs.txt --morphoseg target/release/morphoseg
"""

import argparse
import json
import shlex
import subprocess
import sys

FOLD_A = {1, 33, 52, 73, 92, 111, 124, 142, 175, 185, 203, 236, 257, 293, 309, 324, 341, 367, 386}
FOLD_B = {9, 37, 58, 74, 98, 114, 125, 143, 180, 200, 214, 237, 260, 298, 310, 337, 353, 378, 398}
METRICS = ["rand_index", "hamming", "gce", "cut_discrepancy"]


def score(binary, data, options):
    out = subprocess.run([binary, "--quiet", "psb", "--data", data, "--json", *options],
                         check=True, capture_output=True, text=True)
    models = json.loads(out.stdout)["per_model"]
    ids = {m["model"] for m in models}
    if ids != FOLD_A | FOLD_B:
        sys.exit(f"the data folder holds models {sorted(ids ^ (FOLD_A | FOLD_B))} outside the two folds")

    def mean(fold, metric="rand_index"):
        values = [m["ours"][metric] for m in models if m["model"] in fold and m["ours"][metric] is not None]
        return sum(values) / len(values)

    result = {"A": mean(FOLD_A), "B": mean(FOLD_B)}
    for metric in METRICS:
        result[metric] = mean(FOLD_A | FOLD_B, metric)
    categories = {}
    for m in models:
        categories.setdefault(m["category"], []).append(m["ours"]["rand_index"])
    result["worst"] = max((sum(v) / len(v), c) for c, v in categories.items())
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("configs", help="file with one configuration (psb options) per line")
    parser.add_argument("--morphoseg", default="target/release/morphoseg")
    parser.add_argument("--data", default="../shared/testdata/psb/data")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    configs = []
    with open(args.configs) as lines:
        for line in lines:
            line = line.split("#", 1)[0].strip()
            if line or not configs:
                configs.append(shlex.split(line))
    rows = []
    for options in configs:
        r = score(args.morphoseg, args.data, options)
        rows.append((" ".join(options) or "(defaults)", r))
        if not args.json:
            worst = f"{r['worst'][1]} {r['worst'][0]:.3f}"
            print(f"{r['rand_index']:.4f}  A {r['A']:.4f}  B {r['B']:.4f}  H {r['hamming']:.4f}  "
                  f"GCE {r['gce']:.4f}  CD {r['cut_discrepancy']:.4f}  worst {worst}  {rows[-1][0]}",
                  flush=True)
    best_a = min(rows, key=lambda row: row[1]["A"])
    best_b = min(rows, key=lambda row: row[1]["B"])
    cv = (best_a[1]["B"] + best_b[1]["A"]) / 2
    best_all = min(rows, key=lambda row: row[1]["rand_index"])
    summary = {
        "picked_on_A": best_a[0], "its_B": best_a[1]["B"],
        "picked_on_B": best_b[0], "its_A": best_b[1]["A"],
        "cross_validated_rand_index": cv,
        "in_sample_best": best_all[0], "in_sample_rand_index": best_all[1]["rand_index"],
    }
    if args.json:
        print(json.dumps({"configurations": [{"options": o, **r} for o, r in rows], **summary}, indent=1))
    else:
        print(f"picked on A: {best_a[0]} -> B {best_a[1]['B']:.4f}")
        print(f"picked on B: {best_b[0]} -> A {best_b[1]['A']:.4f}")
        print(f"cross-validated RI {cv:.4f}; in-sample best {best_all[1]['rand_index']:.4f} ({best_all[0]})")


if __name__ == "__main__":
    main()
