// motex-client: the protocol core (no DOM; Node 20 and browsers). The three.js helper is
// 'motex-client/three'.
export { MotexClient, errorOf } from './client.js';
export { MotexStream } from './stream.js';
export { MotexMuxStream } from './mux.js';
export { Emitter } from './emitter.js';
export { MotexError, StreamFormatError } from './errors.js';
export { FrameReconstructor, weigh } from './positions.js';
export { createDracoDecoder, resolveDracoDecoder } from './draco.js';
export {
  MessageType, FrameFlags, NO_FRAME, STREAM_VERSION, FRAME_HEADER_BYTES, MAX_PAYLOAD,
  StreamParser, decodeMessage, parseWeights, readStream,
} from './protocol.js';
