// The texture's cost-matrix heatmap (row = from frame, column = to frame; the daemon scales the
// image so that pixel = frame * width / n) with an overlay canvas: the chosen transitions, the
// transition in progress and a crosshair at the current source frame. Clicking column c asks for
// an on-demand transition to frame c.

export class Heatmap {
  constructor(root, { onPick }) {
    this.root = root;
    this.onPick = onPick;
    this.frames = 0;
    this.transitions = [];
    this.current = null;       // current source frame
    this.active = null;        // {from, landing} of the transition in progress
    this.requested = null;     // frame asked for by a click, until it lands
    this.hover = null;

    this.img = root.querySelector('img');
    this.canvas = root.querySelector('canvas');
    this.caption = root.querySelector('.heatmap-caption');
    this.ctx = this.canvas.getContext('2d');

    this.img.addEventListener('load', () => this._resize());
    this.img.addEventListener('error', () => {
      this.caption.textContent = 'heatmap unavailable';
    });
    new ResizeObserver(() => this._resize()).observe(this.img);

    this.canvas.addEventListener('click', (ev) => {
      const cell = this.cellAt(ev.clientX, ev.clientY);
      if (cell) this.onPick(cell.col);
    });
    this.canvas.addEventListener('mousemove', (ev) => {
      this.hover = this.cellAt(ev.clientX, ev.clientY);
      this._updateCaption();
      this.draw();
    });
    this.canvas.addEventListener('mouseleave', () => {
      this.hover = null;
      this._updateCaption();
      this.draw();
    });
  }

  /** Shows the heatmap of a texture: detail = GET /v1/textures/{id}. */
  setTexture(detail, url) {
    this.frames = detail.frames;
    this.transitions = Array.isArray(detail.transitions) ? detail.transitions : [];
    this.current = null;
    this.active = null;
    this.requested = null;
    this.img.src = url;
    this._updateCaption();
    this._resize();
  }

  setState({ current, active, requested }) {
    if (current === this.current && active === this.active && requested === this.requested) return;
    this.current = current;
    this.active = active;
    this.requested = requested;
    this.draw();
  }

  /** Frame cell under a client (viewport) point, or null. */
  cellAt(clientX, clientY) {
    if (!this.frames) return null;
    const r = this.canvas.getBoundingClientRect();
    const x = (clientX - r.left) / r.width;
    const y = (clientY - r.top) / r.height;
    if (x < 0 || x >= 1 || y < 0 || y >= 1) return null;
    return { row: Math.floor(y * this.frames), col: Math.floor(x * this.frames) };
  }

  /** Client point at the centre of cell (row, col): where a click asks for frame col. */
  clientPoint(col, row = this.current ?? 0) {
    const r = this.canvas.getBoundingClientRect();
    return {
      x: r.left + ((col + 0.5) * r.width) / this.frames,
      y: r.top + ((row + 0.5) * r.height) / this.frames,
    };
  }

  _updateCaption() {
    if (!this.frames) {
      this.caption.textContent = '';
      return;
    }
    const base = `${this.frames}×${this.frames} cost matrix · ${this.transitions.length} transitions`;
    this.caption.textContent = this.hover
      ? `click: jump to frame ${this.hover.col} (from ${this.hover.row})`
      : `${base} · click a column to jump`;
  }

  _resize() {
    const w = this.img.clientWidth;
    const h = this.img.clientHeight;
    if (!w || !h) return;
    const dpr = window.devicePixelRatio || 1;
    this.canvas.style.width = `${w}px`;
    this.canvas.style.height = `${h}px`;
    this.canvas.width = Math.round(w * dpr);
    this.canvas.height = Math.round(h * dpr);
    this.draw();
  }

  draw() {
    const { ctx, canvas } = this;
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    const n = this.frames;
    if (!n || !canvas.width) return;
    const sx = canvas.width / n;
    const sy = canvas.height / n;
    const dpr = window.devicePixelRatio || 1;
    const centre = (f, s) => (f + 0.5) * s;
    const dot = Math.max(2.5 * dpr, Math.min(sx, sy) * 0.6);

    // Chosen transitions: from (row) -> landing (column).
    ctx.lineWidth = 1.5 * dpr;
    for (const t of this.transitions) {
      const isActive = this.active && t.from === this.active.from && t.landing === this.active.landing;
      ctx.strokeStyle = isActive ? '#ffffff' : 'rgba(255,255,255,0.75)';
      ctx.fillStyle = isActive ? '#ffdd33' : 'rgba(0,0,0,0.35)';
      ctx.beginPath();
      ctx.arc(centre(t.landing, sx), centre(t.from, sy), isActive ? dot * 1.6 : dot, 0, Math.PI * 2);
      ctx.fill();
      ctx.stroke();
    }

    // The requested landing column.
    if (this.requested != null) {
      ctx.fillStyle = 'rgba(80,200,255,0.25)';
      ctx.fillRect(this.requested * sx, 0, Math.max(sx, dpr * 2), canvas.height);
    }

    // Hover column.
    if (this.hover) {
      ctx.strokeStyle = 'rgba(255,255,255,0.5)';
      ctx.lineWidth = dpr;
      ctx.strokeRect(this.hover.col * sx, 0, Math.max(sx, dpr), canvas.height);
    }

    // Current frame: crosshair through row = column = current source frame.
    if (this.current != null) {
      const x = centre(this.current, sx);
      const y = centre(this.current, sy);
      ctx.strokeStyle = 'rgba(80,255,160,0.6)';
      ctx.lineWidth = dpr;
      ctx.beginPath();
      ctx.moveTo(0, y); ctx.lineTo(canvas.width, y);
      ctx.moveTo(x, 0); ctx.lineTo(x, canvas.height);
      ctx.stroke();
      ctx.fillStyle = '#50ffa0';
      ctx.strokeStyle = '#000';
      ctx.lineWidth = 1.5 * dpr;
      ctx.beginPath();
      ctx.arc(x, y, Math.max(4 * dpr, dot * 1.3), 0, Math.PI * 2);
      ctx.fill();
      ctx.stroke();
    }
  }
}
