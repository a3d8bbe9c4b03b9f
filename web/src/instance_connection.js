// Instance methods for the connection: the loop that holds a live stream or takes burst turns,
// reconnects with backoff, resumes from the last CURSOR, and reads STREAM messages into the
// decode queue. Installed on Instance.prototype (instance.js).

import { api, ApiError, request } from './api.js';
import { readStream, FrameFlags, StreamFormatError } from './stream.js';

export const BACKOFF_MIN_MS = 250;
const BACKOFF_MAX_MS = 5000;
const STALL_MS = 5000;            // no byte for this long: the stream is dead, reconnect
const BURST_LOW_S = 2;            // burst: fetch more when less than this is buffered
const BURST_S = 3;                // burst: seconds of animation per frames?n=N request

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

class StreamEnded extends Error {
  constructor(reason, detail) {
    super(`stream ended: ${reason}`);
    this.reason = reason;
    this.detail = detail;
  }
}

export const connectionMethods = {
  _abort(reason) {
    if (this.controller && !this.controller.signal.aborted) {
      this.abortReason = reason;
      this.controller.abort();
    }
  },

  _wake() {
    const w = this.wake;
    this.wake = null;
    w?.();
  },

  _wait(ms) {
    return new Promise((resolve) => {
      const t = setTimeout(() => this._wake(), ms);
      this.wake = () => { clearTimeout(t); resolve(); };
    });
  },

  _checkStall() {
    if (this.connected && performance.now() - this.lastByteAt > STALL_MS) this._abort('stall');
  },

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
  },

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
  },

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
  },

  _onMessage(msg) {
    switch (msg.type) {
      case 'hello':
        this.hello = msg;
        if (!this.topology || this.topology.version !== msg.version) this._loadTopology(msg.version);
        if (msg.encoding === 'weights') this._loadBasis(msg);
        break;
      case 'frame':
        if (this.resumeFrom) {
          this.lastResume = { ...this.resumeFrom, firstIndex: msg.index };
          this.resumeFrom = null;
        }
        if (msg.index <= this.lastIndex) return;      // already have it (resumed stream)
        this.lastIndex = msg.index;
        this.stats.framesReceived++;
        this.stats.frameBytes += msg.bytes;   // the FRAME message alone, for bytes per frame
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
  },

};
