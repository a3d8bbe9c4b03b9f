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

export interface FieldOptions {
  /** Instances per row (default ceil(sqrt(K))). */
  columns?: number;
  /** Distance between instances (default 1.25 × the first topology's largest extent). */
  spacing?: number | null;
  /** Recompute normals in update() (default true). */
  normals?: boolean;
}

/** K streams in one Mesh (one geometry, one draw call); call update() once per rendered frame. */
export class MotexField extends Mesh {
  constructor(streams: MotexStream[], material?: Material, options?: FieldOptions);
  readonly streams: MotexStream[];
  /** Per instance, its vertex range in the geometry (null until every topology is in). */
  ranges: { start: number; count: number }[] | null;
  /** Instance i's grid offset [x, z]. */
  offset(i: number): [number, number];
  /** Uploads the frames received since the last call; true when something changed. */
  update(): boolean;
  dispose(): void;
}
