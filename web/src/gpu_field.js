// The field on the GPU (textures offering encoding=weights): K instances (16 … 1,024) over ONE
// multiplexed stream (motex-client muxStream, POST /v1/textures/{id}/streams), drawn by ONE
// MotexGpuField: the basis is a float texture uploaded once per texture version, each instance
// carries only its frame's terms, the vertex shader forms positions and normals. One draw call,
// no per-frame CPU decode, one connection whatever K.
//
// The selected instance is a session instance (POST /v1/sessions, then {"session": id} in the
// mux body, proto/STREAM.md "Multiplexed streams"), so a heatmap click's
// POST /v1/sessions/{id}/transition plays in it. The others are {seed} (first open) or {cursor}.
// A new selection, pause/play and a new speed reopen the mux with every instance's last cursor:
// each instance continues exactly where it was (frames it already showed are dropped), the
// field keeps its textures (MotexGpuField.setStream). Pause stops the stream (the server cannot
// hold a live stream still): the field freezes on the frames shown.

import * as THREE from 'three';
import { MotexGpuField } from 'motex-client/three';
import { FrameFlags, NO_FRAME } from './stream.js';
import { api, client } from './api.js';

const BACKOFF_MIN_MS = 250;
const BACKOFF_MAX_MS = 5000;
const SELECTED_COLOR = new THREE.Color(0xffd23c);
// A live stream keeps playing the version it started on when the texture is replaced (re-upload,
// a new file in the library): look for a new version this often, and reopen on it.
const VERSION_POLL_MS = 3000;

export class GpuFieldPlayer {
  /**
   * ctx: {renderer, makeMaterial() -> THREE.Material, colorOf(i) -> THREE.Color, onReady(player), onVersion(version),
   *       onProblem(message, retryMs), onHealthy(), onTransition(), onUnfit(player, RangeError)}
   */
  constructor(ctx, { textureId, count, seedBase, fps, selected, paused }) {
    Object.assign(this, { ctx, textureId, count, fps, selected, paused });
    this.seedBase = BigInt(seedBase);
    this.cursors = new Array(count).fill(null);   // per instance: its last CURSOR string
    this.lastIndex = new Float64Array(count).fill(-1);
    this.mux = null;
    this.field = null;
    this.gen = 0;              // bumps at every (re)open: a stale open gives up
    this.opens = 0;            // multiplexed streams opened (the test checks: one, not K)
    this.backoff = BACKOFF_MIN_MS;
    this.running = false;
    this.version = null;
    this.bytesBefore = 0;      // bytes of the muxes closed before this one
    this.framesBefore = 0;
    this.sel = null;           // what the overlay, heatmap and test hook show of the selected
    this._resetSelected();
  }

  seedOf(i) {
    return ((this.seedBase + BigInt(i)) % (1n << 64n)).toString();
  }

  get stats() {
    return { bytes: this.bytesBefore + (this.mux?.stats.bytes || 0), frames: this.framesBefore + (this.mux?.stats.frames || 0) };
  }

  start() {
    this.running = true;
    this.poll = setInterval(() => this._pollVersion(), VERSION_POLL_MS);
    if (!this.paused) this._open();
  }

  dispose() {
    this.running = false;
    clearInterval(this.poll);
    this.gen++;
    this._closeMux();
    this.field?.removeFromParent();
    this.field?.dispose();
    this.field?.material.dispose();
    this.field = null;
  }

  setPaused(paused) {
    if (paused === this.paused) return;
    this.paused = paused;
    if (paused) {
      this.gen++;
      this._closeMux();
    } else {
      this._open();
    }
  }

  setFps(fps) {
    if (fps === this.fps) return;
    this.fps = fps;
    if (!this.paused) this._open();
  }

  select(i) {
    if (i === this.selected) return;
    this._paint(this.selected, false);
    this.selected = i;
    this._paint(i, true);
    this._resetSelected();
    if (!this.paused) this._open();   // the new selected instance becomes the session one
  }

  /** A heatmap click: the selected instance transitions to source frame `to`. */
  async requestTransition(to) {
    const s = this.mux?.instances[this.selected];
    if (!s?.session) throw new Error(this.paused ? 'paused: play to steer the selected instance' : 'no session yet');
    this.sel.pendingRequest = { to, at: performance.now() };
    await this.mux.transition(this.selected, to);
  }

  _resetSelected() {
    this.sel = {
      index: this.selected, seed: this.seedOf(this.selected), streamIndex: -1, sourceFrame: null, frameHeader: null,
      pendingRequest: null, transitions: 0, onDemandTransitions: 0, lastOnDemandTransition: null, times: [],
    };
  }

  /** Frames per second the selected instance received over the last second. */
  get measuredFps() {
    const now = performance.now();
    const t = this.sel.times;
    while (t.length && now - t[0] > 1000) t.shift();
    return t.length;
  }

  _paint(i, selected) {
    this.field?.setColor(i, selected ? SELECTED_COLOR : this.ctx.colorOf(i));
  }

  _closeMux() {
    const mux = this.mux;
    if (!mux) return;
    this.mux = null;
    mux.stop();
    this.bytesBefore += mux.stats.bytes;
    this.framesBefore += mux.stats.frames;
    mux.instances.forEach((s, i) => {
      if (s.cursor) this.cursors[i] = s.cursor.cursor;
      this.lastIndex[i] = Math.max(this.lastIndex[i], s.lastIndex);
      // The session instance's session serves nobody once its stream is closed.
      if (s.session) api.deleteSession(s.session);
    });
  }

  /** (Re)opens the multiplexed stream: the selected instance as a session, the others by cursor or seed. */
  async _open() {
    const gen = ++this.gen;
    this._closeMux();
    const sel = this.selected;
    let session;
    try {
      ({ session } = await api.createSession(this.textureId, this.seedOf(sel), this.cursors[sel] ?? undefined));
    } catch (e) {
      return this._failed(gen, e);
    }
    if (gen !== this.gen) {
      api.deleteSession(session);
      return;
    }
    const instances = this.cursors.map((cursor, i) =>
      (i === sel ? { session } : cursor ? { cursor } : { seed: this.seedOf(i) }));
    // versionPollMs 0: the viewer follows a replaced texture itself (its own poll, a new field).
    const mux = client.muxStream({ texture: this.textureId, instances, encoding: 'weights', fps: this.fps, versionPollMs: 0 });
    // Frames an instance already showed (its cursor is up to a second behind) are dropped.
    mux.instances.forEach((s, i) => { s.lastIndex = this.lastIndex[i]; });
    this.mux = mux;
    this.opens++;
    if (!this.field) this._makeField(mux);
    else this.field.setStream(mux);
    mux.on('hello', (hello) => this._onHello(gen, hello));
    mux.on('frame', (f) => { if (f.instance === this.selected) this._onSelectedFrame(f); });
    mux.on('error', (e) => {
      if (gen === this.gen) this.ctx.onProblem(`field stream: ${e.message}`, this.backoff);
    });
    mux.on('end', (end) => {
      if (gen !== this.gen) return;
      if (end.reason === 'texture_removed') this.ctx.onProblem(`texture "${this.textureId}" was removed from the library`, this.backoff);
    });
    mux.run().then(
      (ends) => {
        if (gen !== this.gen || ends === null) return;
        // Every instance ended (texture removed or replaced, session closed): start over from the
        // seeds when the texture is gone (its cursors name a version that is gone too).
        if (ends.some((e) => e?.reason === 'texture_removed')) this._forgetCursors();
        this._retry(gen);
      },
      (e) => this._failed(gen, e),
    );
  }

  _makeField(mux) {
    const { renderer, textureLimit } = this.ctx;
    // ?gpuTextureLimit=N pretends the GPU takes textures up to N texels a side (tests the fallback).
    const limited = textureLimit
      ? { capabilities: { maxTextureSize: Math.min(textureLimit, renderer.capabilities.maxTextureSize) } } : renderer;
    const field = new MotexGpuField(mux, this.ctx.makeMaterial(), { renderer: limited });
    for (let i = 0; i < this.count; i++) field.setColor(i, i === this.selected ? SELECTED_COLOR : this.ctx.colorOf(i));
    this.field = field;
  }

  _onHello(gen, hello) {
    if (gen !== this.gen) return;
    const versionChanged = this.version !== null && hello.version !== this.version;
    this.version = hello.version;
    if (versionChanged) {
      this.lastIndex.fill(-1);   // a new version restarts every instance from its seed (the mux did)
      this._resetSelected();
    }
    this.field.ready?.then(() => {
      if (gen !== this.gen) return;
      this.backoff = BACKOFF_MIN_MS;
      this.ctx.onHealthy();
      this.ctx.onReady(this);
      if (versionChanged) this.ctx.onVersion(hello.version);
    }, (e) => {
      if (gen !== this.gen) return;
      if (e instanceof RangeError) {
        // The basis does not fit the GPU's textures: nothing to retry, the viewer falls back.
        this.gen++;
        this._closeMux();
        this.ctx.onUnfit(this, e);
      } else {
        this.ctx.onProblem(e.message, 0);
      }
    });
  }

  _onSelectedFrame(f) {
    const s = this.sel;
    s.streamIndex = f.index;
    s.frameHeader = f;
    s.times.push(performance.now());
    if (f.sourceFrame !== NO_FRAME) s.sourceFrame = f.sourceFrame;
    if (f.flags & FrameFlags.TRANSITION_START) {
      s.transitions++;
      this.ctx.onTransition();
    }
    if ((f.flags & FrameFlags.ON_DEMAND) && f.steps > 0 && f.step === f.steps && f.sourceFrame !== NO_FRAME) {
      s.onDemandTransitions++;
      const now = performance.now();
      const latencyMs = s.pendingRequest?.to === f.sourceFrame ? now - s.pendingRequest.at : null;
      if (latencyMs !== null) s.pendingRequest = null;
      // terms: what the field draws for it (the landing frame is its source frame alone).
      s.lastOnDemandTransition = { to: f.sourceFrame, from: f.transitionFrom, index: f.index, at: now, latencyMs,
                                   terms: f.terms };
    }
  }

  async _pollVersion() {
    if (this.paused || !this.version || this._polling) return;
    this._polling = true;
    try {
      const t = await api.texture(this.textureId);
      if (this.running && !this.paused && this.version && t.version && t.version !== this.version) {
        // Replaced: every instance starts its seed over on the new version (cursors are per version).
        this.gen++;
        this._closeMux();
        this._forgetCursors();
        this._resetSelected();
        if (this.field) this.field.spacing = null;   // the new mesh's extent sets the grid
        this._open();
      }
    } catch {
      // gone or unreachable: the stream itself says so
    } finally {
      this._polling = false;
    }
  }

  _forgetCursors() {
    this.cursors.fill(null);
    this.lastIndex.fill(-1);
  }

  _failed(gen, e) {
    if (gen !== this.gen) return;
    // A cursor of a version the daemon no longer has: nothing to resume, start from the seeds.
    if (e.parameter === 'cursor' || /cursor/.test(e.parameter || '') || e.code === 'bad_cursor' || e.code === 'invalid_cursor') {
      this._forgetCursors();
    }
    const message = e.status === 404 && /texture/.test(e.message || '')
      ? `texture "${this.textureId}" was removed from the library` : e.message || String(e);
    this.ctx.onProblem(message, this.backoff);
    this._retry(gen);
  }

  _retry(gen) {
    const delay = this.backoff;
    this.backoff = Math.min(this.backoff * 2, BACKOFF_MAX_MS);
    setTimeout(() => {
      if (gen === this.gen && this.running && !this.paused) this._open();
    }, delay);
  }

  /** What the test hook reads. */
  snapshot() {
    const f = this.field;
    return {
      count: this.count, opens: this.opens, connects: this.mux?.stats.connects ?? 0, running: !!this.mux?.running,
      version: f?.version ?? null, selected: this.selected, paused: this.paused, fps: this.fps,
      ...this.stats,
      maxTextureSize: f?.maxTextureSize() ?? null,
      selectedColor: f ? Array.from(f.colors.subarray(3 * this.selected, 3 * this.selected + 3)) : null,
      otherColor: f && this.count > 1 ? Array.from(f.colors.subarray(3 * ((this.selected + 1) % this.count), 3 * ((this.selected + 1) % this.count) + 3)) : null,
      instance: { ...this.sel, times: undefined, session: this.mux?.instances[this.selected]?.session ?? null,
                  measuredFps: this.measuredFps, frameHeader: undefined,
                  frame: this.sel.frameHeader && { index: this.sel.frameHeader.index, sourceFrame: this.sel.frameHeader.sourceFrame,
                    flags: this.sel.frameHeader.flags, step: this.sel.frameHeader.step, steps: this.sel.frameHeader.steps } },
    };
  }
}
