// Instance methods for encoding=weights: each FRAME is ≤ 4 (source frame, weight) terms over the
// texture's basis (basis.js). GPU playback sets the shared morph geometry's influences on this
// instance's mesh — a few dozen bytes per frame and no vertex upload; when the basis has more
// frames than the GPU can hold as morph targets (morphCapacity), the CPU sums Σ w·basis[f] into
// the instance's own geometry instead. Installed on Instance.prototype (instance.js).

import { weigh } from 'motex-client';
import { morphCapacity } from './basis.js';

const SAMPLE_POINTS = 8;          // as instance_mesh.js: vertices sampled per shown frame

export const weightsMethods = {
  /** HELLO of a weights stream: the basis of its version (shared, fetched once). */
  async _loadBasis(hello) {
    const ref = hello.basis;
    if (!ref?.url) {
      this.lastError = 'weights HELLO without a basis';
      this.ctx.onProblem(this, this.lastError, 0);
      return;
    }
    if (this.basis?.url === ref.url) return;
    this.basisPending = ref.url;
    try {
      const basis = await this.ctx.basisStore.get(ref);
      if (this.basisPending !== ref.url || !this.running) return;
      // A new version's basis: the mesh's morph geometry is the old one's until the new
      // topology is in too, so hold the frames (_pump) rather than show them on it.
      if (this.morphGeometry && this.basis && this.basis.url !== basis.url) this.playback = null;
      this.basis = basis;
      this._attachBasis();
    } catch (e) {
      this.lastError = `basis: ${e.message}`;
      this.stats.errors++;
      this.ctx.onProblem(this, this.lastError, 0);
      this._abort('stall');   // reconnect: the next HELLO asks again
    }
  },

  /** Once topology and basis are both in: GPU (shared morph geometry) or CPU playback. */
  _attachBasis() {
    const { basis, topology, mesh } = this;
    if (!basis || !topology || !mesh || basis.version !== topology.version) return;
    if (this.playback && (this.playback === 'cpu' || this.mesh.geometry === this.morphGeometry)) return;
    const cap = morphCapacity(this.ctx.renderer, topology.vertexCount);
    const gpu = this.ctx.playback !== 'cpu' && basis.frames.length <= cap.limit;
    this.playback = gpu ? 'gpu' : 'cpu';
    this.playbackWhy = gpu ? `${basis.frames.length} morph targets (limit ${cap.limit})`
      : this.ctx.playback === 'cpu' ? 'cpu asked for' : `${basis.frames.length} frames > ${cap.limit} morph targets (${cap.by})`;
    if (gpu) {
      this._setGeometry(this.ctx.basisStore.acquireGeometry(basis, topology));
      this.morphGeometry = mesh.geometry;
      mesh.updateMorphTargets();   // this mesh's own influences, all 0
    }
    this._pump();
  },

  /** A weights FRAME shown: its terms as influences (GPU) or summed positions (CPU). */
  _applyTerms(frame, terms, visible) {
    if (frame.index <= this.appliedIndex || !this.mesh || !this.playback) return;
    if (this.playback === 'cpu') {
      this._applyPositions(frame, weigh(terms, this.basis), visible);
      this.shownTerms = terms;
      return;
    }
    this.appliedIndex = frame.index;
    this.stats.framesApplied++;
    if (!visible) return;
    const influences = this.mesh.morphTargetInfluences;
    influences.fill(0);
    for (const t of terms) {
      if (t.frame >= influences.length) {
        this.lastError = `frame ${frame.index} names source frame ${t.frame}, the basis has ${influences.length}`;
        this.stats.errors++;
        this.ctx.onProblem(this, this.lastError, 0);
        return;
      }
      influences[t.frame] = t.weight;
    }
    this.shownTerms = terms;
    this._noteApplied();
    this._sampleMorph();
    this.positionsIndex = frame.index;
    this.ctx.onApplied(this);
  },

  // The positions three.js draws for the sample vertices, from the mesh's own state as the morph
  // shader computes them (base × baseInfluence + Σ influence × target; baseInfluence is 1 for
  // relative targets, WebGLMorphtargets.js): what the browser test compares.
  _sampleMorph() {
    const g = this.mesh.geometry;
    const base = g.getAttribute('position').array;
    const targets = g.morphAttributes.position;
    const influences = this.mesh.morphTargetInfluences;
    const baseInfluence = g.morphTargetsRelative ? 1 : 1 - influences.reduce((s, w) => s + w, 0);
    const vertices = base.length / 3;
    const spread = [];
    for (let k = 0; k < SAMPLE_POINTS; k++) {
      const v = Math.floor(((k + 0.5) * vertices) / SAMPLE_POINTS) * 3;
      for (let c = 0; c < 3; c++) {
        let p = base[v + c] * baseInfluence;
        influences.forEach((w, f) => { if (w !== 0) p += w * targets[f].array[v + c]; });
        spread.push(p);
      }
    }
    this.positionsSpread = spread;
    this.positionsChecksum = spread.reduce((s, p, i) => s + p * ((i % 7) + 1), 0);
  },

  /** For the test hook: the non-zero influences on the mesh, as terms. */
  morphState() {
    if (this.playback !== 'gpu' || !this.mesh?.morphTargetInfluences) return null;
    const active = [];
    this.mesh.morphTargetInfluences.forEach((w, f) => { if (w !== 0) active.push({ frame: f, weight: w }); });
    return { targets: this.mesh.morphTargetInfluences.length, active, geometry: this.mesh.geometry.uuid };
  },
};
