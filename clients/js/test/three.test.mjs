// motex-client/three under node (three needs no DOM for geometry): a MotexMesh shows the
// stream's frames on the topology's index buffer.
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';

import { MotexClient } from 'motex-client';
import { MotexMesh } from 'motex-client/three';
import { makeWorkdir, startMotexd } from './harness.mjs';

let work, daemon;
before(async () => {
  work = makeWorkdir();
  daemon = await startMotexd(work);
});
after(async () => {
  await daemon?.stop();
  work?.remove();
});

test('MotexMesh: the topology\'s index, positions of the latest frame, normals', async () => {
  const client = new MotexClient({ baseUrl: daemon.base });
  const stream = client.stream({ texture: 'flag', encoding: 'delta', fps: 60 });
  const mesh = new MotexMesh(stream);
  const topology = await client.topology('flag');
  let last = null;
  await new Promise((resolve) => {
    stream.on('frame', (f) => {
      last = f;
      if (f.index === 30) resolve();
    });
    stream.start();
  });
  stream.stop();
  await stream.run();
  await new Promise((r) => setTimeout(r, 0));   // let the last frame's apply run
  const g = mesh.geometry;
  assert.equal(g.index.count, topology.index.length);
  assert.deepEqual(Array.from(g.index.array.slice(0, 30)), Array.from(topology.index.slice(0, 30)));
  assert.deepEqual(g.getAttribute('position').array, last.positions);
  assert.ok(g.getAttribute('normal'), 'normals computed');
  assert.ok(g.boundingSphere.radius > 0);
  mesh.dispose();
});

test('MotexField: K streams in one geometry, one draw call, each instance in its own range', async () => {
  const { MotexField } = await import('motex-client/three');
  const client = new MotexClient({ baseUrl: daemon.base });
  const K = 4;
  const streams = Array.from({ length: K }, (_, i) => client.stream({ texture: i === 3 ? 'tree' : 'flag', seed: i + 1, fps: 60 }));
  const field = new MotexField(streams);
  const last = new Array(K).fill(null);
  await new Promise((resolve) => {
    streams.forEach((s, i) => s.on('frame', (f) => {
      last[i] = f;
      if (field.ranges && last.every((x) => x && x.index >= 20)) resolve();
    }));
    streams.forEach((s) => s.start());
  });
  streams.forEach((s) => s.stop());
  await Promise.all(streams.map((s) => s.run()));
  assert.equal(field.update(), true);
  const flag = await client.topology('flag');
  const tree = await client.topology('tree');
  const g = field.geometry;
  assert.equal(g.getAttribute('position').count, 3 * flag.vertexCount + tree.vertexCount);
  assert.equal(g.index.count, 3 * flag.index.length + tree.index.length);
  assert.equal(g.groups.length, 0, 'one draw call');
  for (let i = 0; i < K; i++) {
    const { start, count } = field.ranges[i];
    const [ox, oz] = field.offset(i);
    const p = g.getAttribute('position').array;
    for (const j of [0, count - 1]) {
      assert.ok(Math.abs(p[(start + j) * 3] - (last[i].positions[j * 3] + ox)) < 1e-5);
      assert.ok(Math.abs(p[(start + j) * 3 + 2] - (last[i].positions[j * 3 + 2] + oz)) < 1e-5);
    }
  }
  const maxIndex = g.index.array.reduce((a, b) => Math.max(a, b), 0);
  assert.equal(maxIndex, g.getAttribute('position').count - 1);
  field.dispose();
});

test('MotexGpuField: the basis must fit the renderer\'s maxTextureSize (a clear error), and fits a larger one', async () => {
  const { MotexGpuField } = await import('motex-client/three');
  const client = new MotexClient({ baseUrl: daemon.base });
  const open = (maxTextureSize) => {
    const mux = client.muxStream({ texture: 'flag', instances: 2, seed: 1, encoding: 'weights', fps: 60 });
    const field = new MotexGpuField(mux, undefined, { renderer: { capabilities: { maxTextureSize } } });
    mux.on('error', () => {});
    mux.start();
    return { mux, field };
  };
  const tiny = open(1);   // one texel per side: no basis fits
  await new Promise((r) => tiny.mux.once('hello').then(r));
  await assert.rejects(tiny.field.ready, (e) => e instanceof RangeError
    && /basis of "flag" \(\d+ frames × \d+ vertices\) needs a 2048×\d+ float texture; this renderer's maxTextureSize is 1/.test(e.message));
  assert.equal(tiny.field.version, null, 'nothing uploaded');
  tiny.field.dispose();

  const big = open(16384);
  await big.mux.once('hello');
  await big.field.ready;
  assert.ok(big.field.version, 'uploaded');
  assert.equal(big.field.maxTextureSize(), 16384);

  // setColor: per-instance colour factors in an instanced attribute; setStream: another mux of
  // the same K keeps the textures (same version: nothing re-uploaded).
  big.field.setColor(1, 0xff0000);
  assert.ok(big.field.update());
  assert.deepEqual(Array.from(big.field.geometry.getAttribute('mtxColor').array), [1, 1, 1, 1, 0, 0]);
  const basisTexture = big.field.uniforms.mtxBasis.value;
  big.mux.stop();
  const next = client.muxStream({ texture: 'flag', instances: 2, seed: 5, encoding: 'weights', fps: 60 });
  big.field.setStream(next);
  next.start();
  await next.once('frame');
  await big.field.ready;
  assert.equal(big.field.mux, next);
  assert.equal(big.field.uniforms.mtxBasis.value, basisTexture, 'same version: same texture');
  assert.throws(() => big.field.setStream(client.muxStream({ texture: 'flag', instances: 3 })), RangeError);
  // One field per material (two patches on one program would declare the GLSL twice); after
  // dispose() the material is free again.
  const material = big.field.material;
  assert.throws(() => new MotexGpuField(client.muxStream({ texture: 'flag', instances: 2 }), material), TypeError);
  big.field.dispose();
  const again = new MotexGpuField(client.muxStream({ texture: 'flag', instances: 2 }), material);
  assert.equal(material.userData.motexGpuField, again);
  again.dispose();
  assert.equal(material.userData.motexGpuField, undefined);
});
