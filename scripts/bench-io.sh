#!/usr/bin/env bash
# Times `morphoseg info` (whole process: load + topology analysis) against Python's
# trimesh.load (parse only) on the same files, same run. Then runs the Rust load benchmarks.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
python="$(tools/setup-venv.sh)"
cargo build --release -q -p morphoseg-cli
shared="${MORPHOSEG_TESTDATA:-$root/../shared/testdata}"
extra=()
for f in models/igea.ply models/nefertiti.obj broken/StanfordBunny.ply models/armadillo.obj; do
  [ -f "$shared/$f" ] && extra+=("$shared/$f")
done
"$python" tools/bench_load.py target/release/morphoseg bench-out "${extra[@]}"
if [ "${1:-}" != "--no-cargo-bench" ]; then
  cargo bench -p morphoseg-io --bench io
fi
