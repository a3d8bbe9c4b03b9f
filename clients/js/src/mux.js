// MotexMuxStream: K independent live sequences of one texture over ONE connection
// (proto/STREAM.md "Multiplexed streams"; GET|POST /v1/textures/{id}/streams). Every message
// carries its instance in the header's u16 at offset 6. Each instance keeps its own last cursor
// and last index, so after a cut, an END shutdown or limit the stream reopens (POST) with every
// live instance's cursor and drops the frames an instance already has: none lost or repeated.
// A replaced texture (found by polling its version, as MotexStream does) restarts every instance
// on the new version from its seed; a session instance gets a new session ('session' event).

import { Emitter } from './emitter.js';
import { MotexError, StreamFormatError } from './errors.js';
import { FrameReconstructor } from './positions.js';
import { Playout } from './playout.js';
import { FrameFlags, parseWeights, readStream } from './protocol.js';
import { pollTextureVersion } from './version_poll.js';

const enc = encodeURIComponent;
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

const DEFAULTS = {
  encoding: 'weights',
  fps: null,
  batch: 1,            // frames per write (motexd `batch`); 'frame' events still come at fps
  seed: null,          // instances: K (a number): instance i plays seed + i (GET form)
  reconnect: true,
  backoffMs: 250,
  maxBackoffMs: 5000,
  stallMs: 10000,
  basisPrecision: 'stored',
  positions: false,    // GPU playback reads `terms`; true decodes positions per instance on the CPU
  versionPollMs: 5000, // how often to look for a replaced texture while connected (0: never)
  followVersion: true, // on a replaced texture, restart every instance on the new version
};

// The GET form's seed of instance i, S + i mod 2^64 (STREAM.md), known before any HELLO so a
// connection cut before its HELLO still resumes the same sequences.
function getSeed(seed, i) {
  if (seed === null || seed === undefined || !/^\d+$/.test(String(seed))) return null;
  return ((BigInt(String(seed)) + BigInt(i)) % (1n << 64n)).toString();
}

export class MotexMuxStream extends Emitter {
  constructor(client, options = {}) {
    super();
    const o = { ...DEFAULTS, ...options };
    if (!o.texture) throw new TypeError('MotexMuxStream: give a texture');
    const specs = typeof o.instances === 'number'
      ? Array.from({ length: o.instances }, () => null)   // GET form: seeds from motexd
      : o.instances;
    if (!Array.isArray(specs) || specs.length < 1) throw new TypeError('MotexMuxStream: instances is K >= 1 or an array');
    this.client = client;
    this.options = o;
    this.textureId = o.texture;
    this.hello = null;
    this.version = null;
    this.basis = null;
    this.running = false;
    this.stats = { bytes: 0, frames: 0, connects: 0, reconnects: 0, errors: 0 };
    this.instances = specs.map((spec, i) => ({
      instance: i,
      spec,                                      // as given: {seed} | {cursor} | {session} | {} | null
      seed: spec?.seed !== undefined ? String(spec.seed) : getSeed(o.seed, i),
      session: spec?.session ?? null,
      cursor: spec?.cursor ? { nextIndex: null, cursor: spec.cursor } : null,
      lastIndex: -1,
      received: 0,
      ended: null,                               // its END once it is over
      frames: new FrameReconstructor(null),
    }));
    this._map = null;   // wire instance number -> our instance, for the current connection
    this._controller = null;
    this._done = null;
  }

  /** Starts in the background; errors arrive as 'error' events. Returns this. */
  start() {
    this.run().catch(() => {});
    return this;
  }

  /** Resolves when every instance has ended (null after stop()); rejects on a fatal error. */
  run() {
    if (!this._done) this._done = this._loop();
    return this._done;
  }

  stop() {
    this._stopped = true;
    this.running = false;
    this._controller?.abort();
  }

  /** On-demand transition of a session instance to source frame `to`. */
  transition(instance, to) {
    const id = this.instances[instance]?.session;
    if (!id) throw new MotexError(400, 'bad_request', `transition: instance ${instance} is not a session`);
    return this.client.transition(id, to);
  }

  /** The instances still playing. */
  get live() {
    return this.instances.filter((s) => !s.ended);
  }

  async _loop() {
    const o = this.options;
    this.running = !this._stopped;
    let backoff = o.backoffMs;
    try {
      if (o.positions) {
        const draco = await this.client.draco();
        for (const s of this.instances) s.frames.draco = draco;
      }
      while (this.running) {
        const before = this.stats.frames;
        this._controller = new AbortController();
        const signal = this._controller.signal;
        let delay = 0;
        try {
          const cleanEnd = await this._connectOnce(signal);
          if (this.live.length === 0) return this._finish();
          if (!cleanEnd) throw new MotexError(0, 'stream_cut', 'multiplexed stream cut by the network');
          delay = 0;   // END shutdown / limit: resume at once
        } catch (e) {
          if (!this.running) break;
          if (this._restart) {   // a replaced texture: every instance starts again on it, at once
            this._restart = false;
            this._resetForVersion();
            continue;
          }
          const fatal = e instanceof StreamFormatError || (e instanceof MotexError && e.status >= 400 && e.status < 500);
          this.stats.errors++;
          this.emit('error', e);
          if (fatal || !o.reconnect) throw e;
          delay = backoff;
          backoff = Math.min(backoff * 2, o.maxBackoffMs);
        }
        if (!this.running) break;
        if (!o.reconnect) throw new MotexError(0, 'stream_cut', 'multiplexed stream ended before its instances');
        if (this.stats.frames > before) backoff = o.backoffMs;
        this.stats.reconnects++;
        this.emit('reconnect', { delayMs: delay, instances: this.live.length });
        if (delay) await sleep(delay);
      }
      return null;
    } finally {
      this.running = false;
      this.emit('close', { instances: this.instances.map((s) => ({ lastIndex: s.lastIndex, cursor: s.cursor })) });
    }
  }

  _finish() {
    this.running = false;
    return this.instances.map((s) => s.ended);
  }

  // Cursors and sessions are per version: after a replace every instance restarts from its seed.
  _resetForVersion() {
    for (const s of this.live) {
      s.cursor = null;
      s.lastIndex = -1;
      s.frames.reset();
      if (s.session) {
        this.client.deleteSession(s.session).catch(() => {});
        s.session = null;
        s.newSession = true;
      }
    }
  }

  // While connected: a replaced texture is announced ('version') and, with followVersion,
  // followed by ending this connection (_loop restarts on the new version).
  _pollVersion() {
    const o = this.options;
    const state = () => ({ textureId: this.textureId, version: this.version, running: this.running,
                           announced: this._announced });
    return pollTextureVersion(this.client, o.versionPollMs, state, (version) => {
      this._announced = version;
      this.emit('version', { texture: this.textureId, previous: this.version, version, following: o.followVersion });
      if (o.followVersion) {
        this._restart = true;
        this._controller?.abort();
      }
    });
  }

  // What to ask for this instance now: its cursor once it has one (resume), else as first given.
  async _specOf(s) {
    if (s.newSession) {   // a session instance after a replace: a new session on the new version
      const fresh = await this.client.createSession({ texture: this.textureId, seed: s.seed ?? undefined });
      s.session = fresh.session;
      s.newSession = false;
      this.emit('session', { instance: s.instance, ...fresh });
      return { session: s.session };
    }
    if (s.session) {
      // A session is resumed in a new session made from the cursor (as MotexStream does): the
      // old one may still be attached to the cut connection (409), and may be ahead of us.
      if (s.cursor && this.stats.connects > 0) {
        this.client.deleteSession(s.session).catch(() => {});
        const fresh = await this.client.createSession({ texture: this.textureId, cursor: s.cursor.cursor });
        s.session = fresh.session;
        this.emit('session', { instance: s.instance, ...fresh });
      }
      return { session: s.session };
    }
    if (s.cursor) return { cursor: s.cursor.cursor };
    if (s.seed !== null) return { seed: s.seed };
    return {};
  }

  async _request(signal) {
    const o = this.options;
    const live = this.live;
    this._map = live;
    const fresh = this.stats.connects === 0 && typeof o.instances === 'number';
    if (fresh) {
      // The GET form: K instances, seeds seed + i (or drawn), nothing to resume yet.
      const q = new URLSearchParams({ instances: String(o.instances), encoding: o.encoding });
      if (o.seed !== null && o.seed !== undefined) q.set('seed', String(o.seed));
      if (o.fps) q.set('fps', String(o.fps));
      if (o.batch > 1) q.set('batch', String(o.batch));
      return this.client.request(`/v1/textures/${enc(this.textureId)}/streams?${q}`, { signal, what: 'multiplexed stream' });
    }
    const body = { instances: await Promise.all(live.map((s) => this._specOf(s))), encoding: o.encoding };
    if (o.fps) body.fps = o.fps;
    if (o.batch > 1) body.batch = o.batch;
    return this.client.request(`/v1/textures/${enc(this.textureId)}/streams`,
      { method: 'POST', json: body, signal, what: 'multiplexed stream' });
  }

  /** One connection: true when it ended with every remaining instance's END. */
  async _connectOnce(signal) {
    const response = await this._request(signal);
    this.stats.connects++;
    let lastByteAt = Date.now();
    const stall = this.options.stallMs
      ? setInterval(() => { if (Date.now() - lastByteAt > this.options.stallMs) this._controller.abort(); }, 1000)
      : null;
    stall?.unref?.();
    const poll = this._pollVersion();
    const open = new Set(this._map);
    this._playout = new Playout();   // batched frames (playout.js)
    try {
      await readStream(response, {
        onBytes: (n) => {
          this.stats.bytes += n;
          lastByteAt = Date.now();
        },
        onMessage: async (msg) => {
          if (msg.type === 'hello') {
            await this._onHello(msg);
            return this.running;
          }
          const s = this._map[msg.instance];
          if (!s) throw new StreamFormatError(`message for instance ${msg.instance} of ${this._map.length}`);
          if (msg.type === 'frame') await this._onFrame(s, msg);
          else if (msg.type === 'cursor') this._onCursor(s, msg);
          else if (msg.type === 'end') {
            this._onEnd(s, msg);
            open.delete(s);
            if (open.size === 0) return false;
          } else if (msg.type === 'error') {
            throw new MotexError(502, msg.error.code, `stream error: ${msg.error.message || msg.error.code}`,
                                 msg.error.parameter ?? null);
          }
          return this.running;
        },
      });
    } catch (e) {
      if (e instanceof StreamFormatError || e instanceof MotexError || signal.aborted) throw e;
      throw new MotexError(0, 'stream_cut', `stream cut (${e.message})`);
    } finally {
      if (stall) clearInterval(stall);
      if (poll) clearInterval(poll);
    }
    return open.size === 0;
  }

  async _onHello(msg) {
    if (this.version && msg.version !== this.version && msg.version === this._announced) {
      this.version = msg.version;   // the restart _pollVersion asked for: instances reset already
    } else if (this.version && msg.version !== this.version) {
      // Cursors are per version: a new version restarts every instance from its seed.
      for (const s of this.instances) {
        s.cursor = null;
        s.lastIndex = -1;
        s.frames.reset();
      }
      this.emit('version', { texture: this.textureId, previous: this.version, version: msg.version });
    }
    this.version = msg.version;
    this.hello = msg;
    for (const info of msg.instances || []) {
      const s = this._map[info.instance];
      if (!s) continue;
      if (info.seed !== undefined && s.seed === null) s.seed = String(info.seed);
      // Where it starts: resuming from here before its first CURSOR loses nothing.
      if (!s.cursor && info.cursor) s.cursor = { nextIndex: info.start_index ?? null, cursor: info.cursor };
    }
    if ((msg.encoding || 'draco') === 'weights' && this.options.positions && this.basis?.version !== msg.version) {
      this.basis = await this.client.basis(msg.basis, { precision: this.options.basisPrecision });
    }
    this.emit('hello', msg);
  }

  async _onFrame(s, msg) {
    if (msg.index <= s.lastIndex) return;   // a resumed instance replays what it has
    if (this.hello?.batch > 1) await this._playout.wait(s.instance, msg.index, this.hello.fps);
    const frame = {
      instance: s.instance, index: msg.index, sourceFrame: msg.sourceFrame, flags: msg.flags,
      transitionFrom: msg.transitionFrom, transitionLanding: msg.transitionLanding,
      step: msg.step, steps: msg.steps, version: this.version, bytes: msg.bytes,
      terms: msg.flags & FrameFlags.WEIGHTS ? parseWeights(msg.data) : null,
      data: msg.data, positions: null,
    };
    if (this.options.positions) frame.positions = s.frames.positions(msg, this.hello, this.basis);
    s.lastIndex = msg.index;
    s.received++;
    this.stats.frames++;
    this.emit('frame', frame);
  }

  _onCursor(s, msg) {
    s.cursor = { nextIndex: msg.nextIndex, cursor: msg.cursor };
    this.emit('cursor', { instance: s.instance, ...s.cursor });
  }

  /** An instance's END: false when it resumes (shutdown, limit), true when it is over. */
  _onEnd(s, end) {
    if (end.cursor) s.cursor = { nextIndex: end.next_index ?? null, cursor: end.cursor };
    if ((end.reason === 'shutdown' || end.reason === 'limit') && this.options.reconnect) return false;
    s.ended = end;
    this.emit('end', { ...end, instance: s.instance });
    return true;
  }
}
