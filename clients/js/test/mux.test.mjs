// Multiplexed streams against a REAL motexd (GET|POST /v1/textures/{id}/streams): every instance
// plays exactly its own single /stream (indices, source frames, terms); instances are
// independent (steering one session instance leaves the others alone); a cut connection
// resumes every instance with no frame lost or repeated; one instance resumes alone from its
// cursor; K = 1,024 with weights; a bad K is the 400 JSON error.
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';

import { FrameFlags, MotexClient, MotexError } from '../src/index.js';
import { makeWorkdir, startMotexd, startRelay } from './harness.mjs';

let work, d, relay;
before(async () => {
  work = makeWorkdir();
  d = await startMotexd(work);
  relay = await startRelay(d.port);
});
after(async () => {
  await relay?.close();
  await d?.stop();
  work?.remove();
});

const FPS = 120;   // motexd's maximum: short tests; the sequence does not depend on fps

// The first n frames of one single live /stream.
async function single(base, { seed, cursor }, n) {
  const stream = new MotexClient({ baseUrl: base }).stream({
    texture: 'flag', seed, cursor, encoding: 'weights', fps: FPS, positions: false, reconnect: false,
  });
  const frames = [];
  await new Promise((resolve, reject) => {
    stream.on('frame', (f) => { frames.push(f); if (frames.length === n) { stream.stop(); resolve(); } });
    stream.run().then(() => resolve(), reject);
  });
  assert.equal(frames.length, n);
  return frames;
}

// Runs a mux until every instance has `n` frames; onFrame may steer or cut it.
async function collectMux(mux, n, onFrame = () => {}) {
  const per = mux.instances.map(() => []);
  let full = 0;
  await new Promise((resolve, reject) => {
    mux.on('frame', (f) => {
      const list = per[f.instance];
      if (list.length >= n) return;
      list.push(f);
      onFrame(f, list.length);
      if (list.length === n && ++full === per.length) { mux.stop(); resolve(); }
    });
    mux.run().then(() => resolve(), reject);
  });
  return per;
}

function assertSame(got, ref, what) {
  assert.equal(got.length, ref.length, `${what}: frame count`);
  for (let i = 0; i < ref.length; i++) {
    assert.equal(got[i].index, ref[i].index, `${what} frame ${i}: index`);
    assert.equal(got[i].sourceFrame, ref[i].sourceFrame, `${what} frame ${i}: source frame`);
    assert.deepEqual(got[i].terms, ref[i].terms, `${what} frame ${i}: terms`);
  }
}

test('POST: each instance equals its own single /stream with the same seed', async () => {
  const seeds = ['11', '12', '13', '14'];
  const client = new MotexClient({ baseUrl: d.base });
  const mux = client.muxStream({ texture: 'flag', instances: seeds.map((seed) => ({ seed })), fps: FPS });
  const hello = mux.once('hello');
  const got = await collectMux(mux, 60);
  const h = await hello;
  assert.equal(h.mux, true);
  assert.deepEqual(h.instances.map((i) => i.seed), seeds);
  for (let i = 0; i < seeds.length; i++) assertSame(got[i], await single(d.base, { seed: seeds[i] }, 60), `instance ${i}`);
  // Different seeds are different sequences (the comparison above is not vacuous).
  assert.notDeepEqual(got[0].map((f) => f.terms), got[1].map((f) => f.terms));
});

test('GET ?instances=K&seed=S: instance i plays seed S + i', async () => {
  const mux = new MotexClient({ baseUrl: d.base }).muxStream({ texture: 'flag', instances: 3, seed: 100, fps: FPS });
  const got = await collectMux(mux, 40);
  assert.deepEqual(mux.instances.map((s) => s.seed), ['100', '101', '102']);
  for (let i = 0; i < 3; i++) assertSame(got[i], await single(d.base, { seed: String(100 + i) }, 40), `instance ${i}`);
});

test('instances are independent: a transition of a session instance leaves the others alone', async () => {
  const client = new MotexClient({ baseUrl: d.base });
  const session = await client.createSession({ texture: 'flag', seed: '31' });
  const mux = client.muxStream({ texture: 'flag', instances: [{ seed: '30' }, { session: session.session }, { seed: '32' }], fps: FPS });
  let asked = false;
  let failed = null;
  const got = await collectMux(mux, 120, (f, n) => {
    if (f.instance === 1 && n === 10 && !asked) {
      asked = true;
      mux.transition(1, 60).catch((e) => { failed = e; });
    }
  });
  assert.equal(failed, null);
  assert.ok(got[1].some((f) => f.flags & FrameFlags.ON_DEMAND), 'the session instance played its transition');
  assert.ok(!got[0].some((f) => f.flags & FrameFlags.ON_DEMAND) && !got[2].some((f) => f.flags & FrameFlags.ON_DEMAND));
  assertSame(got[0], await single(d.base, { seed: '30' }, 120), 'instance 0');
  assertSame(got[2], await single(d.base, { seed: '32' }, 120), 'instance 2');
});

test('a cut connection resumes every instance: no frame lost or repeated', async () => {
  const seeds = ['41', '42', '43'];
  const mux = new MotexClient({ baseUrl: relay.base })
    .muxStream({ texture: 'flag', instances: seeds.map((seed) => ({ seed })), fps: FPS, backoffMs: 50 });
  let cuts = 0;
  // A CURSOR per instance every FPS frames: one cut before any (HELLO cursors), one after.
  const got = await collectMux(mux, 2 * FPS + 100, (f, n) => {
    if (f.instance === 0 && (n === 30 || n === FPS + 50)) { cuts++; relay.cut(); }
  });
  assert.equal(cuts, 2);
  assert.ok(mux.stats.connects >= 3, `connects ${mux.stats.connects}`);
  for (let i = 0; i < seeds.length; i++) {
    got[i].forEach((f, k) => assert.equal(f.index, k, `instance ${i}: frame ${k} index`));
    assertSame(got[i], await single(d.base, { seed: seeds[i] }, got[i].length), `instance ${i}`);
  }
});

test('one instance resumes alone from its cursor (/stream?cursor=)', async () => {
  const mux = new MotexClient({ baseUrl: d.base }).muxStream({ texture: 'flag', instances: [{ seed: '51' }, { seed: '52' }], fps: FPS });
  const got = await collectMux(mux, FPS + 20);
  const s = mux.instances[1];
  assert.equal(s.cursor.nextIndex, FPS, 'its last CURSOR');
  const rest = await single(d.base, { cursor: s.cursor.cursor }, 40);
  const ref = await single(d.base, { seed: '52' }, FPS + 40);
  assertSame(got[1], ref.slice(0, FPS + 20), 'instance 1 in the mux');
  assertSame(rest, ref.slice(FPS), 'instance 1 resumed alone');
});

test('K = 1,024 with weights: every instance plays, instance 1023 is seed S + 1023', async () => {
  const mux = new MotexClient({ baseUrl: d.base }).muxStream({ texture: 'flag', instances: 1024, seed: 7000, fps: 60 });
  const got = await collectMux(mux, 5);
  assert.equal(got.length, 1024);
  got.forEach((list, i) => list.forEach((f, k) => assert.equal(f.index, k, `instance ${i} frame ${k}`)));
  assert.equal(mux.instances[1023].seed, '8023');
  assertSame(got[1023], await single(d.base, { seed: '8023' }, 5), 'instance 1023');
  // A weights FRAME is at most 8 + 28 + 36 bytes, whatever the vertex count (STREAM.md).
  const biggest = Math.max(...got.flat().map((f) => f.bytes));
  assert.ok(biggest <= 72, `a FRAME of ${biggest} bytes`);
});

test('a bad K or a bad instance is the 400 JSON error, before any body', async () => {
  const client = new MotexClient({ baseUrl: d.base });
  for (const k of ['0', '1025', 'x']) {
    const r = await fetch(`${d.base}/v1/textures/flag/streams?instances=${k}`);
    assert.equal(r.status, 400, `instances=${k}`);
    const body = await r.json();
    assert.equal(body.error.code, 'bad_parameter', `instances=${k}`);
  }
  const mux = client.muxStream({ texture: 'flag', instances: [{ seed: '1' }, { cursor: 'not-a-cursor' }], reconnect: false });
  mux.on('error', () => {});
  await assert.rejects(mux.run(), (e) => e instanceof MotexError && e.status === 400 && e.code === 'bad_parameter');
});
