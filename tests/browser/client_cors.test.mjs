// motex-client in headless Chromium from a page on a SECOND origin (another loopback port):
// with motexd --cors-origins naming that origin the page lists textures, reads live streams
// (delta, weights), steers a session and shows a MotexMesh; without the flag (or with another
// origin listed) the browser refuses it every answer.
//
//   node --test tests/browser/client_cors.test.mjs      (MOTEXD=path/to/motexd, CHROMIUM=...)
//
// Needs clients/js/node_modules (npm ci: playwright-core, three, draco3d) and /usr/bin/chromium;
// ctest (client_cors_browser) reports it skipped without them.
import assert from 'node:assert/strict';
import { createReadStream, existsSync, mkdirSync, readFileSync, statSync } from 'node:fs';
import http from 'node:http';
import { createRequire } from 'node:module';
import { dirname, extname, join, normalize, resolve } from 'node:path';
import { after, before, test } from 'node:test';
import { fileURLToPath } from 'node:url';

import { makeWorkdir, startMotexd } from '../../clients/js/test/harness.mjs';

const repo = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const pkg = join(repo, 'clients', 'js');
const three = join(pkg, 'node_modules', 'three');
const artifacts = resolve(process.env.MOTEX_ARTIFACTS || join(repo, 'build', 'test-artifacts'));
const { chromium } = createRequire(join(pkg, 'package.json'))('playwright-core');

// The page: the package as plain ES modules (no build step), three's asm.js Draco decoder.
const PAGE = `<!doctype html><html><head><meta charset="utf-8"><title>motex-client</title>
<script type="importmap">{"imports": {"motex-client": "/pkg/src/index.js", "motex-client/three": "/pkg/src/three.js",
  "three": "/three/build/three.module.js"}}</script>
<script src="/three/examples/jsm/libs/draco/draco_decoder.js"></script></head>
<body style="margin:0"><script type="module">
import { MotexClient, FrameFlags } from 'motex-client';
import { MotexMesh } from 'motex-client/three';
import * as THREE from 'three';
window.run = async (base) => {
  const out = { frames: {}, errors: [] };
  try {
    const client = new MotexClient({ baseUrl: base, draco: DracoDecoderModule() });
    const list = await client.textures();
    out.textures = list.map((t) => t.id);
    const flag = list.find((t) => t.id === 'flag');
    out.vertices = flag.vertices;
    for (const encoding of ['delta', 'weights']) {
      const s = client.stream({ texture: 'flag', seed: 5, encoding, fps: 60 });
      const got = [];
      await new Promise((resolve, reject) => {
        s.on('frame', (f) => { got.push({ index: f.index, source: f.sourceFrame, n: f.positions.length, x: f.positions[0] });
                               if (got.length === 20) resolve(); });
        s.on('error', (e) => out.errors.push(e.message));
        s.run().then(() => resolve(), reject);
      });
      s.stop();
      await s.run();
      out.frames[encoding] = got;
    }
    const session = await client.createSession({ texture: 'flag', seed: 9 });
    const s = client.stream({ session, fps: 60 });
    const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    renderer.setSize(480, 360);
    document.body.appendChild(renderer.domElement);
    const scene = new THREE.Scene();
    scene.background = new THREE.Color(0x20242a);
    scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 2.5));
    const mesh = new MotexMesh(s);
    scene.add(mesh);
    const camera = new THREE.PerspectiveCamera(40, 480 / 360, 0.01, 100);
    out.landed = await new Promise((resolve) => {
      let asked = false;
      s.on('frame', (f) => {
        if (!asked && f.index >= 10) { asked = true; s.transition(60).catch((e) => out.errors.push(e.message)); }
        if ((f.flags & FrameFlags.ON_DEMAND) && f.steps > 0 && f.step === f.steps) resolve(f.sourceFrame);
      });
      s.start();
    });
    await new Promise((r) => setTimeout(r, 50));   // the last frame's topology promise settles
    mesh.geometry.computeBoundingSphere();
    const sphere = mesh.geometry.boundingSphere;
    camera.position.set(sphere.center.x, sphere.center.y, sphere.center.z + sphere.radius * 3);
    camera.lookAt(sphere.center);
    renderer.render(scene, camera);
    out.meshVertices = mesh.geometry.getAttribute('position').count;
    out.meshIndices = mesh.geometry.index.count;
    mesh.dispose();
  } catch (e) {
    out.error = { name: e.name, status: e.status, code: e.code, message: e.message };
  }
  return out;
};
window.ready = true;
</script></body></html>`;

// The README's copy-paste example, as it is (its motexd address swapped for the test's).
function readmeExample(base) {
  const readme = readFileSync(join(pkg, 'README.md'), 'utf8');
  const m = readme.match(/<!-- example[^\n]*\n```html\n([\s\S]*?)\n```/);
  assert.ok(m, 'README has the example block');
  assert.ok(m[1].includes("'http://127.0.0.1:8080'"));
  return m[1].replace("'http://127.0.0.1:8080'", `'${base}'`);
}
let exampleBase = null;

const TYPES = { '.js': 'text/javascript', '.mjs': 'text/javascript', '.html': 'text/html', '.wasm': 'application/wasm' };

// The second origin: a static server for the page, the package and three.
function startPageServer() {
  const roots = { '/pkg/': pkg, '/three/': three,
    '/example/node_modules/motex-client/': pkg, '/example/node_modules/three/': three };
  const server = http.createServer((req, res) => {
    const path = decodeURIComponent(new URL(req.url, 'http://x').pathname);
    if (path === '/' || path === '/index.html') {
      res.writeHead(200, { 'content-type': 'text/html' });
      return res.end(PAGE);
    }
    if (path === '/example/' || path === '/example/index.html') {
      res.writeHead(200, { 'content-type': 'text/html' });
      return res.end(readmeExample(exampleBase));
    }
    for (const [prefix, root] of Object.entries(roots)) {
      if (!path.startsWith(prefix)) continue;
      const file = normalize(join(root, path.slice(prefix.length)));
      if (!file.startsWith(root) || !existsSync(file) || !statSync(file).isFile()) break;
      res.writeHead(200, { 'content-type': TYPES[extname(file)] || 'application/octet-stream' });
      return createReadStream(file).pipe(res);
    }
    res.writeHead(404);
    res.end();
  });
  return new Promise((r) => server.listen(0, '127.0.0.1', () => r(server)));
}

let work, pages, origin, withCors, withoutCors, otherCors, browser;

before(async () => {
  pages = await startPageServer();
  origin = `http://127.0.0.1:${pages.address().port}`;
  work = makeWorkdir();
  withCors = await startMotexd(work, ['--cors-origins', origin]);
  withoutCors = await startMotexd(work);
  otherCors = await startMotexd(work, ['--cors-origins', 'http://127.0.0.1:1']);
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking',
           '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-background-timer-throttling'],
  });
});
after(async () => {
  await browser?.close();
  for (const d of [withCors, withoutCors, otherCors]) await d?.stop();
  pages?.close();
  work?.remove();
});

async function runPage(base, screenshot = null) {
  const page = await browser.newPage();
  const problems = [];
  page.on('pageerror', (e) => problems.push(e.message));
  await page.goto(`${origin}/`);
  await page.waitForFunction(() => window.ready === true);
  const out = await page.evaluate((b) => window.run(b), base);
  if (screenshot) {
    mkdirSync(artifacts, { recursive: true });
    await page.screenshot({ path: join(artifacts, screenshot) });
  }
  await page.close();
  assert.deepEqual(problems, []);
  return out;
}

test('with --cors-origins naming the page: lists, live delta and weights streams, a session, a MotexMesh', async () => {
  const out = await runPage(withCors.base, 'client-cors.png');
  assert.equal(out.error, undefined, JSON.stringify(out.error));
  assert.ok(out.textures.includes('flag'));
  for (const encoding of ['delta', 'weights']) {
    const frames = out.frames[encoding];
    assert.equal(frames.length, 20);
    frames.forEach((f, i) => {
      assert.equal(f.index, i);
      assert.equal(f.n, out.vertices * 3);
      assert.ok(Number.isFinite(f.x));
    });
  }
  assert.deepEqual(out.frames.weights.map((f) => f.source), out.frames.delta.map((f) => f.source), 'same sequence');
  assert.equal(out.landed, 60, 'the on-demand transition landed on frame 60');
  assert.equal(out.meshVertices, out.vertices);
  assert.ok(out.meshIndices > 0);
  assert.deepEqual(out.errors, []);
});

test('the README example, as it is, plays a stream from the other origin', async () => {
  exampleBase = withCors.base;
  const page = await browser.newPage({ viewport: { width: 640, height: 400 } });
  const problems = [];
  page.on('pageerror', (e) => problems.push(e.message));
  await page.goto(`${origin}/example/`);
  await page.waitForFunction(() => /frame (\d+)$/.test(document.title) && Number(document.title.split(' ').pop()) >= 30,
                             null, { timeout: 30_000 });
  mkdirSync(artifacts, { recursive: true });
  await page.screenshot({ path: join(artifacts, 'client-readme-example.png') });
  assert.match(await page.title(), /^flag frame \d+$/);
  await page.close();
  assert.deepEqual(problems, []);
});

for (const [name, daemon] of [['without --cors-origins', () => withoutCors], ['with another origin listed', () => otherCors]]) {
  test(`${name}: the browser refuses the page every answer`, async () => {
    const out = await runPage(daemon().base);
    assert.ok(out.error, 'the page could not read the API');
    assert.equal(out.error.name, 'MotexError');
    assert.equal(out.error.status, 0);
    assert.equal(out.error.code, 'unreachable');
  });
}
