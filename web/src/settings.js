// Viewer settings from the URL parameters (texture, mode, count, seed, speed, encoding,
// playback, gpuTextureLimit, selected, workers) and the viewer's mutable state.

// Field sizes: up to 1,024 on the GPU path (weights: one multiplexed stream, one draw call,
// gpu_field.js), up to 64 on the per-instance path (a player each, CPU decode, instance.js).
export const MAX_INSTANCES = 1024;
export const MAX_CPU_INSTANCES = 64;
/** Stream encodings, preferred first (viewer.js encodingFor). */
export const ENCODINGS = ['weights', 'delta', 'draco'];

/** Reads the settings from a query string; returns {state, workers}. */
export function readSettings(search) {
  const params = new URLSearchParams(search);
  const intParam = (name, fallback, min, max) => {
    const v = Number.parseInt(params.get(name) ?? '', 10);
    return Number.isFinite(v) ? Math.min(max, Math.max(min, v)) : fallback;
  };
  const state = {
    textures: [],
    textureId: params.get('texture'),
    detail: null,
    mode: params.get('mode') === 'field' ? 'field' : 'single',
    count: intParam('count', 16, 1, MAX_INSTANCES),
    seedBase: params.get('seed') && /^\d+$/.test(params.get('seed')) ? params.get('seed') : '1',
    speed: Number(params.get('speed')) > 0 ? Number(params.get('speed')) : 1,
    // 'auto': the first of ENCODINGS the texture offers.
    encoding: ENCODINGS.includes(params.get('encoding')) ? params.get('encoding') : 'auto',
    // weights: 'auto' plays on the GPU (morph targets) when the basis fits; 'cpu' always sums on the CPU.
    playback: params.get('playback') === 'cpu' ? 'cpu' : 'auto',
    // The GPU field: pretend the GPU's maxTextureSize is this (0: the GPU's own; the fallback test).
    gpuTextureLimit: intParam('gpuTextureLimit', 0, 0, 1 << 16),
    paused: false,
    selected: intParam('selected', 0, 0, MAX_INSTANCES - 1),
    instances: [],
    generation: 0,
  };
  const cores = navigator.hardwareConcurrency || 2;
  const workers = intParam('workers', Math.max(1, Math.min(4, cores - 1)), 1, 8);
  return { state, workers };
}
