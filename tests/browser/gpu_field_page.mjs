// The page of gpu_field.test.mjs (and bench/bench_gpu_field.mjs): K instances of the flag over
// one multiplexed weights stream, drawn by MotexGpuField in one instanced draw call; or, for the
// benchmark's comparison, today's CPU path: a multiplexed draco stream (one connection: K single
// streams would get 6), each instance Draco-decoded on the CPU into a MotexField.
import * as THREE from 'three';
import { Emitter, MotexClient } from 'motex-client';
import { MotexField, MotexGpuField } from 'motex-client/three';

let state = null;

function scene(width, height) {
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setSize(width, height);
  renderer.setPixelRatio(1);
  document.body.appendChild(renderer.domElement);
  const s = new THREE.Scene();
  s.background = new THREE.Color(0x1c2026);
  s.add(new THREE.HemisphereLight(0xffffff, 0x30343a, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(2, 5, 4);
  s.add(sun);
  const camera = new THREE.PerspectiveCamera(40, width / height, 0.05, 500);
  return { renderer, scene: s, camera };
}

// A camera in front of the grid, a little above it, seeing every row.
function frame(camera, field, K) {
  const cols = field.columns, rows = Math.ceil(K / cols), sp = field.spacing;
  const cx = ((cols - 1) * sp) / 2, cz = ((rows - 1) * sp) / 2;
  const extent = Math.max(cols, rows) * sp;
  camera.position.set(cx, extent * 0.6, cz + extent * 1.15);
  camera.lookAt(cx, 0, cz * 0.9);
}

// One instance of a mux as the single stream MotexField expects (its hello and frames).
function instanceStream(mux, i) {
  const s = new Emitter();
  s.client = mux.client;
  s.stop = () => mux.stop();
  mux.on('hello', (h) => s.emit('hello', h));
  mux.on('frame', (f) => { if (f.instance === i) s.emit('frame', f); });
  return s;
}

/** Starts a field: mode 'gpu' (weights mux, MotexGpuField) or 'cpu' (draco mux, MotexField). */
window.startField = async ({ base, K, seed, mode = 'gpu', fps = 30, precision = 'stored', width = 960, height = 540 }) => {
  const client = new MotexClient({ baseUrl: base, draco: DracoDecoderModule() });
  const view = scene(width, height);
  const material = new THREE.MeshStandardMaterial({ color: 0xb8c4d6, side: THREE.DoubleSide, roughness: 0.6 });
  let field, stats;
  if (mode === 'gpu') {
    const mux = client.muxStream({ texture: 'flag', instances: K, seed, encoding: 'weights', fps });
    field = new MotexGpuField(mux, material, { precision, renderer: view.renderer });
    mux.start();
    await mux.once('hello');
    await field.ready;
    stats = () => ({ bytes: mux.stats.bytes, streamFrames: mux.stats.frames, connects: mux.stats.connects });
  } else {
    const mux = client.muxStream({ texture: 'flag', instances: K, seed, encoding: 'draco', fps, positions: true });
    field = new MotexField(mux.instances.map((_, i) => instanceStream(mux, i)), material);
    field.mux = mux;
    mux.start();
    stats = () => ({ bytes: mux.stats.bytes, streamFrames: mux.stats.frames, connects: mux.stats.connects });
    await new Promise((r) => { const t = setInterval(() => { if (field.ranges) { clearInterval(t); r(); } }, 20); });
  }
  view.scene.add(field);
  frame(view.camera, field, K);
  state = { ...view, field, mode, K, stats, rendered: 0, cpuMs: 0 };
  return true;
};

/**
 * Renders `n` frames at the page's rAF pace, each waited for (a 1-pixel readPixels: the GPU
 * process has drawn it). cpuMs: main-thread time in update + render (submission); gpuWaitMs: the
 * time spent waiting for the frame to be drawn (the bench subtracts it from the thread's busy time).
 */
window.renderFrames = (n) => new Promise((resolve) => {
  const { renderer, scene: s, camera, field } = state;
  const gl = renderer.getContext();
  const pixel = new Uint8Array(4);
  let done = 0, cpu = 0, wait = 0;
  const t0 = performance.now();
  const step = () => {
    const a = performance.now();
    field.update();
    renderer.render(s, camera);
    const b = performance.now();
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
    cpu += b - a;
    wait += performance.now() - b;
    state.rendered++;
    if (++done < n) requestAnimationFrame(step);
    else resolve({ frames: n, wallMs: performance.now() - t0, cpuMs: cpu, gpuWaitMs: wait, calls: renderer.info.render.calls,
                   triangles: renderer.info.render.triangles, ...state.stats() });
  };
  requestAnimationFrame(step);
});

/** Every instance's shown stream index (gpu mode). */
window.shownIndices = () => Array.from(state.field.shownIndex);

/**
 * Freezes the field (stops its stream), then reads back what the shader forms for `instances`:
 * [{instance, index, terms, positions: number[]}] (the test compares them with pc2).
 */
window.readBack = (instances) => {
  const { field, renderer } = state;
  field.mux.stop();
  const positions = field.readPositions(renderer, instances);
  return instances.map((i, k) => ({ instance: i, index: field.shownIndex[i], seed: field.mux.instances[i].seed,
    terms: field.terms(i), positions: Array.from(positions[k]) }));
};

window.stopField = () => {
  state?.field.dispose();
  state?.renderer.dispose();
  state?.renderer.domElement.remove();
  state = null;
};

window.ready = true;
