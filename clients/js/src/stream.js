// MotexStream: one sequence of frames from motexd, decoded to positions, that survives its
// connection. It resumes from the last CURSOR after a cut or an END `shutdown`/`limit` (frames
// it already has are dropped, so none is lost or repeated), follows a replaced texture to its
// new version, and reports a removed texture. Events: see types/index.d.ts.

import { Emitter } from './emitter.js';
import { MotexError, StreamFormatError } from './errors.js';
import { FrameReconstructor } from './positions.js';
import { Playout } from './playout.js';
import { FrameFlags, parseWeights, readStream } from './protocol.js';
import { pollTextureVersion } from './version_poll.js';

const enc = encodeURIComponent;
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

const DEFAULTS = {
  encoding: 'draco',
  fps: null,             // live: the texture's
  batch: 1,              // live: frames per write (motexd `batch`); 'frame' events still come at fps
  seed: null,            // none: motexd draws one (HELLO seed), kept for later reconnects
  cursor: null,          // start here (a cursor string)
  reconnect: true,
  backoffMs: 250,
  maxBackoffMs: 5000,
  stallMs: 10000,        // live: no byte for this long = a dead connection
  versionPollMs: 5000,   // live texture/session streams: how often to look for a replaced texture (0: never)
  followVersion: true,   // on a replaced texture, restart on the new version (same seed)
  basisPrecision: 'stored',
  positions: true,       // false: frames carry terms/data only (for GPU playback)
};

export class MotexStream extends Emitter {
  constructor(client, options = {}) {
    super();
    const o = { ...DEFAULTS, ...options };
    if (!o.texture && !o.session) throw new TypeError('MotexStream: give a texture or a session');
    if (o.n !== undefined && o.live === undefined) o.live = false;
    if (o.live === undefined) o.live = true;
    if (!o.live && !(o.n >= 1)) throw new TypeError('MotexStream: a finite stream needs n >= 1');
    this.client = client;
    this.options = o;
    this.textureId = o.texture || o.session?.texture || null;
    this.sessionId = typeof o.session === 'string' ? o.session : o.session?.session || null;
    this.seed = o.seed ?? (typeof o.session === 'object' ? o.session?.seed : null) ?? null;
    this.cursor = o.cursor ? { nextIndex: null, cursor: o.cursor } : null;
    // A session's own cursor (createSession's answer) is where its stream starts: resuming
    // from it before the first CURSOR arrives loses nothing.
    if (!this.cursor && typeof o.session === 'object' && o.session?.cursor) {
      this.cursor = { nextIndex: o.session.index ?? null, cursor: o.session.cursor };
    }
    this.hello = null;
    this.version = null;
    this.lastIndex = -1;   // stream index of the last frame handed out
    this.received = 0;     // frames handed out (finite streams stop at n)
    this.basis = null;
    this.running = false;
    this.stats = { bytes: 0, frames: 0, connects: 0, reconnects: 0, errors: 0 };
    this._frames = new FrameReconstructor(null);
    this._controller = null;
    this._abortReason = null;
    this._done = null;
  }

  /** Starts in the background; errors arrive as 'error' events. Returns this. */
  start() {
    this.run().catch(() => {});
    return this;
  }

  /**
   * Runs until the stream is over: resolves with the final END (finite: `complete`; a removed
   * texture, a closed session) or null after stop(); rejects on an error it cannot get past.
   */
  run() {
    if (!this._done) this._done = this._loop();
    return this._done;
  }

  /** Ends the stream (and its connection). */
  stop() {
    this._stopped = true;
    this.running = false;
    this._abort('stop');
  }

  /** An on-demand transition to source frame `to` (session streams). */
  async transition(to) {
    if (!this.sessionId) throw new MotexError(400, 'bad_request', 'transition: not a session stream');
    return this.client.transition(this.sessionId, to);
  }

  _abort(reason) {
    if (this._controller && !this._controller.signal.aborted) {
      this._abortReason = reason;
      this._controller.abort();
    }
  }

  async _loop() {
    const o = this.options;
    this.running = !this._stopped;
    let poll = null;
    let backoff = o.backoffMs;
    let conflicts = 0;
    try {
      try {
        this._frames.draco = await this.client.draco();
        if (this.sessionId && !this.cursor) {
          const s = await this.client.session(this.sessionId);
          this.cursor = { nextIndex: s.index, cursor: s.cursor };
          this.textureId = s.texture;
          this.seed = s.seed;
        }
      } catch (e) {
        this.stats.errors++;
        this.emit('error', e);
        throw e;
      }
      poll = this._startVersionPoll();
      while (this.running) {
        const receivedBefore = this.received;
        this._controller = new AbortController();
        this._abortReason = null;
        const signal = this._controller.signal;
        let delay = 0;
        try {
          const end = await this._connectOnce(signal);
          if (!end) throw new MotexError(0, 'stream_cut', 'stream cut by the network');
          const finished = this._onEnd(end);
          if (finished) return end;
          delay = backoff;
        } catch (e) {
          if (!this.running) break;
          if (signal.aborted && this._abortReason === 'version') continue;   // restart on the new version
          const what = await this._failure(e);
          if (what === 'removed') return { reason: 'texture_removed' };
          if (what === 'fatal' || !o.reconnect) {
            this.stats.errors++;
            this.emit('error', e);
            throw e;
          }
          if (what === 'conflict' && conflicts < 20) {
            delay = 100 + 50 * ++conflicts;
          } else if (what === 'now') {
            delay = 0;
          } else {
            this.stats.errors++;
            this.emit('error', e);
            delay = backoff;
            backoff = Math.min(backoff * 2, o.maxBackoffMs);
          }
        }
        if (!this.running) break;
        if (!o.reconnect) throw new MotexError(0, 'stream_cut', 'stream ended before its end');
        this.stats.reconnects++;
        this.emit('reconnect', { delayMs: delay, cursor: this.cursor, lastIndex: this.lastIndex });
        if (delay) await sleep(delay);
        if (this.received > receivedBefore) backoff = o.backoffMs;   // that connection worked
      }
      return null;
    } finally {
      this.running = false;
      if (poll) clearInterval(poll);
      this.emit('close', { lastIndex: this.lastIndex, cursor: this.cursor });
    }
  }

  /** What a failure means for the next attempt: 'fatal', 'removed', 'conflict', 'now', 'retry'. */
  async _failure(e) {
    if (!(e instanceof MotexError)) return e instanceof StreamFormatError ? 'fatal' : 'retry';
    if (e.status === 409) return 'conflict';   // our last connection to the session is not closed yet
    if (e.parameter === 'cursor') {
      // The cursor is for another version of the texture: it was replaced.
      if (await this._checkVersion()) return 'now';
      return 'fatal';
    }
    if (e.status === 404) {
      if (this._phase === 'stream' && this.sessionId) {
        this.sessionId = null;   // expired, or the daemon restarted: a new session from the cursor
        return 'now';
      }
      if (await this._textureGone()) return 'removed';
      return 'retry';
    }
    if (e.status === 0 || e.status >= 500) return 'retry';
    return 'fatal';
  }

  async _textureGone() {
    try {
      await this.client.texture(this.textureId);
      return false;
    } catch (e) {
      if (e.status !== 404) return false;
      this.emit('texture_removed', { texture: this.textureId, version: this.version });
      this.running = false;
      return true;
    }
  }

  /** True (and 'version' emitted, state reset) when the texture's version is not ours. */
  async _checkVersion() {
    let t;
    try {
      t = await this.client.texture(this.textureId);
    } catch {
      return false;
    }
    if (!this.version || t.version === this.version) return false;
    this._newVersion(t.version);
    return true;
  }

  // The texture now has `version`. Following it (followVersion, or when the old version cannot
  // be resumed any more) starts its sequence afresh: cursors are per version.
  _newVersion(version, follow = true) {
    const previous = this.version;
    if (this._announced !== version) {
      this._announced = version;
      this.emit('version', { texture: this.textureId, previous, version, following: follow });
    }
    if (!follow) return;
    this.version = version;
    this.cursor = null;
    this.lastIndex = -1;
    if (this.options.session) this.sessionId = null;   // a session plays the version it was made on
    this.basis = null;
    this._frames.reset();
  }

  _startVersionPoll() {
    const o = this.options;
    if (!o.live) return null;
    const state = () => ({ textureId: this.textureId, version: this.version, running: this.running,
                           announced: this._announced });
    return pollTextureVersion(this.client, o.versionPollMs, state, (version) => {
      this._newVersion(version, o.followVersion);
      if (o.followVersion) this._abort('version');
    });
  }

  // A session stream resumes in a new session made from the cursor (sessions take no cursor
  // on their stream), so the old one is dropped first.
  async _ensureSession(signal) {
    const o = this.options;
    if (!o.session) return;
    if (this.sessionId && this.cursor && this.stats.connects > 0) {
      this.client.deleteSession(this.sessionId).catch(() => {});
      this.sessionId = null;
    }
    if (this.sessionId) return;
    const s = await this.client.createSession({ texture: this.textureId, seed: this.seed,
                                                cursor: this.cursor?.cursor, signal });
    this.sessionId = s.session;
    this.emit('session', s);
  }

  _url() {
    const o = this.options;
    const q = new URLSearchParams();
    q.set('encoding', o.encoding);
    if (!o.live) q.set('n', String(this._remaining()));
    if (o.live && o.fps) q.set('fps', String(o.fps));
    if (o.live && o.batch > 1) q.set('batch', String(o.batch));
    if (this.sessionId) return `/v1/sessions/${enc(this.sessionId)}/${o.live ? 'stream' : 'frames'}?${q}`;
    if (this.cursor) q.set('cursor', this.cursor.cursor);
    else if (this.seed !== null && this.seed !== undefined) q.set('seed', String(this.seed));
    return `/v1/textures/${enc(this.textureId)}/${o.live ? 'stream' : 'frames'}?${q}`;
  }

  // Finite streams: what is still due, plus what a resumed request replays before it.
  _remaining() {
    const due = this.options.n - this.received;
    const replay = this.cursor?.nextIndex !== null && this.cursor?.nextIndex !== undefined
      ? Math.max(0, this.lastIndex + 1 - this.cursor.nextIndex) : 0;
    return Math.max(1, due + replay);
  }

  /** One connection: resolves with its END, or null when the body ended without one. */
  async _connectOnce(signal) {
    this._phase = 'session';
    await this._ensureSession(signal);
    this._phase = 'stream';
    const response = await this.client.request(this._url(), { signal, what: this.options.live ? 'stream' : 'frames' });
    this.stats.connects++;
    let lastByteAt = Date.now();
    const stall = this.options.live && this.options.stallMs
      ? setInterval(() => { if (Date.now() - lastByteAt > this.options.stallMs) this._abort('stall'); }, 1000)
      : null;
    stall?.unref?.();
    let end = null;
    this._playout = new Playout();   // batched frames (playout.js)
    try {
      await readStream(response, {
        onBytes: (n) => {
          this.stats.bytes += n;
          lastByteAt = Date.now();
        },
        onMessage: async (msg) => {
          if (msg.type === 'end') {
            end = msg;
            return false;
          }
          await this._onMessage(msg);
          return this.running;
        },
      });
    } catch (e) {
      if (e instanceof StreamFormatError || e instanceof MotexError || signal.aborted) throw e;
      // fetch's body errors (undici "terminated", a browser's TypeError) are all a cut.
      throw new MotexError(0, 'stream_cut', `stream cut (${e.message})`);
    } finally {
      if (stall) clearInterval(stall);
    }
    return end;
  }

  async _onMessage(msg) {
    switch (msg.type) {
      case 'hello': {
        if (this.version && msg.version !== this.version) this._newVersion(msg.version);
        this.version = msg.version;
        this.textureId = msg.texture;
        if (msg.seed !== undefined) this.seed = msg.seed;
        if (msg.session) this.sessionId = msg.session;
        this.hello = msg;
        if ((msg.encoding || 'draco') === 'weights' && this.options.positions && this.basis?.version !== msg.version) {
          this.basis = await this.client.basis(msg.basis, { precision: this.options.basisPrecision });
        }
        this.emit('hello', msg);
        break;
      }
      case 'frame': {
        if (msg.index <= this.lastIndex) return;   // a resumed stream replays what we have
        if (!this.options.live && this.received >= this.options.n) return;
        const frame = {
          index: msg.index, sourceFrame: msg.sourceFrame, flags: msg.flags,
          transitionFrom: msg.transitionFrom, transitionLanding: msg.transitionLanding,
          step: msg.step, steps: msg.steps, version: this.version, bytes: msg.bytes,
          terms: msg.flags & FrameFlags.WEIGHTS ? parseWeights(msg.data) : null,
          data: msg.data, positions: null,
        };
        if (this.options.positions) frame.positions = this._frames.positions(msg, this.hello, this.basis);
        if (this.options.live && this.hello?.batch > 1) await this._playout.wait(0, msg.index, this.hello.fps);
        this.lastIndex = msg.index;
        this.received++;
        this.stats.frames++;
        this.emit('frame', frame);
        break;
      }
      case 'cursor':
        this.cursor = { nextIndex: msg.nextIndex, cursor: msg.cursor };
        this.emit('cursor', this.cursor);
        break;
      case 'error':
        throw new MotexError(502, msg.error.code, `stream error: ${msg.error.message || msg.error.code}`,
                             msg.error.parameter ?? null);
      default:
        break;
    }
  }

  /** An END: true when the stream is over, false to resume from its cursor. */
  _onEnd(end) {
    if (end.cursor) this.cursor = { nextIndex: end.next_index, cursor: end.cursor };
    switch (end.reason) {
      case 'complete':
        if (!this.options.live && this.received < this.options.n) return false;
        break;
      case 'shutdown':
      case 'limit':
        if (this.options.reconnect) return false;
        break;
      case 'texture_removed':
        this.emit('texture_removed', { texture: this.textureId, version: this.version });
        break;
      default:
        break;
    }
    this.running = false;
    this.emit('end', end);
    return true;
  }
}
