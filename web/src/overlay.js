// The overlay: fps, bytes per second, encoding (and weights' GPU/CPU playback), bytes per frame,
// source frame or transition, transition count, instance, for the selected instance (and the
// field's totals). Also measures the render rate.

const formatBytes = (b) => (b >= 1e6 ? `${(b / 1e6).toFixed(2)} MB` : b >= 1e3 ? `${(b / 1e3).toFixed(1)} kB` : `${b | 0} B`);

export class Overlay {
  constructor(ui, viewer) {
    this.ui = ui;
    this.viewer = viewer;
    this.lastBytes = 0;
    this.lastBytesAt = performance.now();
    this.bytesPerSecond = 0;
    this.renderedFrames = 0;
    this.renderFps = 0;
    this.lastRenderCountAt = performance.now();
    setInterval(() => this.update(), 250);
  }

  update() {
    const { ui, viewer } = this;
    const { state } = viewer;
    const now = performance.now();
    const gpu = viewer.gpu;
    const total = gpu ? gpu.stats.bytes : state.instances.reduce((s, i) => s + i.stats.bytes, 0);
    if (now - this.lastBytesAt >= 1000) {
      this.bytesPerSecond = ((total - this.lastBytes) * 1000) / (now - this.lastBytesAt);
      this.lastBytes = total;
      this.lastBytesAt = now;
      this.renderFps = (this.renderedFrames * 1000) / (now - this.lastRenderCountAt);
      this.renderedFrames = 0;
      this.lastRenderCountAt = now;
    } else if (total < this.lastBytes) {
      this.lastBytes = total;   // instances were rebuilt
    }
    if (gpu) return this.updateGpu(gpu);
    const sel = viewer.selectedInstance();
    if (!sel) return;
    const n = state.instances.length;
    const avgFps = state.instances.reduce((s, i) => s + i.measuredFps, 0) / n;
    ui.fps.textContent = n > 1
      ? `${sel.measuredFps} (avg ${avgFps.toFixed(1)}, ${sel.fps} asked)`
      : `${sel.measuredFps} / ${sel.fps}`;
    ui.bytes.textContent = `${formatBytes(this.bytesPerSecond)}/s`;
    const enc = sel.hello?.encoding || sel.encoding;
    ui.encodingShown.textContent = enc === 'weights' && sel.playback
      ? `weights · ${sel.playback === 'gpu' ? 'GPU' : 'CPU'}` : enc;
    ui.encodingShown.title = sel.playbackWhy || '';
    ui.frameBytes.textContent = sel.bytesPerFrame == null ? '–' : formatBytes(sel.bytesPerFrame);
    const h = sel.frameHeader;
    let frameText = sel.sourceFrame == null ? '–' : String(sel.sourceFrame);
    if (h && h.steps > 0 && h.step < h.steps) {
      frameText = `${h.transitionFrom} → ${h.transitionLanding} (${h.step}/${h.steps})`;
    }
    ui.frame.textContent = frameText;
    const totalTransitions = state.instances.reduce((s, i) => s + i.stats.transitions, 0);
    ui.transitions.textContent = n > 1 ? `${sel.stats.transitions} (all ${totalTransitions})` : String(sel.stats.transitions);
    ui.instance.textContent = `${sel.index} · seed ${sel.seed}${state.paused ? ' · paused' : ''}`;
  }

  /** The GPU field: the selected instance's figures, the stream's totals (one stream for all). */
  updateGpu(gpu) {
    const { ui } = this;
    const sel = gpu.sel;
    const { bytes, frames } = gpu.stats;
    ui.fps.textContent = `${gpu.measuredFps} / ${gpu.fps} (${gpu.count} instances, 1 stream, 1 draw call)`;
    ui.bytes.textContent = `${formatBytes(this.bytesPerSecond)}/s`;
    ui.encodingShown.textContent = 'weights · GPU field';
    ui.encodingShown.title = 'one multiplexed stream; the vertex shader forms every instance from the basis texture';
    ui.frameBytes.textContent = frames ? formatBytes(bytes / frames) : '–';
    const h = sel.frameHeader;
    let frameText = sel.sourceFrame == null ? '–' : String(sel.sourceFrame);
    if (h && h.steps > 0 && h.step < h.steps) frameText = `${h.transitionFrom} → ${h.transitionLanding} (${h.step}/${h.steps})`;
    ui.frame.textContent = frameText;
    ui.transitions.textContent = String(sel.transitions);
    ui.instance.textContent = `${sel.index} · seed ${sel.seed}${gpu.paused ? ' · paused' : ''}`;
  }
}
