// Compiled by test/types.test.mjs with tsc --noEmit --strict: the declarations must type the
// README's example and the whole API surface a user touches.
import { MotexClient, MotexError, FrameFlags, NO_FRAME, type Frame, type Hello } from 'motex-client';
import { MotexField, MotexGpuField, MotexMesh, attachStream } from 'motex-client/three';
import { Mesh, MeshStandardMaterial, Scene } from 'three';

async function example(): Promise<void> {
  const client = new MotexClient({ baseUrl: 'http://127.0.0.1:8080', token: null });
  const textures = await client.textures();
  const id: string = textures[0].id;
  const topo = await client.topology(id, textures[0].version);
  const faces: number = topo.index.length / 3 + topo.faceCount;
  const session = await client.createSession({ texture: id, seed: '42' });
  const stream = client.stream({ session, encoding: 'weights', fps: 30, basisPrecision: 'exact' });
  stream.on('hello', (h: Hello) => console.log(h.version, h.basis?.url));
  stream.on('frame', (f: Frame) => {
    const p: Float32Array | null = f.positions;
    if (f.flags & FrameFlags.ON_DEMAND && f.sourceFrame !== NO_FRAME) console.log(p?.length, f.terms?.[0].weight);
  });
  stream.on('texture_removed', (e) => console.log(e.texture));
  stream.on('version', (e) => console.log(e.previous, e.version, e.following));
  stream.on('error', (e) => console.log(e instanceof MotexError ? e.status : e.message));
  stream.start();
  await stream.transition(10);
  const mesh = new MotexMesh(client.stream({ texture: id }), new MeshStandardMaterial());
  const field = new MotexField([client.stream({ texture: id }), client.stream({ texture: id, seed: 2 })], undefined, { columns: 2 });
  new Scene().add(mesh, field);
  const changed: boolean = field.update();
  const at: [number, number] = field.offset(1);
  console.log(changed, at, field.ranges?.[0].start);
  const detach: () => void = attachStream(new Mesh(), stream, { normals: false });
  detach();
  const end = await stream.run();
  console.log(end?.reason, faces);
  const n = await client.frames({ texture: id, n: 10, encoding: 'delta' });
  console.log(n.frames[0].index, n.hello.grid?.step, n.nextIndex);
  const basis = await client.basis(id);
  console.log(basis.frames.length);
  const mux = client.muxStream({ texture: id, instances: [{ seed: 7 }, { cursor: 'c' }, { session: session.session }, {}], fps: 30 });
  mux.on('hello', (h) => console.log(h.instances?.[0].seed, h.mux));
  mux.on('frame', (f) => console.log(f.instance, f.terms?.[0].frame));
  mux.on('cursor', (c) => console.log(c.instance, c.nextIndex, c.cursor));
  mux.on('end', (e) => console.log(e.instance, e.reason));
  mux.start();
  await mux.transition(2, 5);
  const ends = await mux.run();
  console.log(ends?.[0]?.reason, mux.instances[1].lastIndex, mux.live.length, mux.stats.bytes);
  const many = client.muxStream({ texture: id, instances: 1024, seed: '9', encoding: 'weights', positions: false });
  const gpu = new MotexGpuField(many, new MeshStandardMaterial(), { columns: 32, precision: 'exact' });
  await gpu.ready;
  const moved: boolean = gpu.update();
  const t0 = gpu.terms(0)[0]?.weight;
  console.log(moved, t0, gpu.shownIndex[0], gpu.offset(3)[1], gpu.count);
  const limited = new MotexGpuField(many, undefined, { renderer: { capabilities: { maxTextureSize: 8192 } } });
  limited.setColor(1, 0xffcc00);
  limited.setStream(client.muxStream({ texture: id, instances: [{ seed: '1' }, { session: 's' }], encoding: 'weights' }));
  const side: number = limited.maxTextureSize();
  console.log(side, limited.colors[3]);
  gpu.dispose();
}
void example;
