// One player: a motexd session, its stream, Draco decoding and the mesh it animates.
//
// Browsers open at most 6 HTTP/1.1 connections per host, and motexd speaks HTTP/1.1, so a field
// of 16–64 instances cannot hold one endless stream each. The selected instance (and every
// instance when there are few) is LIVE: it holds GET /v1/sessions/{sid}/stream at the playback
// fps. The others are BURST players: they take turns on a few shared connections (StreamSlots),
// each fetching its session's next few seconds with GET /v1/sessions/{sid}/frames?n=N (the same
// frames, from the same server-side player, that its live stream would have sent) and playing
// them on its own clock. Both kinds show frames through the same decode-ahead queue.
//
// Robustness (proto/STREAM.md, "CURSOR"): the player keeps the last CURSOR and the index of the
// last FRAME it received. A session keeps its place between connections; when the session is gone
// (daemon restarted, texture deleted and rebuilt) the player creates a new one with the same seed
// FROM that cursor, with backoff, and drops frames whose index it already has — it never starts
// over unless the cursor no longer fits the texture (a new version).
//
// The methods are grouped by concern: instance_connection.js (connection loop, reconnects,
// resume), instance_playback.js (decode queue, playback clock, transitions), instance_mesh.js
// (geometry, positions), instance_weights.js (encoding=weights: basis, morph targets),
// grid_delta.js (delta reconstruction), stream_slots.js (shared slots).

import { api, ApiError } from './api.js';
import { BACKOFF_MIN_MS, connectionMethods } from './instance_connection.js';
import { playbackMethods } from './instance_playback.js';
import { meshMethods } from './instance_mesh.js';
import { weightsMethods } from './instance_weights.js';
import { GridDelta } from './grid_delta.js';

export { StreamSlots } from './stream_slots.js';

const LIVE_TARGET = 2;            // live: frames kept in hand against network jitter

export class Instance {
  /**
   * ctx: {decodeFrame(ArrayBuffer) -> Promise<Float32Array>,
   *       getTopology(textureId, version) -> Promise<Topology>,
   *       onApplied(inst), onTransition(inst, frame), onProblem(inst, message, retryMs),
   *       onHealthy(inst), onTopology(inst, topology), slots: StreamSlots,
   *       basisStore: BasisStore, renderer: THREE.WebGLRenderer, playback: 'auto' | 'cpu'}
   */
  constructor(ctx, { index, textureId, seed, fps, material, live = true, encoding = 'draco' }) {
    this.ctx = ctx;
    this.encoding = encoding;     // 'draco' (absolute frames), 'delta' (key + grid deltas) or 'weights'
    this.grid = new GridDelta();  // delta: reconstruction state
    this.index = index;
    this.textureId = textureId;
    this.seed = String(seed);
    this.fps = fps;               // playback rate (and the live stream's rate)
    this.material = material;
    this.live = live;

    this.sessionId = null;
    this.hello = null;
    this.cursor = null;          // {nextIndex, cursor}
    this.lastIndex = -1;         // index of the last FRAME received
    this.appliedIndex = -1;      // index of the frame on screen
    this.topology = null;
    this.mesh = null;
    this.normalsDirty = false;
    this.basis = null;           // weights: the version's source frames (shared, basis.js)
    this.morphGeometry = null;   // weights on the GPU: the shared morph geometry on the mesh
    this.playback = null;        // weights: 'gpu' or 'cpu' once topology and basis are in
    this.playbackWhy = null;
    this.shownTerms = null;      // weights: the terms of the frame on screen

    this.running = false;
    this.paused = false;
    this.connected = false;
    this.controller = null;      // aborts the current connection
    this.abortReason = null;
    this.wake = null;            // resolves a wait (pause, full buffer)
    this.backoff = BACKOFF_MIN_MS;
    this.lastByteAt = 0;
    this.conflicts = 0;

    this.encoded = [];           // FRAME messages received, not decoded yet (stream order)
    this.ready = [];             // {frame, positions} decoded, waiting for the playback clock
    this.nextDue = 0;

    this.stats = {
      framesReceived: 0, framesDecoded: 0, framesApplied: 0, framesSkipped: 0, underruns: 0,
      bytes: 0, frameBytes: 0, connects: 0, errors: 0, transitions: 0, onDemandTransitions: 0,
    };
    this.sourceFrame = null;     // last real source frame shown
    this.frameHeader = null;     // header of the frame shown
    this.lastTransition = null;  // {to, from, at, index, onDemand, latencyMs}
    this.lastOnDemand = null;
    this.lastTransitionStart = null;
    this.pendingRequest = null;  // {to, at}
    this.lastResume = null;      // {cursorNextIndex, firstIndex, lastIndexBefore}
    this.lastError = null;
    this.appliedTimes = [];      // for the measured fps
    this.positionsSample = [];
    this.positionsSpread = [];
    this.positionsChecksum = 0;
    this.positionsIndex = null;  // stream index of the frame positionsSpread is from
  }

  /** Frames in hand (received, not shown yet), in seconds of playback. */
  get bufferedSeconds() {
    return (this.encoded.length + this.ready.length) / this.fps;
  }

  get bufferedFrames() {
    return this.encoded.length + this.ready.length;
  }

  // ---- lifecycle -----------------------------------------------------------------------------

  start() {
    if (this.running) return;
    this.running = true;
    this.watchdog = setInterval(() => this._checkStall(), 1000);
    this._loop();
  }

  stop() {
    this.running = false;
    clearInterval(this.watchdog);
    this._abort('stop');
    this._wake();
    this.ctx.slots.release(this);
    this.encoded.length = 0;
    this.ready.length = 0;
  }

  dispose() {
    this.stop();
    if (this.sessionId) api.deleteSession(this.sessionId);
    if (this.mesh) {
      this._dropGeometry(this.mesh.geometry);
      this.mesh.removeFromParent();
    }
  }

  setPaused(paused) {
    if (this.paused === paused) return;
    this.paused = paused;
    if (paused) {
      if (this.live) this._abort('pause');
    } else {
      this.nextDue = performance.now();
      this._wake();
    }
  }

  /** Live (own connection at the playback fps) or burst (shared slots, client clock). */
  setLive(live) {
    if (this.live === live) return;
    this.live = live;
    if (live) {
      // Frames buffered ahead would delay everything (clicks included) by their length: drop
      // all but a few and stream live from the last cursor.
      this.encoded.length = Math.min(this.encoded.length, LIVE_TARGET);
      // Frames dropped here were never decoded: accept them again from the resumed stream, so
      // delta frames keep following the last frame actually reconstructed.
      const kept = this.encoded.length ? this.encoded[this.encoded.length - 1].index
                                       : (this.ready.length ? this.ready[this.ready.length - 1].frame.index : this.lastIndex);
      this.lastIndex = Math.min(this.lastIndex, kept);
      this.ctx.slots.cancel(this);
    }
    this._abort('reconnect');
    this._wake();
  }

  /** Changes the playback rate; a live stream reconnects with the last cursor at the new fps. */
  setFps(fps) {
    if (fps === this.fps) return;
    this.fps = fps;
    if (this.live) this._abort('reconnect');
  }

  async requestTransition(to) {
    if (!this.sessionId) throw new ApiError(0, 'no_session', 'no session yet');
    this.pendingRequest = { to, at: performance.now() };
    await api.transition(this.sessionId, to);
  }

  /** Mean size of the FRAME messages received (header included), in bytes. */
  get bytesPerFrame() {
    return this.stats.framesReceived ? this.stats.frameBytes / this.stats.framesReceived : null;
  }

  get measuredFps() {
    return this.appliedTimes.length;
  }

  snapshot() {
    const h = this.frameHeader;
    return {
      index: this.index,
      seed: this.seed,
      session: this.sessionId,
      live: this.live,
      fps: this.fps,
      connected: this.connected,
      paused: this.paused,
      framesReceived: this.stats.framesReceived,
      framesDecoded: this.stats.framesDecoded,
      framesApplied: this.stats.framesApplied,
      framesSkipped: this.stats.framesSkipped,
      underruns: this.stats.underruns,
      bufferedFrames: this.bufferedFrames,
      bytes: this.stats.bytes,
      connects: this.stats.connects,
      errors: this.stats.errors,
      lastError: this.lastError,
      measuredFps: this.measuredFps,
      streamIndex: this.appliedIndex,
      lastIndex: this.lastIndex,
      cursor: this.cursor ? { nextIndex: this.cursor.nextIndex } : null,
      lastResume: this.lastResume,
      sourceFrame: this.sourceFrame,
      frame: h && {
        index: h.index, sourceFrame: h.sourceFrame, flags: h.flags, step: h.step, steps: h.steps,
        transitionFrom: h.transitionFrom, transitionLanding: h.transitionLanding,
      },
      transitions: this.stats.transitions,
      onDemandTransitions: this.stats.onDemandTransitions,
      lastTransition: this.lastTransition,
      lastOnDemandTransition: this.lastOnDemand,          // when its landing frame was shown
      lastOnDemandReceived: this.lastOnDemandReceived || null,   // when it arrived
      lastTransitionStart: this.lastTransitionStart,
      pendingRequest: this.pendingRequest,
      positionsSample: this.positionsSample,
      positionsSpread: this.positionsSpread,
      positionsChecksum: this.positionsChecksum,
      positionsIndex: this.positionsIndex,
      version: this.hello?.version ?? null,
      encoding: this.hello?.encoding ?? null,
      bytesPerFrame: this.bytesPerFrame,
      playback: this.playback,
      playbackWhy: this.playbackWhy,
      shownTerms: this.shownTerms,
      morph: this.morphState(),
    };
  }
}

Object.assign(Instance.prototype, connectionMethods, playbackMethods, meshMethods, weightsMethods);
