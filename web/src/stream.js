// The motex stream format (proto/STREAM.md) is the motex-client package's (clients/js/src/protocol.js):
// the viewer reads streams with the same parser any user of the package does.
export {
  MessageType, FrameFlags, NO_FRAME, STREAM_VERSION, MAX_PAYLOAD, FRAME_HEADER_BYTES,
  StreamParser, decodeMessage, readStream, StreamFormatError, parseWeights,
} from 'motex-client';
