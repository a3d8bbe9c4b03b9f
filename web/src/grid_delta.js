// Delta reconstruction for encoding=delta streams (proto/STREAM.md): a key frame holds grid
// coordinates, a delta frame their change since the previous frame; positions = origin + step * q.

import { FrameFlags } from './stream.js';

export class GridDelta {
  constructor() {
    this.q = null;                  // grid coordinates of the last reconstructed frame
    this.index = -1;                // ... and its stream index
    this.chain = Promise.resolve(); // reconstruction runs in stream order
  }

  /**
   * Runs `reconstruct` on `decoded` (a Promise of the frame's values) after every earlier frame's
   * reconstruction: decodes run in parallel on workers, delta sums must follow stream order.
   */
  inOrder(decoded, reconstruct) {
    const reconstructed = this.chain.then(() => decoded).then(reconstruct);
    this.chain = reconstructed.catch(() => {});
    return reconstructed;
  }

  /**
   * The values are exact integers in float32 (DRACOLoader converts the int32 attribute), so sums
   * stay exact. Works in place on the decoded array. An absolute frame passes through.
   * onGap(lastIndex) is called, before the throw, when a delta does not follow the last frame.
   */
  reconstruct(frame, values, onGap) {
    const key = (frame.flags & FrameFlags.GRID_KEY) !== 0;
    if (!key && !(frame.flags & FrameFlags.GRID_DELTA)) return values;
    if (!frame.grid) throw new Error('grid frame without a grid in HELLO');
    if (key) {
      this.q = Float32Array.from(values);
    } else {
      if (!this.q || frame.index !== this.index + 1 || this.q.length !== values.length) {
        // Should not happen (every connection starts with a key); resynchronise from a key.
        this.q = null;
        onGap(this.index);
        throw new Error(`delta frame ${frame.index} does not follow frame ${this.index}`);
      }
      const q = this.q;
      for (let i = 0; i < q.length; i++) q[i] += values[i];
    }
    this.index = frame.index;
    const q = this.q, o = frame.grid.origin, s = frame.grid.step;
    for (let i = 0; i < q.length; i += 3) {
      values[i] = o[0] + s * q[i];
      values[i + 1] = o[1] + s * q[i + 1];
      values[i + 2] = o[2] + s * q[i + 2];
    }
    return values;
  }
}
