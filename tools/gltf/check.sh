#!/usr/bin/env bash
# The .glb output against two independent readers: the Khronos glTF validator (npm, pinned in
# package.json: no error, no warning) and Blender's own importer (Debian's blender package,
# headless: one material per region, every face). Installs what is missing.
#   bash tools/gltf/check.sh target/debug/morphoseg
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
morphoseg="$(realpath "$1")"
# Each only when missing: a machine's own Node.js (not Debian's) conflicts with Debian's npm.
if ! command -v node > /dev/null; then
  (apt-get update -qq && apt-get install -y -qq nodejs npm) > /dev/null
fi
if ! command -v blender > /dev/null; then
  (apt-get update -qq && apt-get install -y -qq blender python3-numpy) > /dev/null
fi
(cd "$here" && npm ci --silent --no-audit --no-fund > /dev/null)
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
root="$here/../.."
"$morphoseg" -q segment "$root/testdata/meshes/figure.obj" --regions 4 -o "$out/figure.glb" --seg "$out/figure.seg"
"$morphoseg" -q convert "$root/testdata/meshes/figure.obj" "$out/figure.ply" --seg "$out/figure.seg" --vertex-colours
"$morphoseg" -q segment "$root/testdata/meshes/cube_quads.obj" --regions 2 -o "$out/cube.glb"
"$morphoseg" -q convert "$root/testdata/meshes/wavy_torus.obj" "$out/torus.glb"
node "$here/validate.js" "$out/figure.glb" "$out/cube.glb" "$out/torus.glb"
counted="$(blender -b --python-exit-code 1 -P "$here/blender_count.py" -- "$out/figure.glb" 2>&1 | grep '^BLENDER ' | cut -c9-)"
echo "blender: $counted"
python3 - "$counted" "$out/figure.seg" <<'PY'
import json, sys
counted = json.loads(sys.argv[1])
regions = len(set(open(sys.argv[2]).read().split()))
assert counted["objects"] == 1, counted
assert len(counted["materials"]) == regions == 4, (counted, regions)
assert counted["faces"] == 3360, counted
PY
# The --vertex-colours PLY: Blender shows one colour per region.
ply="$(blender -b --python-exit-code 1 -P "$here/blender_count.py" -- "$out/figure.ply" 2>&1 | grep '^BLENDER ' | cut -c9-)"
echo "blender (vertex-coloured PLY): $ply"
python3 - "$ply" <<'PY'
import json, sys
counted = json.loads(sys.argv[1])
assert counted["objects"] == 1 and counted["faces"] == 3360, counted
assert counted["colours"] == 4, counted
PY
echo "gltf: valid (Khronos validator), Blender imports one material per region; the vertex-coloured PLY shows one colour per region"
