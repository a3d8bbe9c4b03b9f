// StreamSlots: shares a few of the browser's connections to motexd between the burst players
// (see instance.js for why a big field cannot hold one live stream per instance).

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
