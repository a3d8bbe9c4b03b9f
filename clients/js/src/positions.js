// A FRAME's positions in every encoding (proto/STREAM.md "Frame encodings"): draco decodes
// absolute positions; delta adds int32 grid coordinates in stream order; weights sums its terms
// over the basis (the source frames). One Positions per stream: it holds the delta state.

import { FrameFlags, parseWeights } from './protocol.js';
import { StreamFormatError } from './errors.js';

export class FrameReconstructor {
  /** draco: a decoder from resolveDracoDecoder(). */
  constructor(draco) {
    this.draco = draco;
    this.q = null;       // encoding=delta: grid coordinates of the last frame
    this.qIndex = -1;    // ... and its stream index
  }

  /** Forget the delta state (a new stream on another grid or version). */
  reset() {
    this.q = null;
    this.qIndex = -1;
  }

  /** Float32Array xyz of `frame` under `hello` (its encoding, grid); `basis` for weights. */
  positions(frame, hello, basis) {
    const encoding = hello.encoding || 'draco';
    if (encoding === 'weights' || frame.flags & FrameFlags.WEIGHTS) {
      if (!basis) throw new StreamFormatError('weights FRAME before its basis');
      return weigh(parseWeights(frame.data), basis);
    }
    if (frame.flags & (FrameFlags.GRID_KEY | FrameFlags.GRID_DELTA)) return this._delta(frame, hello.grid);
    return this.draco.decodePositions(frame.data);
  }

  _delta(frame, grid) {
    if (!grid) throw new StreamFormatError('grid FRAME without a grid in HELLO');
    const values = this.draco.decodePositions(frame.data, true);
    if (frame.flags & FrameFlags.GRID_KEY) {
      this.q = values;
    } else {
      if (!this.q || frame.index !== this.qIndex + 1 || this.q.length !== values.length) {
        throw new StreamFormatError(`delta frame ${frame.index} does not follow frame ${this.qIndex}`);
      }
      const q = this.q;
      for (let i = 0; i < q.length; i++) q[i] += values[i];   // exact integer sums: no drift
    }
    this.qIndex = frame.index;
    const q = this.q, o = grid.origin, s = grid.step;
    const out = new Float32Array(q.length);
    for (let i = 0; i < q.length; i += 3) {
      out[i] = o[0] + s * q[i];
      out[i + 1] = o[1] + s * q[i + 1];
      out[i + 2] = o[2] + s * q[i + 2];
    }
    return out;
  }
}

/** Σ weight × basis frame, summed in double (spline weights have opposite signs). */
export function weigh(terms, basis) {
  const first = basis.frames[terms[0].frame];
  if (!first) throw new StreamFormatError(`weights FRAME names source frame ${terms[0].frame} outside the basis`);
  const out = new Float32Array(first.length);
  const sources = terms.map((t) => {
    const f = basis.frames[t.frame];
    if (!f) throw new StreamFormatError(`weights FRAME names source frame ${t.frame} outside the basis`);
    return f;
  });
  for (let i = 0; i < out.length; i++) {
    let sum = 0;
    for (let k = 0; k < sources.length; k++) sum += terms[k].weight * sources[k][i];
    out[i] = sum;
  }
  return out;
}
