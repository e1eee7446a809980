#!/usr/bin/env bash
# Builds the fuzz corpora in tests/fuzz/corpus/<target> (not committed) from the project's
# own files (fixtures/, recipes/, tests/fuzz/seeds/) and, when present, the real files in
# ../shared/data (never copied into the project). Large files are cut to their first
# 64 KiB (their headers and first rows are what the readers branch on); the CSV target's
# and Live Link take inputs get a first byte that picks the reader's options (src/tools/fuzz.rs).
# Usage: bash tests/fuzz/seed.sh [DATA_DIR]   (default ../shared/data beside the project)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
data="${1:-$root/../shared/data}"
out="$here/corpus"
rm -rf "$out"
python3 - "$root" "$data" "$out" "$here/seeds" <<'PY'
import base64, hashlib, json, os, sys
root, data, out, seeds = sys.argv[1:5]
CUT = 64 << 10
targets = "trc c3d csv gltf obj recipe marker_map eval_recipe livelink".split()
for t in targets:
    os.makedirs(os.path.join(out, t), exist_ok=True)
count = dict.fromkeys(targets, 0)

def put(target, blob):
    blob = blob[:CUT] if len(blob) > CUT else blob
    name = hashlib.sha1(blob).hexdigest()
    with open(os.path.join(out, target, name), "wb") as f:
        f.write(blob)
    count[target] += 1

def files(*dirs):
    for d in dirs:
        if not os.path.isdir(d):
            continue
        for base, _, names in os.walk(d):
            for n in sorted(names):
                yield os.path.join(base, n)

def gltf_embedded(path):
    """A .gltf with its external buffers put in data: URIs (the fuzz entry reads no files)."""
    doc = json.load(open(path))
    for b in doc.get("buffers", []):
        uri = b.get("uri", "")
        if uri and not uri.startswith("data:"):
            raw = open(os.path.join(os.path.dirname(path), uri), "rb").read()
            if len(raw) > CUT:
                return None
            b["uri"] = "data:application/octet-stream;base64," + base64.b64encode(raw).decode()
    doc.pop("images", None)
    doc.pop("textures", None)
    for m in doc.get("materials", []):
        m.pop("pbrMetallicRoughness", None)
    return json.dumps(doc).encode()

for p in files(os.path.join(root, "fixtures"), os.path.join(root, "recipes"), seeds, data):
    ext = os.path.splitext(p)[1].lower()
    low = p.lower()
    try:
        blob = open(p, "rb").read()
    except OSError:
        continue
    if ext == ".trc":
        put("trc", blob)
    elif ext == ".c3d":
        # Whole when small (the data section is read by the header's pointers).
        if len(blob) <= 1 << 20:
            with open(os.path.join(out, "c3d", hashlib.sha1(blob).hexdigest()), "wb") as f:
                f.write(blob)
            count["c3d"] += 1
        else:
            put("c3d", blob)
    elif ext in (".csv", ".tsv"):
        for pick in (0x00, 0x08, 0x0c, 0x01 if b"," in blob[:200] else 0x02, 0x03):
            put("csv", bytes([pick]) + blob[:CUT])
        # Live Link Face takes (an ARKit weight header) seed the take reader too.
        if b"EyeBlinkLeft" in blob[:4096]:
            for pick in (0x00, 0x01):
                put("livelink", bytes([pick]) + blob[:CUT])
    elif ext == ".obj":
        # The ICT FaceKit shapes share one topology: two of them are enough.
        if "ict_facekit" in low and not low.endswith(("neutral.obj", "jawopen.obj")):
            continue
        put("obj", blob)
    elif ext == ".glb":
        if len(blob) <= 1 << 20:
            with open(os.path.join(out, "gltf", hashlib.sha1(blob).hexdigest()), "wb") as f:
                f.write(blob)
            count["gltf"] += 1
    elif ext == ".gltf":
        e = gltf_embedded(p)
        if e is not None:
            put("gltf", e)
    elif ext in (".yaml", ".yml"):
        if "markers" in low or "landmarks" in low or "/seeds/marker_map/" in low:
            put("marker_map", blob)
        elif "/eval/" in low or "/seeds/eval_recipe/" in low:
            put("eval_recipe", blob)
        else:
            put("recipe", blob)
for t in targets:
    print(f"{t}: {count[t]} seeds")
PY
