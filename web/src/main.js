// motex viewer: plays motexd's endless streams on three.js meshes.
//
// The entry point: it only wires the parts together and starts them. settings.js (URL
// parameters), decoder.js (Draco worker pool, topologies), scene.js (three.js scene, layout,
// render), banner.js (error banner), viewer.js (instances, selection, library), controls.js
// (DOM and listeners), overlay.js, test_hook.js (window.motexViewer); instance.js is one player,
// gpu_field.js the field on the GPU (one multiplexed stream, one draw call).

import { readSettings } from './settings.js';
import { createDecoder } from './decoder.js';
import { View } from './scene.js';
import { Banner } from './banner.js';
import { Viewer } from './viewer.js';
import { findUi, bindControls } from './controls.js';
import { Overlay } from './overlay.js';
import { createTestHook } from './test_hook.js';
import { Heatmap } from './heatmap.js';
import { NO_FRAME } from './stream.js';

/** Runs the render loop: instances' clocks, the heatmap's state, the throttled render. */
function startRenderLoop(viewer, view, heatmap, overlay) {
  const { state } = viewer;
  function tick(now) {
    requestAnimationFrame(tick);
    view.controls.update();
    for (const inst of state.instances) inst.tick(now);
    if (viewer.gpu?.field?.update()) view.needsRender = true;   // the terms that arrived: one upload
    const sel = viewer.gpu ? viewer.gpu.sel : viewer.selectedInstance();
    if (sel) {
      const h = sel.frameHeader;
      const inTransition = h && h.transitionFrom !== NO_FRAME && h.steps > 0 && h.step < h.steps;
      heatmap.setState({
        current: sel.sourceFrame,
        active: inTransition ? { from: h.transitionFrom, landing: h.transitionLanding } : null,
        requested: sel.pendingRequest ? sel.pendingRequest.to : null,
      });
    }
    if (view.render(now, viewer.streamFps(), state.instances)) overlay.renderedFrames++;
  }
  requestAnimationFrame(tick);
}

async function main() {
  const { state, workers } = readSettings(location.search);
  const ui = findUi();
  const view = new View(ui.canvas);
  const decoder = createDecoder(workers);
  const banner = new Banner(ui, () => state.mode === 'field');
  let viewer = null;
  const heatmap = new Heatmap(ui.heatmap, { onPick: (frame) => viewer?.pickFrame(frame) });
  viewer = new Viewer({ state, ui, view, banner, decoder, heatmap });
  bindControls(ui, viewer, view);
  const overlay = new Overlay(ui, viewer);
  const hook = createTestHook({ viewer, view, overlay, banner, decoder, heatmap });
  window.motexViewer = hook;

  try {
    ui.mode.value = state.mode;
    ui.count.value = String(state.count);
    ui.seed.value = state.seedBase;
    ui.speed.value = String(state.speed);
    ui.encoding.value = state.encoding;
    document.body.classList.toggle('field', state.mode === 'field');
    startRenderLoop(viewer, view, heatmap, overlay);
    if (!(await viewer.loadLibrary())) return;
    await viewer.selectTexture(state.textureId);
    hook.ready = true;
  } catch (e) {
    banner.set('app', `viewer failed to start: ${e.message}`);
  }
}

main();
