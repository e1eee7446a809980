// node viewer_check.mjs PAGE.html --clip NAME --time T [--screenshot OUT.png]
// Opens facebake's viewer page from file:// in headless Chromium (playwright-core from
// $FACEBAKE_CLIENTS_CACHE/web, the system chromium), and prints one JSON object:
//   {"messages":[...],            console warnings/errors and page errors of the viewer
//    "requests":[...],            every request the page made other than its own file://
//    "names":[...], "clips":[...], what its panel lists
//    "slider":{"changed":N},      pixels that changed when the last target's slider went 0 -> 1
//    "frame":{"differing":N,"maxDiff":D,"pixels":P}}
// "frame" compares the page's canvas at clip NAME, time T with three.js's own render of that
// frame: three's npm build (from $FACEBAKE_CLIENTS_CACHE/node) loading the page's embedded
// .glb in a bare page (same camera, lights and canvas size), served through a route that
// only answers from disk. "differing" counts pixels whose largest channel difference is
// above 8/255 (the viewer's marker dots are switched off first). --screenshot saves the
// whole page (panel and dots included) at that frame.
import fs from 'node:fs/promises';
import path from 'node:path';
import os from 'node:os';
import { pathToFileURL } from 'node:url';

const args = process.argv.slice(2);
let page = null, clip = null, time = 0, shot = null;
for (let i = 0; i < args.length; i++) {
  const a = args[i];
  if (a === '--clip') clip = args[++i];
  else if (a === '--time') time = Number(args[++i]);
  else if (a === '--screenshot') shot = args[++i];
  else page = a;
}
if (!page || !clip) { console.error('usage: node viewer_check.mjs PAGE.html --clip NAME --time T [--screenshot OUT.png]'); process.exit(2); }
const cache = process.env.FACEBAKE_CLIENTS_CACHE || path.join(os.homedir(), '.cache', 'facebake-clients');
const { chromium } = await import(pathToFileURL(path.join(cache, 'web', 'node_modules', 'playwright-core', 'index.mjs')).href);
const threeDir = path.join(cache, 'node', 'node_modules', 'three');
const chromeBin = process.env.CHROMIUM_BIN || '/usr/bin/chromium';
// The Debian launcher script only adds flags; call the real binary when present.
const realBin = chromeBin === '/usr/bin/chromium' ? '/usr/lib/chromium/chromium' : chromeBin;
const W = 900, H = 600;

const out = { messages: [], requests: [] };
const browser = await chromium.launch({
  executablePath: await fs.access(realBin).then(() => realBin, () => chromeBin),
  headless: true, // Playwright passes --headless and a fresh temporary --user-data-dir
  args: ['--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-component-update',
    '--disable-sync', '--no-first-run', '--disable-dev-shm-usage', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
const noise = (t) => /GL Driver Message \(OpenGL, Performance|GPU stall due to ReadPixels/.test(t);
try {
  const ctx = await browser.newContext({ viewport: { width: W + 300, height: H } });
  const v = await ctx.newPage();
  v.on('console', (m) => { if (['warning', 'error'].includes(m.type()) && !noise(m.text())) out.messages.push(`${m.type()}: ${m.text()}`); });
  v.on('pageerror', (e) => out.messages.push(`pageerror: ${e.message}`));
  v.on('request', (r) => { if (!r.url().startsWith('file:') && !r.url().startsWith('data:') && !r.url().startsWith('blob:')) out.requests.push(r.url()); });
  await v.goto(pathToFileURL(path.resolve(page)).href);
  await v.waitForFunction(() => window.facebakeViewer && (window.facebakeViewer.ready || window.facebakeViewer.error), null, { timeout: 60000 });
  const err = await v.evaluate(() => window.facebakeViewer.error);
  if (err) throw new Error(`viewer: ${err}`);
  Object.assign(out, await v.evaluate(() => ({ names: window.facebakeViewer.names, clips: window.facebakeViewer.clips })));
  const grab = (p) => p.evaluate(() => {
    const c = document.querySelector('canvas');
    const k = document.createElement('canvas');
    k.width = c.width; k.height = c.height;
    const g = k.getContext('2d');
    g.drawImage(c, 0, 0);
    return Array.from(g.getImageData(0, 0, k.width, k.height).data);
  });
  const diff = (a, b) => {
    let differing = 0, maxDiff = 0;
    for (let i = 0; i < Math.min(a.length, b.length); i += 4) {
      const d = Math.max(Math.abs(a[i] - b[i]), Math.abs(a[i + 1] - b[i + 1]), Math.abs(a[i + 2] - b[i + 2]));
      maxDiff = Math.max(maxDiff, d);
      if (d > 8) differing++;
    }
    return { differing, maxDiff, pixels: a.length / 4, sameSize: a.length === b.length };
  };
  // Moving a slider (through its input event, as a user would).
  const last = out.names.length - 1;
  const before = await grab(v);
  await v.evaluate((i) => {
    const s = document.querySelectorAll('#targets input')[i];
    s.value = '1';
    s.dispatchEvent(new Event('input'));
  }, last);
  const after = await grab(v);
  out.slider = { changed: diff(before, after).differing };
  // The clip frame, and three's own render of it.
  await v.evaluate(([c, t]) => window.facebakeViewer.setClip(c, t), [clip, time]);
  if (shot) await v.screenshot({ path: shot });
  // The marker dots are the page's own: off for the comparison.
  await v.evaluate(() => { const d = document.getElementById('dots'); d.checked = false; d.dispatchEvent(new Event('change')); });
  const frame = await grab(v);
  const glb = await v.evaluate(() => document.getElementById('facebake-glb').textContent.trim());

  const ORIGIN = 'http://facebake.test';
  const r = await ctx.newPage();
  r.on('console', (m) => { if (m.type() === 'error' && !noise(m.text())) out.messages.push(`reference: ${m.text()}`); });
  r.on('pageerror', (e) => out.messages.push(`reference pageerror: ${e.message}`));
  await r.route('**/*', async (route) => {
    const u = new URL(route.request().url());
    if (u.origin !== ORIGIN) return route.abort();
    if (u.pathname === '/') {
      return route.fulfill({ status: 200, contentType: 'text/html', body: REFERENCE(W, H) });
    }
    const f = path.join(threeDir, path.normalize(u.pathname.replace(/^\/three\//, '')));
    try { await route.fulfill({ status: 200, contentType: 'text/javascript', body: await fs.readFile(f) }); }
    catch { await route.fulfill({ status: 404, body: 'not found' }); }
  });
  await r.goto(ORIGIN + '/');
  await r.waitForFunction(() => window.renderFrame, null, { timeout: 30000 });
  await r.evaluate(([g, c, t]) => window.renderFrame(g, c, t), [glb, clip, time]);
  const ref = await grab(r);
  out.frame = diff(frame, ref);
} catch (e) {
  out.error = String(e && e.message ? e.message.split('\n')[0] : e);
} finally {
  await browser.close().catch(() => {});
}
process.stdout.write(JSON.stringify(out) + '\n');

// A bare three.js page: the viewer's camera and lights, three from npm, no panel.
function REFERENCE(w, h) {
  return `<!DOCTYPE html><html><head><style>body{margin:0;background:#20232a}</style>
<script type="importmap">{"imports":{"three":"/three/build/three.module.js","three/addons/":"/three/examples/jsm/"}}</script></head>
<body><canvas id="c" width="${w}" height="${h}" style="width:${w}px;height:${h}px"></canvas>
<script type="module">
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';
window.renderFrame = async (b64, clipName, time) => {
  const bin = atob(b64), bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  await MeshoptDecoder.ready;
  const gltf = await new GLTFLoader().setMeshoptDecoder(MeshoptDecoder).parseAsync(bytes.buffer, '');
  const canvas = document.getElementById('c');
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  renderer.setSize(${w}, ${h}, false);
  renderer.outputColorSpace = THREE.SRGBColorSpace;
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x20232a);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.2));
  const key = new THREE.DirectionalLight(0xffffff, 2.0); key.position.set(1, 1.5, 2); scene.add(key);
  const fill = new THREE.DirectionalLight(0xffffff, 0.6); fill.position.set(-2, 0.5, -1); scene.add(fill);
  scene.add(gltf.scene);
  const camera = new THREE.PerspectiveCamera(30, ${w} / ${h}, 0.001, 1000);
  const box = new THREE.Box3().setFromObject(gltf.scene);
  const size = box.getSize(new THREE.Vector3()).length() || 1;
  const center = box.getCenter(new THREE.Vector3());
  camera.near = size / 100; camera.far = size * 100;
  camera.position.copy(center).add(new THREE.Vector3(0, 0, size * 1.6));
  camera.lookAt(center);
  camera.updateProjectionMatrix();
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const action = mixer.clipAction(gltf.animations.find((a) => a.name === clipName));
  action.setLoop(THREE.LoopOnce, 1); action.clampWhenFinished = true; action.play();
  mixer.setTime(time);
  renderer.render(scene, camera);
};
</script></body></html>`;
}
