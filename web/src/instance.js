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

import * as THREE from 'three';
import { api, ApiError, request } from './api.js';
import { readStream, FrameFlags, NO_FRAME, StreamFormatError } from './stream.js';

const BACKOFF_MIN_MS = 250;
const BACKOFF_MAX_MS = 5000;
const STALL_MS = 5000;            // no byte for this long: the stream is dead, reconnect
const LIVE_TARGET = 2;            // live: frames kept in hand against network jitter
const LIVE_MAX_LAG = 8;           // live: more than this in hand (clock drift): skip ahead
const DECODE_AHEAD = 6;           // frames being decoded or decoded ahead of the playback clock
const BURST_LOW_S = 2;            // burst: fetch more when less than this is buffered
const BURST_S = 3;                // burst: seconds of animation per frames?n=N request
const SAMPLE_POINTS = 8;

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

class StreamEnded extends Error {
  constructor(reason, detail) {
    super(`stream ended: ${reason}`);
    this.reason = reason;
    this.detail = detail;
  }
}

/** Shares a few of the browser's connections to motexd between the burst players. */
export class StreamSlots {
  constructor(slots) {
    this.slots = slots;
    this.busy = new Set();
    this.waiting = new Set();
  }

  /** Resolves when `inst` may open a connection; the most starved waiter goes first. */
  acquire(inst) {
    return new Promise((resolve) => {
      inst._grant = resolve;
      this.waiting.add(inst);
      this._dispatch();
    });
  }

  /** Stops waiting (the player became live): its acquire() resolves without a slot. */
  cancel(inst) {
    if (!this.waiting.delete(inst)) return;
    const grant = inst._grant;
    inst._grant = null;
    grant?.();
  }

  release(inst) {
    this.busy.delete(inst);
    if (this.waiting.delete(inst)) inst._grant = null;
    this._dispatch();
  }

  _dispatch() {
    while (this.busy.size < this.slots && this.waiting.size) {
      let best = null;
      for (const w of this.waiting) if (!best || w.bufferedSeconds < best.bufferedSeconds) best = w;
      this.waiting.delete(best);
      this.busy.add(best);
      const grant = best._grant;
      best._grant = null;
      grant();
    }
  }
}

export class Instance {
  /**
   * ctx: {decodeFrame(ArrayBuffer) -> Promise<Float32Array>,
   *       getTopology(textureId, version) -> Promise<Topology>,
   *       onApplied(inst), onTransition(inst, frame), onProblem(inst, message, retryMs),
   *       onHealthy(inst), onTopology(inst, topology), slots: StreamSlots}
   */
  constructor(ctx, { index, textureId, seed, fps, material, live = true, encoding = 'draco' }) {
    this.ctx = ctx;
    this.encoding = encoding;     // 'draco' (absolute frames) or 'delta' (key + grid deltas)
    this.gridQ = null;            // delta: grid coordinates of the last reconstructed frame
    this.gridIndex = -1;          // ... and its stream index
    this.gridChain = Promise.resolve();   // reconstruction runs in stream order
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
      bytes: 0, connects: 0, errors: 0, transitions: 0, onDemandTransitions: 0,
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
      this.mesh.geometry.dispose();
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

  _abort(reason) {
    if (this.controller && !this.controller.signal.aborted) {
      this.abortReason = reason;
      this.controller.abort();
    }
  }

  _wake() {
    const w = this.wake;
    this.wake = null;
    w?.();
  }

  _wait(ms) {
    return new Promise((resolve) => {
      const t = setTimeout(() => this._wake(), ms);
      this.wake = () => { clearTimeout(t); resolve(); };
    });
  }

  _checkStall() {
    if (this.connected && performance.now() - this.lastByteAt > STALL_MS) this._abort('stall');
  }

  // ---- connection loop -----------------------------------------------------------------------

  async _loop() {
    while (this.running) {
      if (this.live && this.paused) {
        await this._wait(60000);
        continue;
      }
      const live = this.live;
      if (!live && (this.paused || this.bufferedSeconds >= BURST_LOW_S)) {
        await this._wait(250);   // enough in hand: let the others have the connections
        continue;
      }
      if (!live) {
        await this.ctx.slots.acquire(this);
        if (!this.running) break;
        if (this.live) {   // became live while waiting
          this.ctx.slots.release(this);
          continue;
        }
      }
      this.controller = new AbortController();
      this.abortReason = null;
      const signal = this.controller.signal;
      try {
        if (!this.sessionId) {
          // With a cursor, the new session continues exactly where the old stream stopped.
          const s = await api.createSession(this.textureId, this.seed, this.cursor?.cursor, signal);
          this.sessionId = s.session;
        }
        const complete = await this._streamOnce(signal, live);
        if (!complete) throw new ApiError(0, 'stream_cut', 'stream cut by the network');
        this.backoff = BACKOFF_MIN_MS;
        this.conflicts = 0;
      } catch (e) {
        if (!this.running) break;
        if (signal.aborted && this.abortReason !== 'stall') {
          // Pause, speed or mode change. Give the daemon a moment to see the old connection
          // close (it does at its next write), or the session is still claimed (409).
          if (this.abortReason !== 'stop' && this.abortReason !== 'pause') await sleep(150);
          continue;
        }
        this.quiet = false;   // set by _handleFailure for retries that need no backoff
        const retry = this._handleFailure(e);
        const quiet = this.quiet;
        if (retry === 0) continue;
        if (!live) this.ctx.slots.release(this);
        if (quiet) {
          await sleep(retry);
          continue;
        }
        this.ctx.onProblem(this, this.lastError, retry);
        await sleep(retry);
        this.backoff = Math.min(this.backoff * 2, BACKOFF_MAX_MS);
      } finally {
        this.connected = false;
        this.controller = null;
        if (!live) this.ctx.slots.release(this);
      }
    }
  }

  /** Decides what a failure means for the next attempt. Returns the delay before it (ms). */
  _handleFailure(e) {
    let message = e.message || String(e);
    if (e instanceof StreamEnded) {
      switch (e.reason) {
        case 'shutdown':
        case 'limit':
          message = `stream ended (${e.reason}); resuming with cursor`;
          break;
        case 'session_closed':
          this.sessionId = null;
          return 0;
        case 'texture_removed':
          this.sessionId = null;
          message = `texture "${this.textureId}" was removed from the library`;
          break;
        default:
          message = `stream ended (${e.reason})`;
      }
    } else if (this.abortReason === 'stall') {
      message = `no data for ${STALL_MS / 1000} s: stream stalled`;
    } else if (e instanceof ApiError) {
      if (e.status === 409 && this.conflicts < 20) {
        // The daemon has not noticed yet that our previous connection to this session closed.
        this.conflicts++;
        this.quiet = true;
        return 100 + 50 * this.conflicts;
      }
      if (e.parameter === 'cursor' || e.code === 'bad_cursor' || e.code === 'invalid_cursor') {
        // The cursor belongs to another texture version: nothing to resume, start fresh.
        this.cursor = null;
        this.lastIndex = -1;
        this.appliedIndex = -1;
        this.lastError = `${message} — restarting without cursor`;
        this.stats.errors++;
        this.ctx.onProblem(this, this.lastError, 0);
        return 0;
      }
      if ((e.status === 404 || e.status === 410) && this.sessionId) {
        // Session gone (daemon restarted, session expired): a new session with the same seed
        // continues from the cursor — at once; if the texture is gone too, that one backs off.
        this.sessionId = null;
        this.lastError = `${message} — resuming in a new session from the last cursor`;
        this.stats.errors++;
        this.ctx.onProblem(this, this.lastError, 0);
        this.quiet = true;
        return 50;
      }
    } else if (e instanceof StreamFormatError) {
      message = `bad stream: ${message}`;
    } else if (e.name === 'TypeError' || e.name === 'AbortError') {
      message = `connection lost (${message})`;
    }
    this.lastError = message;
    this.stats.errors++;
    return this.backoff;
  }

  /** One connection. Returns true when a burst (frames?n=N) was read to its END. */
  async _streamOnce(signal, live) {
    const n = Math.max(1, Math.round(this.fps * BURST_S));
    const url = live ? api.sessionStreamUrl(this.sessionId, this.fps, this.encoding)
                     : api.sessionFramesUrl(this.sessionId, n, this.encoding);
    const response = await request(url, { what: live ? 'live stream' : 'frames', signal });
    this.connected = true;
    this.lastByteAt = performance.now();
    this.stats.connects++;
    this.resumeFrom = { cursorNextIndex: this.cursor?.nextIndex ?? null, lastIndexBefore: this.lastIndex };
    let complete = false;
    await readStream(response, {
      onBytes: (bytes) => {
        this.stats.bytes += bytes;
        this.lastByteAt = performance.now();
      },
      onMessage: (msg) => {
        if (msg.type === 'end' && msg.reason === 'complete' && !live) {
          if (msg.cursor) this.cursor = { nextIndex: msg.next_index, cursor: msg.cursor };
          complete = true;
          return false;
        }
        this._onMessage(msg);
        return true;
      },
    });
    return complete;
  }

  _onMessage(msg) {
    switch (msg.type) {
      case 'hello':
        this.hello = msg;
        if (!this.topology || this.topology.version !== msg.version) this._loadTopology(msg.version);
        break;
      case 'frame':
        if (this.resumeFrom) {
          this.lastResume = { ...this.resumeFrom, firstIndex: msg.index };
          this.resumeFrom = null;
        }
        if (msg.index <= this.lastIndex) return;      // already have it (resumed stream)
        this.lastIndex = msg.index;
        this.stats.framesReceived++;
        if ((msg.flags & FrameFlags.ON_DEMAND) && msg.steps > 0 && msg.step === msg.steps) {
          this.lastOnDemandReceived = { to: msg.sourceFrame, index: msg.index, at: performance.now() };
        }
        if (this.hello?.encoding === 'delta') msg.grid = this.hello.grid;
        this.encoded.push(msg);
        this._pump();
        if (this.lastError) {
          this.lastError = null;
          this.backoff = BACKOFF_MIN_MS;
          this.ctx.onHealthy(this);
        }
        break;
      case 'cursor':
        this.cursor = { nextIndex: msg.nextIndex, cursor: msg.cursor };
        break;
      case 'end':
        if (msg.cursor) this.cursor = { nextIndex: msg.next_index, cursor: msg.cursor };
        throw new StreamEnded(msg.reason || 'unknown', msg);
      case 'error':
        throw new ApiError(502, msg.error.code, `stream error: ${msg.error.message || msg.error.code}`,
                           msg.error.parameter ?? null);
    }
  }

  async _loadTopology(version) {
    this.topologyPending = version;
    try {
      const topology = await this.ctx.getTopology(this.textureId, version);
      if (this.topologyPending !== version || !this.running) return;
      this._setTopology(topology);
    } catch (e) {
      this.lastError = `topology: ${e.message}`;
      this.stats.errors++;
      this.ctx.onProblem(this, this.lastError, 0);
      this._abort('stall');
    }
  }

  _setTopology(topology) {
    this.topology = topology;
    const geometry = new THREE.BufferGeometry();
    geometry.setIndex(topology.index);   // shared by every instance of this texture version
    const position = new THREE.BufferAttribute(topology.positions.slice(), 3);
    position.setUsage(THREE.DynamicDrawUsage);
    geometry.setAttribute('position', position);
    geometry.computeVertexNormals();
    geometry.getAttribute('normal').setUsage(THREE.DynamicDrawUsage);
    geometry.boundingSphere = topology.boundingSphere.clone();
    geometry.boundingSphere.radius *= 1.5;   // frames move: a generous sphere for picking
    if (this.mesh) {
      this.mesh.geometry.dispose();
      this.mesh.geometry = geometry;
    } else {
      this.mesh = new THREE.Mesh(geometry, this.material);
      this.mesh.frustumCulled = false;
      this.mesh.userData.instance = this;
    }
    this.ctx.onTopology(this, topology);
    this._pump();
  }

  // ---- decoding and playback -----------------------------------------------------------------

  /** Keeps a few frames decoded ahead of the playback clock, several decodes in flight. */
  _pump() {
    if (!this.topology || !this.running) return;
    while (this.encoded.length && this.ready.length < DECODE_AHEAD) {
      const frame = this.encoded.shift();
      const slot = { frame, positions: null, done: false };
      this.ready.push(slot);   // in stream order; filled when its decode finishes
      // Decodes run in parallel on workers; delta reconstruction must follow stream order.
      const decoded = this.ctx.decodeFrame(frame.draco);
      const reconstructed = this.gridChain.then(() => decoded).then((values) => this._reconstruct(frame, values));
      this.gridChain = reconstructed.catch(() => {});
      reconstructed.then((positions) => {
        this.stats.framesDecoded++;
        slot.positions = positions;
      }, (e) => {
        this.lastError = `Draco decode failed for frame ${frame.index}: ${e.message || e.error || e}`;
        this.stats.errors++;
        this.ctx.onProblem(this, this.lastError, 0);
      }).finally(() => {
        slot.done = true;
        slot.frame.draco = null;
      });
    }
  }

  /**
   * Delta encoding: a key frame holds grid coordinates, a delta frame their change since the
   * previous frame; positions = origin + step * q. The values are exact integers in float32
   * (DRACOLoader converts the int32 attribute), so sums stay exact. Works in place on the
   * decoded array. An absolute frame passes through.
   */
  _reconstruct(frame, values) {
    const key = (frame.flags & FrameFlags.GRID_KEY) !== 0;
    if (!key && !(frame.flags & FrameFlags.GRID_DELTA)) return values;
    if (!frame.grid) throw new Error('grid frame without a grid in HELLO');
    if (key) {
      this.gridQ = Float32Array.from(values);
    } else {
      if (!this.gridQ || frame.index !== this.gridIndex + 1 || this.gridQ.length !== values.length) {
        // Should not happen (every connection starts with a key); resynchronise from a key.
        this.gridQ = null;
        this.lastIndex = this.gridIndex;
        this._abort('reconnect');
        throw new Error(`delta frame ${frame.index} does not follow frame ${this.gridIndex}`);
      }
      const q = this.gridQ;
      for (let i = 0; i < q.length; i++) q[i] += values[i];
    }
    this.gridIndex = frame.index;
    const q = this.gridQ, o = frame.grid.origin, s = frame.grid.step;
    for (let i = 0; i < q.length; i += 3) {
      values[i] = o[0] + s * q[i];
      values[i + 1] = o[1] + s * q[i + 1];
      values[i + 2] = o[2] + s * q[i + 2];
    }
    return values;
  }

  /** Called every animation frame: shows the frames that are due on this player's clock. */
  tick(now) {
    if (this.paused || !this.running) return;
    const period = 1000 / this.fps;
    if (this.live) {
      // The daemon paces a live stream: skip ahead if we lag behind it.
      while (this.bufferedFrames > LIVE_MAX_LAG && this.ready.length > 1 && this.ready[0].done) {
        this._show(this.ready.shift(), false);
        this.stats.framesSkipped++;
      }
    }
    if (now < this.nextDue) return;
    // Show every frame that is due (a slow page shows only the newest of them): the animation
    // keeps its speed even when rendering cannot keep up.
    let shown = null;
    while (now >= this.nextDue && this.ready.length && this.ready[0].done) {
      if (shown) this._show(shown, false);
      shown = this.ready.shift();
      this.nextDue += period;
    }
    if (shown) {
      this._show(shown, true);
      if (this.nextDue < now - 2 * period) this.nextDue = now;   // too far behind: don't race
    } else {
      if (this.appliedIndex >= 0) this.stats.underruns++;
      this.nextDue = now + period / 2;
    }
    this._pump();
  }

  _show({ frame, positions }, visible) {
    this._applyHeader(frame);
    if (positions) this._applyPositions(frame, positions, visible);
  }

  /** Transition bookkeeping from a FRAME header, when that frame is shown. */
  _applyHeader(frame) {
    this.frameHeader = frame;
    const now = performance.now();
    if (frame.sourceFrame !== NO_FRAME) this.sourceFrame = frame.sourceFrame;
    if (frame.flags & FrameFlags.TRANSITION_START) {
      this.stats.transitions++;
      this.lastTransitionStart = {
        from: frame.transitionFrom, landing: frame.transitionLanding, steps: frame.steps,
        onDemand: !!(frame.flags & FrameFlags.ON_DEMAND), index: frame.index, at: now,
      };
      this.ctx.onTransition(this, frame);
    }
    const landing = frame.steps > 0 && frame.step === frame.steps && frame.sourceFrame !== NO_FRAME;
    if (landing) {
      const onDemand = !!(frame.flags & FrameFlags.ON_DEMAND);
      this.lastTransition = {
        to: frame.sourceFrame, from: frame.transitionFrom, onDemand, index: frame.index, at: now,
        latencyMs: null,
      };
      if (onDemand) {
        this.stats.onDemandTransitions++;
        if (this.pendingRequest && this.pendingRequest.to === frame.sourceFrame) {
          this.lastTransition.latencyMs = now - this.pendingRequest.at;
          this.pendingRequest = null;
        }
        this.lastOnDemand = this.lastTransition;
      }
    }
  }

  _applyPositions(frame, positions, visible) {
    if (frame.index <= this.appliedIndex || !this.mesh) return;
    const attr = this.mesh.geometry.getAttribute('position');
    if (positions.length !== attr.array.length) {
      this.lastError = `frame ${frame.index} has ${positions.length / 3} vertices, topology has ${attr.count}`;
      this.stats.errors++;
      this.ctx.onProblem(this, this.lastError, 0);
      return;
    }
    this.appliedIndex = frame.index;
    this.stats.framesApplied++;
    if (!visible) return;
    attr.array.set(positions);
    attr.needsUpdate = true;
    this.normalsDirty = true;

    const now = performance.now();
    this.appliedTimes.push(now);
    while (this.appliedTimes.length && now - this.appliedTimes[0] > 1000) this.appliedTimes.shift();

    this.positionsSample = Array.from(positions.subarray(0, 6));
    const vertices = positions.length / 3;
    const spread = [];
    let checksum = 0;
    for (let k = 0; k < SAMPLE_POINTS; k++) {
      const v = Math.floor(((k + 0.5) * vertices) / SAMPLE_POINTS) * 3;
      spread.push(positions[v], positions[v + 1], positions[v + 2]);
    }
    for (let i = 0; i < positions.length; i++) checksum += positions[i] * ((i % 7) + 1);
    this.positionsSpread = spread;
    this.positionsChecksum = checksum;
    this.ctx.onApplied(this);
  }

  /** Called before rendering: normals follow the positions at most once per rendered frame. */
  prepareRender() {
    if (this.normalsDirty && this.mesh) {
      this.mesh.geometry.computeVertexNormals();
      this.normalsDirty = false;
    }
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
      version: this.hello?.version ?? null,
      encoding: this.hello?.encoding ?? null,
    };
  }
}
