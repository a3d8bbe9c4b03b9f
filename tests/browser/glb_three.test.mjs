// frames?format=glb in three.js, in headless Chromium: a page on a second origin fetches the GLB
// from a real motexd (--cors-origins), loads it with GLTFLoader, renders it (WebGL2 morph
// targets, software GL) and plays its animation with an AnimationMixer; at every key the mesh's
// morphed positions (base + sum of mixer's morphTargetInfluences x targets, computed on the CPU
// from the loaded geometry) must equal the frames of the same request as format=pc2.
// A textured glTF source (fuzz/corpus/gltf/tiny-textured.glb) uploaded and built: its GLB loads
// with its UVs, both PNG textures decoded and its material's factors (issue 12).
//
//   node --test tests/browser/glb_three.test.mjs      (MOTEXD=path/to/motexd, CHROMIUM=...)
//
// Needs clients/js/node_modules (npm ci: playwright-core, three) and /usr/bin/chromium; ctest
// (browser_glb_three) reports it skipped (77) without them.
import assert from 'node:assert/strict';
import { createReadStream, existsSync, mkdirSync, statSync } from 'node:fs';
import http from 'node:http';
import { createRequire } from 'node:module';
import { dirname, extname, join, normalize, resolve } from 'node:path';
import { after, before, test } from 'node:test';
import { fileURLToPath } from 'node:url';

import { readFileSync } from 'node:fs';

import { TOKEN, makeWorkdir, startMotexd } from '../../clients/js/test/harness.mjs';

const repo = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const pkg = join(repo, 'clients', 'js');
const three = join(pkg, 'node_modules', 'three');
const artifacts = resolve(process.env.MOTEX_ARTIFACTS || join(repo, 'build', 'test-artifacts'));
const { chromium } = createRequire(join(pkg, 'package.json'))('playwright-core');

// The page: three as plain ES modules. run() returns, per asked key, the morphed positions.
const PAGE = `<!doctype html><html><head><meta charset="utf-8"><title>glb</title>
<script type="importmap">{"imports": {"three": "/three/build/three.module.js"}}</script></head>
<body style="margin:0"><script type="module">
import * as THREE from 'three';
import { GLTFLoader } from '/three/examples/jsm/loaders/GLTFLoader.js';
window.run = async (glbUrl, pc2Url) => {
  const out = { keys: [] };
  const res = await fetch(glbUrl);
  out.status = res.status;
  out.type = res.headers.get('content-type');
  const bytes = await res.arrayBuffer();
  const gltf = await new Promise((ok, fail) => new GLTFLoader().parse(bytes, '', ok, fail));
  // PC2 of the same request: "POINTCACHE2\0", version, points, start, rate, samples, frames.
  const pc2 = await (await fetch(pc2Url)).arrayBuffer();
  const head = new DataView(pc2);
  const points = head.getInt32(16, true);
  out.pc2Frames = head.getInt32(28, true);
  const frame = (k) => new Float32Array(pc2, 32 + k * points * 12, points * 3);
  let mesh = null;
  gltf.scene.traverse((o) => { if (o.isMesh && !mesh) mesh = o; });
  const geometry = mesh.geometry;
  out.targets = geometry.morphAttributes.position.length;
  out.normalTargets = geometry.morphAttributes.normal?.length ?? 0;
  out.relative = geometry.morphTargetsRelative;
  const clip = gltf.animations[0];
  const track = clip.tracks.find((t) => t.name.endsWith('.morphTargetInfluences'));
  out.trackKeys = track.times.length;
  // Tolerance: 1e-6 of the first frame's bounding-box diagonal.
  const f0 = frame(0), lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < f0.length; ++i) lo[i % 3] = Math.min(lo[i % 3], f0[i]), hi[i % 3] = Math.max(hi[i % 3], f0[i]);
  out.tolerance = 1e-6 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);

  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setSize(480, 360);
  document.body.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x000000);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 3));
  scene.add(gltf.scene);
  // glTF's default material is fully metallic (black without an environment): show the
  // morphed normals instead, which the int8 normal targets feed.
  mesh.material = new THREE.MeshNormalMaterial({ side: THREE.DoubleSide });
  geometry.computeBoundingSphere();
  const s = geometry.boundingSphere;
  const camera = new THREE.PerspectiveCamera(40, 480 / 360, s.radius * 0.01, s.radius * 100);
  camera.position.set(s.center.x, s.center.y, s.center.z + s.radius * 3.5);
  camera.lookAt(s.center);

  const mixer = new THREE.AnimationMixer(gltf.scene);
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;   // the last key stays, not frame 0 again
  action.play();
  const base = geometry.attributes.position, morphs = geometry.morphAttributes.position;
  let now = 0;
  for (let k = 0; k < track.times.length; ++k) {
    mixer.update(track.times[k] - now);   // played forward key by key, as a render loop does
    now = track.times[k];
    if (k % 50 === 0 || k === track.times.length - 1) renderer.render(scene, camera);
    // What the GPU draws, on the CPU: base + sum of influences x targets (morphTargetsRelative).
    const w = mesh.morphTargetInfluences, want = frame(k);
    let worst = 0;
    for (let v = 0; v < base.count; ++v)
      for (let c = 0; c < 3; ++c) {
        let x = base.getComponent(v, c);
        for (let t = 0; t < morphs.length; ++t) if (w[t] !== 0) x += w[t] * morphs[t].getComponent(v, c);
        worst = Math.max(worst, Math.abs(x - want[3 * v + c]));
      }
    out.keys.push({ k, worst, nonzero: w.filter((x) => x !== 0).length });
  }
  // Something was drawn: pixels brighter than the background.
  const gl = renderer.getContext();
  const px = new Uint8Array(480 * 360 * 4);
  gl.readPixels(0, 0, 480, 360, gl.RGBA, gl.UNSIGNED_BYTE, px);
  out.lit = 0;
  for (let i = 0; i < px.length; i += 4) if (px[i] + px[i + 1] + px[i + 2] > 30) ++out.lit;
  return out;
};
// A textured GLB (a glTF source's UVs and material, issue 12): what three made of its surface.
window.surface = async (glbUrl) => {
  const bytes = await (await fetch(glbUrl)).arrayBuffer();
  const gltf = await new Promise((ok, fail) => new GLTFLoader().parse(bytes, '', ok, fail));
  let mesh = null;
  gltf.scene.traverse((o) => { if (o.isMesh && !mesh) mesh = o; });
  const m = mesh.material, g = mesh.geometry;
  const renderer = new THREE.WebGLRenderer({ preserveDrawingBuffer: true });
  renderer.setSize(240, 180);
  document.body.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 3));
  scene.add(gltf.scene);
  g.computeBoundingSphere();
  const s = g.boundingSphere;
  const camera = new THREE.PerspectiveCamera(40, 240 / 180, s.radius * 0.01, s.radius * 100);
  camera.position.set(s.center.x, s.center.y, s.center.z + s.radius * 3.5);
  camera.lookAt(s.center);
  renderer.render(scene, camera);
  const uv = g.attributes.uv;
  return {
    vertices: g.attributes.position.count, uvCount: uv?.count ?? 0,
    uv: uv ? Array.from(uv.array.slice(0, 8)) : [],
    uvMorphs: g.morphAttributes.uv?.length ?? 0, targets: g.morphAttributes.position?.length ?? 0,
    type: m.type, name: m.name, roughness: m.roughness, metalness: m.metalness,
    map: m.map ? [m.map.image.width, m.map.image.height] : null,
    normalMap: m.normalMap ? [m.normalMap.image.width, m.normalMap.image.height] : null,
    doubleSided: m.side === THREE.DoubleSide, alphaTest: m.alphaTest,
  };
};
window.ready = true;
</script></body></html>`;

const TYPES = { '.js': 'text/javascript', '.mjs': 'text/javascript', '.html': 'text/html' };

function startPageServer() {
  const server = http.createServer((req, res) => {
    const path = decodeURIComponent(new URL(req.url, 'http://x').pathname);
    if (path === '/') {
      res.writeHead(200, { 'content-type': 'text/html' });
      return res.end(PAGE);
    }
    if (path.startsWith('/three/')) {
      const file = normalize(join(three, path.slice('/three/'.length)));
      if (file.startsWith(three) && existsSync(file) && statSync(file).isFile()) {
        res.writeHead(200, { 'content-type': TYPES[extname(file)] || 'application/octet-stream' });
        return createReadStream(file).pipe(res);
      }
    }
    res.writeHead(404);
    res.end();
  });
  return new Promise((r) => server.listen(0, '127.0.0.1', () => r(server)));
}

let work, pages, origin, daemon, browser;

before(async () => {
  pages = await startPageServer();
  origin = `http://127.0.0.1:${pages.address().port}`;
  work = makeWorkdir();
  daemon = await startMotexd(work, ['--cors-origins', origin]);
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking',
           '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
});
after(async () => {
  await browser?.close();
  await daemon?.stop();
  pages?.close();
  work?.remove();
});

test('frames?format=glb plays in three.js GLTFLoader + AnimationMixer: every key equals format=pc2', async () => {
  const n = 600, seed = 7;
  const query = `${daemon.base}/v1/textures/flag/frames?n=${n}&seed=${seed}`;
  const page = await browser.newPage();
  const problems = [];
  page.on('pageerror', (e) => problems.push(e.message));
  await page.goto(`${origin}/`);
  await page.waitForFunction(() => window.ready === true);
  const out = await page.evaluate(([g, p]) => window.run(g, p), [`${query}&format=glb`, `${query}&format=pc2`]);
  mkdirSync(artifacts, { recursive: true });
  await page.screenshot({ path: join(artifacts, 'glb-three.png') });
  await page.close();
  assert.deepEqual(problems, []);

  assert.equal(out.status, 200);
  assert.equal(out.type, 'model/gltf-binary');
  assert.equal(out.pc2Frames, n);
  const list = await (await fetch(`${daemon.base}/v1/textures`)).json();
  const flag = (Array.isArray(list) ? list : list.textures).find((t) => t.id === 'flag');
  assert.equal(out.targets, flag.frames - 1, 'one morph target per source frame but the base');
  assert.equal(out.normalTargets, out.targets, 'int8 normal targets loaded');
  assert.equal(out.relative, true);
  assert.equal(out.trackKeys, n);
  assert.ok(out.lit > 1000, `the mesh is drawn (${out.lit} lit pixels)`);
  assert.equal(out.keys.length, n);
  for (const key of out.keys) {
    assert.ok(key.worst <= out.tolerance, `key ${key.k}: off by ${key.worst} (tolerance ${out.tolerance})`);
    assert.ok(key.nonzero <= 4, `key ${key.k}: ${key.nonzero} non-zero weights`);
  }
  const blends = out.keys.filter((k) => k.nonzero >= 2).length;
  assert.ok(blends > 0, 'transitions were played');
  console.log(`# ${n} keys equal pc2 within ${out.tolerance}; ${blends} blends; ${out.lit} lit pixels`);
});

test('a textured glTF source, uploaded: frames?format=glb loads in three.js with its UVs, textures and material', async () => {
  // fuzz/corpus/gltf/tiny-textured.glb: the sheet of fuzz/tiny_textured.h (make_seeds writes it).
  const glb = readFileSync(join(repo, 'fuzz', 'corpus', 'gltf', 'tiny-textured.glb'));
  const up = await fetch(`${daemon.base}/v1/textures/sheet`, {
    method: 'PUT', body: glb, headers: { authorization: `Bearer ${TOKEN}`, 'content-type': 'model/gltf-binary' },
  });
  assert.equal(up.status, 202, await up.clone().text());
  const job = (await up.json()).id;
  let state;
  for (let i = 0; i < 1200 && !['done', 'failed'].includes(state?.state); ++i) {
    await new Promise((r) => setTimeout(r, 50));
    state = await (await fetch(`${daemon.base}/v1/jobs/${job}`)).json();
  }
  assert.equal(state.state, 'done', JSON.stringify(state));
  const page = await browser.newPage();
  const problems = [];
  page.on('pageerror', (e) => problems.push(e.message));
  await page.goto(`${origin}/`);
  await page.waitForFunction(() => window.ready === true);
  const out = await page.evaluate((u) => window.surface(u), `${daemon.base}/v1/textures/sheet/frames?n=90&seed=2&format=glb`);
  await page.close();
  assert.deepEqual(problems, []);
  assert.equal(out.uvCount, out.vertices);
  assert.deepEqual(out.uv.map((x) => Math.round(x * 1000) / 1000), [0, 0, 0.333, 0, 0.667, 0, 1, 0]);
  assert.equal(out.uvMorphs, 0, 'UVs are written once, not per target');
  assert.ok(out.targets > 0);
  assert.equal(out.type, 'MeshStandardMaterial');
  assert.equal(out.name, 'sheet');
  assert.ok(Math.abs(out.roughness - 0.7) < 1e-6 && out.metalness === 0);
  assert.deepEqual(out.map, [8, 8], 'the base color PNG decoded');
  assert.deepEqual(out.normalMap, [4, 4], 'the normal PNG decoded');
  assert.equal(out.doubleSided, true);
  assert.equal(out.alphaTest, 0.25);
  console.log(`# textured GLB: ${out.vertices} vertices with UVs, map ${out.map}, normalMap ${out.normalMap}`);
});
