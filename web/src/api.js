// The motexd HTTP API for the viewer (same origin as the page), through the motex-client
// package's MotexClient: the same requests and the same errors (MotexError) as any user's.

import { MotexClient, MotexError } from 'motex-client';

export const client = new MotexClient({ baseUrl: '' });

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
