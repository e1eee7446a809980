// facebake's viewer page: loads the embedded .glb with three.js (MeshoptDecoder for
// compressed bakes) and wires the panel. No network: everything is in the page.
(function () {
  'use strict';
  const { THREE, GLTFLoader, OrbitControls, MeshoptDecoder } = FACEBAKE_THREE;
  const info = JSON.parse(document.getElementById('facebake-info').textContent);
  const $ = (id) => document.getElementById(id);
  const status = (t) => { $('status').textContent = t; };
  const api = { ready: false, error: null, frames: 0 };
  window.facebakeViewer = api;

  const canvas = $('view');
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  renderer.outputColorSpace = THREE.SRGBColorSpace;
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x20232a);
  const camera = new THREE.PerspectiveCamera(30, 1, 0.001, 1000);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.2));
  const key = new THREE.DirectionalLight(0xffffff, 2.0);
  key.position.set(1, 1.5, 2);
  scene.add(key);
  const fill = new THREE.DirectionalLight(0xffffff, 0.6);
  fill.position.set(-2, 0.5, -1);
  scene.add(fill);
  const controls = new OrbitControls(camera, canvas);

  function resize() {
    const w = canvas.clientWidth || 1, h = canvas.clientHeight || 1;
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }
  window.addEventListener('resize', () => { resize(); draw(); });

  let mixer = null, action = null, clip = null, playing = false, last = null;
  const morphed = [];
  let names = [];
  const sliders = [];

  function draw() {
    renderer.render(scene, camera);
    api.frames++;
  }

  function setWeight(i, w) {
    stopClip();
    for (const m of morphed) m.morphTargetInfluences[i] = w;
    sliders[i].value = w;
    sliders[i].nextSibling.textContent = Number(w).toFixed(2);
    draw();
  }

  function stopClip() {
    playing = false;
    $('play').textContent = 'play';
    if (action) { action.stop(); action = null; }
  }

  function showWeights() {
    const m = morphed[0];
    if (!m) return;
    m.morphTargetInfluences.forEach((w, i) => {
      if (sliders[i]) { sliders[i].value = w; sliders[i].nextSibling.textContent = w.toFixed(2); }
    });
  }

  function setClip(name, time) {
    const c = api.gltf.animations.find((a) => a.name === name);
    if (!c) throw new Error('no clip ' + name);
    if (clip !== c || !action) {
      if (action) action.stop();
      clip = c;
      action = mixer.clipAction(c);
      action.setLoop(THREE.LoopOnce, 1);
      action.clampWhenFinished = true;
      action.play();
      document.querySelectorAll('.clip').forEach((b) => b.classList.toggle('on', b.dataset.name === name));
      $('time').max = c.duration;
    }
    mixer.setTime(Math.min(time, c.duration));
    $('time').value = time;
    $('clock').textContent = time.toFixed(3) + ' s';
    showWeights();
    draw();
  }

  function tick(now) {
    if (playing && clip) {
      const dt = last === null ? 0 : (now - last) / 1000;
      let t = action.time + dt;
      if (t >= clip.duration) { t = clip.duration; playing = false; $('play').textContent = 'play'; }
      setClip(clip.name, t);
    }
    last = now;
    requestAnimationFrame(tick);
  }

  function frame(root) {
    const box = new THREE.Box3().setFromObject(root);
    const size = box.getSize(new THREE.Vector3()).length() || 1;
    const center = box.getCenter(new THREE.Vector3());
    camera.near = size / 100;
    camera.far = size * 100;
    camera.position.copy(center).add(new THREE.Vector3(0, 0, size * 1.6));
    camera.updateProjectionMatrix();
    controls.target.copy(center);
    controls.update();
    return size;
  }

  function panel(gltf) {
    const table = $('numbers');
    for (const [k, v] of info.numbers) {
      const tr = table.insertRow();
      tr.insertCell().textContent = k;
      tr.insertCell().textContent = v;
    }
    const targets = $('targets');
    names.forEach((n, i) => {
      const row = document.createElement('div');
      row.className = 'target';
      const label = document.createElement('span');
      label.textContent = n;
      label.title = n;
      const s = document.createElement('input');
      s.type = 'range'; s.min = '0'; s.max = '1'; s.step = '0.01'; s.value = '0';
      s.dataset.index = i;
      const val = document.createElement('span');
      val.textContent = '0.00';
      s.addEventListener('input', () => setWeight(i, Number(s.value)));
      row.append(label, s, val);
      targets.append(row);
      sliders.push(s);
    });
    const clips = $('clips');
    for (const c of gltf.animations) {
      const b = document.createElement('button');
      b.type = 'button'; b.className = 'clip'; b.dataset.name = c.name;
      b.textContent = c.name + ' (' + c.duration.toFixed(2) + ' s)';
      b.addEventListener('click', () => { setClip(c.name, 0); playing = true; $('play').textContent = 'pause'; });
      clips.append(b);
    }
    if (!gltf.animations.length) clips.textContent = 'none';
    $('play').addEventListener('click', () => {
      if (!clip) { if (gltf.animations.length) setClip(gltf.animations[0].name, 0); else return; }
      if (!action) setClip(clip.name, 0);
      if (!playing && action.time >= clip.duration) setClip(clip.name, 0);
      playing = !playing;
      $('play').textContent = playing ? 'pause' : 'play';
    });
    $('time').addEventListener('input', () => {
      if (!clip) return;
      playing = false;
      $('play').textContent = 'play';
      setClip(clip.name, Number($('time').value));
    });
  }

  function markers(size) {
    if (!info.markers.length) return;
    const pos = new Float32Array(info.markers.length * 3);
    info.markers.forEach((m, i) => { pos[3 * i] = m[1]; pos[3 * i + 1] = m[2]; pos[3 * i + 2] = m[3]; });
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
    const dots = new THREE.Points(g, new THREE.PointsMaterial({ color: 0xff5a36, size: size / 70, depthTest: false }));
    dots.renderOrder = 1;
    scene.add(dots);
    $('dots').addEventListener('change', () => { dots.visible = $('dots').checked; draw(); });
  }

  try {
    const text = document.getElementById('facebake-glb').textContent.trim();
    const bin = atob(text);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    const loader = new GLTFLoader();
    loader.setMeshoptDecoder(MeshoptDecoder);
    resize();
    MeshoptDecoder.ready.then(() => loader.parse(bytes.buffer, '', (gltf) => {
      api.gltf = gltf;
      scene.add(gltf.scene);
      gltf.scene.traverse((o) => { if (o.isMesh && o.morphTargetInfluences) morphed.push(o); });
      if (morphed[0]) {
        const dict = morphed[0].morphTargetDictionary || {};
        names = Object.keys(dict).sort((a, b) => dict[a] - dict[b]);
      }
      mixer = new THREE.AnimationMixer(gltf.scene);
      const size = frame(gltf.scene);
      panel(gltf);
      markers(size);
      controls.addEventListener('change', draw);
      draw();
      status(names.length + ' targets, ' + gltf.animations.length + ' clips');
      api.setWeight = setWeight;
      api.setClip = setClip;
      api.names = names;
      api.clips = gltf.animations.map((a) => a.name);
      api.ready = true;
      requestAnimationFrame(tick);
    }, (e) => { api.error = String(e && e.message || e); status('cannot load: ' + api.error); console.error(api.error); }));
  } catch (e) {
    api.error = String(e && e.message || e);
    status('cannot load: ' + api.error);
    console.error(api.error);
  }
})();
