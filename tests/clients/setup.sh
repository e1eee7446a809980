#!/usr/bin/env bash
# Installs the third-party glTF clients used by facebake's tests into a cache
# outside the repo. Idempotent; concurrent runs are serialised with flock.
#
#   bash tests/clients/setup.sh           # all of them
#   bash tests/clients/setup.sh node      # npm: gltf-validator, three (package.json here)
#   bash tests/clients/setup.sh blender   # PyPI: bpy==5.0.1 in a CPython 3.11 venv
#   bash tests/clients/setup.sh web       # npm: gltfpack, playwright-core (web/package.json);
#                                         # Debian: chromium (headless, for the viewer page)
#   bash tests/clients/setup.sh ninja     # Debian: ninja-build (the per-character build example)
#
# Cache: ${FACEBAKE_CLIENTS_CACHE:-$HOME/.cache/facebake-clients}
#   node/           npm install of package.json (redone only when it changes)
#   bpy-5.0.1/      venv; run scripts with $CACHE/bpy-5.0.1/bin/python
#   web/            npm install of web/package.json (redone only when it changes)
# All progress goes to stderr; stdout stays empty.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
CACHE="${FACEBAKE_CLIENTS_CACHE:-$HOME/.cache/facebake-clients}"
BPY_VERSION=5.0.1
BPY_PY_MINOR=3.11
VENV="$CACHE/bpy-$BPY_VERSION"
# X11/GL client libraries that bpy links against even when run headless.
APT_LIBS=(libx11-6 libxext6 libxrender1 libxxf86vm1 libxfixes3 libxi6 libxkbcommon0 libsm6 libice6 libgl1 libegl1)

log() { echo "[facebake-clients] $*" >&2; }
die() { echo "[facebake-clients] ERROR: $*" >&2; exit 1; }

# locked NAME FUNC: run FUNC holding $CACHE/.NAME.lock (waits up to 30 min).
locked() {
  local lock="$CACHE/.$1.lock"
  (flock -w 1800 9 || die "timed out waiting for $lock"; "$2") 9>"$lock"
}

node_ready() {
  [[ -d "$CACHE/node/node_modules" ]] && cmp -s "$HERE/package.json" "$CACHE/node/.installed-package.json"
}

install_node() {
  node_ready && return 0   # another run finished it while we waited
  command -v node >/dev/null || die "node is not on PATH (Node.js >= 20 needed)"
  command -v npm >/dev/null || die "npm is not on PATH"
  local major; major="$(node -p 'process.versions.node.split(".")[0]')"
  (( major >= 20 )) || die "Node.js >= 20 needed, found $(node --version)"
  log "npm install (gltf-validator, three) into $CACHE/node ..."
  mkdir -p "$CACHE/node"
  rm -f "$CACHE/node/.installed-package.json"
  cp "$HERE/package.json" "$CACHE/node/package.json"
  (cd "$CACHE/node" && npm install --no-audit --no-fund --loglevel=error 1>&2) \
    || die "npm install failed in $CACHE/node"
  cp "$HERE/package.json" "$CACHE/node/.installed-package.json"
  log "node clients ready."
}

web_ready() {
  [[ -d "$CACHE/web/node_modules" ]] && cmp -s "$HERE/web/package.json" "$CACHE/web/.installed-package.json" \
    && command -v chromium >/dev/null
}

install_web() {
  web_ready && return 0
  command -v npm >/dev/null || die "npm is not on PATH"
  if ! command -v chromium >/dev/null; then
    [[ "$(id -u)" == 0 ]] || die "chromium is not installed and apt-get needs root"
    export DEBIAN_FRONTEND=noninteractive
    log "apt-get install chromium ..."
    if ! apt-get install -y --no-install-recommends chromium 1>&2; then
      apt-get update 1>&2 || die "apt-get update failed"
      apt-get install -y --no-install-recommends chromium 1>&2 || die "apt-get install chromium failed"
    fi
  fi
  log "npm install (gltfpack, playwright-core) into $CACHE/web ..."
  mkdir -p "$CACHE/web"
  rm -f "$CACHE/web/.installed-package.json"
  cp "$HERE/web/package.json" "$CACHE/web/package.json"
  (cd "$CACHE/web" && npm install --no-audit --no-fund --loglevel=error 1>&2) \
    || die "npm install failed in $CACHE/web"
  cp "$HERE/web/package.json" "$CACHE/web/.installed-package.json"
  log "web clients ready."
}

ninja_ready() { command -v ninja >/dev/null; }

install_ninja() {
  ninja_ready && return 0
  [[ "$(id -u)" == 0 ]] || die "ninja is not installed and apt-get needs root"
  export DEBIAN_FRONTEND=noninteractive
  log "apt-get install ninja-build ..."
  if ! apt-get install -y --no-install-recommends ninja-build 1>&2; then
    apt-get update 1>&2 || die "apt-get update failed"
    apt-get install -y --no-install-recommends ninja-build 1>&2 || die "apt-get install ninja-build failed"
  fi
  log "ninja ready."
}

bpy_ready() { [[ -f "$VENV/.ready" ]]; }

find_python311() {
  local c v
  for c in "${FACEBAKE_PYTHON:-}" "python$BPY_PY_MINOR" python3 "/usr/bin/python$BPY_PY_MINOR"; do
    [[ -n "$c" ]] && command -v "$c" >/dev/null 2>&1 || continue
    v="$("$c" -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null)" || continue
    if [[ "$v" == "$BPY_PY_MINOR" ]] && "$c" -c 'import venv, ensurepip' 2>/dev/null; then
      command -v "$c"; return 0
    fi
  done
  return 1
}

apt_libs() {
  [[ "$(id -u)" == 0 ]] || die "import bpy fails and installing ${APT_LIBS[*]} needs root"
  export DEBIAN_FRONTEND=noninteractive
  log "apt-get install ${APT_LIBS[*]} ..."
  if ! apt-get install -y --no-install-recommends "${APT_LIBS[@]}" 1>&2; then
    log "apt-get install failed; apt-get update and retry"
    apt-get update 1>&2 || die "apt-get update failed"
    apt-get install -y --no-install-recommends "${APT_LIBS[@]}" 1>&2 || die "apt-get install failed"
  fi
}

install_bpy() {
  bpy_ready && return 0
  local py; py="$(find_python311)" \
    || die "bpy==$BPY_VERSION needs CPython $BPY_PY_MINOR with venv/ensurepip (set FACEBAKE_PYTHON)"
  log "creating $VENV with $py and pip installing bpy==$BPY_VERSION (~1 GB) ..."
  rm -rf "$VENV"
  "$py" -m venv "$VENV" 1>&2 || die "python -m venv failed"
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check "bpy==$BPY_VERSION" 1>&2 \
    || die "pip install bpy==$BPY_VERSION failed"
  if ! "$VENV/bin/python" -c 'import bpy' >/dev/null 2>&1; then
    log "import bpy failed; installing the X11/GL libraries it needs"
    apt_libs
    "$VENV/bin/python" -c 'import bpy' 1>&2 || die "import bpy still fails after apt-get"
  fi
  touch "$VENV/.ready"
  log "bpy $BPY_VERSION ready."
}

what="${1:-all}"
case "$what" in
  all|node|blender|web|ninja) ;;
  -h|--help) sed -n '2,13p' "$0" >&2; exit 0 ;;
  *) echo "usage: setup.sh [node|blender|web|ninja]" >&2; exit 2 ;;
esac
mkdir -p "$CACHE" || die "cannot create $CACHE"
# (not "ready || install": set -e is off on the left of || and inside its callee)
if [[ "$what" == all || "$what" == node ]] && ! node_ready; then locked node install_node; fi
if [[ "$what" == all || "$what" == blender ]] && ! bpy_ready; then locked bpy install_bpy; fi
if [[ "$what" == all || "$what" == web ]] && ! web_ready; then locked web install_web; fi
if [[ "$what" == all || "$what" == ninja ]] && ! ninja_ready; then locked ninja install_ninja; fi
log "ok ($what) in $CACHE"
