// Instance methods for playback: the decode-ahead queue (Draco on the worker pool, delta
// reconstruction in stream order), the playback clock, and the transition bookkeeping of the
// frames shown. Installed on Instance.prototype (instance.js).

import { FrameFlags, NO_FRAME, parseWeights } from './stream.js';

const LIVE_MAX_LAG = 8;           // live: more than this in hand (clock drift): skip ahead
const DECODE_AHEAD = 6;           // frames being decoded or decoded ahead of the playback clock

export const playbackMethods = {
  /** Keeps a few frames decoded ahead of the playback clock, several decodes in flight. */
  _pump() {
    if (!this.topology || !this.running) return;
    if (this.hello?.encoding === 'weights' && !this.playback) return;   // the basis is not in yet
    while (this.encoded.length && this.ready.length < DECODE_AHEAD) {
      const frame = this.encoded.shift();
      if (frame.flags & FrameFlags.WEIGHTS) {
        // Terms, not positions: nothing to decode; summed (CPU) or set (GPU) when shown.
        try {
          this.ready.push({ frame, terms: parseWeights(frame.data), done: true });
          this.stats.framesDecoded++;
        } catch (e) {
          this.lastError = `weights frame ${frame.index}: ${e.message}`;
          this.stats.errors++;
          this.ctx.onProblem(this, this.lastError, 0);
        }
        continue;
      }
      const slot = { frame, positions: null, done: false };
      this.ready.push(slot);   // in stream order; filled when its decode finishes
      // Decodes run in parallel on workers; delta reconstruction must follow stream order.
      const decoded = this.ctx.decodeFrame(frame.data.buffer);   // data owns exactly its buffer
      const reconstructed = this.grid.inOrder(decoded, (values) => this.grid.reconstruct(frame, values, (last) => {
        this.lastIndex = last;   // accept the frames after the last reconstructed one again
        this._abort('reconnect');
      }));
      reconstructed.then((positions) => {
        this.stats.framesDecoded++;
        slot.positions = positions;
      }, (e) => {
        this.lastError = `Draco decode failed for frame ${frame.index}: ${e.message || e.error || e}`;
        this.stats.errors++;
        this.ctx.onProblem(this, this.lastError, 0);
      }).finally(() => {
        slot.done = true;
        slot.frame.data = null;
      });
    }
  },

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
  },

  _show({ frame, positions, terms }, visible) {
    this._applyHeader(frame);
    if (terms) this._applyTerms(frame, terms, visible);
    else if (positions) this._applyPositions(frame, positions, visible);
  },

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
  },
};
