// MotexGpuField: the K instances of a multiplexed weights stream (MotexMuxStream) in ONE
// instanced draw call, formed on the GPU (vertex animation texture style). The basis (every
// source frame's positions) and its normals are uploaded once per texture version as float
// textures; each instance carries only its frame's ≤ 4 (source frame, weight) terms as instanced
// attributes, and the vertex shader sums Σ weight × basis[frame][gl_VertexID]. Per tick the CPU
// writes 8 floats per instance: no decode, no vertex upload, no normal pass.

import * as THREE from 'three';

const TEXTURE_WIDTH = 2048;   // texels per row of the basis textures (frame f, vertex v at f·V + v)
// Without a renderer to ask (options.renderer, or one that drew the field already): the largest
// texture size every WebGL 2 implementation supports (MAX_TEXTURE_SIZE ≥ 2048).
const WEBGL2_MIN_TEXTURE_SIZE = 2048;

// Shared by the drawing material and the read-back pass, so what the test reads is what is drawn.
export const GPU_FIELD_GLSL = /* glsl */ `
uniform highp sampler2D mtxBasis;
uniform highp sampler2D mtxNormals;
uniform int mtxVertices;
uniform int mtxWidth;
attribute vec4 mtxFrames;
attribute vec4 mtxWeights;
attribute vec3 mtxOffset;
vec3 mtxSum(highp sampler2D tex, int vid) {
  vec3 p = vec3(0.0);
  for (int k = 0; k < 4; k++) {
    float w = mtxWeights[k];
    if (w == 0.0) continue;
    int t = int(mtxFrames[k] + 0.5) * mtxVertices + vid;
    p += w * texelFetch(tex, ivec2(t % mtxWidth, t / mtxWidth), 0).xyz;
  }
  return p;
}
`;

/** One float RGBA texture holding `frames` (Float32Array xyz each) at texel f·V + v. */
function frameTexture(frames, vertices) {
  const texels = frames.length * vertices;
  const height = Math.ceil(texels / TEXTURE_WIDTH);
  const data = new Float32Array(TEXTURE_WIDTH * height * 4);
  frames.forEach((f, k) => {
    let o = k * vertices * 4;
    for (let i = 0; i < f.length; i += 3, o += 4) {
      data[o] = f[i];
      data[o + 1] = f[i + 1];
      data[o + 2] = f[i + 2];
    }
  });
  const tex = new THREE.DataTexture(data, TEXTURE_WIDTH, height, THREE.RGBAFormat, THREE.FloatType);
  tex.minFilter = tex.magFilter = THREE.NearestFilter;
  tex.generateMipmaps = false;
  tex.needsUpdate = true;
  return tex;
}

/** Vertex normals of each source frame, once (the shader weighs them like the positions). */
function basisNormals(frames, index) {
  return frames.map((positions) => {
    const g = new THREE.BufferGeometry();
    g.setIndex(new THREE.BufferAttribute(index, 1));
    g.setAttribute('position', new THREE.BufferAttribute(positions, 3));
    g.computeVertexNormals();
    const n = g.getAttribute('normal').array;
    g.dispose();
    return n;
  });
}

export class MotexGpuField extends THREE.Mesh {
  /**
   * mux: a MotexMuxStream with encoding=weights (not started). options: columns (default
   * ceil(sqrt(K))), spacing (default 1.25 × the topology's largest extent), precision of the
   * basis ('stored' default, or 'exact'), renderer (the WebGLRenderer that will draw it: its
   * capabilities.maxTextureSize bounds the basis textures; without it, the renderer that drew
   * the field last, else WebGL 2's guaranteed 2048).
   */
  constructor(mux, material = new THREE.MeshStandardMaterial({ color: 0x8899aa, side: THREE.DoubleSide }),
              { columns = null, spacing = null, precision = 'stored', renderer = null } = {}) {
    super(new THREE.InstancedBufferGeometry(), material);
    this.mux = mux;
    this.count = mux.instances.length;
    this.columns = columns || Math.ceil(Math.sqrt(this.count));
    this.spacing = spacing;
    this.precision = precision;
    this.renderer = renderer;
    this.version = null;
    this.vertices = 0;
    this.frustumCulled = false;   // the shader moves every vertex: the geometry's bounds say nothing
    this.uniforms = {
      mtxBasis: { value: null }, mtxNormals: { value: null },
      mtxVertices: { value: 0 }, mtxWidth: { value: TEXTURE_WIDTH },
    };
    // Per instance: its shown terms (4 frames, 4 weights; weight 0 = unused) and stream index.
    this.frames = new Float32Array(this.count * 4);
    this.weights = new Float32Array(this.count * 4);
    for (let i = 0; i < this.count; i++) this.weights[4 * i] = 1;   // source frame 0 until a first frame
    this.shownIndex = new Float64Array(this.count).fill(-1);
    // Per instance: an RGB factor on the material's colour (white = the material's own).
    this.colors = new Float32Array(this.count * 3).fill(1);
    this.ready = null;   // Promise: the first version's textures and geometry are in
    this._dirty = false;
    this._colorsDirty = false;
    this._patch(material);
    this._offs = [];
    this.setStream(mux);
  }

  /**
   * Plays another multiplexed stream of the same texture and K (e.g. reopened with other
   * instance specs): what is on screen stays until its frames arrive; a HELLO of the version on
   * the GPU uploads nothing. The old stream is not stopped here.
   */
  setStream(mux) {
    if (mux.instances.length !== this.count) {
      throw new RangeError(`MotexGpuField.setStream: ${mux.instances.length} instances, the field has ${this.count}`);
    }
    this._offs.forEach((off) => off());
    this.mux = mux;
    this._offs = [
      mux.on('hello', (hello) => { this.ready = this._onHello(hello); this.ready.catch((e) => mux.emit('error', e)); }),
      mux.on('frame', (frame) => this._onFrame(frame)),
    ];
  }

  /** Instance i's colour factor (a THREE.Color, a hex number or a CSS string). */
  setColor(i, color) {
    const c = color instanceof THREE.Color ? color : new THREE.Color(color);
    this.colors[3 * i] = c.r;
    this.colors[3 * i + 1] = c.g;
    this.colors[3 * i + 2] = c.b;
    this._colorsDirty = true;
  }

  /** The largest texture side the drawing renderer takes. */
  maxTextureSize() {
    const r = this.renderer || this._drawnBy;
    return r?.capabilities?.maxTextureSize || WEBGL2_MIN_TEXTURE_SIZE;
  }

  onBeforeRender(renderer) {
    this._drawnBy = renderer;
  }

  // The material's vertex stage forms position and normal from the basis (onBeforeCompile keeps
  // three's lighting, fog and shadows as they are).
  // One field per material: the patched program reads THIS field's uniforms (dispose() undoes it).
  _patch(material) {
    if (material.userData.motexGpuField && material.userData.motexGpuField !== this) {
      throw new TypeError('MotexGpuField: this material already draws another MotexGpuField; '
        + 'give each field its own material (material.clone()), or dispose() the other field first');
    }
    material.userData.motexGpuField = this;
    const before = material.onBeforeCompile;
    const cacheKey = material.customProgramCacheKey;
    this._unpatch = () => {
      material.onBeforeCompile = before;
      material.customProgramCacheKey = cacheKey;
      delete material.userData.motexGpuField;
      material.needsUpdate = true;
    };
    material.onBeforeCompile = (shader, renderer) => {
      before?.call(material, shader, renderer);
      Object.assign(shader.uniforms, this.uniforms);
      shader.vertexShader = shader.vertexShader
        .replace('#include <common>', `#include <common>\n${GPU_FIELD_GLSL}\nattribute vec3 mtxColor;\nvarying vec3 vMtxColor;`)
        .replace('#include <beginnormal_vertex>', 'vec3 objectNormal = normalize(mtxSum(mtxNormals, gl_VertexID) + vec3(0.0, 1e-20, 0.0));')
        .replace('#include <begin_vertex>', 'vec3 transformed = mtxSum(mtxBasis, gl_VertexID) + mtxOffset;\nvMtxColor = mtxColor;');
      shader.fragmentShader = shader.fragmentShader
        .replace('#include <common>', '#include <common>\nvarying vec3 vMtxColor;')
        .replace('#include <color_fragment>', '#include <color_fragment>\ndiffuseColor.rgb *= vMtxColor;');
    };
    material.customProgramCacheKey = () => 'motex-gpu-field';
    material.needsUpdate = true;
  }

  async _onHello(hello) {
    if (hello.version === this.version) return;
    if ((hello.encoding || 'draco') !== 'weights') throw new Error('MotexGpuField: the stream must use encoding=weights');
    const client = this.mux.client;
    const [topology, basis] = await Promise.all([
      client.topology(hello.texture, hello.version),
      client.basis(hello.basis, { precision: this.precision }),
    ]);
    const V = topology.vertexCount;
    const maxSize = this.maxTextureSize();
    const rows = Math.ceil((basis.frames.length * V) / TEXTURE_WIDTH);
    if (rows > maxSize || TEXTURE_WIDTH > maxSize) {
      throw new RangeError(`MotexGpuField: the basis of "${hello.texture}" (${basis.frames.length} frames × ${V} vertices) `
        + `needs a ${TEXTURE_WIDTH}×${rows} float texture; this renderer's maxTextureSize is ${maxSize}`);
    }
    this.uniforms.mtxBasis.value?.dispose();
    this.uniforms.mtxNormals.value?.dispose();
    this.uniforms.mtxBasis.value = frameTexture(basis.frames, V);
    this.uniforms.mtxNormals.value = frameTexture(basisNormals(basis.frames, topology.index), V);
    this.uniforms.mtxVertices.value = V;
    this.vertices = V;
    this.version = hello.version;
    this.basis = basis;
    if (this.spacing === null) {
      const size = new THREE.Box3().setFromArray(topology.positions).getSize(new THREE.Vector3());
      this.spacing = 1.25 * Math.max(size.x, size.y, size.z);
    }
    this._build(topology);
  }

  _build(topology) {
    const g = new THREE.InstancedBufferGeometry();
    g.setIndex(new THREE.BufferAttribute(topology.index, 1));
    g.setAttribute('position', new THREE.BufferAttribute(topology.positions, 3));   // bounds, raycasts
    const offsets = new Float32Array(this.count * 3);
    for (let i = 0; i < this.count; i++) [offsets[3 * i], offsets[3 * i + 2]] = this.offset(i);
    const frames = new THREE.InstancedBufferAttribute(this.frames, 4);
    const weights = new THREE.InstancedBufferAttribute(this.weights, 4);
    frames.setUsage(THREE.DynamicDrawUsage);
    weights.setUsage(THREE.DynamicDrawUsage);
    g.setAttribute('mtxFrames', frames);
    g.setAttribute('mtxWeights', weights);
    g.setAttribute('mtxOffset', new THREE.InstancedBufferAttribute(offsets, 3));
    g.setAttribute('mtxColor', new THREE.InstancedBufferAttribute(this.colors, 3));
    g.instanceCount = this.count;
    const old = this.geometry;
    this.geometry = g;
    old.dispose();
    this._dirty = true;
  }

  /** Instance i's grid offset [x, z]. */
  offset(i) {
    return [(i % this.columns) * this.spacing, Math.floor(i / this.columns) * this.spacing];
  }

  _onFrame(frame) {
    if (!frame.terms || frame.version !== this.version) return;   // another version's: wait for its basis
    const i = frame.instance;
    for (let k = 0; k < 4; k++) {
      const t = frame.terms[k];
      this.frames[4 * i + k] = t ? t.frame : 0;
      this.weights[4 * i + k] = t ? t.weight : 0;
    }
    this.shownIndex[i] = frame.index;
    this._dirty = true;
  }

  /** Instance i's shown terms [{frame, weight}] (weight 0 slots left out). */
  terms(i) {
    const out = [];
    for (let k = 0; k < 4; k++) if (this.weights[4 * i + k] !== 0) out.push({ frame: this.frames[4 * i + k], weight: this.weights[4 * i + k] });
    return out;
  }

  /** Uploads the terms that arrived since the last call (call once per rendered frame). */
  update() {
    if (this._colorsDirty && this.version) {
      this._colorsDirty = false;
      this.geometry.getAttribute('mtxColor').needsUpdate = true;
      this._dirty = true;
    }
    if (!this._dirty || !this.version) return false;
    this._dirty = false;
    this.geometry.getAttribute('mtxFrames').needsUpdate = true;
    this.geometry.getAttribute('mtxWeights').needsUpdate = true;
    return true;
  }

  /**
   * The positions the vertex shader forms for `instances` (without the grid offset), read back
   * from the GPU: the same GLSL, one point per (vertex, instance) into a float render target.
   * Returns one Float32Array (xyz per vertex) per instance asked.
   */
  readPositions(renderer, instances) {
    this.update();
    const V = this.vertices;
    const rows = instances.length;
    const target = new THREE.WebGLRenderTarget(V, rows, { type: THREE.FloatType, format: THREE.RGBAFormat,
      minFilter: THREE.NearestFilter, magFilter: THREE.NearestFilter, depthBuffer: false });
    const g = new THREE.InstancedBufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(V * 3), 3));
    const pick = (src, n) => {
      const out = new Float32Array(rows * n);
      instances.forEach((i, r) => out.set(src.subarray(n * i, n * i + n), n * r));
      return new THREE.InstancedBufferAttribute(out, n);
    };
    g.setAttribute('mtxFrames', pick(this.frames, 4));
    g.setAttribute('mtxWeights', pick(this.weights, 4));
    g.setAttribute('mtxOffset', new THREE.InstancedBufferAttribute(new Float32Array(rows * 3), 3));
    g.setAttribute('mtxRow', new THREE.InstancedBufferAttribute(Float32Array.from(instances.map((_, r) => r)), 1));
    g.instanceCount = rows;
    const material = new THREE.ShaderMaterial({
      uniforms: { ...this.uniforms, mtxRows: { value: rows } },
      vertexShader: `${GPU_FIELD_GLSL}
        attribute float mtxRow;
        uniform float mtxRows;
        out vec3 vPosition;
        void main() {
          vPosition = mtxSum(mtxBasis, gl_VertexID);
          vec2 pixel = (vec2(float(gl_VertexID), mtxRow) + 0.5) / vec2(float(mtxVertices), mtxRows);
          gl_Position = vec4(pixel * 2.0 - 1.0, 0.0, 1.0);
          gl_PointSize = 1.0;
        }`,
      fragmentShader: 'in vec3 vPosition; void main() { gl_FragColor = vec4(vPosition, 1.0); }',
      blending: THREE.NoBlending, depthTest: false, depthWrite: false,
    });
    const points = new THREE.Points(g, material);
    points.frustumCulled = false;
    const scene = new THREE.Scene().add(points);
    const camera = new THREE.OrthographicCamera();
    const before = renderer.getRenderTarget();
    renderer.setRenderTarget(target);
    renderer.setClearColor(0x000000, 0);
    renderer.clear();
    renderer.render(scene, camera);
    const pixels = new Float32Array(V * rows * 4);
    renderer.readRenderTargetPixels(target, 0, 0, V, rows, pixels);
    renderer.setRenderTarget(before);
    g.dispose();
    material.dispose();
    target.dispose();
    return instances.map((_, r) => {
      const out = new Float32Array(V * 3);
      for (let v = 0; v < V; v++) for (let c = 0; c < 3; c++) out[3 * v + c] = pixels[4 * (r * V + v) + c];
      return out;
    });
  }

  /** Stops the stream, frees the textures and geometry, and gives the material back unpatched. */
  dispose() {
    this._offs.forEach((off) => off());
    this.mux.stop();
    this._unpatch?.();
    this._unpatch = null;
    this.uniforms.mtxBasis.value?.dispose();
    this.uniforms.mtxNormals.value?.dispose();
    this.geometry.dispose();
  }
}
