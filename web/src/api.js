// Small client for the motexd HTTP API (same origin as the page).

export class ApiError extends Error {
  /** status: HTTP status (0 = network failure); code/parameter from {"error":{...}} when present. */
  constructor(status, code, message, parameter = null) {
    super(message);
    this.name = 'ApiError';
    this.status = status;
    this.code = code;
    this.parameter = parameter;
  }

  get isNetwork() {
    return this.status === 0;
  }
}

/** Turns a non-2xx Response into an ApiError carrying the daemon's error JSON. */
export async function errorFromResponse(response, what) {
  let code = `http_${response.status}`;
  let message = `${what}: HTTP ${response.status} ${response.statusText}`.trim();
  let parameter = null;
  try {
    const body = await response.json();
    if (body && body.error) {
      code = body.error.code || code;
      message = `${what}: ${body.error.message || code}`;
      parameter = body.error.parameter ?? null;
    }
  } catch {
    // not JSON: keep the status line
  }
  return new ApiError(response.status, code, message, parameter);
}

/** fetch() that turns network failures and HTTP errors into ApiError. */
export async function request(url, { what = url, signal, method = 'GET', json } = {}) {
  const init = { method, signal, headers: {} };
  if (json !== undefined) {
    init.headers['content-type'] = 'application/json';
    init.body = JSON.stringify(json);
  }
  let response;
  try {
    response = await fetch(url, init);
  } catch (e) {
    if (signal && signal.aborted) throw e;
    throw new ApiError(0, 'unreachable', `${what}: daemon unreachable (${e.message})`);
  }
  if (!response.ok) throw await errorFromResponse(response, what);
  return response;
}

export async function getJson(url, options) {
  return (await request(url, options)).json();
}

export async function postJson(url, json, options = {}) {
  const response = await request(url, { ...options, method: 'POST', json });
  const text = await response.text();
  return text ? JSON.parse(text) : {};
}

export const api = {
  textures: () => getJson('/v1/textures', { what: 'texture list' }),
  texture: (id) => getJson(`/v1/textures/${encodeURIComponent(id)}`, { what: `texture "${id}"` }),
  topologyUrl: (id) => `/v1/textures/${encodeURIComponent(id)}/topology`,
  heatmapUrl: (id) => `/v1/textures/${encodeURIComponent(id)}/heatmap.png`,
  /** A new session; with `cursor` it continues exactly where that cursor points. */
  createSession: (texture, seed, cursor, signal) =>
    // seed: a decimal string, so all 64 bits survive JSON.
    postJson('/v1/sessions', cursor ? { texture, seed, cursor } : { texture, seed },
             { what: `new session on "${texture}"`, signal }),
  deleteSession: (sid) =>
    fetch(`/v1/sessions/${encodeURIComponent(sid)}`, { method: 'DELETE', keepalive: true }).catch(() => {}),
  transition: (sid, to) =>
    postJson(`/v1/sessions/${encodeURIComponent(sid)}/transition`, { to }, { what: `transition to ${to}` }),
  /** The session's endless live stream, paced by the daemon at `fps`. */
  sessionStreamUrl: (sid, fps, encoding = 'draco') =>
    `/v1/sessions/${encodeURIComponent(sid)}/stream?fps=${fps}&encoding=${encoding}`,
  /** The session's next `n` frames as one finite stream (sent as fast as the daemon makes them). */
  sessionFramesUrl: (sid, n, encoding = 'draco') =>
    `/v1/sessions/${encodeURIComponent(sid)}/frames?n=${n}&encoding=${encoding}`,
};
