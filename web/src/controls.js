// The page's controls: the DOM elements the viewer uses, and the listeners that drive the Viewer
// (form controls, space to pause, click on a mesh to select it).

const $ = (id) => document.getElementById(id);

export function findUi() {
  return {
    canvas: $('view'),
    texture: $('texture'),
    mode: $('mode'),
    count: $('count'),
    seed: $('seed'),
    restart: $('restart'),
    play: $('play'),
    speed: $('speed'),
    encoding: $('encoding'),
    selected: $('selected'),
    heatmap: $('heatmap'),
    banner: $('error-banner'),
    bannerText: document.querySelector('#error-banner .message'),
    fps: $('ov-fps'),
    bytes: $('ov-bytes'),
    encodingShown: $('ov-encoding'),
    frameBytes: $('ov-frame-bytes'),
    frame: $('ov-frame'),
    transitions: $('ov-transitions'),
    instance: $('ov-instance'),
    flash: $('flash'),
  };
}

/** Connects the controls to `viewer` (a Viewer) and mesh picking to `view` (a View). */
export function bindControls(ui, viewer, view) {
  const { state } = viewer;
  ui.texture.addEventListener('change', () => viewer.selectTexture(ui.texture.value));
  ui.mode.addEventListener('change', () => viewer.setMode(ui.mode.value));
  ui.count.addEventListener('change', () => viewer.setCount(ui.count.value));
  ui.seed.addEventListener('change', () => viewer.setSeed(ui.seed.value));
  ui.restart.addEventListener('click', () => viewer.setSeed(ui.seed.value));
  ui.play.addEventListener('click', () => viewer.setPaused(!state.paused));
  ui.speed.addEventListener('change', () => viewer.setSpeed(ui.speed.value));
  ui.encoding.addEventListener('change', () => viewer.setEncoding(ui.encoding.value));
  ui.selected.addEventListener('change', () => viewer.select(ui.selected.value));
  window.addEventListener('keydown', (ev) => {
    if (ev.code === 'Space' && !(ev.target instanceof HTMLInputElement || ev.target instanceof HTMLSelectElement)) {
      ev.preventDefault();
      viewer.setPaused(!state.paused);
    }
  });

  // Click (not drag) on a mesh selects that instance.
  let downAt = null;
  ui.canvas.addEventListener('pointerdown', (ev) => { downAt = { x: ev.clientX, y: ev.clientY }; });
  ui.canvas.addEventListener('pointerup', (ev) => {
    if (!downAt || Math.hypot(ev.clientX - downAt.x, ev.clientY - downAt.y) > 4) return;
    const inst = view.pick(ev.clientX, ev.clientY);
    if (inst) viewer.select(inst.index);
  });
}
