// Every encoding gives the draco path's frames (same indices, source frames, positions within
// tolerance), against a real motexd: N-frame bodies and live streams.
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';

import { MotexClient } from '../src/index.js';
import { collect, diagonal, makeWorkdir, maxDiff, startMotexd } from './harness.mjs';

let work, daemon, client, diag;
const N = 120;
const SEED = '12345';

before(async () => {
  work = makeWorkdir();
  daemon = await startMotexd(work);
  client = new MotexClient({ baseUrl: daemon.base });
  diag = diagonal((await client.topology('flag')).positions);
});
after(async () => {
  await daemon?.stop();
  work?.remove();
});

test('textures and topology', async () => {
  const list = await client.textures();
  const flag = list.find((t) => t.id === 'flag');
  assert.ok(flag, 'flag is listed');
  assert.deepEqual([...flag.encodings].sort(), ['delta', 'draco', 'weights']);
  const topo = await client.topology('flag', flag.version);
  assert.equal(topo.version, flag.version);
  assert.equal(topo.vertexCount, flag.vertices);
  assert.equal(topo.index.length, topo.faceCount * 3);
  assert.ok(topo.index.every((i) => i < topo.vertexCount));
  assert.equal(await client.topology('flag', flag.version), topo, 'cached per version');
});

test('frames?n=N: delta and weights (stored and exact basis) equal draco within tolerance', async () => {
  const ref = await client.frames({ texture: 'flag', n: N, seed: SEED, encoding: 'draco' });
  assert.equal(ref.frames.length, N);
  assert.equal(ref.nextIndex, N);
  const figures = {};
  const wire = { draco: ref.frames.reduce((a, f) => a + f.bytes, 0) / N };
  for (const [encoding, precision, tolerance] of [['delta', 'stored', 1e-3], ['weights', 'stored', 2e-4], ['weights', 'exact', 2e-4]]) {
    const other = new MotexClient({ baseUrl: daemon.base });
    const got = await other.frames({ texture: 'flag', n: N, seed: SEED, encoding, basisPrecision: precision });
    assert.equal(got.hello.encoding, encoding);
    assert.equal(got.frames.length, N);
    let worst = 0;
    for (let i = 0; i < N; i++) {
      assert.equal(got.frames[i].index, ref.frames[i].index);
      assert.equal(got.frames[i].sourceFrame, ref.frames[i].sourceFrame);
      assert.equal(got.frames[i].flags & 7, ref.frames[i].flags & 7);   // transition flags agree
      worst = Math.max(worst, maxDiff(got.frames[i].positions, ref.frames[i].positions));
    }
    figures[`${encoding}/${precision}`] = worst / diag;
    wire[encoding] = got.frames.reduce((a, f) => a + f.bytes, 0) / N;
    assert.ok(worst <= tolerance * diag, `${encoding}/${precision}: max diff ${worst / diag} of the diagonal`);
    if (encoding === 'weights') assert.ok(got.frames.some((f) => f.terms.length > 1), 'some frames are blends');
  }
  console.log(`max |positions - draco| / diagonal over ${N} flag frames:`, JSON.stringify(figures));
  console.log(`mean FRAME message bytes over ${N} flag frames (${ref.hello.vertices} vertices):`, JSON.stringify(wire));
  assert.ok(wire.weights < 80 && wire.delta < wire.draco, JSON.stringify(wire));
});

test('the basis is fetched once per version and kept', async () => {
  const c = new MotexClient({ baseUrl: daemon.base });
  let basisFetches = 0;
  const counting = new MotexClient({
    baseUrl: daemon.base,
    fetch: (url, init) => {
      if (String(url).includes('/basis')) basisFetches++;
      return fetch(url, init);
    },
  });
  await counting.frames({ texture: 'flag', n: 10, seed: 1, encoding: 'weights' });
  await counting.frames({ texture: 'flag', n: 10, seed: 2, encoding: 'weights' });
  assert.equal(basisFetches, 1);
  const b = await c.basis('flag');
  assert.equal(b.frames.length, (await c.texture('flag')).frames);
});

test('live streams in every encoding play the same sequence', async () => {
  const count = 60;
  const runs = {};
  for (const encoding of ['draco', 'delta', 'weights']) {
    const s = client.stream({ texture: 'flag', seed: SEED, encoding, fps: 120 });
    const { done } = collect(s, count);
    const frames = await done;
    s.stop();
    await s.run();
    runs[encoding] = frames;
  }
  for (const encoding of ['delta', 'weights']) {
    for (let i = 0; i < count; i++) {
      assert.equal(runs[encoding][i].index, i);
      assert.equal(runs[encoding][i].sourceFrame, runs.draco[i].sourceFrame);
      assert.ok(maxDiff(runs[encoding][i].positions, runs.draco[i].positions) <= 1e-3 * diag);
    }
  }
});

test('bad input is a MotexError with motexd\'s code and parameter', async () => {
  await assert.rejects(client.frames({ texture: 'flag', n: 5, encoding: 'nope' }),
                       (e) => e.name === 'MotexError' && e.status === 400 && e.parameter === 'encoding');
  await assert.rejects(client.texture('no-such'), (e) => e.status === 404 && e.code === 'not_found');
  const unreachable = new MotexClient({ baseUrl: 'http://127.0.0.1:1' });
  await assert.rejects(unreachable.textures(), (e) => e.isNetwork && e.code === 'unreachable');
});
