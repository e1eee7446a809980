#!/usr/bin/env bash
# Re-fits the marker maps of the real targets in ../shared/data from their landmark files,
# checks them and draws their previews (PNG next to each map, not committed).
# Usage: recipes/maps/fit_maps.sh [path/to/facebake]   (default: target/release/facebake)
set -euo pipefail
cd "$(dirname "$0")"
fb=${1:-../../target/release/facebake}
data=../../../shared/data
src=$data/animface_mocap/JawMoCap.trc   # row 0 = the neutral pose of every take
fit() { # name mesh [extra args...]
  local name=$1 mesh=$2; shift 2
  "$fb" markers fit "$mesh" "$@" --source "$src" --landmarks "$name.landmarks.yaml" \
    --out "$name.fitted.markers.yaml" > "$name.fit.txt"
  "$fb" markers preview "$mesh" "$@" --map "$name.fitted.markers.yaml" --out "/tmp/facebake-maps/$name.png" > /dev/null
  tail -n 2 "$name.fit.txt"
}
mkdir -p /tmp/facebake-maps
fit ict_facekit $data/ict_facekit/neutral.obj --units cm
fit lee_perry_smith $data/lee_perry_smith/LeePerrySmith.obj
fit suzanne_subdiv $data/suzanne/suzanne_subdiv.obj
fit suzanne_lowpoly $data/suzanne/suzanne_lowpoly.obj
# Suzanne low-poly: its usable map is the subdiv hand map carried over (all 41 points as landmarks).
"$fb" markers fit $data/suzanne/suzanne_lowpoly.obj --source "$src" --landmarks suzanne_lowpoly.all41.landmarks.yaml \
  --out suzanne_lowpoly.markers.yaml > /dev/null
"$fb" markers preview $data/suzanne/suzanne_lowpoly.obj --map suzanne_lowpoly.markers.yaml --out /tmp/facebake-maps/suzanne_lowpoly.hand.png | tail -n 1
fit mediapipe_canonical $data/mediapipe_canonical/canonical_face_model.obj --units cm
