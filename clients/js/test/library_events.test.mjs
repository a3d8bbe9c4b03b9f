// Library changes seen by a stream: a texture removed (DELETE with the token) ends it with the
// texture_removed event; a texture replaced (re-upload, a new version) gives the version event
// and the stream follows the new version.
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { after, before, test } from 'node:test';

import { MotexClient } from '../src/index.js';
import { TOKEN, makeWorkdir, startMotexd, startRelay } from './harness.mjs';

let work, daemon, writer;

before(async () => {
  work = makeWorkdir();
  daemon = await startMotexd(work);
  writer = new MotexClient({ baseUrl: daemon.base, token: TOKEN });
});
after(async () => {
  await daemon?.stop();
  work?.remove();
});

// PUT a .mtex (the demo textures motexd built) under `id`.
async function upload(id, file) {
  const r = await fetch(`${daemon.base}/v1/textures/${id}`, {
    method: 'PUT', headers: { authorization: `Bearer ${TOKEN}` }, body: readFileSync(join(work.library, file)),
  });
  assert.ok(r.status === 200 || r.status === 201, `upload: HTTP ${r.status}`);
  return r.json();
}

const frameAfter = (stream, pred) => new Promise((resolve) => {
  const off = stream.on('frame', (f) => { if (pred(f)) { off(); resolve(f); } });
});

test('a removed texture gives texture_removed and ends the stream', async () => {
  await upload('doomed', 'flag.mtex');
  const stream = new MotexClient({ baseUrl: daemon.base }).stream({ texture: 'doomed', encoding: 'delta', fps: 60 });
  const removed = stream.once('texture_removed');
  const ended = stream.run();
  await frameAfter(stream, (f) => f.index >= 10);
  await assert.rejects(new MotexClient({ baseUrl: daemon.base }).deleteTexture('doomed'), (e) => e.status === 401);
  await writer.deleteTexture('doomed');
  const event = await removed;
  assert.equal(event.texture, 'doomed');
  const end = await ended;
  assert.equal(end.reason, 'texture_removed');
  assert.equal(stream.running, false);
});

test('a replaced texture gives the version event and the stream plays the new version', async () => {
  const first = await upload('swap', 'tree.mtex');
  const client = new MotexClient({ baseUrl: daemon.base });
  for (const encoding of ['draco', 'weights']) {
    if (encoding === 'weights') await upload('swap', 'tree.mtex');
    const stream = client.stream({ texture: 'swap', encoding, fps: 60, versionPollMs: 100 });
    const versions = [];
    stream.on('version', (v) => versions.push(v));
    stream.start();
    const old = await frameAfter(stream, (f) => f.index >= 5);
    const treeVertices = old.positions.length / 3;
    const replaced = await upload('swap', 'flag.mtex');
    assert.notEqual(replaced.version, first.version);
    const fresh = await frameAfter(stream, (f) => f.version === replaced.version);
    assert.equal(versions.length, 1);
    assert.equal(versions[0].previous, old.version);
    assert.equal(versions[0].version, replaced.version);
    assert.equal(versions[0].following, true);
    assert.notEqual(fresh.positions.length / 3, treeVertices, 'frames of the new texture (flag)');
    assert.equal(fresh.positions.length / 3, (await client.topology('swap', replaced.version)).vertexCount);
    assert.equal(stream.hello.version, replaced.version);
    stream.stop();
    await stream.run();
  }
});

test('a cursor of the replaced version (a cut after the re-upload) restarts on the new version', async () => {
  const first = await upload('swap2', 'flag.mtex');
  const relay = await startRelay(daemon.port);
  try {
    const stream = new MotexClient({ baseUrl: relay.base })
      .stream({ texture: 'swap2', encoding: 'delta', fps: 60, versionPollMs: 0, backoffMs: 50 });
    const versions = [];
    stream.on('version', (v) => versions.push(v));
    stream.start();
    await frameAfter(stream, (f) => f.index >= 65);   // a CURSOR every 60 frames: the stream holds one
    assert.ok(stream.cursor, 'has a cursor');
    const replaced = await upload('swap2', 'tree.mtex');
    relay.cut();
    const fresh = await frameAfter(stream, (f) => f.version === replaced.version);
    assert.equal(versions.length, 1);
    assert.equal(versions[0].previous, first.version);
    assert.equal(fresh.index, 0, 'the new version\'s sequence starts again');
    stream.stop();
    await stream.run();
  } finally {
    await relay.close();
  }
});

test('a multiplexed stream follows a replaced texture: every instance restarts on the new version', async () => {
  const client = new MotexClient({ baseUrl: daemon.base });
  const first = await upload('mswap', 'flag.mtex');
  const session = await client.createSession({ texture: 'mswap', seed: 3 });
  const mux = client.muxStream({
    texture: 'mswap', instances: [{ seed: '1' }, { seed: '2' }, { session: session.session }],
    encoding: 'weights', fps: 60, versionPollMs: 100,
  });
  const versions = [], sessions = [], errors = [];
  mux.on('version', (v) => versions.push(v));
  mux.on('session', (s) => sessions.push(s));
  mux.on('error', (e) => errors.push(e));
  const firstNew = new Map();   // instance -> its first frame of the new version
  let replaced = null;
  const allNew = new Promise((resolve) => {
    mux.on('frame', (f) => {
      if (replaced && f.version === replaced.version && !firstNew.has(f.instance)) {
        firstNew.set(f.instance, f);
        if (firstNew.size === 3) resolve();
      }
    });
  });
  mux.start();
  await frameAfter(mux, (f) => f.instance === 2 && f.index >= 5);
  replaced = await upload('mswap', 'tree.mtex');
  assert.notEqual(replaced.version, first.version);
  const timeout = new Promise((_, reject) => setTimeout(() => reject(new Error('no frame of the new version in 20 s')), 20000).unref());
  await Promise.race([allNew, timeout]);
  mux.stop();
  assert.equal(versions.length, 1);
  assert.equal(versions[0].previous, first.version);
  assert.equal(versions[0].version, replaced.version);
  assert.equal(versions[0].following, true);
  for (const [i, f] of firstNew) assert.equal(f.index, 0, `instance ${i} restarts its sequence`);
  assert.equal(sessions.length, 1);   // the session instance plays the new version in a new session
  assert.equal(sessions[0].instance, 2);
  assert.notEqual(sessions[0].session, session.session);
  assert.equal(mux.instances[2].session, sessions[0].session);
  assert.deepEqual(errors, []);
});
