// motex-client/three: TypeScript declarations (src/three.js).
import type { BufferGeometry, Material, Mesh } from 'three';
import type { MotexStream, Topology } from './index.js';

export interface AttachOptions {
  /** Recompute vertex normals per frame (default true). */
  normals?: boolean;
  /** Called when a new geometry was made (first HELLO, or a new texture version). */
  onGeometry?: (geometry: BufferGeometry, topology: Topology) => void;
}

/** Keeps mesh.geometry showing the stream's latest frame; returns a function that detaches it. */
export function attachStream(mesh: Mesh, stream: MotexStream, options?: AttachOptions): () => void;

/** A Mesh playing a stream; dispose() stops the stream and frees the geometry. */
export class MotexMesh extends Mesh {
  constructor(stream: MotexStream, material?: Material, options?: AttachOptions);
  readonly stream: MotexStream;
  detach(): void;
  dispose(): void;
}
