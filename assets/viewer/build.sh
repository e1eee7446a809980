#!/usr/bin/env bash
# Rebuilds three.bundle.min.js (the viewer page's vendored three.js) from the npm packages
# pinned below; the bake never runs this: the bundle is committed and compiled into the
# binary (include_str!), so `cargo build` and a bake need no network and no npm.
#   bash assets/viewer/build.sh
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"
npm init -y >/dev/null
npm install --no-audit --no-fund --loglevel=error three@0.187.0 esbuild@0.25 1>&2
cp "$HERE/entry.js" .
npx esbuild entry.js --bundle --minify --format=iife --global-name=FACEBAKE_THREE \
  --legal-comments=none --outfile="$HERE/three.bundle.min.js"
cp node_modules/three/LICENSE "$HERE/LICENSE-three.txt"
