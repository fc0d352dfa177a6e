#!/usr/bin/env bash
# Rebuilds crates/view/assets/viewer.js, the script every `morphoseg view` page embeds:
# src/viewer.js with the parts of three.js it imports (versions pinned in package-lock.json),
# minified into one classic script (no modules, so the page works from a file URL offline).
#   bash tools/view/bundle.sh            # rebuild
#   bash tools/view/bundle.sh --check    # fail if the committed bundle is not what src/ builds
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
target="$here/../../crates/view/assets/viewer.js"
(cd "$here" && npm ci --silent --no-audit --no-fund > /dev/null)
built="$(mktemp)"
trap 'rm -f "$built"' EXIT
three="$(node -p "require('$here/node_modules/three/package.json').version")"
"$here/node_modules/.bin/esbuild" "$here/src/viewer.js" --bundle --format=iife --minify \
  --legal-comments=eof --target=es2020 --log-level=warning \
  --banner:js="/* morphoseg view: tools/view/src/viewer.js bundled with three.js $three (MIT, https://threejs.org) by tools/view/bundle.sh */" \
  --outfile="$built"
if [ "${1:-}" = "--check" ]; then
  cmp -s "$built" "$target" || { echo "crates/view/assets/viewer.js is not what tools/view/src builds: run bash tools/view/bundle.sh" >&2; exit 1; }
  echo "view bundle: up to date (three.js $three)"
else
  mkdir -p "$(dirname "$target")"
  cp "$built" "$target"
  echo "wrote $target ($(wc -c < "$target") bytes, three.js $three)"
fi
