// The error banner: problems by source (library, texture, transition, instance:N), each with an
// optional time to live; a history of what it showed for the browser test.

export class Banner {
  /** ui: {banner, bannerText}; fieldMode() tells whether instance numbers are worth showing. */
  constructor(ui, fieldMode) {
    this.ui = ui;
    this.fieldMode = fieldMode;
    this.problems = new Map();   // source -> {message, until}
    this.history = [];
    setInterval(() => this.render(), 1000);
  }

  set(source, message, { retryMs = 0, ttlMs = 0 } = {}) {
    const text = retryMs > 0 ? `${message} — reconnecting in ${(retryMs / 1000).toFixed(1)} s` : message;
    this.problems.set(source, { message: text, until: ttlMs ? performance.now() + ttlMs : Infinity });
    this.history.push({ source, message: text, at: Date.now() });
    if (this.history.length > 200) this.history.shift();
    this.render();
  }

  clear(source) {
    if (this.problems.delete(source)) this.render();
  }

  /** Forgets every instance's problem (the instances are rebuilt). */
  clearInstances() {
    for (const key of [...this.problems.keys()]) if (key.startsWith('instance:')) this.problems.delete(key);
    this.render();
  }

  render() {
    const { ui, problems } = this;
    const now = performance.now();
    for (const [k, p] of problems) if (p.until < now) problems.delete(k);
    if (!problems.size) {
      ui.banner.hidden = true;
      return;
    }
    const list = [...problems.entries()];
    const streams = list.filter(([k]) => k.startsWith('instance:'));
    const others = list.filter(([k]) => !k.startsWith('instance:'));
    const parts = others.map(([, p]) => p.message);
    if (streams.length === 1) {
      const [k, p] = streams[0];
      parts.push(this.fieldMode() ? `instance ${k.slice(9)}: ${p.message}` : p.message);
    } else if (streams.length > 1) {
      parts.push(`${streams.length} streams: ${streams[0][1].message}`);
    }
    ui.bannerText.textContent = parts.join(' · ');
    ui.banner.hidden = false;
  }

  get visible() {
    return !this.ui.banner.hidden;
  }

  get text() {
    return this.ui.banner.hidden ? '' : this.ui.bannerText.textContent;
  }
}
