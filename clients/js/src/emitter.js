// A minimal event emitter (no DOM EventTarget needed, same in Node and browsers).

export class Emitter {
  constructor() {
    this._handlers = new Map();
  }

  /** Calls `fn(detail)` on each `type` event; returns a function that removes it. */
  on(type, fn) {
    if (!this._handlers.has(type)) this._handlers.set(type, new Set());
    this._handlers.get(type).add(fn);
    return () => this.off(type, fn);
  }

  off(type, fn) {
    this._handlers.get(type)?.delete(fn);
  }

  /** Resolves with the next `type` event's detail. */
  once(type) {
    return new Promise((resolve) => {
      const off = this.on(type, (detail) => {
        off();
        resolve(detail);
      });
    });
  }

  emit(type, detail) {
    const handlers = this._handlers.get(type);
    if (!handlers) return false;
    for (const fn of [...handlers]) {
      try {
        fn(detail);
      } catch (e) {
        // A listener's bug must not kill the stream; report it like any other error.
        if (type !== 'error') this.emit('error', e);
      }
    }
    return handlers.size > 0;
  }
}
