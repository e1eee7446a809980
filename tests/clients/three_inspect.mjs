// node three_inspect.mjs FILE [--time T] [--clip NAME] [--weights W0,W1,...] [--world]
// Loads a .glb/.gltf with three.js GLTFLoader under plain Node.js (no browser,
// no WebGL) and prints one JSON object:
//   {"meshes":[{"name","nodeName","meshName","vertexCount","morphTargetDictionary",
//               "morphTargetInfluences","morphTargetsRelative","morphPositionCount"}],
//    "clips":[{"name","duration","valid","tracks":[{"name","times","valuesPerKey",
//              "interpolation","first","last"}]}],
//    "messages":["warn: ...", ...]}          (what three printed via console.warn/error)
// --time T plays the clip (--clip NAME, default the first) in an AnimationMixer
// at time T and adds per mesh "sample": {"weights":[...], "positions":[[x,y,z],...]}:
// morphed positions in the mesh's local (geometry) space, computed on the CPU as
// base + sum_k weight_k * delta_k (GLTFLoader sets morphTargetsRelative = true).
// "name" is the three.js object name (what tracks bind to: the node name for a
// one-primitive mesh, "<mesh>_<i>" for the primitives of a multi-primitive mesh).
// Times past the clip's end hold its last keyframe (LoopOnce + clampWhenFinished,
// not three's default LoopRepeat). Without animations, --time samples the
// default weights ("clip": null).
// --weights sets every morphed mesh's influences to W0, W1, ... (instead of a clip; with
// --time 0 for the sample). --world gives the sampled positions in scene space (the
// mesh's matrixWorld applied): a quantized or compressed file stores them in grid units
// under a leaf node's scale and offset. Files with EXT_meshopt_compression are decoded
// with three's MeshoptDecoder (examples/jsm/libs/meshopt_decoder.module.js).
// Exit 1 on a load error or an unknown --clip, 2 on usage error / not installed.
import fs from 'node:fs';
import path from 'node:path';
import os from 'node:os';
import { pathToFileURL, fileURLToPath } from 'node:url';
import { resolveObjectURL } from 'node:buffer';

function usage(msg) {
  if (msg) console.error(`three_inspect.mjs: ${msg}`);
  console.error('usage: node three_inspect.mjs FILE [--time T] [--clip NAME]');
  process.exit(2);
}
const args = process.argv.slice(2);
let file = null, time = null, clipName = null, weightsArg = null, world = false;
for (let i = 0; i < args.length; i++) {
  const a = args[i];
  if (a === '--time') { time = Number(args[++i]); if (!Number.isFinite(time)) usage('--time needs a number'); }
  else if (a === '--clip') { clipName = args[++i]; if (clipName === undefined) usage('--clip needs a name'); }
  else if (a === '--weights') { weightsArg = String(args[++i]).split(',').map(Number); if (weightsArg.some((w) => !Number.isFinite(w))) usage('--weights needs numbers'); }
  else if (a === '--world') world = true;
  else if (a.startsWith('-')) usage(`unknown option ${a}`);
  else if (file === null) file = a;
  else usage('only one FILE');
}
if (file === null) usage('missing FILE');

// ---- browser shims (before three is loaded) ----
globalThis.self ??= globalThis;                       // GLTFLoader reads self.URL
const nodeFetch = globalThis.fetch;
globalThis.fetch = async (input, init) => {           // local files only, never the network
  const url = typeof input === 'string' ? input : input.url ?? String(input);
  if (url.startsWith('file:')) return new Response(fs.readFileSync(fileURLToPath(url)));
  if (url.startsWith('blob:')) {                      // images stored in bufferViews
    const blob = resolveObjectURL(url);
    return blob ? new Response(blob) : new Response(null, { status: 404 });
  }
  if (url.startsWith('data:')) return nodeFetch(input, init);
  throw new TypeError(`three_inspect: refusing to fetch ${url}`);
};
globalThis.ProgressEvent ??= class extends Event {
  constructor(type, o = {}) { super(type); Object.assign(this, { lengthComputable: false, loaded: 0, total: 0 }, o); }
};
// Textures are not decoded: a 1x1 placeholder is enough for geometry/morph checks.
globalThis.createImageBitmap ??= async () => ({ width: 1, height: 1, close() {} });

const messages = [];
for (const level of ['warn', 'error']) console[level] = (...xs) => messages.push(`${level}: ${xs.map(String).join(' ')}`);

const cache = process.env.FACEBAKE_CLIENTS_CACHE || path.join(os.homedir(), '.cache', 'facebake-clients');
const threeDir = path.join(cache, 'node', 'node_modules', 'three');
if (!fs.existsSync(threeDir)) {
  process.stderr.write(`three_inspect.mjs: three not found in ${threeDir}; run: bash tests/clients/setup.sh node\n`);
  process.exit(2);
}
// ES modules ignore NODE_PATH: import by absolute URL. GLTFLoader's own
// `import 'three'` resolves to the same build/three.module.js instance.
const THREE = await import(pathToFileURL(path.join(threeDir, 'build', 'three.module.js')).href);
const { GLTFLoader } = await import(pathToFileURL(path.join(threeDir, 'examples', 'jsm', 'loaders', 'GLTFLoader.js')).href);
const { MeshoptDecoder } = await import(pathToFileURL(path.join(threeDir, 'examples', 'jsm', 'libs', 'meshopt_decoder.module.js')).href);

const r7 = (x) => Math.round(x * 1e7) / 1e7;
const INTERP = { [THREE.InterpolateDiscrete]: 'DISCRETE', [THREE.InterpolateLinear]: 'LINEAR', [THREE.InterpolateSmooth]: 'SMOOTH' };

function emit(obj, code) {
  process.stdout.write(JSON.stringify(obj) + '\n', () => process.exit(code));
}

let gltf;
try {
  const abs = path.resolve(file);
  const buf = fs.readFileSync(abs);
  const ab = buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
  await MeshoptDecoder.ready;
  gltf = await new GLTFLoader().setMeshoptDecoder(MeshoptDecoder).parseAsync(ab, pathToFileURL(path.dirname(abs)).href + '/');
} catch (e) {
  emit({ error: String(e && e.message ? e.message : e), meshes: [], clips: [], messages }, 1);
  await new Promise(() => {}); // wait for emit's exit
}

const parser = gltf.parser;
const json = parser.json;
const meshes = [];
gltf.scene.traverse((o) => { if (o.isMesh) meshes.push(o); });

function nodeNameOf(o) {
  for (let x = o; x; x = x.parent) {            // a primitive of a multi-primitive mesh: its Group is the node
    const a = parser.associations.get(x);
    if (a && a.nodes !== undefined) return json.nodes[a.nodes].name ?? null;
  }
  return null;
}

const out = {
  meshes: meshes.map((o) => {
    const a = parser.associations.get(o) || {};
    const g = o.geometry;
    return {
      name: o.name,
      nodeName: nodeNameOf(o),
      meshName: a.meshes !== undefined ? json.meshes[a.meshes].name ?? null : null,
      vertexCount: g.attributes.position ? g.attributes.position.count : 0,
      morphTargetDictionary: o.morphTargetDictionary ?? null,
      morphTargetInfluences: o.morphTargetInfluences ? Array.from(o.morphTargetInfluences) : null,
      morphTargetsRelative: !!g.morphTargetsRelative,
      morphPositionCount: (g.morphAttributes.position || []).length,
      baseColorMap: !!(o.material && o.material.map),
    };
  }),
  clips: gltf.animations.map((c) => ({
    name: c.name,
    duration: c.duration,
    valid: c.validate(),
    tracks: c.tracks.map((t) => {
      const n = t.times.length;
      const cubic = !!(t.createInterpolant && t.createInterpolant.isInterpolantFactoryMethodGLTFCubicSpline);
      return {
        name: t.name,
        times: n,
        valuesPerKey: n ? t.values.length / n : 0,   // CUBICSPLINE: 3 x targets (in, value, out)
        interpolation: cubic ? 'CUBICSPLINE' : INTERP[t.getInterpolation()] ?? String(t.getInterpolation()),
        first: n ? t.times[0] : null,
        last: n ? t.times[n - 1] : null,
      };
    }),
  })),
  messages,
};

let code = 0;
if (time !== null) {
  const clip = clipName === null ? gltf.animations[0] : gltf.animations.find((c) => c.name === clipName);
  if (clipName !== null && !clip) {
    out.error = `no clip named ${JSON.stringify(clipName)}`;
    code = 1;
  } else {
    if (weightsArg) {
      for (const o of meshes) if (o.morphTargetInfluences) weightsArg.forEach((w, k) => { o.morphTargetInfluences[k] = w; });
    } else if (clip) {
      // LoopOnce + clamp: past the clip's end the last keyframe holds (as in
      // Blender and the glTF spec) instead of three's default wrap-around.
      const mixer = new THREE.AnimationMixer(gltf.scene);
      const action = mixer.clipAction(clip);
      action.setLoop(THREE.LoopOnce, 1);
      action.clampWhenFinished = true;
      action.play();
      mixer.setTime(time);
    } // a file without animations is sampled at its default weights (mesh.weights)
    out.sample = { clip: clip && !weightsArg ? clip.name : null, time };
    gltf.scene.updateMatrixWorld(true);
    const v = new THREE.Vector3();
    meshes.forEach((o, mi) => {
      const g = o.geometry, pos = g.attributes.position;
      const w = o.morphTargetInfluences ? Array.from(o.morphTargetInfluences) : [];
      const deltas = g.morphAttributes.position || [];
      const positions = [];
      for (let i = 0; i < pos.count; i++) {
        // getX/Y/Z de-normalize quantized (KHR_mesh_quantization) data.
        let x = pos.getX(i), y = pos.getY(i), z = pos.getZ(i);
        for (let k = 0; k < deltas.length; k++) {
          const d = deltas[k], wk = w[k] || 0;
          if (!wk) continue;
          if (g.morphTargetsRelative) { x += wk * d.getX(i); y += wk * d.getY(i); z += wk * d.getZ(i); }
          else { x += wk * (d.getX(i) - pos.getX(i)); y += wk * (d.getY(i) - pos.getY(i)); z += wk * (d.getZ(i) - pos.getZ(i)); }
        }
        if (world) { v.set(x, y, z).applyMatrix4(o.matrixWorld); x = v.x; y = v.y; z = v.z; }
        positions.push([r7(x), r7(y), r7(z)]);
      }
      out.meshes[mi].sample = { weights: w.map(r7), positions };
    });
  }
}
emit(out, code);
