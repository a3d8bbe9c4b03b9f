// The viewer's controller: the instances (rebuilt when texture, mode, count or seed change),
// selection, the texture library and details, and the URL that keeps the settings. A field of a
// texture that streams weights plays on the GPU (gpu_field.js: one multiplexed stream, one draw
// call, up to 1,024 instances); other fields are Instances (instance.js, up to 64).

import { api } from './api.js';
import { Instance, StreamSlots } from './instance.js';
import { MAX_INSTANCES, MAX_CPU_INSTANCES, ENCODINGS } from './settings.js';
import { BasisStore } from './basis.js';
import { GpuFieldPlayer } from './gpu_field.js';

// Browsers allow 6 HTTP/1.1 connections per host. Up to LIVE_LIMIT instances hold their own live
// stream; in a bigger field only the selected one does and the rest share BURST_SLOTS
// connections (see instance.js), which leaves one connection for control requests.
const LIVE_LIMIT = 5;
export const BURST_SLOTS = 4;

export class Viewer {
  /** parts: {state, ui, view: View, banner: Banner, decoder, heatmap} */
  constructor({ state, ui, view, banner, decoder, heatmap }) {
    Object.assign(this, { state, ui, view, banner, decoder, heatmap });
    this.slots = new StreamSlots(BURST_SLOTS);
    this.basisStore = new BasisStore(decoder.decodeFrame);   // one basis per texture version
    this.instanceCtx = {
      slots: this.slots,
      basisStore: this.basisStore,
      renderer: view.renderer,
      playback: state.playback,
      decodeFrame: decoder.decodeFrame,
      getTopology: decoder.getTopology,
      onApplied: () => { view.needsRender = true; },
      onTopology: (inst, topology) => {
        if (inst.generation !== state.generation) return;
        if (!inst.mesh.parent) view.field.add(inst.mesh);
        view.layout(topology, state.instances);
        if (state.detail && topology.version !== state.detail.version && topology.textureId === state.textureId) {
          this.loadDetail();   // the texture was rebuilt: new heatmap and transitions
        }
      },
      onTransition: (inst) => {
        if (inst === this.selectedInstance()) this._flash();
      },
      onProblem: (inst, message, retryMs) => {
        if (inst.generation !== state.generation) return;
        banner.set(`instance:${inst.index}`, message, { retryMs, ttlMs: retryMs ? 0 : 5000 });
      },
      onHealthy: (inst) => banner.clear(`instance:${inst.index}`),
    };
    this.gpu = null;   // the field on the GPU (gpu_field.js), when it plays instead of instances
    this.gpuUnfit = null;   // a texture whose basis the GPU field could not hold
    this.gpuCtx = {
      renderer: view.renderer,
      makeMaterial: () => view.gpuMaterial(),   // one per field (MotexGpuField patches it)
      get textureLimit() { return state.gpuTextureLimit; },
      onUnfit: (player, e) => {
        if (player !== this.gpu) return;
        this.gpuUnfit = state.textureId;   // this texture plays on the per-instance path from now on
        this.rebuildInstances();
        banner.set('gpu-field', `${e.message}: the field plays ${state.instances.length} instances one player each`, { ttlMs: 20000 });
      },
      colorOf: (i) => view.colorOf(i),
      onReady: (player) => {
        if (player !== this.gpu) return;
        if (!player.field.parent) view.field.add(player.field);
        view.layoutGpu(player.field);
        if (state.detail && player.version !== state.detail.version) this.loadDetail();   // rebuilt texture
      },
      onVersion: () => {},
      onTransition: () => this._flash(),
      onProblem: (message, retryMs) => banner.set('field', message, { retryMs, ttlMs: retryMs ? 0 : 5000 }),
      onHealthy: () => banner.clear('field'),
    };
  }

  _flash() {
    const { ui } = this;
    ui.flash.classList.remove('on');
    void ui.flash.offsetWidth;   // restart the CSS animation
    ui.flash.classList.add('on');
  }

  /** True when the field plays on the GPU: field mode on a texture that streams weights. */
  gpuFieldFor(encoding) {
    const { state } = this;
    return state.mode === 'field' && encoding === 'weights' && state.playback !== 'cpu' && this.gpuUnfit !== state.textureId;
  }

  selectedInstance() {
    const { state } = this;
    return state.instances[Math.min(state.selected, state.instances.length - 1)] || null;
  }

  streamFps() {
    const { state } = this;
    const base = state.detail?.fps || state.textures.find((t) => t.id === state.textureId)?.fps || 30;
    return Math.max(1, Math.round(base * state.speed));
  }

  rebuildInstances() {
    const { state, ui, view } = this;
    for (const inst of state.instances) inst.dispose();
    this.gpu?.dispose();
    this.gpu = null;
    this.banner.clearInstances();
    this.banner.clear('field');
    state.generation++;
    view.laidOut = null;
    const encoding = this.encodingFor(state.textures.find((t) => t.id === state.textureId));
    const gpu = this.gpuFieldFor(encoding);
    // The per-instance path holds a player each: at most MAX_CPU_INSTANCES of them.
    const n = state.mode !== 'field' ? 1 : gpu ? state.count : Math.min(state.count, MAX_CPU_INSTANCES);
    if (state.mode === 'field' && n < state.count && this.gpuUnfit !== state.textureId) {
      this.banner.set('field', `${state.count} instances need encoding=weights (the GPU field); `
        + `this field plays ${n}, one player each`, { ttlMs: 8000 });
    }
    state.selected = Math.min(state.selected, n - 1);
    ui.selected.value = String(state.selected);
    ui.selected.max = String(n - 1);
    state.instances = [];
    if (gpu) {
      this.gpu = new GpuFieldPlayer(this.gpuCtx, {
        textureId: state.textureId, count: n, seedBase: state.seedBase, fps: this.streamFps(),
        selected: state.selected, paused: state.paused,
      });
      this.gpu.start();
      view.needsRender = true;
      return;
    }
    const base = BigInt(state.seedBase);
    for (let i = 0; i < n; i++) {
      const inst = new Instance(this.instanceCtx, {
        index: i, textureId: state.textureId, seed: (base + BigInt(i)).toString(), fps: this.streamFps(),
        material: view.materialFor(i), live: n <= LIVE_LIMIT || i === state.selected, encoding,
      });
      inst.generation = state.generation;
      inst.paused = state.paused;
      state.instances.push(inst);
      inst.start();
    }
    view.updateSelectionLook(state.instances, state.selected);
    view.needsRender = true;
  }

  /**
   * The encoding to stream `summary` (a texture of the list) in: the one asked for when the
   * texture offers it, else the smallest offered — weights (terms over the basis, a few dozen
   * bytes per frame), then delta (a key, then grid differences: about a third of draco's bytes).
   */
  encodingFor(summary) {
    const offered = summary?.encodings || ['draco'];
    if (this.state.encoding !== 'auto' && offered.includes(this.state.encoding)) return this.state.encoding;
    return ENCODINGS.find((e) => offered.includes(e)) || 'draco';
  }

  /** A click on the heatmap: the selected instance transitions to `frame`. */
  pickFrame(frame) {
    const inst = this.gpu || this.selectedInstance();
    if (!inst) return;
    inst.requestTransition(frame).then(
      () => this.banner.clear('transition'),
      (e) => this.banner.set('transition', `transition to frame ${frame} failed: ${e.message}`, { ttlMs: 5000 }),
    );
  }

  async loadDetail() {
    const { state } = this;
    const id = state.textureId;
    try {
      const detail = await api.texture(id);
      if (id !== state.textureId) return;
      state.detail = detail;
      this.heatmap.setTexture(detail, `${api.heatmapUrl(id)}?v=${encodeURIComponent(detail.version || '')}`);
      this.banner.clear('texture');
    } catch (e) {
      this.banner.set('texture', e.message, { ttlMs: 8000 });
    }
  }

  async selectTexture(id) {
    const { state } = this;
    if (id !== state.textureId) this.gpuUnfit = null;
    state.textureId = id;
    this.ui.texture.value = id;
    state.detail = null;
    await this.loadDetail();
    this.rebuildInstances();
    this.syncUrl();
  }

  /** Lists the library (retrying with backoff); false when it has no textures. */
  async loadLibrary() {
    const { state, banner } = this;
    let delay = 500;
    for (;;) {
      try {
        const list = await api.textures();
        state.textures = list.textures || [];
        banner.clear('library');
        break;
      } catch (e) {
        banner.set('library', e.message, { retryMs: delay });
        await new Promise((r) => setTimeout(r, delay));
        delay = Math.min(delay * 2, 8000);
      }
    }
    this.ui.texture.replaceChildren(...state.textures.map((t) => {
      const o = document.createElement('option');
      o.value = t.id;
      o.textContent = `${t.id} (${t.frames} frames, ${t.vertices} vertices)`;
      return o;
    }));
    if (!state.textures.length) {
      banner.set('library', 'the library has no textures');
      return false;
    }
    if (!state.textures.some((t) => t.id === state.textureId)) {
      state.textureId = (state.textures.find((t) => t.id === 'flag') || state.textures[0]).id;
    }
    return true;
  }

  syncUrl() {
    const { state } = this;
    const q = new URLSearchParams(location.search);
    q.set('texture', state.textureId);
    q.set('mode', state.mode);
    q.set('count', String(state.count));
    q.set('seed', state.seedBase);
    q.set('speed', String(state.speed));
    q.set('encoding', state.encoding);
    history.replaceState(null, '', `${location.pathname}?${q}`);
  }

  // ---- controls (also the test hook's setters) ------------------------------------------------

  setMode(mode) {
    const { state } = this;
    state.mode = mode === 'field' ? 'field' : 'single';
    this.ui.mode.value = state.mode;
    document.body.classList.toggle('field', state.mode === 'field');
    this.rebuildInstances();
    this.syncUrl();
  }

  setCount(count) {
    const { state } = this;
    state.count = Math.min(MAX_INSTANCES, Math.max(1, Math.round(Number(count) || 16)));
    this.ui.count.value = String(state.count);
    if (state.mode === 'field') this.rebuildInstances();
    this.syncUrl();
  }

  setSeed(seed) {
    const { state } = this;
    const s = String(seed).trim();
    state.seedBase = /^\d+$/.test(s) ? BigInt(s).toString() : state.seedBase;
    this.ui.seed.value = state.seedBase;
    this.rebuildInstances();   // new sessions: the same seed replays the same animation
    this.syncUrl();
  }

  setEncoding(encoding) {
    const { state } = this;
    state.encoding = encoding === 'auto' || ENCODINGS.includes(encoding) ? encoding : 'auto';
    this.ui.encoding.value = state.encoding;
    this.rebuildInstances();
    this.syncUrl();
  }

  setPaused(paused) {
    const { state } = this;
    state.paused = !!paused;
    this.ui.play.textContent = state.paused ? 'play' : 'pause';
    for (const inst of state.instances) inst.setPaused(state.paused);
    this.gpu?.setPaused(state.paused);
  }

  setSpeed(speed) {
    const { state } = this;
    state.speed = Number(speed) > 0 ? Number(speed) : 1;
    this.ui.speed.value = String(state.speed);
    const fps = this.streamFps();
    for (const inst of state.instances) inst.setFps(fps);   // reconnect with the cursor
    this.gpu?.setFps(fps);                                   // reopen the mux with the cursors
    this.syncUrl();
  }

  select(i) {
    const { state } = this;
    const n = this.gpu ? this.gpu.count : state.instances.length;
    state.selected = Math.min(n - 1, Math.max(0, Math.round(Number(i) || 0)));
    this.ui.selected.value = String(state.selected);
    if (this.gpu) {
      this.gpu.select(state.selected);   // it becomes the session instance: the heatmap steers it
      this.view.needsRender = true;
      return;
    }
    // The selected instance streams live, so a click on the heatmap shows up at once.
    state.instances.forEach((inst, k) => inst.setLive(n <= LIVE_LIMIT || k === state.selected));
    this.view.updateSelectionLook(state.instances, state.selected);
  }
}
