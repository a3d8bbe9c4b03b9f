// motex-client under Node against a real motexd: wire bytes per frame (everything the stream
// sends, CURSOR and HELLO included) and the client's CPU time per frame to turn a FRAME into
// positions, for each encoding, on the same texture and seed, same run.
//
//   MOTEXD=build/server/motexd node clients/js/bench/client.mjs [texture=flag] [frames=2000]
import { MotexClient } from '../src/index.js';
import { makeWorkdir, startMotexd } from '../test/harness.mjs';

const texture = process.argv[2] || 'flag';
const n = Number(process.argv[3] || 2000);
const work = makeWorkdir();
const daemon = await startMotexd(work);
try {
  const info = (await new MotexClient({ baseUrl: daemon.base }).texture(texture));
  console.log(`${texture}: ${info.vertices} vertices, ${info.frames} source frames, ${n} frames, seed 1, node ${process.version}`);
  console.log('| encoding | bytes / frame (wire) | bytes / s per instance at 30 fps | client ms / frame (decode + reconstruct) |');
  console.log('|---|---|---|---|');
  for (const encoding of ['draco', 'delta', 'weights']) {
    const client = new MotexClient({ baseUrl: daemon.base });
    if (encoding === 'weights') await client.basis(texture);   // fetched once per version: not per frame
    const stream = client.stream({ texture, n, seed: 1, encoding, reconnect: false, positions: false });
    const frames = [];
    stream.on('frame', (f) => frames.push(f));
    await stream.run();
    const hello = stream.hello;
    const basis = encoding === 'weights' ? await client.basis(hello.basis) : null;
    const { FrameReconstructor } = await import('../src/positions.js');
    const r = new FrameReconstructor(await client.draco());
    const t0 = process.hrtime.bigint();
    for (const f of frames) r.positions(f, hello, basis);
    const ms = Number(process.hrtime.bigint() - t0) / 1e6 / frames.length;
    const perFrame = stream.stats.bytes / frames.length;
    console.log(`| ${encoding} | ${perFrame.toFixed(1)} | ${(perFrame * 30 / 1000).toFixed(1)} kB/s | ${ms.toFixed(3)} |`);
  }
} finally {
  await daemon.stop();
  work.remove();
}
