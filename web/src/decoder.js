// Draco decoding: one shared DRACOLoader decodes the topology mesh (index + frame-0 positions)
// once per texture version and every streamed FRAME (a Draco point cloud in topology vertex
// order) in its worker pool.

import * as THREE from 'three';
import { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { api, request } from './api.js';

const DECODER_PATH = new URL('./vendor/three/examples/jsm/libs/draco/', import.meta.url).href;

const FRAME_TASK = {
  attributeIDs: { position: 'POSITION' },
  attributeTypes: { position: 'Float32Array' },
  useUniqueIDs: false,
  vertexColorSpace: THREE.LinearSRGBColorSpace,
};
const TOPOLOGY_TASK = FRAME_TASK;   // the index comes along for a mesh

/** Returns {decodeFrame, getTopology, stats, workers}; starts the workers. */
export function createDecoder(workerLimit) {
  const draco = new DRACOLoader().setDecoderPath(DECODER_PATH).setWorkerLimit(workerLimit);
  draco.preload();

  const decodeStats = { decodes: 0, totalMs: 0 };
  async function decodeFrame(buffer) {
    const t0 = performance.now();
    const geometry = await draco.decodeGeometry(buffer, FRAME_TASK);
    decodeStats.decodes++;
    decodeStats.totalMs += performance.now() - t0;
    const position = geometry.getAttribute('position');
    if (!position) throw new Error('frame has no POSITION attribute');
    return position.array;
  }

  const topologies = new Map();   // `${texture}@${version}` -> Promise<Topology>
  function getTopology(textureId, version) {
    const key = `${textureId}@${version}`;
    if (!topologies.has(key)) {
      const pending = (async () => {
        const response = await request(api.topologyUrl(textureId), { what: `topology of "${textureId}"` });
        const buffer = await response.arrayBuffer();
        const geometry = await draco.decodeGeometry(buffer, TOPOLOGY_TASK);
        if (!geometry.index) throw new Error('topology is not a mesh (no faces)');
        const position = geometry.getAttribute('position');
        geometry.computeBoundingBox();
        geometry.computeBoundingSphere();
        return {
          textureId, version,
          index: geometry.index,
          positions: position.array,
          vertexCount: position.count,
          faces: geometry.index.count / 3,
          boundingBox: geometry.boundingBox,
          boundingSphere: geometry.boundingSphere,
        };
      })();
      pending.catch(() => topologies.delete(key));
      topologies.set(key, pending);
    }
    return topologies.get(key);
  }

  return { decodeFrame, getTopology, stats: decodeStats, workers: workerLimit };
}
