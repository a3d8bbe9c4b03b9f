// MotexGpuField in headless Chromium (software GL) against the REAL motexd: 256 and 1,024 flag
// instances over ONE multiplexed weights stream, one draw call each; the positions the vertex
// shader forms (read back from a float render target, same GLSL as the draw) equal
// frames?format=pc2 of each instance's seed at the index it shows; takes the README screenshot.
//
//   node --test tests/browser/gpu_field.test.mjs      (MOTEXD=path/to/motexd, CHROMIUM=...)
//
// Needs clients/js/node_modules (npm ci) and /usr/bin/chromium; ctest browser_gpu_field skips (77)
// without them.
import assert from 'node:assert/strict';
import { copyFileSync, mkdirSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { after, before, test } from 'node:test';

import { makeWorkdir, startMotexd } from '../../clients/js/test/harness.mjs';
import { CHROMIUM_ARGS, chromium, repo, startPageServer } from './gpu_field_harness.mjs';

const artifacts = resolve(process.env.MOTEX_ARTIFACTS || join(repo, 'build', 'test-artifacts'));

let pages, work, d, browser;
before(async () => {
  pages = await startPageServer();
  const origin = `http://127.0.0.1:${pages.address().port}`;
  work = makeWorkdir();
  d = await startMotexd(work, ['--cors-origins', origin]);
  d.origin = origin;
  browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', headless: true, args: CHROMIUM_ARGS });
});
after(async () => {
  await browser?.close();
  await d?.stop();
  pages?.close();
  work?.remove();
});

async function openField(options) {
  const page = await browser.newPage({ viewport: { width: 960, height: 540 } });
  const problems = [];
  page.on('pageerror', (e) => problems.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') problems.push(m.text()); });
  await page.goto(`${d.origin}/`);
  await page.waitForFunction(() => window.ready === true);
  await page.evaluate((o) => window.startField(o), { base: d.base, ...options });
  return { page, problems };
}

// pc2 frame `index` of `seed` (the reference: the frames the player plays, exact).
async function pc2Frame(seed, index) {
  const res = await fetch(`${d.base}/v1/textures/flag/frames?n=${index + 1}&seed=${seed}&format=pc2`);
  assert.equal(res.status, 200);
  const buf = Buffer.from(await res.arrayBuffer());
  const V = buf.readInt32LE(16);
  const at = 32 + index * V * 12;
  return new Float32Array(buf.buffer.slice(buf.byteOffset + at, buf.byteOffset + at + V * 12));
}

async function assertDrawnEqualsPc2(page, instances, precision) {
  const detail = await (await fetch(`${d.base}/v1/textures/flag`)).json();
  const diag = detail.metadata?.stats?.diagonal ?? detail.stats?.diagonal;
  const bits = detail.metadata?.draco?.quantization_bits ?? 14;
  assert.ok(diag > 0);
  const got = await page.evaluate((i) => window.readBack(i), instances);
  for (const g of got) {
    assert.ok(g.index >= 0, `instance ${g.instance} shows a frame`);
    const ref = await pc2Frame(g.seed, g.index);
    assert.equal(g.positions.length, ref.length, `instance ${g.instance}: vertex count`);
    // exact basis: float32 sums (weights of a few units); stored: the Draco quantization, as
    // viewer_weights.test.mjs.
    const w = Math.max(1, g.terms.reduce((s, t) => s + Math.abs(t.weight), 0));
    const limit = precision === 'exact' ? w * 2e-6 * diag
      : w * (Math.sqrt(3) / 2) * (diag / ((1 << bits) - 1)) + 1e-6 * diag;
    let worst = 0;
    for (let v = 0; v < ref.length; v += 3) {
      worst = Math.max(worst, Math.hypot(g.positions[v] - ref[v], g.positions[v + 1] - ref[v + 1], g.positions[v + 2] - ref[v + 2]));
    }
    assert.ok(worst <= limit, `instance ${g.instance} (seed ${g.seed}, frame ${g.index}): ${worst} > ${limit}`);
  }
  return got;
}

test('256 instances, one mux, one draw call: drawn positions = pc2 of each seed; README screenshot', async () => {
  const { page, problems } = await openField({ K: 256, seed: 500, precision: 'exact', fps: 30 });
  const r = await page.evaluate(() => window.renderFrames(20));
  assert.equal(r.calls, 1, 'one draw call for 256 instances');
  assert.equal(r.connects, 1, 'one connection');
  const shown = await page.evaluate(() => window.shownIndices());
  assert.ok(shown.every((i) => i >= 0), `every instance plays (${shown.filter((i) => i < 0).length} do not)`);
  mkdirSync(artifacts, { recursive: true });
  await page.screenshot({ path: join(artifacts, 'gpu-field-256.png') });
  const got = await assertDrawnEqualsPc2(page, [0, 1, 137, 255], 'exact');
  // The instances are different sequences (not one frame drawn 256 times).
  assert.ok(new Set(got.map((g) => JSON.stringify(g.terms))).size > 1, JSON.stringify(got.map((g) => g.terms)));
  if (process.env.MOTEX_UPDATE_SCREENSHOT) copyFileSync(join(artifacts, 'gpu-field-256.png'), join(repo, 'docs', 'gpu-field-256.png'));
  await page.evaluate(() => window.stopField());
  await page.close();
  assert.deepEqual(problems, []);
});

test('1,024 instances with the stored basis: one draw call, every instance plays, drawn = pc2', async () => {
  const { page, problems } = await openField({ K: 1024, seed: 9000, precision: 'stored', fps: 30, width: 320, height: 180 });
  const r = await page.evaluate(() => window.renderFrames(10));
  assert.equal(r.calls, 1, 'one draw call for 1,024 instances');
  const shown = await page.evaluate(() => window.shownIndices());
  assert.ok(shown.every((i) => i >= 0), `every instance plays (${shown.filter((i) => i < 0).length} do not)`);
  await assertDrawnEqualsPc2(page, [3, 511, 1023], 'stored');
  await page.evaluate(() => window.stopField());
  await page.close();
  assert.deepEqual(problems, []);
});
