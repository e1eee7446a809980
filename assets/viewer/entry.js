// Entry of the viewer page's vendored three.js bundle (three.bundle.min.js): what the page
// uses, as one script that defines the global `FACEBAKE_THREE`. Rebuild with build.sh.
export * as THREE from 'three';
export { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
export { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
export { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';
