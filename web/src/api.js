// The motexd HTTP API for the viewer (same origin as the page), through the motex-client
// package's MotexClient: the same requests and the same errors (MotexError) as any user's.

import { MotexClient, MotexError } from 'motex-client';

// The client's own Draco decoder (topology meshes for the GPU field, motex-client/three): three's
// draco_decoder.js, loaded on first use only (a lazy thenable: the per-instance path never needs it).
const DRACO_SCRIPT = new URL('./vendor/three/examples/jsm/libs/draco/draco_decoder.js', import.meta.url).href;
let dracoModule = null;
const lazyDraco = {
  then(resolve, reject) {
    dracoModule ||= new Promise((ok, fail) => {
      const script = document.createElement('script');
      script.src = DRACO_SCRIPT;
      script.onload = () => ok(globalThis.DracoDecoderModule());
      script.onerror = () => { dracoModule = null; fail(new Error(`could not load ${DRACO_SCRIPT}`)); };
      document.head.append(script);
    });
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
