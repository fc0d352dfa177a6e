#!/usr/bin/env bash
# Times two morphoseg binaries against each other in one sitting, rounds alternating (this
# machine is noisy: compare the two columns of one run, never runs of different days).
#
#   scripts/bench-against.sh OLD_BINARY NEW_BINARY [ROUNDS]
#
# Per round and binary: `segment` of the 1.31M-face bumpy sphere to .ply + .seg (no work
# directory), the cached re-run with a new --regions (a work directory made once before), and
# `psb` over the shared 38. Prints the median wall time and peak RSS of each, and the median of
# the per-round ratios new / old. The sphere is made once under $BENCH_DIR (default
# /tmp/morphoseg-bench) with tools/.venv (`bash tools/setup-venv.sh`).
set -euo pipefail
cd "$(dirname "$0")/.."
old=$(realpath "$1")
new=$(realpath "$2")
rounds=${3:-6}
data=${MORPHOSEG_TESTDATA:-$(realpath ../shared/testdata)}
dir=${BENCH_DIR:-/tmp/morphoseg-bench}
mkdir -p "$dir"
sphere="$dir/bumpy.ply"
if [ ! -f "$sphere" ]; then
    tools/.venv/bin/python -c "import sys; sys.path.insert(0, 'tools')
import bench_segment, curvature_reference
v, f = bench_segment.bumpy_sphere(8)
curvature_reference.write_ply('$sphere', v, f)"
fi
times="$dir/times.txt"
: > "$times"
for which in old new; do
    binary=${!which}
    rm -rf "$dir/work-$which"
    "$binary" segment "$sphere" --seg "$dir/out.seg" --work "$dir/work-$which" --quiet
done
for round in $(seq "$rounds"); do
    for which in old new; do
        binary=${!which}
        timed() { /usr/bin/time -f "$which $1 %e %M" -a -o "$times" "${@:2}" > /dev/null 2>&1; }
        timed segment "$binary" segment "$sphere" -o "$dir/out.ply" --seg "$dir/out.seg" --quiet
        timed rerun "$binary" segment "$sphere" -o "$dir/out.ply" --seg "$dir/out.seg" \
            --work "$dir/work-$which" --regions $((6 + round % 2 * 3)) --quiet
        timed psb "$binary" psb --data "$data/psb/data"
    done
done
python3 - "$times" <<'EOF'
import statistics, sys
rows = {}
for line in open(sys.argv[1]):
    which, work, seconds, kb = line.split()
    rows.setdefault((work, which), []).append((float(seconds), int(kb)))
for work in ("segment", "rerun", "psb"):
    old, new = rows[(work, "old")], rows[(work, "new")]
    ratio = statistics.median(n[0] / o[0] for o, n in zip(old, new))
    line = [f"{work:8}"]
    for name, runs in (("old", old), ("new", new)):
        median = statistics.median(s for s, _ in runs)
        rss = statistics.median(k for _, k in runs) / 1024
        line.append(f"{name} {median:.3f} s {rss:.0f} MB")
    print("  ".join(line), f"  new/old per round {ratio:.2f}")
EOF
