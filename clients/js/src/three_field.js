// MotexField: many streams in ONE three.js Mesh (one draw call): the instances' topologies
// concatenated into one geometry, each frame copied into its instance's range at its grid
// place. The CPU still decodes every stream (GPU playback from the basis is another path).

import * as THREE from 'three';

export class MotexField extends THREE.Mesh {
  /**
   * streams: MotexStream[] (not started). options: columns (default ceil(sqrt(K))), spacing
   * (default 1.25 × the first topology's largest extent), normals (recompute per frame, default true).
   */
  constructor(streams, material = new THREE.MeshStandardMaterial({ color: 0x8899aa, side: THREE.DoubleSide }),
              { columns = Math.ceil(Math.sqrt(streams.length)), spacing = null, normals = true } = {}) {
    super(new THREE.BufferGeometry(), material);
    this.streams = streams;
    this.columns = columns;
    this.spacing = spacing;
    this.normals = normals;
    this.topologies = new Array(streams.length).fill(null);   // per instance, its version's
    this.ranges = null;   // per instance {start, count} in vertices, for the current geometry
    this._dirty = false;
    this._offs = streams.map((stream, i) => [
      stream.on('hello', (hello) => this._onHello(i, hello)),
      stream.on('frame', (frame) => this._onFrame(i, frame)),
    ]);
  }

  async _onHello(i, hello) {
    if (this.topologies[i]?.version === hello.version) return;
    const topology = await this.streams[i].client.topology(hello.texture, hello.version);
    this.topologies[i] = topology;
    if (this.topologies.every(Boolean)) this._rebuild();
  }

  // One geometry for every instance's topology, instance i's vertices at ranges[i].
  _rebuild() {
    const tops = this.topologies;
    if (this.spacing === null) {
      const p = tops[0].positions;
      const box = new THREE.Box3().setFromArray(p);
      const size = box.getSize(new THREE.Vector3());
      this.spacing = 1.25 * Math.max(size.x, size.y, size.z);
    }
    const vertices = tops.reduce((a, t) => a + t.vertexCount, 0);
    const indices = tops.reduce((a, t) => a + t.index.length, 0);
    const position = new Float32Array(vertices * 3);
    const index = new Uint32Array(indices);
    this.ranges = [];
    let v = 0, k = 0;
    tops.forEach((t, i) => {
      this.ranges.push({ start: v, count: t.vertexCount });
      for (let j = 0; j < t.index.length; j++) index[k + j] = t.index[j] + v;
      this._place(i, t.positions, position, v);
      v += t.vertexCount;
      k += t.index.length;
    });
    const geometry = new THREE.BufferGeometry();
    geometry.setIndex(new THREE.BufferAttribute(index, 1));
    const attribute = new THREE.BufferAttribute(position, 3);
    attribute.setUsage(THREE.DynamicDrawUsage);
    geometry.setAttribute('position', attribute);
    geometry.computeVertexNormals();
    geometry.computeBoundingSphere();
    const old = this.geometry;
    this.geometry = geometry;
    old.dispose();
  }

  /** Instance i's grid offset (x, z). */
  offset(i) {
    return [(i % this.columns) * this.spacing, Math.floor(i / this.columns) * this.spacing];
  }

  _place(i, src, dst, startVertex) {
    const [ox, oz] = this.offset(i);
    const base = startVertex * 3;
    for (let j = 0; j < src.length; j += 3) {
      dst[base + j] = src[j] + ox;
      dst[base + j + 1] = src[j + 1];
      dst[base + j + 2] = src[j + 2] + oz;
    }
  }

  _onFrame(i, frame) {
    const range = this.ranges?.[i];
    if (!range || !frame.positions || frame.positions.length !== range.count * 3) return;   // topology not ready
    if (frame.version !== this.topologies[i].version) return;
    const attribute = this.geometry.getAttribute('position');
    this._place(i, frame.positions, attribute.array, range.start);
    this._dirty = true;
  }

  /**
   * Uploads the frames that arrived since the last call (call once per rendered frame): one
   * upload and one normal pass for all instances. Returns whether anything changed.
   */
  update() {
    if (!this._dirty) return false;
    this._dirty = false;
    this.geometry.getAttribute('position').needsUpdate = true;
    if (this.normals) this.geometry.computeVertexNormals();
    this.geometry.computeBoundingSphere();
    return true;
  }

  /** Stops every stream and frees the geometry. */
  dispose() {
    for (const offs of this._offs) offs.forEach((off) => off());
    for (const s of this.streams) s.stop();
    this.geometry.dispose();
  }
}
