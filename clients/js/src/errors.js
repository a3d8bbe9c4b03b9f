// Errors the client throws or emits. MotexError carries motexd's JSON error
// ({"error": {"code", "message", "parameter"}}) or a transport failure (status 0).

export class MotexError extends Error {
  constructor(status, code, message, parameter = null) {
    super(message);
    this.name = 'MotexError';
    this.status = status;        // HTTP status; 0: no answer (network), 502: ERROR message in a stream
    this.code = code;            // motexd's error code, or 'unreachable', 'stream_cut', ...
    this.parameter = parameter;  // the request parameter at fault, when motexd names one
  }

  get isNetwork() {
    return this.status === 0;
  }
}

/** The stream's bytes are not the motex stream format (proto/STREAM.md). */
export class StreamFormatError extends Error {
  constructor(message) {
    super(message);
    this.name = 'StreamFormatError';
  }
}
