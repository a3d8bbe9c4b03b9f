// motex-client: TypeScript declarations of the protocol core (src/index.js).

/** HELLO (proto/STREAM.md): the first message of every stream. Unknown fields may appear. */
export interface Hello {
  type: 'hello';
  proto: number;
  texture: string;
  /** Texture version (32 hex): a cursor is valid only for it. */
  version: string;
  frames: number;
  vertices: number;
  texture_fps: number;
  fps: number;
  /** Live streams asked for batch=K above 1: frames come K to a write. */
  batch?: number;
  /** Decimal 64-bit seed (drawn by motexd when the request had none). */
  seed: string;
  start_index: number;
  encoding?: Encoding;
  session?: string;
  count?: number;
  grid?: { origin: [number, number, number]; step: number; max_error: number };
  basis?: BasisRef;
  [field: string]: unknown;
}

export type Encoding = 'draco' | 'delta' | 'weights';
export type BasisPrecision = 'stored' | 'exact';

/** HELLO `basis`: where the source frames of a weights stream are. */
export interface BasisRef {
  url: string;
  version: string;
  frames: number;
}

/** END payload. */
export interface End {
  type?: 'end';
  reason: 'complete' | 'shutdown' | 'texture_removed' | 'session_closed' | 'limit' | string;
  cursor?: string;
  next_index?: number;
  [field: string]: unknown;
}

export interface Cursor {
  /** Stream index of the frame that follows (null: not known, e.g. a cursor given by the caller). */
  nextIndex: number | null;
  cursor: string;
}

/** One frame term of encoding=weights. */
export interface Term {
  frame: number;
  weight: number;
}

/** A decoded frame, as the 'frame' event hands it. */
export interface Frame {
  /** Position in the endless stream: +1 per frame, never repeats or skips. */
  index: number;
  /** The source frame shown, or NO_FRAME for a synthesized one. */
  sourceFrame: number;
  /** FrameFlags bits. */
  flags: number;
  transitionFrom: number;
  transitionLanding: number;
  step: number;
  steps: number;
  /** Texture version the frame belongs to. */
  version: string;
  /** Message bytes on the wire. */
  bytes: number;
  /** encoding=weights: the terms (positions = Σ weight × basis frame); else null. */
  terms: Term[] | null;
  /** The payload after the 28-byte FRAME header (Draco bytes, or the weights terms). */
  data: Uint8Array;
  /** xyz per vertex in topology vertex order; null with `positions: false`. */
  positions: Float32Array | null;
}

export interface TextureSummary {
  id: string;
  version: string;
  frames: number;
  vertices: number;
  fps: number;
  transitions: number;
  encodings: Encoding[];
  bytes: number;
}

export interface TextureDetail extends TextureSummary {
  topology: string;
  heatmap: string;
  /** Versioned basis URL (encoding=weights). */
  basis: string;
  playable_frames: number;
  transition_count: number;
  [field: string]: unknown;
}

export interface Topology {
  textureId: string;
  version: string | null;
  /** Triangle indices (3 per face). */
  index: Uint32Array;
  /** Positions of the topology mesh (source frame 0). */
  positions: Float32Array;
  vertexCount: number;
  faceCount: number;
}

export interface Basis {
  version: string;
  precision: BasisPrecision;
  /** One Float32Array of xyz per source frame. */
  frames: Float32Array[];
}

export interface SessionInfo {
  session: string;
  texture: string;
  version: string;
  seed: string;
  /** Stream index of the session's next frame. */
  index: number;
  cursor: string;
  streaming: boolean;
}

/** A Draco decoder as resolveDracoDecoder() returns it. */
export interface DracoDecoder {
  /** A FRAME's point cloud: xyz floats, or with int32 the exact grid integers (encoding=delta). */
  decodePositions(bytes: Uint8Array, int32?: false): Float32Array;
  decodePositions(bytes: Uint8Array, int32: true): Int32Array;
  decodeMesh(bytes: Uint8Array): { positions: Float32Array; index: Uint32Array; vertexCount: number; faceCount: number };
}

/** An emscripten Draco decoder module (npm draco3d createDecoderModule(), three's DracoDecoderModule()). */
export type DracoModule = object;

export interface ClientOptions {
  /** motexd's address, e.g. "http://127.0.0.1:8080"; "" for the page's own origin. */
  baseUrl?: string;
  /** Bearer token for writes (deleteTexture). */
  token?: string | null;
  /** A Draco decoder module, a wrapped DracoDecoder, or a Promise of either; default: npm draco3d. */
  draco?: DracoModule | DracoDecoder | Promise<DracoModule | DracoDecoder> | null;
  /** fetch implementation; default globalThis.fetch. */
  fetch?: typeof fetch | null;
}

export interface RequestOptions {
  method?: string;
  json?: unknown;
  signal?: AbortSignal;
  auth?: boolean;
  what?: string;
}

export interface StreamOptions {
  /** A texture id (texture streams) ... */
  texture?: string;
  /** ... or a session (createSession's answer, or its id): its stream, with transitions. */
  session?: SessionInfo | string;
  encoding?: Encoding;
  /** Decimal string or number; none: motexd draws one (kept for reconnects). */
  seed?: string | number | null;
  /** Start at this cursor. */
  cursor?: string | null;
  /** Live stream (default) or, with n, a finite frames?n=N body. */
  live?: boolean;
  n?: number;
  /** Live rate; default the texture's. */
  fps?: number | null;
  /** Live: frames per write, 1..8 (motexd `batch`; fewer sends per stream). 'frame' events still come at fps. */
  batch?: number;
  /** Resume after a cut, END shutdown or limit (default true). */
  reconnect?: boolean;
  backoffMs?: number;
  maxBackoffMs?: number;
  /** Live: a connection silent this long is dropped and resumed (default 10000; 0: never). */
  stallMs?: number;
  /** Live: how often to look for a replaced texture (default 5000; 0: never). */
  versionPollMs?: number;
  /** On a replaced texture, restart on the new version with the same seed (default true). */
  followVersion?: boolean;
  /** Basis of weights streams (default 'stored'). */
  basisPrecision?: BasisPrecision;
  /** Compute positions (default true); false leaves frames with terms / data only. */
  positions?: boolean;
}

export interface StreamEvents {
  hello: Hello;
  frame: Frame;
  cursor: Cursor;
  /** The stream is over (finite: complete; session_closed; texture_removed). */
  end: End;
  /** About to reconnect from `cursor` (frames up to lastIndex are dropped when replayed). */
  reconnect: { delayMs: number; cursor: Cursor | null; lastIndex: number };
  /** The texture was removed from motexd's library; the stream is over. */
  texture_removed: { texture: string; version: string | null };
  /** The texture was replaced (a new version); following: the stream restarts on it. */
  version: { texture: string; previous: string | null; version: string; following: boolean };
  /** A session stream (re)created its session (resuming in a new one from the cursor). */
  session: SessionInfo;
  /** A failure; the stream retries transient ones (network, 5xx) and ends on the others. */
  error: MotexError | StreamFormatError | Error;
  /** run() is over. */
  close: { lastIndex: number; cursor: Cursor | null };
}

export class Emitter<Events> {
  on<K extends keyof Events>(type: K, fn: (detail: Events[K]) => void): () => void;
  off<K extends keyof Events>(type: K, fn: (detail: Events[K]) => void): void;
  once<K extends keyof Events>(type: K): Promise<Events[K]>;
  emit<K extends keyof Events>(type: K, detail: Events[K]): boolean;
}

export class MotexStream extends Emitter<StreamEvents> {
  constructor(client: MotexClient, options: StreamOptions);
  readonly client: MotexClient;
  readonly options: Required<Pick<StreamOptions, 'encoding' | 'reconnect'>> & StreamOptions;
  textureId: string | null;
  sessionId: string | null;
  seed: string | null;
  cursor: Cursor | null;
  hello: Hello | null;
  version: string | null;
  lastIndex: number;
  received: number;
  running: boolean;
  stats: { bytes: number; frames: number; connects: number; reconnects: number; errors: number };
  /** Starts in the background (errors arrive as 'error' events). */
  start(): this;
  /** Resolves with the final END (or a texture_removed one), null after stop(); rejects on a fatal error. */
  run(): Promise<End | null>;
  stop(): void;
  /** On-demand transition to source frame `to` (session streams). */
  transition(to: number): Promise<SessionInfo & { [field: string]: unknown }>;
}

/** One instance of a multiplexed stream, as asked for (proto/STREAM.md "Multiplexed streams"). */
export type MuxInstanceSpec =
  | { seed: string | number }
  | { cursor: string }
  | { session: string }
  | Record<string, never>;

export interface MuxStreamOptions {
  texture: string;
  /** K (GET form: instance i plays `seed` + i, or a drawn seed each) or one spec per instance (POST form). */
  instances: number | MuxInstanceSpec[];
  /** With `instances: K`: instance 0's seed. */
  seed?: string | number | null;
  /** Default 'weights'. */
  encoding?: Encoding;
  fps?: number | null;
  /** Frames per write, 1..8 (motexd `batch`: K ticks of every instance in one write). 'frame' events still come at fps. */
  batch?: number;
  /** Resume after a cut, END shutdown or limit with every live instance's cursor (default true). */
  reconnect?: boolean;
  backoffMs?: number;
  maxBackoffMs?: number;
  /** A connection silent this long is dropped and resumed (default 10000; 0: never). */
  stallMs?: number;
  basisPrecision?: BasisPrecision;
  /** Decode positions per instance on the CPU (default false: frames carry terms / data, for GPU playback). */
  positions?: boolean;
  /** While connected, how often to look for a replaced texture (default 5000 ms; 0: never; a reconnect sees it too). */
  versionPollMs?: number;
  /** On a replaced texture, restart every instance on the new version from its seed (default true); session instances get new sessions ('session' event). */
  followVersion?: boolean;
}

/** A multiplexed HELLO: a single stream's, plus each instance's seed and start. */
export interface MuxHello extends Hello {
  mux?: true;
  instances?: { instance: number; seed: string; start_index: number; cursor: string; [field: string]: unknown }[];
}

export interface MuxInstance {
  /** Our instance number (stable across reconnects; the wire number may differ after some ended). */
  readonly instance: number;
  spec: MuxInstanceSpec | null;
  seed: string | null;
  /** Session id of a session instance (a new one after a resume). */
  session: string | null;
  cursor: Cursor | null;
  lastIndex: number;
  received: number;
  /** Its END once it is over. */
  ended: End | null;
}

export interface MuxStreamEvents {
  hello: MuxHello;
  frame: Frame & { instance: number };
  cursor: Cursor & { instance: number };
  /** One instance is over (session_closed, texture_removed, ...). */
  end: End & { instance: number };
  reconnect: { delayMs: number; instances: number };
  /** A session instance was resumed in a new session made from its cursor. */
  session: SessionInfo & { instance: number };
  /** The texture was replaced: every instance restarts from its seed. */
  version: { texture: string; previous: string | null; version: string; following?: boolean };
  error: MotexError | StreamFormatError | Error;
  close: { instances: { lastIndex: number; cursor: Cursor | null }[] };
}

export class MotexMuxStream extends Emitter<MuxStreamEvents> {
  constructor(client: MotexClient, options: MuxStreamOptions);
  readonly client: MotexClient;
  readonly options: MuxStreamOptions;
  textureId: string;
  hello: MuxHello | null;
  version: string | null;
  basis: Basis | null;
  running: boolean;
  readonly instances: MuxInstance[];
  /** The instances still playing. */
  readonly live: MuxInstance[];
  stats: { bytes: number; frames: number; connects: number; reconnects: number; errors: number };
  start(): this;
  /** Resolves with every instance's END once all are over, null after stop(); rejects on a fatal error. */
  run(): Promise<(End | null)[] | null>;
  stop(): void;
  /** On-demand transition of a session instance. */
  transition(instance: number, to: number): Promise<SessionInfo & { [field: string]: unknown }>;
}

export class MotexClient {
  constructor(options?: ClientOptions);
  readonly baseUrl: string;
  token: string | null;
  url(path: string): string;
  draco(): Promise<DracoDecoder>;
  request(path: string, options?: RequestOptions): Promise<Response>;
  textures(): Promise<TextureSummary[]>;
  texture(id: string): Promise<TextureDetail>;
  topology(id: string, version?: string | null): Promise<Topology>;
  basis(ref: BasisRef | string, options?: { precision?: BasisPrecision }): Promise<Basis>;
  deleteTexture(id: string): Promise<{ [field: string]: unknown }>;
  createSession(options: { texture: string; seed?: string | number | null; cursor?: string | null; signal?: AbortSignal }): Promise<SessionInfo>;
  session(id: string): Promise<SessionInfo>;
  transition(sessionId: string, to: number): Promise<SessionInfo & { [field: string]: unknown }>;
  deleteSession(id: string): Promise<{ deleted: string }>;
  stream(options: StreamOptions): MotexStream;
  /** K live sequences of one texture over one connection. */
  muxStream(options: MuxStreamOptions): MotexMuxStream;
  frames(options: Omit<StreamOptions, 'live' | 'reconnect'> & { n: number }): Promise<{
    hello: Hello; frames: Frame[]; cursor: string | undefined; nextIndex: number | undefined;
  }>;
}

export class MotexError extends Error {
  constructor(status: number, code: string, message: string, parameter?: string | null);
  /** HTTP status; 0: no answer (network); 502: an ERROR message inside a stream. */
  status: number;
  code: string;
  parameter: string | null;
  readonly isNetwork: boolean;
}

export class StreamFormatError extends Error {}

export function errorOf(response: Response, what: string): Promise<MotexError>;

export class FrameReconstructor {
  constructor(draco: DracoDecoder | null);
  draco: DracoDecoder | null;
  reset(): void;
  positions(frame: RawFrame, hello: Hello, basis: Basis | null): Float32Array;
}
export function weigh(terms: Term[], basis: Basis): Float32Array;

export function createDracoDecoder(module: DracoModule): DracoDecoder;
export function resolveDracoDecoder(given?: ClientOptions['draco']): Promise<DracoDecoder>;

export const MessageType: Readonly<{ HELLO: 1; FRAME: 2; CURSOR: 3; END: 4; ERROR: 5 }>;
export const FrameFlags: Readonly<{
  TRANSITION_START: number; SYNTHESIZED: number; ON_DEMAND: number; GRID_KEY: number; GRID_DELTA: number; WEIGHTS: number;
}>;
export const NO_FRAME: 0xffffffff;
export const STREAM_VERSION: 1;
export const FRAME_HEADER_BYTES: 28;
export const MAX_PAYLOAD: number;

/** A FRAME message as the parser returns it (before decoding). */
export interface RawFrame {
  type: 'frame';
  index: number; sourceFrame: number; flags: number; transitionFrom: number; transitionLanding: number;
  step: number; steps: number; data: Uint8Array; bytes: number;
}
/** Every parsed message carries `instance`: the header's u16 at offset 6 (multiplexed streams; else 0). */
export type Message = (
  | Hello
  | RawFrame
  | { type: 'cursor'; nextIndex: number; cursor: string }
  | (End & { type: 'end' })
  | { type: 'error'; error: { code: string; message: string; parameter?: string } }
) & { instance: number };

export class StreamParser {
  readonly buffered: number;
  push(chunk: Uint8Array): Message[];
}
export function decodeMessage(type: number, payload: Uint8Array, instance?: number): Message | null;
export function parseWeights(payload: Uint8Array): Term[];
export function readStream(response: Response, handlers: {
  onMessage: (msg: Message) => boolean | void | Promise<boolean | void>;
  onBytes?: (n: number) => void;
}): Promise<void>;
