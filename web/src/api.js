// The motexd HTTP API for the viewer (same origin as the page), through the motex-client
// package's MotexClient: the same requests and the same errors (MotexError) as any user's.

import { MotexClient, MotexError } from 'motex-client';

// The client's own Draco decoder (topology meshes for the GPU field, motex-client/three): three's
// WebAssembly build (draco_wasm_wrapper.js + draco_decoder.wasm), loaded on first use only (a lazy
// thenable: the per-instance path never needs it). The asm.js draco_decoder.js (about 1.7 s to
// load and compile here) is the fallback where WebAssembly is missing or the .wasm fails.
const DRACO_DIR = new URL('./vendor/three/examples/jsm/libs/draco/', import.meta.url).href;
let dracoModule = null;

function loadScript(src) {
  return new Promise((ok, fail) => {
    const script = document.createElement('script');
    script.src = src;
    script.onload = ok;
    script.onerror = () => fail(new Error(`could not load ${src}`));
    document.head.append(script);
  });
}

async function loadDraco() {
  if (globalThis.WebAssembly) {
    try {
      const wasm = await fetch(`${DRACO_DIR}draco_decoder.wasm`);
      if (!wasm.ok) throw new Error(`draco_decoder.wasm: HTTP ${wasm.status}`);
      const wasmBinary = await wasm.arrayBuffer();
      await loadScript(`${DRACO_DIR}draco_wasm_wrapper.js`);
      const module = await globalThis.DracoDecoderModule({ wasmBinary });
      dracoBuild = 'wasm';
      return module;
    } catch (e) {
      console.warn(`motex viewer: the WebAssembly Draco decoder failed (${e.message}); using the asm.js one`);
      delete globalThis.DracoDecoderModule;
    }
  }
  await loadScript(`${DRACO_DIR}draco_decoder.js`);
  const module = await globalThis.DracoDecoderModule();
  dracoBuild = 'asm.js';
  return module;
}

/** Which Draco decoder build the viewer loaded: 'wasm', 'asm.js', or null before the first use. */
export let dracoBuild = null;

const lazyDraco = {
  then(resolve, reject) {
    dracoModule ||= loadDraco().catch((e) => { dracoModule = null; throw e; });
    return dracoModule.then(resolve, reject);
  },
};

export const client = new MotexClient({ baseUrl: '', draco: lazyDraco });

/** The package's error type; the viewer's name for it. */
export const ApiError = MotexError;

/** fetch() that turns network failures and HTTP errors into ApiError. */
export function request(url, { what = url, signal, method = 'GET', json } = {}) {
  return client.request(url, { what, signal, method, json });
}

export const api = {
  textures: async () => ({ textures: await client.textures() }),
  texture: (id) => client.texture(id),
  topologyUrl: (id) => `/v1/textures/${encodeURIComponent(id)}/topology`,
  heatmapUrl: (id) => `/v1/textures/${encodeURIComponent(id)}/heatmap.png`,
  /** A new session; with `cursor` it continues exactly where that cursor points. */
  createSession: (texture, seed, cursor, signal) => client.createSession({ texture, seed, cursor, signal }),
  // keepalive: the request outlives the page when the viewer is closed.
  deleteSession: (sid) =>
    fetch(`/v1/sessions/${encodeURIComponent(sid)}`, { method: 'DELETE', keepalive: true }).catch(() => {}),
  transition: (sid, to) => client.transition(sid, to),
  /** The session's endless live stream, paced by the daemon at `fps`. */
  sessionStreamUrl: (sid, fps, encoding = 'draco') =>
    `/v1/sessions/${encodeURIComponent(sid)}/stream?fps=${fps}&encoding=${encoding}`,
  /** The session's next `n` frames as one finite stream (sent as fast as the daemon makes them). */
  sessionFramesUrl: (sid, n, encoding = 'draco') =>
    `/v1/sessions/${encodeURIComponent(sid)}/frames?n=${n}&encoding=${encoding}`,
};
