// Bad input to the client: what is not a motex stream, a stream's ERROR, a cut mid-message,
// weights frames with no basis. Each is a clear error, never a hang or a crash.
import assert from 'node:assert/strict';
import http from 'node:http';
import { after, before, test } from 'node:test';

import { FrameReconstructor, MotexClient, StreamParser, parseWeights } from '../src/index.js';
import { wireMessage as message } from './harness.mjs';

let server, base;
const routes = new Map();
before(async () => {
  server = http.createServer((req, res) => {
    const handler = routes.get(new URL(req.url, 'http://x').pathname);
    if (!handler) {
      res.writeHead(404, { 'content-type': 'application/json' });
      return res.end('{"error":{"code":"not_found","message":"no such thing"}}');
    }
    handler(req, res);
  });
  await new Promise((r) => server.listen(0, '127.0.0.1', r));
  base = `http://127.0.0.1:${server.address().port}`;
});
after(() => new Promise((r) => server.close(r)));

const preamble = () => new Uint8Array([0x4d, 0x54, 0x58, 0x53, 1, 0, 0, 0]);
const json = (o) => new TextEncoder().encode(JSON.stringify(o));
const hello = { proto: 1, texture: 't', version: 'v1', frames: 2, vertices: 1, seed: '1', start_index: 0, encoding: 'draco' };

test('a server that is not motexd: StreamFormatError, the stream ends', async () => {
  routes.set('/v1/textures/t/frames', (req, res) => { res.writeHead(200); res.end('<html>hello</html>'); });
  const client = new MotexClient({ baseUrl: base });
  await assert.rejects(client.frames({ texture: 't', n: 3 }), (e) => e.name === 'StreamFormatError' && /preamble/.test(e.message));
});

test('an ERROR message in a stream is a MotexError with its code', async () => {
  routes.set('/v1/textures/t/frames', (req, res) => {
    res.writeHead(200);
    res.end(Buffer.concat([preamble(), message(1, json(hello)),
      message(5, json({ error: { code: 'internal', message: 'boom' } }))]));
  });
  const client = new MotexClient({ baseUrl: base });
  await assert.rejects(client.frames({ texture: 't', n: 3 }), (e) => e.name === 'MotexError' && e.code === 'internal' && e.status === 502);
});

test('a body cut inside a message is a cut: an error for frames(), a resume for a stream', async () => {
  let calls = 0;
  routes.set('/v1/textures/t/frames', (req, res) => {
    calls++;
    res.writeHead(200);
    const m = message(1, json(hello));
    res.end(Buffer.concat([preamble(), m.subarray(0, m.length - 3)]));
  });
  const client = new MotexClient({ baseUrl: base });
  await assert.rejects(client.frames({ texture: 't', n: 3 }),
                       (e) => e.name === 'MotexError' && e.code === 'stream_cut' && /cut inside/.test(e.message));
  const s = client.stream({ texture: 't', n: 3, backoffMs: 1 });
  const errors = [];
  s.on('error', (e) => errors.push(e));
  s.on('reconnect', () => { if (errors.length >= 2) s.stop(); });
  assert.equal(await s.run(), null);
  assert.ok(errors.length >= 2 && errors.every((e) => e.code === 'stream_cut'));
  assert.ok(calls >= 3);
});

test('HTTP errors keep motexd\'s JSON; a 404 texture is texture_removed for a stream', async () => {
  const client = new MotexClient({ baseUrl: base });
  await assert.rejects(client.texture('gone'), (e) => e.status === 404 && e.code === 'not_found');
  const s = client.stream({ texture: 'gone', reconnect: true });
  const removed = s.once('texture_removed');
  assert.deepEqual(await s.run(), { reason: 'texture_removed' });
  assert.equal((await removed).texture, 'gone');
});

test('malformed weights and oversize messages are refused', () => {
  assert.throws(() => parseWeights(new Uint8Array([0, 0, 0, 0])), /term count/);
  assert.throws(() => parseWeights(new Uint8Array([5, 0, 0, 0])), /term count/);
  assert.throws(() => parseWeights(new Uint8Array([2, 0, 0, 0, 1, 0, 0, 0])), /term count/);
  const r = new FrameReconstructor(null);
  const frame = { index: 0, flags: 1 << 5, data: new Uint8Array([1, 0, 0, 0, 7, 0, 0, 0, 0, 0, 128, 63]) };
  assert.throws(() => r.positions(frame, { encoding: 'weights' }, null), /before its basis/);
  assert.throws(() => r.positions(frame, { encoding: 'weights' }, { frames: [new Float32Array(3)] }), /outside the basis/);
  const big = new Uint8Array(16);
  big.set(preamble());
  new DataView(big.buffer).setUint32(8, 65 * 1024 * 1024, true);
  assert.throws(() => new StreamParser().push(big), /exceeds 64 MiB/);
  const v2 = preamble();
  v2[4] = 2;
  assert.throws(() => new StreamParser().push(v2), /version 2/);
});
