// Resume: a live stream cut by the network (a relay drops its connections) or ended by a
// motexd's shutdown (END `shutdown`, another motexd with the same cursor key behind the relay)
// continues the same sequence: no frame lost or repeated, positions equal the reference.
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';

import { FrameFlags, MotexClient } from '../src/index.js';
import { collect, makeWorkdir, maxDiff, startMotexd, startRelay } from './harness.mjs';

let work, a, relay;
const SEED = '777';

before(async () => {
  work = makeWorkdir();
  a = await startMotexd(work);
  relay = await startRelay(a.port);
});
after(async () => {
  await relay?.close();
  await a?.stop();
  work?.remove();
});

// The sequence for SEED, in one N-frame body, from the daemon itself.
async function reference(base, n, encoding) {
  return (await new MotexClient({ baseUrl: base }).frames({ texture: 'flag', n, seed: SEED, encoding })).frames;
}

function assertSameSequence(got, ref) {
  assert.equal(got.length, ref.length);
  for (let i = 0; i < ref.length; i++) {
    assert.equal(got[i].index, i, `frame ${i}: index`);
    assert.equal(got[i].sourceFrame, ref[i].sourceFrame, `frame ${i}: source frame`);
    assert.ok(maxDiff(got[i].positions, ref[i].positions) <= 1e-6, `frame ${i}: positions`);
  }
}

for (const encoding of ['draco', 'delta', 'weights']) {
  test(`${encoding}: a dropped connection resumes from the last cursor`, async () => {
    const total = 200;
    const ref = await reference(a.base, total, encoding);
    const client = new MotexClient({ baseUrl: relay.base, draco: undefined });
    const stream = client.stream({ texture: 'flag', seed: SEED, encoding, fps: 60, backoffMs: 50 });
    const reconnects = [];
    stream.on('reconnect', (r) => reconnects.push(r));
    const errors = [];
    stream.on('error', (e) => errors.push(e));
    const { done } = collect(stream, total, (f, n) => {
      // A CURSOR every 60 frames: the first cut comes before any (the seed restarts the
      // sequence), the second after one (frames past it are replayed and dropped).
      if (n === 45 || n === 130) relay.cut();
    });
    const frames = await done;
    stream.stop();
    await stream.run();
    assert.ok(reconnects.length >= 2, `reconnected ${reconnects.length} times`);
    assert.ok(errors.every((e) => e.isNetwork), errors.map((e) => e.message).join('; '));
    assertSameSequence(frames, ref);
  });
}

test('END shutdown: the stream resumes on another motexd with the same cursor key', async () => {
  const b = await startMotexd(work);
  try {
    const total = 150;
    const ref = await reference(a.base, total, 'delta');
    const client = new MotexClient({ baseUrl: relay.base });
    const stream = client.stream({ texture: 'flag', seed: SEED, encoding: 'delta', fps: 120, backoffMs: 50 });
    const ends = [];
    stream.on('reconnect', (r) => ends.push(r));
    let stopping = null;
    const { done } = collect(stream, total, (f, n) => {
      if (n === 60) {
        relay.target = b.port;   // new connections go to b ...
        stopping = a.stop();     // ... and a ends its streams with END shutdown
      }
    });
    const frames = await done;
    stream.stop();
    await stream.run();
    await stopping;
    assert.ok(ends.length >= 1);
    assertSameSequence(frames, ref);
  } finally {
    relay.target = b.port;
    a = b;   // after() stops it
  }
});

test('session stream: on-demand transition, and resume in a new session from the cursor', async () => {
  const client = new MotexClient({ baseUrl: relay.base });
  const session = await client.createSession({ texture: 'flag', seed: SEED });
  assert.equal(session.seed, SEED);
  const stream = client.stream({ session, encoding: 'delta', fps: 60, backoffMs: 50 });
  const sessions = [];
  stream.on('session', (s) => sessions.push(s.session));
  let asked = false;
  let landed = null;
  const { done } = collect(stream, 200, (f, n) => {
    if (n === 30 && !asked) {
      asked = true;
      stream.transition(100).catch((e) => assert.fail(e));
    }
    if (n === 80 || n === 150) relay.cut();
    if (!landed && f.flags & FrameFlags.ON_DEMAND && f.step === f.steps && f.steps > 0) landed = f;
  });
  const frames = await done;
  stream.stop();
  await stream.run();
  for (let i = 0; i < frames.length; i++) assert.equal(frames[i].index, i);
  assert.ok(landed, 'the on-demand transition landed');
  assert.equal(landed.sourceFrame, 100);
  assert.ok(sessions.length >= 1, 'resumed in a new session');
  assert.notEqual(sessions.at(-1), session.session);
});
