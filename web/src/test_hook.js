// window.motexViewer: the test / debugging hook (tests/browser/viewer.test.mjs reads it).

import { BURST_SLOTS } from './viewer.js';
import { dracoBuild } from './api.js';

/** The hook over a Viewer, its Overlay, Banner and decoder. */
export function createTestHook({ viewer, view, overlay, banner, decoder, heatmap }) {
  const { state } = viewer;
  return {
    ready: false,
    get mode() { return state.mode; },
    get texture() { return state.textureId; },
    get textures() { return state.textures.map((t) => t.id); },
    get frames() { return state.detail?.frames ?? null; },
    get version() { return state.detail?.version ?? null; },
    get transitions() { return state.detail?.transitions ?? []; },
    get count() { return viewer.gpu ? viewer.gpu.count : state.instances.length; },
    /** 'gpu' (one multiplexed stream, one MotexGpuField) or 'instances' (a player each). */
    get fieldPath() { return viewer.gpu ? 'gpu' : 'instances'; },
    get gpuField() { return viewer.gpu?.snapshot() ?? null; },
    /** The Draco decoder build the GPU field's topology meshes use: 'wasm', 'asm.js' or null (not loaded). */
    get dracoBuild() { return dracoBuild; },
    /** Every GPU field instance's shown stream index (-1: none yet). */
    gpuShownIndices: () => (viewer.gpu?.field ? Array.from(viewer.gpu.field.shownIndex) : null),
    /**
     * What the GPU field's vertex shader forms for `list` (instance numbers), read back from the
     * GPU with the stream index and terms shown: [{instance, seed, index, terms, samples}] with
     * `samples` xyz of 8 vertices at floor((k + 0.5)·V / 8) (instance_mesh.js's sample points).
     */
    gpuReadBack: (list) => {
      const f = viewer.gpu?.field;
      if (!f?.version) return null;
      const positions = f.readPositions(view.renderer, list);
      const V = f.vertices;
      return list.map((i, r) => ({
        instance: i, seed: viewer.gpu.seedOf(i), index: f.shownIndex[i], terms: f.terms(i),
        samples: Array.from({ length: 24 }, (_, c) => positions[r][3 * Math.floor(((Math.floor(c / 3) + 0.5) * V) / 8) + (c % 3)]),
      }));
    },
    /** Client coordinates of GPU field instance i's centre (mid-height): where a click selects it. */
    gpuInstancePoint: (i) => {
      const gl = view.gpuLayout;
      if (!gl) return null;
      const [ox, oz] = gl.field.offset(i);
      const p = gl.field.position.clone();
      p.x += ox + gl.centre.x;
      p.y = gl.size.y / 2;
      p.z += oz + gl.centre.z;
      p.project(view.camera);
      return { x: ((p.x + 1) / 2) * window.innerWidth, y: ((1 - p.y) / 2) * window.innerHeight };
    },
    /** Draw calls of the last rendered frame (the whole scene: the ground grid, the field). */
    get renderCalls() { return view.lastCalls ?? null; },
    /** Draw calls of the GPU field alone (rendered on its own, now). */
    gpuFieldDrawCalls: () => {
      const f = viewer.gpu?.field;
      if (!f?.version) return null;
      f.update();
      // The scene with everything but the lights and the field hidden: the program drawn is the field's.
      const hidden = view.scene.children.filter((o) => o !== view.field && !o.isLight && o.visible);
      hidden.forEach((o) => { o.visible = false; });
      view.renderer.render(view.scene, view.camera);
      hidden.forEach((o) => { o.visible = true; });
      const calls = view.renderer.info.render.calls;
      view.needsRender = true;
      return calls;
    },
    get seedBase() { return state.seedBase; },
    get paused() { return state.paused; },
    get speed() { return state.speed; },
    get encoding() { return state.encoding; },
    get basisFetches() { return viewer.basisStore.fetches; },
    get fps() { return viewer.streamFps(); },
    get selected() { return state.selected; },
    get instances() { return state.instances.map((i) => i.snapshot()); },

    get streams() {
      return { live: state.instances.filter((i) => i.live && i.connected).length,
               burst: state.instances.filter((i) => !i.live && i.connected).length,
               slots: BURST_SLOTS };
    },
    get bytesPerSecond() { return overlay.bytesPerSecond; },
    get renderFps() { return overlay.renderFps; },
    get banner() { return { visible: banner.visible, text: banner.text }; },
    get bannerHistory() { return banner.history.slice(); },
    get decoder() {
      const s = decoder.stats;
      return { workers: decoder.workers, decodes: s.decodes, avgMs: s.decodes ? s.totalMs / s.decodes : 0 };
    },
    /** Client coordinates of the heatmap cell whose column is `frame` (what a click there asks for). */
    heatmapPoint: (frame) => heatmap.clientPoint(frame),
    setMode: (mode) => viewer.setMode(mode),
    /** What ?gpuTextureLimit=N does, for the next GPU field. */
    setGpuTextureLimit: (n) => { state.gpuTextureLimit = n; },
    setCount: (count) => viewer.setCount(count),
    setSeed: (seed) => viewer.setSeed(seed),
    setPaused: (paused) => viewer.setPaused(paused),
    setSpeed: (speed) => viewer.setSpeed(speed),
    setEncoding: (encoding) => viewer.setEncoding(encoding),
    select: (i) => viewer.select(i),
    selectTexture: (id) => viewer.selectTexture(id),
    requestTransition: (i, to) => (viewer.gpu && i === state.selected ? viewer.gpu : state.instances[i]).requestTransition(to),
  };
}
