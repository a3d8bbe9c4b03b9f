// Instance methods for the mesh: the geometry built from a texture version's topology (its
// index buffer shared by every instance), frame positions written into it, normals recomputed
// once per rendered frame, and the position samples the browser test compares.
// Installed on Instance.prototype (instance.js).

import * as THREE from 'three';

const SAMPLE_POINTS = 8;          // vertices sampled per shown frame (tests/browser/viewer.test.mjs)

export const meshMethods = {
  async _loadTopology(version) {
    this.topologyPending = version;
    try {
      const topology = await this.ctx.getTopology(this.textureId, version);
      if (this.topologyPending !== version || !this.running) return;
      this._setTopology(topology);
    } catch (e) {
      this.lastError = `topology: ${e.message}`;
      this.stats.errors++;
      this.ctx.onProblem(this, this.lastError, 0);
      this._abort('stall');
    }
  },

  _setTopology(topology) {
    this.topology = topology;
    const geometry = new THREE.BufferGeometry();
    geometry.setIndex(topology.index);   // shared by every instance of this texture version
    const position = new THREE.BufferAttribute(topology.positions.slice(), 3);
    position.setUsage(THREE.DynamicDrawUsage);
    geometry.setAttribute('position', position);
    geometry.computeVertexNormals();
    geometry.getAttribute('normal').setUsage(THREE.DynamicDrawUsage);
    geometry.boundingSphere = topology.boundingSphere.clone();
    geometry.boundingSphere.radius *= 1.5;   // frames move: a generous sphere for picking
    if (this.mesh) {
      this._setGeometry(geometry);
    } else {
      this.mesh = new THREE.Mesh(geometry, this.material);
      this.mesh.frustumCulled = false;
      this.mesh.userData.instance = this;
    }
    this.playback = null;    // the mesh has its own geometry again until the basis fits it
    this.ctx.onTopology(this, topology);
    this._attachBasis();   // encoding=weights: GPU or CPU playback once the basis is in too
    this._pump();
  },

  /** Puts `geometry` on the mesh; frees the old one if it was ours, releases it if shared. */
  _setGeometry(geometry) {
    const old = this.mesh.geometry;
    if (old === geometry) return;
    this.mesh.geometry = geometry;
    this._dropGeometry(old);
  },

  _dropGeometry(geometry) {
    if (geometry === this.morphGeometry) {
      this.morphGeometry = null;
      this.ctx.basisStore.releaseGeometry(geometry);
      this.mesh.morphTargetInfluences = undefined;
      this.mesh.morphTargetDictionary = undefined;
    } else {
      geometry.dispose();
    }
  },

  _applyPositions(frame, positions, visible) {
    if (frame.index <= this.appliedIndex || !this.mesh) return;
    const attr = this.mesh.geometry.getAttribute('position');
    if (positions.length !== attr.array.length) {
      this.lastError = `frame ${frame.index} has ${positions.length / 3} vertices, topology has ${attr.count}`;
      this.stats.errors++;
      this.ctx.onProblem(this, this.lastError, 0);
      return;
    }
    this.appliedIndex = frame.index;
    this.stats.framesApplied++;
    if (!visible) return;
    attr.array.set(positions);
    attr.needsUpdate = true;
    this.normalsDirty = true;
    this._noteApplied();

    this.positionsSample = Array.from(positions.subarray(0, 6));
    const vertices = positions.length / 3;
    const spread = [];
    let checksum = 0;
    for (let k = 0; k < SAMPLE_POINTS; k++) {
      const v = Math.floor(((k + 0.5) * vertices) / SAMPLE_POINTS) * 3;
      spread.push(positions[v], positions[v + 1], positions[v + 2]);
    }
    for (let i = 0; i < positions.length; i++) checksum += positions[i] * ((i % 7) + 1);
    this.positionsSpread = spread;
    this.positionsChecksum = checksum;
    this.positionsIndex = frame.index;
    this.ctx.onApplied(this);
  },

  /** For the measured fps: one more frame on screen. */
  _noteApplied() {
    const now = performance.now();
    this.appliedTimes.push(now);
    while (this.appliedTimes.length && now - this.appliedTimes[0] > 1000) this.appliedTimes.shift();
  },

  /** Called before rendering: normals follow the positions at most once per rendered frame. */
  prepareRender() {
    if (this.normalsDirty && this.mesh) {
      this.mesh.geometry.computeVertexNormals();
      this.normalsDirty = false;
    }
  },
};
