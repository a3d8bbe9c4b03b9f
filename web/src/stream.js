// Parser for the motex stream format, version 1 (proto/STREAM.md).
//
// A stream is an 8-byte preamble ("MTXS", u16 version, u16 reserved) followed by messages, each an
// 8-byte header (u32 length, u16 type, u16 reserved) and `length` payload bytes. Bytes arrive from
// HTTP in arbitrary pieces: StreamParser buffers them and hands out whole messages.

export const MessageType = Object.freeze({ HELLO: 1, FRAME: 2, CURSOR: 3, END: 4, ERROR: 5 });

export const FrameFlags = Object.freeze({
  TRANSITION_START: 1 << 0,
  SYNTHESIZED: 1 << 1,
  ON_DEMAND: 1 << 2,
  GRID_KEY: 1 << 3,     // encoding=delta: int32 grid coordinates
  GRID_DELTA: 1 << 4,   // encoding=delta: change since the previous frame
});

/** source_frame / transition_* value meaning "none" (a synthesized frame, or outside transitions). */
export const NO_FRAME = 0xffffffff;

export const STREAM_VERSION = 1;
export const MAX_PAYLOAD = 64 * 1024 * 1024;
export const FRAME_HEADER_BYTES = 28;

const PREAMBLE_BYTES = 8;
const MESSAGE_HEADER_BYTES = 8;
const utf8 = new TextDecoder('utf-8');

export class StreamFormatError extends Error {
  constructor(message) {
    super(message);
    this.name = 'StreamFormatError';
  }
}

function u64(view, offset) {
  // Stream indices stay far below 2^53 in practice; Number keeps the client simple.
  return Number(view.getBigUint64(offset, true));
}

function parseJson(bytes, what) {
  try {
    return JSON.parse(utf8.decode(bytes));
  } catch (e) {
    throw new StreamFormatError(`${what}: invalid JSON payload (${e.message})`);
  }
}

/**
 * Decodes one message payload. `payload` is a Uint8Array that the caller owns (a copy), so the
 * Draco part of a FRAME can be handed to a worker as a transferable ArrayBuffer.
 * Returns null for unknown message types (they must be skipped).
 */
export function decodeMessage(type, payload) {
  const view = new DataView(payload.buffer, payload.byteOffset, payload.byteLength);
  switch (type) {
    case MessageType.HELLO:
      return { type: 'hello', ...parseJson(payload, 'HELLO') };
    case MessageType.FRAME: {
      if (payload.byteLength < FRAME_HEADER_BYTES) {
        throw new StreamFormatError(`FRAME: payload of ${payload.byteLength} bytes is shorter than its header`);
      }
      const draco = payload.buffer.slice(payload.byteOffset + FRAME_HEADER_BYTES,
                                         payload.byteOffset + payload.byteLength);
      return {
        type: 'frame',
        index: u64(view, 0),
        sourceFrame: view.getUint32(8, true),
        flags: view.getUint32(12, true),
        transitionFrom: view.getUint32(16, true),
        transitionLanding: view.getUint32(20, true),
        step: view.getUint16(24, true),
        steps: view.getUint16(26, true),
        draco,
        bytes: payload.byteLength + MESSAGE_HEADER_BYTES,
      };
    }
    case MessageType.CURSOR: {
      if (payload.byteLength < 8) throw new StreamFormatError('CURSOR: payload shorter than 8 bytes');
      return {
        type: 'cursor',
        nextIndex: u64(view, 0),
        cursor: utf8.decode(payload.subarray(8)),
      };
    }
    case MessageType.END:
      return { type: 'end', ...parseJson(payload, 'END') };
    case MessageType.ERROR: {
      const body = parseJson(payload, 'ERROR');
      return { type: 'error', error: body.error || { code: 'unknown', message: JSON.stringify(body) } };
    }
    default:
      return null;
  }
}

/** Incremental parser: push() byte pieces, get back the whole messages they complete. */
export class StreamParser {
  constructor() {
    this.buf = new Uint8Array(64 * 1024);
    this.start = 0;          // first unread byte
    this.end = 0;            // one past the last buffered byte
    this.sawPreamble = false;
    this.version = 0;
    this.bytesIn = 0;
  }

  get buffered() {
    return this.end - this.start;
  }

  _append(chunk) {
    const need = this.buffered + chunk.byteLength;
    if (this.end + chunk.byteLength > this.buf.byteLength) {
      if (need <= this.buf.byteLength / 2) {
        this.buf.copyWithin(0, this.start, this.end);   // compact in place
      } else {
        let size = this.buf.byteLength;
        while (size < need * 2) size *= 2;
        const grown = new Uint8Array(size);
        grown.set(this.buf.subarray(this.start, this.end));
        this.buf = grown;
      }
      this.end -= this.start;
      this.start = 0;
    }
    this.buf.set(chunk, this.end);
    this.end += chunk.byteLength;
  }

  /** Adds a piece of the stream; returns the messages that are now complete (maybe none). */
  push(chunk) {
    this.bytesIn += chunk.byteLength;
    this._append(chunk);
    const out = [];
    const view = new DataView(this.buf.buffer);
    if (!this.sawPreamble) {
      if (this.buffered < PREAMBLE_BYTES) return out;
      const magic = String.fromCharCode(...this.buf.subarray(this.start, this.start + 4));
      if (magic !== 'MTXS') throw new StreamFormatError(`not a motex stream (preamble "${magic}")`);
      this.version = view.getUint16(this.start + 4, true);
      if (this.version !== STREAM_VERSION) {
        throw new StreamFormatError(`unsupported stream format version ${this.version}`);
      }
      this.start += PREAMBLE_BYTES;
      this.sawPreamble = true;
    }
    while (this.buffered >= MESSAGE_HEADER_BYTES) {
      const length = view.getUint32(this.start, true);
      const type = view.getUint16(this.start + 4, true);
      if (length > MAX_PAYLOAD) throw new StreamFormatError(`message length ${length} exceeds 64 MiB`);
      if (this.buffered < MESSAGE_HEADER_BYTES + length) break;
      const from = this.start + MESSAGE_HEADER_BYTES;
      this.start = from + length;
      if (type < MessageType.HELLO || type > MessageType.ERROR) continue;   // unknown: skip
      const msg = decodeMessage(type, this.buf.slice(from, from + length));
      if (msg) out.push(msg);
    }
    if (this.start === this.end) this.start = this.end = 0;
    return out;
  }
}

/**
 * Reads a fetch() Response body as a motex stream, calling onMessage(msg) for each message and
 * onBytes(n) for each received piece. Resolves when the body ends; rejects on a format error or
 * a network error (including abort).
 */
export async function readStream(response, { onMessage, onBytes = () => {} }) {
  const reader = response.body.getReader();
  const parser = new StreamParser();
  try {
    for (;;) {
      const { value, done } = await reader.read();
      if (done) break;
      onBytes(value.byteLength);
      for (const msg of parser.push(value)) {
        if (onMessage(msg) === false) return;   // the consumer asked to stop
      }
    }
    if (parser.buffered > 0) throw new StreamFormatError(`stream cut inside a message (${parser.buffered} bytes left)`);
  } finally {
    reader.cancel().catch(() => {});
  }
}
