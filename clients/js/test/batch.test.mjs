// A live stream (single or multiplexed) asked for batch=K gets K frames per write from motexd,
// yet the client hands them out at the stream's rate, in order, the same frames as unbatched.
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';

import { MotexClient } from '../src/index.js';
import { collect, makeWorkdir, startMotexd } from './harness.mjs';

let work, daemon, client;

before(async () => {
  work = makeWorkdir();
  daemon = await startMotexd(work);
  client = new MotexClient({ baseUrl: daemon.base });
});
after(async () => {
  await daemon?.stop();
  work?.remove();
});

test('batch=4 at 30 fps: frames every period, not 4 at a time, the same sequence', async () => {
  const N = 24;
  const batched = client.stream({ texture: 'flag', seed: '77', encoding: 'weights', fps: 30, batch: 4, positions: false });
  const times = [];
  const got = collect(batched, N, () => times.push(performance.now()));
  const frames = await got.done;
  batched.stop();
  assert.equal(batched.hello.batch, 4);
  frames.forEach((f, i) => assert.equal(f.index, i));
  // Unpaced, a batch's 4 frames would come within a millisecond; paced, a period apart.
  const gaps = times.slice(1).map((t, i) => t - times[i]);
  const short = gaps.filter((g) => g < 15).length;
  assert.ok(short <= 2, `frame gaps (ms): ${gaps.map((g) => g.toFixed(0)).join(' ')}`);
  const span = times[N - 1] - times[0];
  assert.ok(span >= (N - 1) * (1000 / 30) - 20, `24 frames over ${span.toFixed(0)} ms`);

  const plain = client.stream({ texture: 'flag', seed: '77', encoding: 'weights', fps: 30, positions: false });
  const ref = await collect(plain, N).done;
  plain.stop();
  assert.equal(plain.hello.batch, undefined);
  assert.deepEqual(frames.map((f) => [f.index, f.sourceFrame, f.terms]), ref.map((f) => [f.index, f.sourceFrame, f.terms]));
});

test('muxStream batch=4 at 30 fps: every instance paced a period apart, the same sequences', async () => {
  const K = 3, N = 16;
  const run = async (batch) => {
    const mux = client.muxStream({ texture: 'flag', instances: K, seed: '500', encoding: 'weights', fps: 30, batch });
    const frames = Array.from({ length: K }, () => []);
    const times = Array.from({ length: K }, () => []);
    const done = new Promise((resolve, reject) => {
      mux.on('error', reject);
      mux.on('frame', (f) => {
        if (frames[f.instance].length >= N) return;
        frames[f.instance].push(f);
        times[f.instance].push(performance.now());
        if (frames.every((x) => x.length >= N)) resolve();
      });
    });
    mux.start();
    await done;
    mux.stop();
    return { mux, frames, times };
  };
  const b = await run(4);
  assert.equal(b.mux.hello.batch, 4);
  for (let i = 0; i < K; i++) {
    b.frames[i].forEach((f, j) => assert.equal(f.index, j));
    const gaps = b.times[i].slice(1).map((t, j) => t - b.times[i][j]);
    const short = gaps.filter((g) => g < 15).length;
    assert.ok(short <= 2, `instance ${i} frame gaps (ms): ${gaps.map((g) => g.toFixed(0)).join(' ')}`);
    const span = b.times[i][N - 1] - b.times[i][0];
    assert.ok(span >= (N - 1) * (1000 / 30) - 20, `instance ${i}: ${N} frames over ${span.toFixed(0)} ms`);
  }
  const plain = await run(1);
  assert.equal(plain.mux.hello.batch, undefined);
  const seqs = (r) => r.frames.map((x) => x.map((f) => [f.index, f.sourceFrame, f.terms]));
  assert.deepEqual(seqs(b), seqs(plain));
});
