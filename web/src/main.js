// motex viewer: plays motexd's endless streams on three.js meshes.
//
// One shared DRACOLoader decodes the topology mesh (index + frame-0 positions) once per texture
// version and every streamed FRAME (a Draco point cloud in topology vertex order) in its worker
// pool; each Instance owns a session, its stream and a mesh that shares the topology's index buffer.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { api, request } from './api.js';
import { Instance, StreamSlots } from './instance.js';
import { Heatmap } from './heatmap.js';
import { NO_FRAME } from './stream.js';

const MAX_INSTANCES = 64;
// Browsers allow 6 HTTP/1.1 connections per host. Up to LIVE_LIMIT instances hold their own live
// stream; in a bigger field only the selected one does and the rest share BURST_SLOTS
// connections (see instance.js), which leaves one connection for control requests.
const LIVE_LIMIT = 5;
const BURST_SLOTS = 4;
const DECODER_PATH = new URL('./vendor/three/examples/jsm/libs/draco/', import.meta.url).href;

// ---- settings (URL parameters: texture, mode, count, seed, speed, selected, workers) ------------

const params = new URLSearchParams(location.search);
const intParam = (name, fallback, min, max) => {
  const v = Number.parseInt(params.get(name) ?? '', 10);
  return Number.isFinite(v) ? Math.min(max, Math.max(min, v)) : fallback;
};

const state = {
  textures: [],
  textureId: params.get('texture'),
  detail: null,
  mode: params.get('mode') === 'field' ? 'field' : 'single',
  count: intParam('count', 16, 1, MAX_INSTANCES),
  seedBase: params.get('seed') && /^\d+$/.test(params.get('seed')) ? params.get('seed') : '1',
  speed: Number(params.get('speed')) > 0 ? Number(params.get('speed')) : 1,
  paused: false,
  selected: intParam('selected', 0, 0, MAX_INSTANCES - 1),
  instances: [],
  generation: 0,
};

// ---- DOM --------------------------------------------------------------------------------------

const $ = (id) => document.getElementById(id);
const ui = {
  canvas: $('view'),
  texture: $('texture'),
  mode: $('mode'),
  count: $('count'),
  seed: $('seed'),
  restart: $('restart'),
  play: $('play'),
  speed: $('speed'),
  selected: $('selected'),
  banner: $('error-banner'),
  bannerText: document.querySelector('#error-banner .message'),
  fps: $('ov-fps'),
  bytes: $('ov-bytes'),
  frame: $('ov-frame'),
  transitions: $('ov-transitions'),
  instance: $('ov-instance'),
  flash: $('flash'),
};

// ---- three.js scene ---------------------------------------------------------------------------

/** True on a software rasterizer (SwiftShader, llvmpipe), where multisampling costs too much. */
function softwareGl() {
  try {
    const gl = document.createElement('canvas').getContext('webgl2');
    if (!gl) return false;
    const ext = gl.getExtension('WEBGL_debug_renderer_info');
    const name = String(gl.getParameter(ext ? ext.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
    gl.getExtension('WEBGL_lose_context')?.loseContext();
    return /swiftshader|llvmpipe|software/i.test(name);
  } catch {
    return false;
  }
}

const renderer = new THREE.WebGLRenderer({ canvas: ui.canvas, antialias: !softwareGl() });
renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
renderer.setSize(window.innerWidth, window.innerHeight, false);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0x10141c);
scene.fog = new THREE.Fog(0x10141c, 50, 200);
scene.add(new THREE.HemisphereLight(0xdde8ff, 0x2a2418, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 2.2);
sun.position.set(3, 6, 4);
scene.add(sun);
const field = new THREE.Group();
scene.add(field);
let grid = null;

const camera = new THREE.PerspectiveCamera(40, window.innerWidth / window.innerHeight, 0.01, 1000);
camera.position.set(0, 1, 4);
const controls = new OrbitControls(camera, ui.canvas);
controls.enableDamping = true;
controls.addEventListener('change', () => { needsRender = true; cameraMoving = true; });

let needsRender = true;
let cameraMoving = false;
let lastRenderAt = 0;

const palette = (i, n) => new THREE.Color().setHSL((0.02 + (i * 0.61803398875) % 1) % 1, 0.55, 0.55);
const materials = [];
function materialFor(i) {
  if (!materials[i]) {
    materials[i] = new THREE.MeshStandardMaterial({
      color: i === 0 ? new THREE.Color(0xd94a3a) : palette(i),
      side: THREE.DoubleSide,
      roughness: 0.65,
      metalness: 0.05,
    });
  }
  return materials[i];
}

// ---- Draco decoding ---------------------------------------------------------------------------

const cores = navigator.hardwareConcurrency || 2;
const workerLimit = intParam('workers', Math.max(1, Math.min(4, cores - 1)), 1, 8);
const draco = new DRACOLoader().setDecoderPath(DECODER_PATH).setWorkerLimit(workerLimit);
draco.preload();

const FRAME_TASK = {
  attributeIDs: { position: 'POSITION' },
  attributeTypes: { position: 'Float32Array' },
  useUniqueIDs: false,
  vertexColorSpace: THREE.LinearSRGBColorSpace,
};
const TOPOLOGY_TASK = FRAME_TASK;   // the index comes along for a mesh

const decodeStats = { decodes: 0, totalMs: 0 };
async function decodeFrame(buffer) {
  const t0 = performance.now();
  const geometry = await draco.decodeGeometry(buffer, FRAME_TASK);
  decodeStats.decodes++;
  decodeStats.totalMs += performance.now() - t0;
  const position = geometry.getAttribute('position');
  if (!position) throw new Error('frame has no POSITION attribute');
  return position.array;
}

const topologies = new Map();   // `${texture}@${version}` -> Promise<Topology>
function getTopology(textureId, version) {
  const key = `${textureId}@${version}`;
  if (!topologies.has(key)) {
    const pending = (async () => {
      const response = await request(api.topologyUrl(textureId), { what: `topology of "${textureId}"` });
      const buffer = await response.arrayBuffer();
      const geometry = await draco.decodeGeometry(buffer, TOPOLOGY_TASK);
      if (!geometry.index) throw new Error('topology is not a mesh (no faces)');
      const position = geometry.getAttribute('position');
      geometry.computeBoundingBox();
      geometry.computeBoundingSphere();
      return {
        textureId, version,
        index: geometry.index,
        positions: position.array,
        vertexCount: position.count,
        faces: geometry.index.count / 3,
        boundingBox: geometry.boundingBox,
        boundingSphere: geometry.boundingSphere,
      };
    })();
    pending.catch(() => topologies.delete(key));
    topologies.set(key, pending);
  }
  return topologies.get(key);
}

// ---- error banner -----------------------------------------------------------------------------

const problems = new Map();   // source -> {message, until}
const bannerHistory = [];
function setProblem(source, message, { retryMs = 0, ttlMs = 0 } = {}) {
  const text = retryMs > 0 ? `${message} — reconnecting in ${(retryMs / 1000).toFixed(1)} s` : message;
  problems.set(source, { message: text, until: ttlMs ? performance.now() + ttlMs : Infinity });
  bannerHistory.push({ source, message: text, at: Date.now() });
  if (bannerHistory.length > 200) bannerHistory.shift();
  renderBanner();
}
function clearProblem(source) {
  if (problems.delete(source)) renderBanner();
}
function renderBanner() {
  const now = performance.now();
  for (const [k, p] of problems) if (p.until < now) problems.delete(k);
  if (!problems.size) {
    ui.banner.hidden = true;
    return;
  }
  const list = [...problems.entries()];
  const streams = list.filter(([k]) => k.startsWith('instance:'));
  const others = list.filter(([k]) => !k.startsWith('instance:'));
  const parts = others.map(([, p]) => p.message);
  if (streams.length === 1) {
    const [k, p] = streams[0];
    parts.push(state.mode === 'field' ? `instance ${k.slice(9)}: ${p.message}` : p.message);
  } else if (streams.length > 1) {
    parts.push(`${streams.length} streams: ${streams[0][1].message}`);
  }
  ui.bannerText.textContent = parts.join(' · ');
  ui.banner.hidden = false;
}
setInterval(renderBanner, 1000);

// ---- instances --------------------------------------------------------------------------------

const slots = new StreamSlots(BURST_SLOTS);

const instanceCtx = {
  slots,
  decodeFrame,
  getTopology,
  onApplied: () => { needsRender = true; },
  onTopology: (inst, topology) => {
    if (inst.generation !== state.generation) return;
    if (!inst.mesh.parent) field.add(inst.mesh);
    layout(topology);
    if (state.detail && topology.version !== state.detail.version && topology.textureId === state.textureId) {
      loadDetail();   // the texture was rebuilt: new heatmap and transitions
    }
  },
  onTransition: (inst) => {
    if (inst === selectedInstance()) {
      ui.flash.classList.remove('on');
      void ui.flash.offsetWidth;   // restart the CSS animation
      ui.flash.classList.add('on');
    }
  },
  onProblem: (inst, message, retryMs) => {
    if (inst.generation !== state.generation) return;
    setProblem(`instance:${inst.index}`, message, { retryMs, ttlMs: retryMs ? 0 : 5000 });
  },
  onHealthy: (inst) => clearProblem(`instance:${inst.index}`),
};

function selectedInstance() {
  return state.instances[Math.min(state.selected, state.instances.length - 1)] || null;
}

function streamFps() {
  const base = state.detail?.fps || state.textures.find((t) => t.id === state.textureId)?.fps || 30;
  return Math.max(1, Math.round(base * state.speed));
}

let laidOut = null;
function rebuildInstances() {
  for (const inst of state.instances) inst.dispose();
  for (const key of [...problems.keys()]) if (key.startsWith('instance:')) problems.delete(key);
  renderBanner();
  state.generation++;
  laidOut = null;
  const n = state.mode === 'field' ? state.count : 1;
  state.selected = Math.min(state.selected, n - 1);
  ui.selected.value = String(state.selected);
  ui.selected.max = String(n - 1);
  const base = BigInt(state.seedBase);
  // Delta frames (a key, then grid differences: about a third of the bytes) when the texture has them.
  const summary = state.textures.find((t) => t.id === state.textureId);
  const encoding = summary?.encodings?.includes('delta') ? 'delta' : 'draco';
  state.instances = [];
  for (let i = 0; i < n; i++) {
    const inst = new Instance(instanceCtx, {
      index: i, textureId: state.textureId, seed: (base + BigInt(i)).toString(), fps: streamFps(),
      material: materialFor(i), live: n <= LIVE_LIMIT || i === state.selected, encoding,
    });
    inst.generation = state.generation;
    inst.paused = state.paused;
    state.instances.push(inst);
    inst.start();
  }
  updateSelectionLook();
  needsRender = true;
}

/** Places the instances on a grid on the ground plane and frames the camera (once per layout). */
function layout(topology) {
  const box = topology.boundingBox;
  const size = box.getSize(new THREE.Vector3());
  const centre = box.getCenter(new THREE.Vector3());
  const n = state.instances.length;
  const cols = Math.ceil(Math.sqrt(n));
  const rows = Math.ceil(n / cols);
  const extent = Math.max(size.x, size.y, size.z, 1e-6);
  const dx = Math.max(size.x * 1.3, extent * 0.5);
  const dz = Math.max(size.z * 1.6, extent * 0.9);
  state.instances.forEach((inst, i) => {
    if (!inst.mesh) return;
    const c = i % cols;
    const r = Math.floor(i / cols);
    inst.mesh.position.set((c - (cols - 1) / 2) * dx - centre.x, -box.min.y, ((rows - 1) / 2 - r) * dz - centre.z);
  });
  const key = `${topology.textureId}@${topology.version}/${n}`;
  if (laidOut === key) return;
  laidOut = key;

  const width = (cols - 1) * dx + size.x;
  const depth = (rows - 1) * dz + size.z;
  const target = new THREE.Vector3(0, size.y * 0.45, 0);
  const radius = 0.5 * Math.sqrt(width * width + depth * depth + size.y * size.y);
  const fov = THREE.MathUtils.degToRad(camera.fov);
  const fit = Math.max(radius / Math.sin(fov / 2), radius / Math.sin(Math.atan(Math.tan(fov / 2) * camera.aspect)));
  const dir = new THREE.Vector3(0.45, 0.5, 1).normalize();
  camera.position.copy(target).addScaledVector(dir, fit * (n === 1 ? 1.2 : 0.95));
  camera.near = fit / 100;
  camera.far = fit * 20;
  camera.updateProjectionMatrix();
  controls.target.copy(target);
  controls.update();
  scene.fog.near = fit * 1.5;
  scene.fog.far = fit * 6;

  if (grid) { grid.removeFromParent(); grid.geometry.dispose(); grid.material.dispose(); }
  const span = Math.max(width, depth) * 1.6;
  grid = new THREE.GridHelper(span, Math.max(8, Math.round(span / (extent * 0.25))), 0x2c3648, 0x1b2230);
  scene.add(grid);
  needsRender = true;
}

function updateSelectionLook() {
  state.instances.forEach((inst, i) => {
    const m = materialFor(i);
    const on = state.instances.length > 1 && i === state.selected;
    m.emissive.setHex(on ? 0x554400 : 0x000000);
  });
  needsRender = true;
}

// ---- texture selection -------------------------------------------------------------------------

const heatmap = new Heatmap($('heatmap'), {
  onPick: (frame) => {
    const inst = selectedInstance();
    if (!inst) return;
    inst.requestTransition(frame).then(
      () => clearProblem('transition'),
      (e) => setProblem('transition', `transition to frame ${frame} failed: ${e.message}`, { ttlMs: 5000 }),
    );
  },
});

async function loadDetail() {
  const id = state.textureId;
  try {
    const detail = await api.texture(id);
    if (id !== state.textureId) return;
    state.detail = detail;
    heatmap.setTexture(detail, `${api.heatmapUrl(id)}?v=${encodeURIComponent(detail.version || '')}`);
    clearProblem('texture');
  } catch (e) {
    setProblem('texture', e.message, { ttlMs: 8000 });
  }
}

async function selectTexture(id) {
  state.textureId = id;
  ui.texture.value = id;
  state.detail = null;
  await loadDetail();
  rebuildInstances();
  syncUrl();
}

async function loadLibrary() {
  let delay = 500;
  for (;;) {
    try {
      const list = await api.textures();
      state.textures = list.textures || [];
      clearProblem('library');
      break;
    } catch (e) {
      setProblem('library', e.message, { retryMs: delay });
      await new Promise((r) => setTimeout(r, delay));
      delay = Math.min(delay * 2, 8000);
    }
  }
  ui.texture.replaceChildren(...state.textures.map((t) => {
    const o = document.createElement('option');
    o.value = t.id;
    o.textContent = `${t.id} (${t.frames} frames, ${t.vertices} vertices)`;
    return o;
  }));
  if (!state.textures.length) {
    setProblem('library', 'the library has no textures');
    return false;
  }
  if (!state.textures.some((t) => t.id === state.textureId)) {
    state.textureId = (state.textures.find((t) => t.id === 'flag') || state.textures[0]).id;
  }
  return true;
}

function syncUrl() {
  const q = new URLSearchParams(location.search);
  q.set('texture', state.textureId);
  q.set('mode', state.mode);
  q.set('count', String(state.count));
  q.set('seed', state.seedBase);
  q.set('speed', String(state.speed));
  history.replaceState(null, '', `${location.pathname}?${q}`);
}

// ---- controls ---------------------------------------------------------------------------------

function setMode(mode) {
  state.mode = mode === 'field' ? 'field' : 'single';
  ui.mode.value = state.mode;
  document.body.classList.toggle('field', state.mode === 'field');
  rebuildInstances();
  syncUrl();
}

function setCount(count) {
  state.count = Math.min(MAX_INSTANCES, Math.max(1, Math.round(Number(count) || 16)));
  ui.count.value = String(state.count);
  if (state.mode === 'field') rebuildInstances();
  syncUrl();
}

function setSeed(seed) {
  const s = String(seed).trim();
  state.seedBase = /^\d+$/.test(s) ? BigInt(s).toString() : state.seedBase;
  ui.seed.value = state.seedBase;
  rebuildInstances();   // new sessions: the same seed replays the same animation
  syncUrl();
}

function setPaused(paused) {
  state.paused = !!paused;
  ui.play.textContent = state.paused ? 'play' : 'pause';
  for (const inst of state.instances) inst.setPaused(state.paused);
}

function setSpeed(speed) {
  state.speed = Number(speed) > 0 ? Number(speed) : 1;
  ui.speed.value = String(state.speed);
  const fps = streamFps();
  for (const inst of state.instances) inst.setFps(fps);   // reconnect with the cursor
  syncUrl();
}

function select(i) {
  state.selected = Math.min(state.instances.length - 1, Math.max(0, Math.round(Number(i) || 0)));
  ui.selected.value = String(state.selected);
  const n = state.instances.length;
  // The selected instance streams live, so a click on the heatmap shows up at once.
  state.instances.forEach((inst, k) => inst.setLive(n <= LIVE_LIMIT || k === state.selected));
  updateSelectionLook();
}

ui.texture.addEventListener('change', () => selectTexture(ui.texture.value));
ui.mode.addEventListener('change', () => setMode(ui.mode.value));
ui.count.addEventListener('change', () => setCount(ui.count.value));
ui.seed.addEventListener('change', () => setSeed(ui.seed.value));
ui.restart.addEventListener('click', () => setSeed(ui.seed.value));
ui.play.addEventListener('click', () => setPaused(!state.paused));
ui.speed.addEventListener('change', () => setSpeed(ui.speed.value));
ui.selected.addEventListener('change', () => select(ui.selected.value));
window.addEventListener('keydown', (ev) => {
  if (ev.code === 'Space' && !(ev.target instanceof HTMLInputElement || ev.target instanceof HTMLSelectElement)) {
    ev.preventDefault();
    setPaused(!state.paused);
  }
});

// Click (not drag) on a mesh selects that instance.
const raycaster = new THREE.Raycaster();
let downAt = null;
ui.canvas.addEventListener('pointerdown', (ev) => { downAt = { x: ev.clientX, y: ev.clientY }; });
ui.canvas.addEventListener('pointerup', (ev) => {
  if (!downAt || Math.hypot(ev.clientX - downAt.x, ev.clientY - downAt.y) > 4) return;
  const ndc = new THREE.Vector2((ev.clientX / window.innerWidth) * 2 - 1, -(ev.clientY / window.innerHeight) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
  const hit = raycaster.intersectObjects(field.children, false)[0];
  if (hit?.object.userData.instance) select(hit.object.userData.instance.index);
});

window.addEventListener('resize', () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight, false);
  needsRender = true;
});

// ---- overlay ----------------------------------------------------------------------------------

const formatBytes = (b) => (b >= 1e6 ? `${(b / 1e6).toFixed(2)} MB` : b >= 1e3 ? `${(b / 1e3).toFixed(1)} kB` : `${b | 0} B`);
let lastBytes = 0;
let lastBytesAt = performance.now();
let bytesPerSecond = 0;
let renderedFrames = 0;
let renderFps = 0;
let lastRenderCountAt = performance.now();

function updateOverlay() {
  const now = performance.now();
  const total = state.instances.reduce((s, i) => s + i.stats.bytes, 0);
  if (now - lastBytesAt >= 1000) {
    bytesPerSecond = ((total - lastBytes) * 1000) / (now - lastBytesAt);
    lastBytes = total;
    lastBytesAt = now;
    renderFps = (renderedFrames * 1000) / (now - lastRenderCountAt);
    renderedFrames = 0;
    lastRenderCountAt = now;
  } else if (total < lastBytes) {
    lastBytes = total;   // instances were rebuilt
  }
  const sel = selectedInstance();
  if (!sel) return;
  const n = state.instances.length;
  const avgFps = state.instances.reduce((s, i) => s + i.measuredFps, 0) / n;
  ui.fps.textContent = n > 1
    ? `${sel.measuredFps} (avg ${avgFps.toFixed(1)}, ${sel.fps} asked)`
    : `${sel.measuredFps} / ${sel.fps}`;
  ui.bytes.textContent = `${formatBytes(bytesPerSecond)}/s`;
  const h = sel.frameHeader;
  let frameText = sel.sourceFrame == null ? '–' : String(sel.sourceFrame);
  if (h && h.steps > 0 && h.step < h.steps) {
    frameText = `${h.transitionFrom} → ${h.transitionLanding} (${h.step}/${h.steps})`;
  }
  ui.frame.textContent = frameText;
  const totalTransitions = state.instances.reduce((s, i) => s + i.stats.transitions, 0);
  ui.transitions.textContent = n > 1 ? `${sel.stats.transitions} (all ${totalTransitions})` : String(sel.stats.transitions);
  ui.instance.textContent = `${sel.index} · seed ${sel.seed}${state.paused ? ' · paused' : ''}`;
}
setInterval(updateOverlay, 250);

// ---- render loop ------------------------------------------------------------------------------

function tick(now) {
  requestAnimationFrame(tick);
  controls.update();
  for (const inst of state.instances) inst.tick(now);
  const sel = selectedInstance();
  if (sel) {
    const h = sel.frameHeader;
    const inTransition = h && h.transitionFrom !== NO_FRAME && h.steps > 0 && h.step < h.steps;
    heatmap.setState({
      current: sel.sourceFrame,
      active: inTransition ? { from: h.transitionFrom, landing: h.transitionLanding } : null,
      requested: sel.pendingRequest ? sel.pendingRequest.to : null,
    });
  }
  // Render at most at the stream rate (software WebGL is slow), except while the camera moves.
  if (!needsRender || (!cameraMoving && now - lastRenderAt < 1000 / Math.max(24, streamFps()) - 4)) return;
  needsRender = false;
  cameraMoving = false;
  lastRenderAt = now;
  for (const inst of state.instances) inst.prepareRender();
  renderer.render(scene, camera);
  renderedFrames++;
}

// ---- test / debugging hook ---------------------------------------------------------------------

window.motexViewer = {
  ready: false,
  get mode() { return state.mode; },
  get texture() { return state.textureId; },
  get textures() { return state.textures.map((t) => t.id); },
  get frames() { return state.detail?.frames ?? null; },
  get version() { return state.detail?.version ?? null; },
  get transitions() { return state.detail?.transitions ?? []; },
  get count() { return state.instances.length; },
  get seedBase() { return state.seedBase; },
  get paused() { return state.paused; },
  get speed() { return state.speed; },
  get fps() { return streamFps(); },
  get selected() { return state.selected; },
  get instances() { return state.instances.map((i) => i.snapshot()); },

  get streams() {
    return { live: state.instances.filter((i) => i.live && i.connected).length,
             burst: state.instances.filter((i) => !i.live && i.connected).length,
             slots: BURST_SLOTS };
  },
  get bytesPerSecond() { return bytesPerSecond; },
  get renderFps() { return renderFps; },
  get banner() { return { visible: !ui.banner.hidden, text: ui.banner.hidden ? '' : ui.bannerText.textContent }; },
  get bannerHistory() { return bannerHistory.slice(); },
  get decoder() {
    return { workers: workerLimit, decodes: decodeStats.decodes,
             avgMs: decodeStats.decodes ? decodeStats.totalMs / decodeStats.decodes : 0 };
  },
  /** Client coordinates of the heatmap cell whose column is `frame` (what a click there asks for). */
  heatmapPoint: (frame) => heatmap.clientPoint(frame),
  setMode, setCount, setSeed, setPaused, setSpeed, select, selectTexture,
  requestTransition: (i, to) => state.instances[i].requestTransition(to),
};

async function main() {
  ui.mode.value = state.mode;
  ui.count.value = String(state.count);
  ui.seed.value = state.seedBase;
  ui.speed.value = String(state.speed);
  document.body.classList.toggle('field', state.mode === 'field');
  requestAnimationFrame(tick);
  if (!(await loadLibrary())) return;
  await selectTexture(state.textureId);
  window.motexViewer.ready = true;
}

main().catch((e) => setProblem('app', `viewer failed to start: ${e.message}`));
