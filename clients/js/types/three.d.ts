// motex-client/three: TypeScript declarations (src/three.js).
import type { BufferGeometry, Color, Material, Mesh, WebGLRenderer } from 'three';
import type { Basis, BasisPrecision, MotexMuxStream, MotexStream, Term, Topology } from './index.js';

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

export interface GpuFieldOptions {
  /** Instances per row (default ceil(sqrt(K))). */
  columns?: number | null;
  /** Distance between instances (default 1.25 × the topology's largest extent). */
  spacing?: number | null;
  /** Basis precision (default 'stored'). */
  precision?: BasisPrecision;
  /**
   * The renderer that will draw the field: its capabilities.maxTextureSize bounds the basis
   * textures (a basis that does not fit rejects `ready` with a RangeError). Without it: the
   * renderer that drew the field last, else 2048 (WebGL 2's guaranteed minimum).
   */
  renderer?: { capabilities: { maxTextureSize: number } } | WebGLRenderer | null;
}

/** The GLSL the field's vertex stage and readPositions share (mtxSum over the basis textures). */
export const GPU_FIELD_GLSL: string;

/**
 * The K instances of a multiplexed encoding=weights stream in one instanced draw call: the basis
 * as float textures (once per version), each instance's terms as instanced attributes, positions
 * and normals formed by the vertex shader. Call update() once per rendered frame.
 */
export class MotexGpuField extends Mesh {
  constructor(mux: MotexMuxStream, material?: Material, options?: GpuFieldOptions);
  readonly mux: MotexMuxStream;
  renderer: { capabilities: { maxTextureSize: number } } | WebGLRenderer | null;
  /** K. */
  readonly count: number;
  columns: number;
  spacing: number | null;
  /** Texture version on the GPU (null until the first HELLO's basis is in). */
  version: string | null;
  vertices: number;
  basis?: Basis;
  /** Resolves when the current version's textures and geometry are built (null before a HELLO). */
  ready: Promise<void> | null;
  /** Per instance, the stream index of the frame it shows (-1: none yet). */
  shownIndex: Float64Array;
  offset(i: number): [number, number];
  /** Per instance, an RGB factor on the material's colour (1, 1, 1 = unchanged). */
  colors: Float32Array;
  /** Sets instance i's colour factor (uploaded by the next update()). */
  setColor(i: number, color: Color | number | string): void;
  /** Plays another multiplexed stream with the same K (the old one is not stopped); same version: nothing re-uploaded. */
  setStream(mux: MotexMuxStream): void;
  /** The largest texture side the drawing renderer takes (2048 when unknown). */
  maxTextureSize(): number;
  /** Instance i's shown terms. */
  terms(i: number): Term[];
  /** Uploads the terms received since the last call; true when something changed. */
  update(): boolean;
  /** What the vertex shader forms for these instances (no grid offset), read back from a float render target. */
  readPositions(renderer: WebGLRenderer, instances: number[]): Float32Array[];
  dispose(): void;
}
