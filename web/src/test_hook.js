// window.motexViewer: the test / debugging hook (tests/browser/viewer.test.mjs reads it).

import { BURST_SLOTS } from './viewer.js';

/** The hook over a Viewer, its Overlay, Banner and decoder. */
export function createTestHook({ viewer, overlay, banner, decoder, heatmap }) {
  const { state } = viewer;
  return {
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
    setCount: (count) => viewer.setCount(count),
    setSeed: (seed) => viewer.setSeed(seed),
    setPaused: (paused) => viewer.setPaused(paused),
    setSpeed: (speed) => viewer.setSpeed(speed),
    setEncoding: (encoding) => viewer.setEncoding(encoding),
    select: (i) => viewer.select(i),
    selectTexture: (id) => viewer.selectTexture(id),
    requestTransition: (i, to) => state.instances[i].requestTransition(to),
  };
}
