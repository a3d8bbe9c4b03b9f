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
