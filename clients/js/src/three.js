// motex-client/three: a MotexStream on a three.js Mesh. The geometry's index and first positions
// come from the texture's topology (per version: a replaced texture may have another mesh);
// every frame then overwrites the position attribute. three is a peer dependency.

import * as THREE from 'three';

/**
 * Keeps `mesh.geometry` showing `stream`'s latest frame (call before stream.start()).
 * Returns a function that detaches it. options.normals: recompute vertex normals per frame
 * (default true); options.onGeometry(geometry, topology): a new geometry was made.
 */
export function attachStream(mesh, stream, { normals = true, onGeometry = () => {} } = {}) {
  let version = null;
  let ready = null;     // Promise of the geometry for `version`
  let latest = null;    // the newest frame not yet applied
  let detached = false;

  const apply = (geometry, frame) => {
    const position = geometry.getAttribute('position');
    if (frame.positions.length !== position.array.length) return;   // another version's frame
    position.array.set(frame.positions);
    position.needsUpdate = true;
    if (normals) geometry.computeVertexNormals();
    geometry.computeBoundingSphere();
  };

  const offHello = stream.on('hello', (hello) => {
    if (hello.version === version) return;
    version = hello.version;
    ready = stream.client.topology(hello.texture, hello.version).then((topology) => {
      if (detached || version !== hello.version) return null;
      const geometry = new THREE.BufferGeometry();
      geometry.setIndex(new THREE.BufferAttribute(topology.index, 1));
      const position = new THREE.BufferAttribute(Float32Array.from(topology.positions), 3);
      position.setUsage(THREE.DynamicDrawUsage);
      geometry.setAttribute('position', position);
      geometry.computeVertexNormals();
      geometry.computeBoundingBox();
      geometry.computeBoundingSphere();
      const old = mesh.geometry;
      mesh.geometry = geometry;
      old?.dispose?.();
      onGeometry(geometry, topology);
      if (latest) apply(geometry, latest);
      latest = null;
      return geometry;
    });
    ready.catch((e) => stream.emit('error', e));
  });

  const offFrame = stream.on('frame', (frame) => {
    if (!frame.positions) return;
    latest = frame;
    ready?.then((geometry) => {
      if (geometry && latest === frame) {
        apply(geometry, frame);
        latest = null;
      }
    });
  });

  return () => {
    detached = true;
    offHello();
    offFrame();
  };
}

/** A Mesh that plays `stream` (attachStream); `dispose()` stops the stream and frees the GPU side. */
export class MotexMesh extends THREE.Mesh {
  constructor(stream, material = new THREE.MeshStandardMaterial({ color: 0x8899aa, side: THREE.DoubleSide }),
              options = {}) {
    super(new THREE.BufferGeometry(), material);
    this.stream = stream;
    this.detach = attachStream(this, stream, options);
  }

  dispose() {
    this.detach();
    this.stream.stop();
    this.geometry.dispose();
  }
}

export { MotexField } from './three_field.js';
export { MotexGpuField, GPU_FIELD_GLSL } from './three_gpu_field.js';
