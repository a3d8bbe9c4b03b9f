// The motex stream format, version 1 (proto/STREAM.md): an 8-byte preamble ("MTXS", u16
// version, u16 reserved), then messages of an 8-byte header (u32 length, u16 type, u16
// reserved) and `length` payload bytes. No DOM: TextDecoder, DataView and ReadableStream only.

import { MotexError, StreamFormatError } from './errors.js';

export const MessageType = Object.freeze({ HELLO: 1, FRAME: 2, CURSOR: 3, END: 4, ERROR: 5 });

export const FrameFlags = Object.freeze({
  TRANSITION_START: 1 << 0,
  SYNTHESIZED: 1 << 1,
  ON_DEMAND: 1 << 2,
  GRID_KEY: 1 << 3,     // encoding=delta: int32 grid coordinates
  GRID_DELTA: 1 << 4,   // encoding=delta: their change since the previous frame
  WEIGHTS: 1 << 5,      // encoding=weights: the frame's terms, no positions
});

/** source_frame / transition_* value meaning "none". */
export const NO_FRAME = 0xffffffff;
export const STREAM_VERSION = 1;
export const MAX_PAYLOAD = 64 * 1024 * 1024;
export const FRAME_HEADER_BYTES = 28;
const PREAMBLE_BYTES = 8;
const MESSAGE_HEADER_BYTES = 8;
const utf8 = new TextDecoder('utf-8');

// Stream indices stay far below 2^53: Number keeps the API simple.
const u64 = (view, offset) => Number(view.getBigUint64(offset, true));

function parseJson(bytes, what) {
  try {
    return JSON.parse(utf8.decode(bytes));
  } catch (e) {
    throw new StreamFormatError(`${what}: invalid JSON payload (${e.message})`);
  }
}

/** Terms of an encoding=weights payload: [{frame, weight}] (1 to 4, frames ascending). */
export function parseWeights(payload) {
  if (payload.byteLength < 4) throw new StreamFormatError('weights FRAME: payload shorter than 4 bytes');
  const count = payload[0];
  if (count < 1 || count > 4 || payload.byteLength < 4 + 8 * count) {
    throw new StreamFormatError(`weights FRAME: bad term count ${count} for ${payload.byteLength} bytes`);
  }
  const view = new DataView(payload.buffer, payload.byteOffset, payload.byteLength);
  const terms = [];
  for (let i = 0; i < count; i++) {
    terms.push({ frame: view.getUint32(4 + 8 * i, true), weight: view.getFloat32(8 + 8 * i, true) });
  }
  return terms;
}

/**
 * One message payload (a Uint8Array the caller owns) as an object, or null for an unknown
 * type (which must be skipped). A FRAME's `data` is the bytes after its 28-byte header.
 * `instance` is the header's u16 at offset 6: the instance of a multiplexed stream (0 elsewhere).
 */
export function decodeMessage(type, payload, instance = 0) {
  const msg = decodeBody(type, payload);
  if (msg) msg.instance = instance;
  return msg;
}

function decodeBody(type, payload) {
  const view = new DataView(payload.buffer, payload.byteOffset, payload.byteLength);
  switch (type) {
    case MessageType.HELLO:
      return { type: 'hello', ...parseJson(payload, 'HELLO') };
    case MessageType.FRAME:
      if (payload.byteLength < FRAME_HEADER_BYTES) {
        throw new StreamFormatError(`FRAME: payload of ${payload.byteLength} bytes is shorter than its header`);
      }
      return {
        type: 'frame',
        index: u64(view, 0),
        sourceFrame: view.getUint32(8, true),
        flags: view.getUint32(12, true),
        transitionFrom: view.getUint32(16, true),
        transitionLanding: view.getUint32(20, true),
        step: view.getUint16(24, true),
        steps: view.getUint16(26, true),
        // Its own buffer, exactly the payload: a page can transfer data.buffer to a worker.
        data: payload.slice(FRAME_HEADER_BYTES),
        bytes: payload.byteLength + MESSAGE_HEADER_BYTES,
      };
    case MessageType.CURSOR:
      if (payload.byteLength < 8) throw new StreamFormatError('CURSOR: payload shorter than 8 bytes');
      return { type: 'cursor', nextIndex: u64(view, 0), cursor: utf8.decode(payload.subarray(8)) };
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

/** Incremental parser: push() byte pieces as they arrive, get back the whole messages. */
export class StreamParser {
  constructor() {
    this.buf = new Uint8Array(64 * 1024);
    this.start = 0;   // first unread byte
    this.end = 0;     // one past the last buffered byte
    this.sawPreamble = false;
  }

  get buffered() {
    return this.end - this.start;
  }

  _append(chunk) {
    if (this.end + chunk.byteLength > this.buf.byteLength) {
      const need = this.buffered + chunk.byteLength;
      if (need <= this.buf.byteLength / 2) {
        this.buf.copyWithin(0, this.start, this.end);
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

  /** Adds a piece of the stream; returns the messages it completes (maybe none). */
  push(chunk) {
    this._append(chunk);
    const out = [];
    const view = new DataView(this.buf.buffer);
    if (!this.sawPreamble) {
      if (this.buffered < PREAMBLE_BYTES) return out;
      const magic = String.fromCharCode(...this.buf.subarray(this.start, this.start + 4));
      if (magic !== 'MTXS') throw new StreamFormatError(`not a motex stream (preamble "${magic}")`);
      const version = view.getUint16(this.start + 4, true);
      if (version !== STREAM_VERSION) throw new StreamFormatError(`unsupported stream format version ${version}`);
      this.start += PREAMBLE_BYTES;
      this.sawPreamble = true;
    }
    while (this.buffered >= MESSAGE_HEADER_BYTES) {
      const length = view.getUint32(this.start, true);
      const type = view.getUint16(this.start + 4, true);
      const instance = view.getUint16(this.start + 6, true);
      if (length > MAX_PAYLOAD) throw new StreamFormatError(`message length ${length} exceeds 64 MiB`);
      if (this.buffered < MESSAGE_HEADER_BYTES + length) break;
      const from = this.start + MESSAGE_HEADER_BYTES;
      this.start = from + length;
      const msg = decodeMessage(type, this.buf.slice(from, from + length), instance);
      if (msg) out.push(msg);
    }
    if (this.start === this.end) this.start = this.end = 0;
    return out;
  }
}

/**
 * Reads a fetch() Response body as a motex stream: onMessage(msg) per message (return false to
 * stop), onBytes(n) per piece. Resolves at the body's end; rejects on a format or network error.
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
        if ((await onMessage(msg)) === false) return;
      }
    }
    // A body that ends mid-message was cut (a proxy, a dropped server): retryable, not a format error.
    if (parser.buffered > 0) {
      throw new MotexError(0, 'stream_cut', `stream cut inside a message (${parser.buffered} bytes left)`);
    }
  } finally {
    reader.cancel().catch(() => {});
  }
}
