#!/usr/bin/env python3
"""Five-fold cross-validation of segmentation parameters on the 95 Princeton models.

The folds are those of ../shared/testdata/psb95/README.md: five folds of 19 models, one per
category. For every configuration (a list of `morphoseg psb` options) this runs `psb --json`
once over the 95 and reports its in-sample scores. Then, for each fold in turn, it picks the
configuration with the lowest mean Rand Index error on the other four folds and scores it on
the held-out fold; the cross-validated RI is the mean of the five held-out scores, and the
spread is their standard deviation. The first configuration is the baseline (today's
defaults): the gain of the cross-validated choice over it is the mean of the 95 per-model
differences, and it passes when it is larger than twice their standard error. A configuration
file has one configuration per line (options as on the command line; `#` starts a comment; an
empty first line is the defaults).

    python3 scripts/psb-cv.py configs.txt --morphoseg target/release/morphoseg
"""

import argparse
import json
import math
import shlex
import statistics
import subprocess
import sys

FOLDS = {
    "A": [1, 32, 46, 61, 81, 101, 121, 142, 162, 184, 203, 224, 241, 293, 301, 324, 341, 367, 386],
    "B": [3, 33, 47, 63, 83, 104, 124, 143, 165, 185, 211, 236, 243, 294, 303, 327, 342, 372, 391],
    "C": [9, 34, 52, 72, 84, 110, 125, 152, 172, 186, 213, 237, 251, 296, 309, 333, 343, 378, 398],
    "D": [12, 36, 58, 73, 92, 111, 128, 156, 175, 192, 214, 238, 257, 297, 310, 337, 353, 379, 399],
    "E": [15, 37, 60, 74, 98, 114, 129, 160, 180, 200, 219, 239, 260, 298, 313, 340, 360, 380, 400],
}
ALL = {m for fold in FOLDS.values() for m in fold}
METRICS = ["rand_index", "hamming", "gce", "cut_discrepancy"]


def run_psb(binary, data, options):
    """Per-model scores of one configuration: {model: {metric: value}}, and the categories."""
    out = subprocess.run([binary, "--quiet", "psb", "--data", data, "--json", *options],
                         check=True, capture_output=True, text=True)
    models = json.loads(out.stdout)["per_model"]
    ids = {m["model"] for m in models}
    if ids != ALL:
        sys.exit(f"{data} holds models {sorted(ids ^ ALL)} outside the five folds")
    scores = {m["model"]: m["ours"] for m in models}
    categories = {m["model"]: m["category"] for m in models}
    return scores, categories


def mean_of(scores, models, metric="rand_index"):
    values = [scores[m][metric] for m in models if scores[m][metric] is not None]
    return sum(values) / len(values) if values else math.nan


def summarise(scores, categories):
    row = {metric: mean_of(scores, ALL, metric) for metric in METRICS}
    row["folds"] = {name: mean_of(scores, fold) for name, fold in FOLDS.items()}
    by_category = {}
    for model, category in categories.items():
        by_category.setdefault(category, []).append(scores[model]["rand_index"])
    row["worst"] = max((sum(v) / len(v), c) for c, v in by_category.items())
    return row


def cross_validate(rows):
    """Per fold: the configuration best on the other four, and its held-out scores."""
    picks, held_out = {}, {}
    for name, fold in FOLDS.items():
        training = ALL - set(fold)
        best = min(range(len(rows)), key=lambda i: (mean_of(rows[i]["scores"], training), i))
        picks[name] = best
        for model in fold:
            held_out[model] = rows[best]["scores"][model]["rand_index"]
    return picks, held_out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("configs", help="file with one configuration (psb options) per line")
    parser.add_argument("--morphoseg", default="target/release/morphoseg")
    parser.add_argument("--data", default="../shared/testdata/psb95/data")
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
        scores, categories = run_psb(args.morphoseg, args.data, options)
        row = {"options": " ".join(options) or "(defaults)", "scores": scores,
               **summarise(scores, categories)}
        rows.append(row)
        if not args.json:
            folds = " ".join(f"{k} {v:.4f}" for k, v in row["folds"].items())
            print(f"{row['rand_index']:.4f}  {folds}  H {row['hamming']:.4f}  GCE {row['gce']:.4f}  "
                  f"CD {row['cut_discrepancy']:.4f}  worst {row['worst'][1]} {row['worst'][0]:.3f}  "
                  f"{row['options']}", flush=True)

    picks, held_out = cross_validate(rows)
    fold_scores = {name: sum(held_out[m] for m in fold) / len(fold) for name, fold in FOLDS.items()}
    cv = sum(held_out.values()) / len(held_out)
    baseline = rows[0]["scores"]
    gains = [baseline[m]["rand_index"] - held_out[m] for m in sorted(ALL)]
    gain = sum(gains) / len(gains)
    standard_error = statistics.stdev(gains) / math.sqrt(len(gains))
    best_all = min(range(len(rows)), key=lambda i: (rows[i]["rand_index"], i))
    summary = {
        "picked": {name: rows[i]["options"] for name, i in picks.items()},
        "held_out": fold_scores,
        "cross_validated_rand_index": cv,
        "fold_spread": statistics.stdev(fold_scores.values()),
        "baseline": rows[0]["options"],
        "baseline_rand_index": rows[0]["rand_index"],
        "gain_over_baseline": gain,
        "standard_error": standard_error,
        "passes": gain > 2 * standard_error,
        "in_sample_best": rows[best_all]["options"],
        "in_sample_rand_index": rows[best_all]["rand_index"],
    }
    if args.json:
        for row in rows:
            del row["scores"]
        print(json.dumps({"configurations": rows, **summary}, indent=1))
        return
    for name in FOLDS:
        print(f"fold {name}: picked on the other four: {summary['picked'][name]} -> held out "
              f"{fold_scores[name]:.4f}")
    print(f"cross-validated RI {cv:.4f} (fold spread {summary['fold_spread']:.4f}); in-sample best "
          f"{summary['in_sample_rand_index']:.4f} ({summary['in_sample_best']})")
    verdict = "passes" if summary["passes"] else "does not pass"
    print(f"gain over the baseline ({summary['baseline']}, {summary['baseline_rand_index']:.4f}): "
          f"{gain:+.4f}, standard error {standard_error:.4f}: {verdict} the 2-SE rule")


if __name__ == "__main__":
    main()
