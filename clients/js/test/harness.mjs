// Test harness: a REAL motexd on an ephemeral loopback port (like tests/server_harness.h), and a
// loopback TCP relay in front of it that a test can cut or point at another motexd.
import { spawn } from 'node:child_process';
import { copyFileSync, existsSync, mkdirSync, mkdtempSync, readFileSync, readdirSync, renameSync, rmSync, statSync,
  writeFileSync } from 'node:fs';
import net from 'node:net';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const repo = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..', '..');
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/** One STREAM.md message: u32 length, u16 type, u16 reserved, then the payload. */
export function wireMessage(type, payload) {
  const out = new Uint8Array(8 + payload.byteLength);
  const v = new DataView(out.buffer);
  v.setUint32(0, payload.byteLength, true);
  v.setUint16(4, type, true);
  out.set(payload, 8);
  return out;
}

/** motexd from $MOTEXD (ctest sets it), else the first build dir's server/motexd; null if none. */
export function findMotexd() {
  if (process.env.MOTEXD) return resolve(process.env.MOTEXD);
  const builds = readdirSync(repo).filter((d) => d.startsWith('build')).map((d) => join(repo, d, 'server', 'motexd'));
  return builds.find((p) => existsSync(p)) || null;
}

export const TOKEN = 'client-test-token';

// The demo textures --demo builds, kept once per motexd binary: a sanitizer build takes tens of
// seconds to build them, and every test file starts its own daemons.
function demoCache() {
  const bin = findMotexd();
  if (!bin) return null;
  const key = `${bin}@${statSync(bin).mtimeMs}`.replace(/[^A-Za-z0-9]+/g, '_').slice(-120);
  return join(tmpdir(), `motex-client-demo-${key}`);
}
const DEMO = ['flag.mtex', 'tree.mtex'];

/** A temp folder with a library (the demo textures), a token file and a cursor key. */
export function makeWorkdir() {
  const dir = mkdtempSync(join(tmpdir(), 'motex-client-'));
  mkdirSync(join(dir, 'library'));
  const cache = demoCache();
  if (cache && DEMO.every((f) => existsSync(join(cache, f)))) {
    for (const f of DEMO) copyFileSync(join(cache, f), join(dir, 'library', f));
  }
  writeFileSync(join(dir, 'token'), TOKEN);
  writeFileSync(join(dir, 'cursor-key'), 'a-cursor-key-shared-by-replicas-0123456789');
  return { dir, library: join(dir, 'library'), remove: () => rmSync(dir, { recursive: true, force: true }) };
}

let counter = 0;

function keepDemo(library) {
  const cache = demoCache();
  if (!cache || DEMO.every((f) => existsSync(join(cache, f)))) return;
  mkdirSync(cache, { recursive: true });
  for (const f of DEMO) {
    if (!existsSync(join(library, f))) return;
    const tmp = join(cache, `${f}.tmp-${process.pid}`);
    copyFileSync(join(library, f), tmp);
    renameSync(tmp, join(cache, f));   // atomic: a reader never sees half a file
  }
}

/** Starts motexd over `work.library` (`--demo` builds flag and tree there). */
export async function startMotexd(work, extraArgs = []) {
  const bin = findMotexd();
  if (!bin) throw new Error('motexd not built (set MOTEXD)');
  const n = counter++;
  const portFile = join(work.dir, `port-${n}`);
  const args = ['--library', work.library, '--port', '0', '--port-file', portFile, '--demo', '--threads', '64',
    '--token-file', join(work.dir, 'token'), '--cursor-key-file', join(work.dir, 'cursor-key'), ...extraArgs];
  const child = spawn(bin, args, { stdio: ['ignore', 'ignore', 'pipe'] });
  let log = '';
  child.stderr.on('data', (d) => { log += d; });
  const exited = new Promise((r) => child.once('exit', r));
  const deadline = Date.now() + 180_000;   // --demo builds the textures at the first start (slow under ASan)
  while (Date.now() < deadline) {
    if (child.exitCode !== null) throw new Error(`motexd exited: ${log}`);
    if (existsSync(portFile)) {
      const port = Number.parseInt(readFileSync(portFile, 'utf8'), 10);
      if (port > 0) {
        try {
          const r = await fetch(`http://127.0.0.1:${port}/readyz`);
          if (r.ok) {
            keepDemo(work.library);
            return {
              port, base: `http://127.0.0.1:${port}`, log: () => log,
              async stop(signal = 'SIGTERM') {
                if (child.exitCode !== null || child.signalCode !== null) return;
                child.kill(signal);
                const t = setTimeout(() => child.kill('SIGKILL'), 7000);
                await exited;
                clearTimeout(t);
              },
            };
          }
        } catch { /* not yet */ }
      }
    }
    await sleep(20);
  }
  child.kill('SIGKILL');
  throw new Error(`motexd did not become ready: ${log}`);
}

/** A TCP relay on an ephemeral loopback port to `targetPort`; cut() drops every connection. */
export async function startRelay(targetPort) {
  const sockets = new Set();
  const relay = { target: targetPort, connections: 0 };
  const server = net.createServer((client) => {
    relay.connections++;
    const upstream = net.connect(relay.target, '127.0.0.1');
    for (const s of [client, upstream]) {
      sockets.add(s);
      s.on('close', () => sockets.delete(s));
      s.on('error', () => {});
    }
    client.pipe(upstream);
    upstream.pipe(client);
    client.on('close', () => upstream.destroy());
    upstream.on('close', () => client.destroy());
  });
  await new Promise((r) => server.listen(0, '127.0.0.1', r));
  relay.port = server.address().port;
  relay.base = `http://127.0.0.1:${relay.port}`;
  relay.cut = () => { for (const s of sockets) s.destroy(); };
  relay.close = () => new Promise((r) => { relay.cut(); server.close(() => r()); });
  return relay;
}

/** Resolves when `stream` has emitted `count` frames (collected into the returned array). */
export function collect(stream, count, onEach = () => {}) {
  const frames = [];
  return {
    frames,
    done: new Promise((resolveDone, reject) => {
      stream.on('frame', (f) => {
        frames.push(f);
        onEach(f, frames.length);
        if (frames.length === count) resolveDone(frames);
      });
      stream.run().then(() => { if (frames.length < count) reject(new Error(`stream ended after ${frames.length} frames`)); }, reject);
    }),
  };
}

/** Largest |a - b| over two position arrays. */
export function maxDiff(a, b) {
  let m = 0;
  for (let i = 0; i < a.length; i++) m = Math.max(m, Math.abs(a[i] - b[i]));
  return m;
}

/** Bounding-box diagonal of xyz positions. */
export function diagonal(p) {
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < p.length; i += 3) {
    for (let k = 0; k < 3; k++) {
      lo[k] = Math.min(lo[k], p[i + k]);
      hi[k] = Math.max(hi[k], p[i + k]);
    }
  }
  return Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
}
