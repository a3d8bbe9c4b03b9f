// MotexClient: the motexd HTTP API (proto/openapi.yaml) from any origin, in Node 20 or a browser.
// It owns what is shared by every stream of one daemon: fetch, the token, the Draco decoder, and
// the topologies and bases, each fetched once per texture version.

import { MotexError } from './errors.js';
import { resolveDracoDecoder } from './draco.js';
import { readStream } from './protocol.js';
import { MotexMuxStream } from './mux.js';
import { MotexStream } from './stream.js';

const enc = encodeURIComponent;

export class MotexClient {
  /**
   * baseUrl: motexd's address ("http://127.0.0.1:8080"; "" or a path: same origin).
   * token: bearer token for writes. draco: a Draco decoder module (or its Promise); default npm
   * draco3d. fetch: a fetch implementation (default globalThis.fetch).
   */
  constructor({ baseUrl = '', token = null, draco = null, fetch: fetchFn = null } = {}) {
    this.baseUrl = String(baseUrl).replace(/\/+$/, '');
    this.token = token;
    this._fetch = fetchFn || ((...a) => globalThis.fetch(...a));
    this._draco = null;
    this._dracoGiven = draco;
    this._topologies = new Map();   // `${id}@${version}` -> Promise<Topology>
    this._bases = new Map();        // basis url (carries the version) -> Promise<Basis>
  }

  url(path) {
    return this.baseUrl + path;
  }

  /** The Draco decoder (loaded on first use). */
  draco() {
    if (!this._draco) {
      this._draco = resolveDracoDecoder(this._dracoGiven);
      this._draco.catch(() => { this._draco = null; });
    }
    return this._draco;
  }

  /** fetch() with motexd's JSON errors as MotexError; `auth` sends the token. */
  async request(path, { method = 'GET', json, signal, auth = false, what = `${method} ${path}` } = {}) {
    const headers = {};
    if (json !== undefined) headers['content-type'] = 'application/json';
    if (auth) {
      if (!this.token) throw new MotexError(401, 'unauthorized', `${what}: this client has no token`);
      headers.authorization = `Bearer ${this.token}`;
    }
    let response;
    try {
      response = await this._fetch(this.url(path), {
        method, signal, headers, body: json === undefined ? undefined : JSON.stringify(json),
      });
    } catch (e) {
      if (signal?.aborted) throw e;
      throw new MotexError(0, 'unreachable', `${what}: motexd unreachable (${e.message})`);
    }
    if (!response.ok) throw await errorOf(response, what);
    return response;
  }

  async _json(path, options) {
    const text = await (await this.request(path, options)).text();
    return text ? JSON.parse(text) : {};
  }

  // ---- textures -------------------------------------------------------------------------

  /** [{id, version, frames, vertices, fps, transitions, encodings, bytes}] */
  async textures() {
    return (await this._json('/v1/textures', { what: 'texture list' })).textures || [];
  }

  /** One texture's detail (transitions, playable frames, basis url, ...). */
  texture(id) {
    return this._json(`/v1/textures/${enc(id)}`, { what: `texture "${id}"` });
  }

  /**
   * The mesh every frame of `id` is positions for: {textureId, version, index, positions,
   * vertexCount, faceCount}. Cached per version (pass the HELLO's; without one, the current).
   */
  async topology(id, version = null) {
    const key = `${id}@${version}`;
    if (version && this._topologies.has(key)) return this._topologies.get(key);
    const pending = (async () => {
      const response = await this.request(`/v1/textures/${enc(id)}/topology`, { what: `topology of "${id}"` });
      const served = response.headers.get('x-motex-version');
      const bytes = new Uint8Array(await response.arrayBuffer());
      const mesh = (await this.draco()).decodeMesh(bytes);
      return { textureId: id, version: served || version, ...mesh };
    })();
    if (version) {
      this._topologies.set(key, pending);
      pending.catch(() => this._topologies.delete(key));
    }
    return pending;
  }

  /**
   * The source frames of encoding=weights: {version, precision, frames: Float32Array[]}.
   * `ref` is HELLO `basis` ({url, version}) or a texture id (its current version). Fetched once
   * per version and precision, then kept (a basis is immutable).
   */
  async basis(ref, { precision = 'stored' } = {}) {
    let url = typeof ref === 'string' ? null : ref.url;
    if (!url) {
      const t = await this.texture(ref);
      url = t.basis;
    }
    if (precision !== 'stored') url += `${url.includes('?') ? '&' : '?'}precision=${enc(precision)}`;
    if (!this._bases.has(url)) {
      const pending = this._fetchBasis(url, precision);
      this._bases.set(url, pending);
      pending.catch(() => this._bases.delete(url));
    }
    return this._bases.get(url);
  }

  async _fetchBasis(url, precision) {
    const draco = await this.draco();
    const response = await this.request(url, { what: 'basis' });
    let hello = null;
    const frames = [];
    await readStream(response, {
      onMessage: (msg) => {
        if (msg.type === 'hello') hello = msg;
        else if (msg.type === 'frame') frames[msg.index] = draco.decodePositions(msg.data);
        else if (msg.type === 'error') throw new MotexError(502, msg.error.code, `basis: ${msg.error.message}`);
      },
    });
    if (!hello || frames.length !== hello.count) {
      throw new MotexError(0, 'stream_cut', `basis: got ${frames.length} of ${hello?.count ?? '?'} frames`);
    }
    return { version: hello.version, precision: hello.precision || precision, frames };
  }

  /** Removes a texture (needs the token); live streams on it end with texture_removed. */
  deleteTexture(id) {
    return this._json(`/v1/textures/${enc(id)}`, { method: 'DELETE', auth: true, what: `delete "${id}"` });
  }

  // ---- sessions -------------------------------------------------------------------------

  /**
   * A new session on `texture`: {session, texture, version, seed, index, cursor}. With `cursor`
   * it continues exactly where that cursor points. `seed`: a decimal string (64 bits) or number.
   */
  createSession({ texture, seed, cursor, signal } = {}) {
    const body = { texture };
    if (seed !== undefined && seed !== null) body.seed = String(seed);
    if (cursor) body.cursor = cursor;
    return this._json('/v1/sessions', { method: 'POST', json: body, signal, what: `new session on "${texture}"` });
  }

  session(id) {
    return this._json(`/v1/sessions/${enc(id)}`, { what: `session ${id}` });
  }

  /** On-demand transition of a session to source frame `to` (its streams morph there). */
  transition(sessionId, to) {
    return this._json(`/v1/sessions/${enc(sessionId)}/transition`, {
      method: 'POST', json: { to }, what: `transition to ${to}`,
    });
  }

  deleteSession(id) {
    return this._json(`/v1/sessions/${enc(id)}`, { method: 'DELETE', what: `delete session ${id}` });
  }

  // ---- animation ------------------------------------------------------------------------

  /**
   * A stream of decoded frames (MotexStream): live (default) or `n` frames, on a texture or a
   * session, in any encoding; it resumes from its last cursor when cut. Call start().
   */
  stream(options) {
    return new MotexStream(this, options);
  }

  /**
   * K live sequences of one texture over one connection (MotexMuxStream): `instances` is K
   * (instance i plays `seed` + i) or [{seed} | {cursor} | {session} | {}]. Call start().
   */
  muxStream(options) {
    return new MotexMuxStream(this, options);
  }

  /**
   * `n` frames at once: resolves {hello, frames: [{index, sourceFrame, ..., positions}], cursor,
   * nextIndex}. Same options as stream() ({texture | session, seed, cursor, encoding}).
   */
  async frames(options) {
    const stream = this.stream({ ...options, live: false, reconnect: false });
    const frames = [];
    stream.on('frame', (f) => frames.push(f));
    const end = await stream.run();
    return { hello: stream.hello, frames, cursor: end?.cursor ?? stream.cursor?.cursor, nextIndex: end?.next_index };
  }
}

/** A non-2xx response as MotexError with motexd's code, message and parameter. */
export async function errorOf(response, what) {
  let code = `http_${response.status}`;
  let message = `${what}: HTTP ${response.status} ${response.statusText || ''}`.trim();
  let parameter = null;
  try {
    const body = await response.json();
    if (body?.error) {
      code = body.error.code || code;
      message = `${what}: ${body.error.message || code}`;
      parameter = body.error.parameter ?? null;
    }
  } catch {
    // not JSON: keep the status line
  }
  return new MotexError(response.status, code, message, parameter);
}
