// The multiplexed wire format read from hand-made bytes (proto/STREAM.md "Multiplexed streams"):
// the instance in each header's u16 at offset 6, per-instance cursors, and the resume request a
// cut connection leads to (every live instance's cursor, replayed frames dropped). The same
// client against a real motexd: mux.test.mjs.
import assert from 'node:assert/strict';
import { test } from 'node:test';

import { MessageType, MotexClient, StreamParser } from '../src/index.js';

const utf8 = new TextEncoder();

function message(type, payload, instance = 0) {
  const out = new Uint8Array(8 + payload.byteLength);
  const v = new DataView(out.buffer);
  v.setUint32(0, payload.byteLength, true);
  v.setUint16(4, type, true);
  v.setUint16(6, instance, true);
  out.set(payload, 8);
  return out;
}
const json = (type, obj, instance = 0) => message(type, utf8.encode(JSON.stringify(obj)), instance);
const PREAMBLE = new Uint8Array([0x4d, 0x54, 0x58, 0x53, 1, 0, 0, 0]);

function weightsFrame(index, frame, instance) {
  const p = new Uint8Array(28 + 12);
  const v = new DataView(p.buffer);
  v.setBigUint64(0, BigInt(index), true);
  v.setUint32(8, frame, true);
  v.setUint32(12, 1 << 5, true);
  v.setUint32(16, 0xffffffff, true);
  v.setUint32(20, 0xffffffff, true);
  p[28] = 1;
  v.setUint32(32, frame, true);
  v.setFloat32(36, 1, true);
  return message(MessageType.FRAME, p, instance);
}

function cursorMessage(nextIndex, cursor, instance) {
  const c = utf8.encode(cursor);
  const p = new Uint8Array(8 + c.byteLength);
  new DataView(p.buffer).setBigUint64(0, BigInt(nextIndex), true);
  p.set(c, 8);
  return message(MessageType.CURSOR, p, instance);
}

const hello = (instances) => json(MessageType.HELLO, {
  proto: 1, texture: 't', version: 'v1', frames: 10, vertices: 3, texture_fps: 30, fps: 30, seed: '5',
  start_index: 0, encoding: 'weights', mux: true, instances,
});

const concat = (parts) => {
  const out = new Uint8Array(parts.reduce((a, p) => a + p.byteLength, 0));
  let at = 0;
  for (const p of parts) { out.set(p, at); at += p.byteLength; }
  return out;
};

test('StreamParser reports each message\'s instance (header offset 6)', () => {
  const bytes = concat([PREAMBLE, hello([]), weightsFrame(0, 3, 0), weightsFrame(0, 7, 1023), cursorMessage(1, 'c', 9)]);
  const parser = new StreamParser();
  const got = [];
  for (let i = 0; i < bytes.length; i += 5) got.push(...parser.push(bytes.subarray(i, i + 5)));
  assert.deepEqual(got.map((m) => [m.type, m.instance]), [['hello', 0], ['frame', 0], ['frame', 1023], ['cursor', 9]]);
  assert.equal(got[2].sourceFrame, 7);
});

// A fetch that answers each request with the next body, cut (no END) or whole.
function scriptedFetch(bodies, requests) {
  return async (url, init) => {
    requests.push({ url, method: init.method, body: init.body ? JSON.parse(init.body) : null });
    const body = bodies.shift();
    return new Response(new ReadableStream({
      start(c) { c.enqueue(body); c.close(); },
    }), { status: 200 });
  };
}

test('a cut multiplexed stream reopens with each instance\'s cursor; replayed frames are dropped', async () => {
  const first = concat([
    PREAMBLE,
    hello([{ instance: 0, seed: '5', start_index: 0, cursor: 'a0' }, { instance: 1, seed: '6', start_index: 0, cursor: 'b0' }]),
    weightsFrame(0, 1, 0), weightsFrame(0, 2, 1),
    weightsFrame(1, 1, 0), weightsFrame(1, 2, 1),
    cursorMessage(2, 'a2', 0),
    weightsFrame(2, 1, 0), weightsFrame(2, 2, 1),
  ]);   // cut here: no END
  const second = concat([
    PREAMBLE,
    hello([{ instance: 0, seed: '5', start_index: 2, cursor: 'a2' }, { instance: 1, seed: '6', start_index: 0, cursor: 'b0' }]),
    weightsFrame(2, 1, 0), weightsFrame(0, 2, 1), weightsFrame(1, 2, 1), weightsFrame(2, 2, 1),
    weightsFrame(3, 1, 0), weightsFrame(3, 2, 1),
    json(MessageType.END, { reason: 'session_closed', cursor: 'a4', next_index: 4 }, 0),
    json(MessageType.END, { reason: 'texture_removed', cursor: 'b4', next_index: 4 }, 1),
  ]);
  const requests = [];
  const client = new MotexClient({ baseUrl: 'http://x', fetch: scriptedFetch([first, second], requests) });
  const mux = client.muxStream({ texture: 't', instances: 2, seed: 5, backoffMs: 1 });
  const frames = [];
  mux.on('frame', (f) => frames.push(`${f.instance}:${f.index}`));
  const errors = [];
  mux.on('error', (e) => errors.push(e));
  const ends = await mux.run();
  assert.equal(requests[0].method ?? 'GET', 'GET');
  assert.match(requests[0].url, /\/v1\/textures\/t\/streams\?instances=2&encoding=weights&seed=5$/);
  assert.equal(requests[1].method, 'POST');
  assert.deepEqual(requests[1].body.instances, [{ cursor: 'a2' }, { cursor: 'b0' }]);
  assert.deepEqual(frames, ['0:0', '1:0', '0:1', '1:1', '0:2', '1:2', '0:3', '1:3']);
  assert.deepEqual(ends.map((e) => e.reason), ['session_closed', 'texture_removed']);
  assert.equal(errors.length, 1);
  assert.equal(errors[0].code, 'stream_cut');
});

test('END shutdown of every instance resumes only those; ended instances are not asked for again', async () => {
  const first = concat([
    PREAMBLE, hello([]),
    weightsFrame(0, 1, 0), weightsFrame(0, 2, 1), weightsFrame(0, 3, 2),
    json(MessageType.END, { reason: 'shutdown', cursor: 'a1', next_index: 1 }, 0),
    json(MessageType.END, { reason: 'session_closed', cursor: 'b1', next_index: 1 }, 1),
    json(MessageType.END, { reason: 'shutdown', cursor: 'c1', next_index: 1 }, 2),
  ]);
  const second = concat([
    PREAMBLE, hello([]),
    weightsFrame(1, 1, 0), weightsFrame(1, 3, 1),   // wire instance 1 is our instance 2 now
    json(MessageType.END, { reason: 'texture_removed' }, 0),
    json(MessageType.END, { reason: 'texture_removed' }, 1),
  ]);
  const requests = [];
  const client = new MotexClient({ baseUrl: 'http://x', fetch: scriptedFetch([first, second], requests) });
  const mux = client.muxStream({ texture: 't', instances: [{ seed: 1 }, { cursor: 'x' }, {}] });
  const frames = [];
  mux.on('frame', (f) => frames.push(`${f.instance}:${f.index}:${f.terms[0].frame}`));
  await mux.run();
  assert.deepEqual(requests.map((r) => r.body.instances), [[{ seed: '1' }, { cursor: 'x' }, {}], [{ cursor: 'a1' }, { cursor: 'c1' }]]);
  assert.deepEqual(frames, ['0:0:1', '1:0:2', '2:0:3', '0:1:1', '2:1:3']);
  assert.equal(mux.instances[1].ended.reason, 'session_closed');
});

test('GET form cut before its HELLO: the reopened POST names seed + i (mod 2^64)', async () => {
  const second = concat([
    PREAMBLE, hello([]),
    json(MessageType.END, { reason: 'texture_removed' }, 0),
    json(MessageType.END, { reason: 'texture_removed' }, 1),
  ]);
  const requests = [];
  const client = new MotexClient({ baseUrl: 'http://x', fetch: scriptedFetch([PREAMBLE, second], requests) });
  const mux = client.muxStream({ texture: 't', instances: 2, seed: '18446744073709551615', backoffMs: 1 });
  mux.on('error', () => {});
  await mux.run();
  assert.deepEqual(requests[1].body.instances, [{ seed: '18446744073709551615' }, { seed: '0' }]);
});
