// encoding=weights (proto/STREAM.md "The basis"): the texture's source frames, fetched once per
// texture version and shared by every instance of it, and the one morph-target geometry built
// from them that every GPU-playing instance of that version draws with its own influences.

import * as THREE from 'three';
import { request } from './api.js';
import { readStream } from './stream.js';

// Room left in the vertex shader's uniforms for what MeshStandardMaterial itself needs
// (matrices, lights, fog): three.js declares `uniform float morphTargetInfluences[F]`, one
// uniform vector per entry on ANGLE, so F must fit beside them.
const MATERIAL_UNIFORM_VECTORS = 128;
// Every target's positions and normals live in one float DataArrayTexture (three.js
// WebGLMorphtargets): above this the GPU memory is not worth it and the CPU sums instead.
const MAX_MORPH_TEXTURE_BYTES = 256 << 20;

/** How many morph targets of `vertices` vertices this renderer can draw, and why not more. */
export function morphCapacity(renderer, vertices) {
  const gl = renderer.getContext();
  const uniforms = renderer.capabilities.maxVertexUniforms - MATERIAL_UNIFORM_VECTORS;
  const layers = gl.getParameter(gl.MAX_ARRAY_TEXTURE_LAYERS);
  const memory = Math.floor(MAX_MORPH_TEXTURE_BYTES / Math.max(1, vertices * 2 * 16));
  const limit = Math.max(0, Math.min(uniforms, layers, memory));
  const by = limit === uniforms ? 'vertex uniforms' : limit === layers ? 'array texture layers' : 'texture memory';
  return { limit, by };
}

export class BasisStore {
  /** decodeFrame(ArrayBuffer) -> Promise<Float32Array> (the Draco workers). */
  constructor(decodeFrame) {
    this.decodeFrame = decodeFrame;
    this.bases = new Map();       // basis url (carries the version) -> Promise<Basis>
    this.geometries = new Map();  // basis url -> {geometry, refs}
    this.fetches = 0;             // basis downloads started (the browser test counts them)
  }

  /** {url, version, frames: Float32Array[], bytes} for HELLO `basis`, fetched once per url. */
  get(ref) {
    if (!this.bases.has(ref.url)) {
      const pending = this._fetch(ref);
      this.bases.set(ref.url, pending);
      pending.catch(() => this.bases.delete(ref.url));
    }
    return this.bases.get(ref.url);
  }

  async _fetch(ref) {
    this.fetches++;
    const response = await request(ref.url, { what: 'basis' });
    let hello = null;
    let bytes = 0;
    const decodes = [];
    await readStream(response, {
      onBytes: (n) => { bytes += n; },
      onMessage: (msg) => {
        if (msg.type === 'hello') hello = msg;
        else if (msg.type === 'frame') decodes[msg.index] = this.decodeFrame(msg.data.buffer);
        else if (msg.type === 'error') throw new Error(`basis: ${msg.error.message || msg.error.code}`);
        return true;
      },
    });
    if (!hello || decodes.length !== hello.count) {
      throw new Error(`basis: got ${decodes.length} of ${hello?.count ?? '?'} frames`);
    }
    const frames = await Promise.all(decodes);
    return { url: ref.url, version: hello.version ?? ref.version, frames, bytes };
  }

  /**
   * The shared morph geometry of `basis` on `topology`'s index (one per version, counted: the
   * last release() frees its GPU buffers).
   */
  acquireGeometry(basis, topology) {
    let entry = this.geometries.get(basis.url);
    if (!entry) {
      entry = { geometry: buildMorphGeometry(basis, topology), refs: 0 };
      this.geometries.set(basis.url, entry);
    }
    entry.refs++;
    return entry.geometry;
  }

  releaseGeometry(geometry) {
    for (const [url, entry] of this.geometries) {
      if (entry.geometry !== geometry) continue;
      if (--entry.refs <= 0) {
        geometry.dispose();
        this.geometries.delete(url);
      }
      return;
    }
  }
}

// Base = source frame 0; target f = basis[f] − base (morphTargetsRelative), so with weights
// summing to 1 the shader's base + Σ w·target is exactly Σ w·basis[f]. Normals the same way:
// Σ w·n_f, renormalised by the fragment shader — no per-frame normal pass on the CPU.
function buildMorphGeometry(basis, topology) {
  const frames = basis.frames;
  const normalsOf = (positions) => {
    const g = new THREE.BufferGeometry();
    g.setIndex(topology.index);
    g.setAttribute('position', new THREE.BufferAttribute(positions, 3));
    g.computeVertexNormals();
    return g.getAttribute('normal').array;
  };
  const base = frames[0];
  const baseNormal = normalsOf(base);
  const geometry = new THREE.BufferGeometry();
  geometry.setIndex(topology.index);
  geometry.setAttribute('position', new THREE.BufferAttribute(Float32Array.from(base), 3));
  geometry.setAttribute('normal', new THREE.BufferAttribute(baseNormal, 3));
  const positions = [];
  const normals = [];
  for (const frame of frames) {
    const d = new Float32Array(frame.length);
    for (let i = 0; i < d.length; i++) d[i] = frame[i] - base[i];
    positions.push(new THREE.BufferAttribute(d, 3));
    const n = normalsOf(frame);
    for (let i = 0; i < n.length; i++) n[i] -= baseNormal[i];
    normals.push(new THREE.BufferAttribute(n, 3));
  }
  geometry.morphAttributes.position = positions;
  geometry.morphAttributes.normal = normals;
  geometry.morphTargetsRelative = true;
  geometry.boundingSphere = topology.boundingSphere.clone();
  geometry.boundingSphere.radius *= 1.5;   // frames move: a generous sphere for picking
  geometry.userData.shared = true;
  return geometry;
}
