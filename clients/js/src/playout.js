// Playout of batched live frames (motexd `batch=K`): a batch leaves when its first frame is due,
// so the others arrive up to (K - 1) / fps early. Each frame waits for its tick's time on the
// connection's clock (the first frame's arrival); a tick is a frame's index less the index its
// stream (or mux instance) started at on this connection. Reading pauses meanwhile, which holds
// at most a batch. One Playout per connection.

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

export class Playout {
  constructor() {
    this.at = null;            // performance.now() of the connection's first frame
    this.start = new Map();    // stream key (0, or a mux instance) -> its first index here
  }

  /** Resolves when frame `index` of stream `key` is due at `fps`. */
  async wait(key, index, fps) {
    const now = performance.now();
    if (this.at === null) this.at = now;
    if (!this.start.has(key)) this.start.set(key, index);
    const due = this.at + ((index - this.start.get(key)) * 1000) / fps;
    if (due > now + 1) await sleep(due - now);
  }
}
