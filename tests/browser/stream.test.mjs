// Unit test of the STREAM.md parser the viewer uses (web/src/stream.js re-exports the
// motex-client package's, clients/js/src/protocol.js) under node: a stream cut into
// arbitrary pieces parses to the same messages; unknown types are skipped; bad input is refused.
//   node --test tests/browser/stream.test.mjs
import test from 'node:test';
import assert from 'node:assert/strict';
import { StreamFormatError } from '../../clients/js/src/errors.js';
import { StreamParser, FrameFlags, NO_FRAME } from '../../clients/js/src/protocol.js';
import { wireMessage as message } from '../../clients/js/test/harness.mjs';

const enc = new TextEncoder();
function frame(index, source, flags, from, landing, step, steps, draco) {
  const p = new Uint8Array(28 + draco.length);
  const v = new DataView(p.buffer);
  v.setBigUint64(0, BigInt(index), true);
  v.setUint32(8, source, true);
  v.setUint32(12, flags, true);
  v.setUint32(16, from, true);
  v.setUint32(20, landing, true);
  v.setUint16(24, step, true);
  v.setUint16(26, steps, true);
  p.set(draco, 28);
  return message(2, p);
}
function cursor(next, text) {
  const p = new Uint8Array(8 + text.length);
  new DataView(p.buffer).setBigUint64(0, BigInt(next), true);
  p.set(enc.encode(text), 8);
  return message(3, p);
}
const concat = (parts) => {
  const out = new Uint8Array(parts.reduce((s, p) => s + p.byteLength, 0));
  let o = 0;
  for (const p of parts) { out.set(p, o); o += p.byteLength; }
  return out;
};
const preamble = new Uint8Array([0x4d, 0x54, 0x58, 0x53, 1, 0, 0, 0]);

function sample() {
  return concat([
    preamble,
    message(1, enc.encode(JSON.stringify({ proto: 1, texture: 'flag', frames: 3, vertices: 1, seed: '42' }))),
    frame(0, 5, 0, NO_FRAME, NO_FRAME, 0, 0, new Uint8Array([1, 2, 3])),
    message(99, new Uint8Array(17)),   // unknown type: skipped
    frame(1, NO_FRAME, FrameFlags.TRANSITION_START | FrameFlags.SYNTHESIZED | FrameFlags.ON_DEMAND, 5, 9, 1, 2, new Uint8Array(300)),
    frame(2, 9, FrameFlags.ON_DEMAND, 5, 9, 2, 2, new Uint8Array([7])),
    cursor(3, 'abc_-XYZ'),
    message(4, enc.encode(JSON.stringify({ reason: 'complete', cursor: 'abc_-XYZ', next_index: 3 }))),
  ]);
}

function parseInPieces(bytes, sizes) {
  const p = new StreamParser();
  const out = [];
  let o = 0;
  let k = 0;
  while (o < bytes.byteLength) {
    const n = Math.max(1, sizes[k++ % sizes.length]);
    out.push(...p.push(bytes.subarray(o, o + n)));
    o += n;
  }
  assert.equal(p.buffered, 0);
  return out;
}

test('parses every message type and skips unknown ones', () => {
  const msgs = parseInPieces(sample(), [1 << 20]);
  assert.deepEqual(msgs.map((m) => m.type), ['hello', 'frame', 'frame', 'frame', 'cursor', 'end']);
  assert.equal(msgs[0].texture, 'flag');
  assert.equal(msgs[1].index, 0);
  assert.equal(msgs[1].sourceFrame, 5);
  assert.deepEqual([...msgs[1].data], [1, 2, 3]);
  assert.equal(msgs[2].sourceFrame, NO_FRAME);
  assert.equal(msgs[2].flags & FrameFlags.TRANSITION_START, 1);
  assert.equal(msgs[2].data.byteLength, 300);
  assert.deepEqual([msgs[3].step, msgs[3].steps, msgs[3].sourceFrame, msgs[3].transitionLanding], [2, 2, 9, 9]);
  assert.deepEqual([msgs[4].nextIndex, msgs[4].cursor], [3, 'abc_-XYZ']);
  assert.equal(msgs[5].reason, 'complete');
});

test('any split into pieces gives the same messages', () => {
  const bytes = sample();
  const whole = JSON.stringify(parseInPieces(bytes, [bytes.byteLength]).map((m) => ({ ...m, data: m.data && [...m.data] })));
  for (const sizes of [[1], [2], [3, 7], [8], [9, 1, 30], [64], [5, 300]]) {
    const got = JSON.stringify(parseInPieces(bytes, sizes).map((m) => ({ ...m, data: m.data && [...m.data] })));
    assert.equal(got, whole, `pieces ${sizes}`);
  }
});

test('refuses a foreign preamble, another version and oversized messages', () => {
  assert.throws(() => new StreamParser().push(enc.encode('HTTP/1.1')), StreamFormatError);
  assert.throws(() => new StreamParser().push(new Uint8Array([0x4d, 0x54, 0x58, 0x53, 2, 0, 0, 0])), StreamFormatError);
  const big = new Uint8Array(16);
  big.set(preamble);
  new DataView(big.buffer).setUint32(8, 65 * 1024 * 1024, true);
  assert.throws(() => new StreamParser().push(big), StreamFormatError);
});
