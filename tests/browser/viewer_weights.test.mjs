#!/usr/bin/env node
// Browser test of the viewer playing encoding=weights against the REAL motexd.
//
//   node tests/browser/viewer_weights.test.mjs [path/to/motexd]      (or MOTEXD=path/to/motexd)
//
// Needs what viewer.test.mjs needs (viewer_harness.mjs). The flag offers weights, so the viewer
// picks it by default and plays it on the GPU: the basis once, one shared morph geometry, each
// FRAME's terms as the mesh's morph influences. Checks that the influences are the terms received,
// that the positions three.js draws (base + Σ influence × target, from the mesh's own state) equal
// frames?format=pc2 of the same seed within the texture's Draco quantization, in single mode, in a
// field of 16 (the GPU field: one multiplexed stream, positions read back from the GPU) and with
// ?playback=cpu, and that the encoding control switches to draco.

import { join } from 'node:path';
import { artifacts, fail, finish, openPage, pass, setup, sleep } from './viewer_harness.mjs';

const FIELD = 16;
const SAMPLE_POINTS = 8;   // web/src/instance_mesh.js

const shown = (page, n) => page.evaluate((n) => window.motexViewer.instances.slice(0, n).map((i) => ({
  seed: i.seed, index: i.positionsIndex, samples: i.positionsSpread, terms: i.shownTerms, morph: i.morph,
  playback: i.playback, encoding: i.encoding, why: i.playbackWhy, err: i.lastError, bytesPerFrame: i.bytesPerFrame,
  decoded: i.framesDecoded })), n);

/** Worst distance of the shown samples from pc2 of the same seed and stream index, and its limit. */
async function against(base, texture, insts) {
  const detail = await (await fetch(`${base}/v1/textures/${texture}`)).json();
  const diag = detail.metadata?.stats?.diagonal ?? detail.stats?.diagonal;
  const bits = detail.metadata?.draco?.quantization_bits ?? 14;
  let worst = 0, ratio = 0, checked = 0;
  for (const inst of insts) {
    if (inst.index == null || !inst.samples.length || !inst.terms) continue;
    const res = await fetch(`${base}/v1/textures/${texture}/frames?n=${inst.index + 1}&seed=${inst.seed}&format=pc2`);
    const buf = Buffer.from(await res.arrayBuffer());
    const V = buf.readInt32LE(16);
    const at = buf.byteOffset + 32 + inst.index * V * 12;
    const frame = new Float32Array(buf.buffer.slice(at, at + V * 12));
    // The stored basis is the texture's Draco frames: each coordinate within half a quantization
    // step of the extent (≤ diagonal); a frame sums up to 4 of them with weights of either sign.
    const w = inst.terms.reduce((s, t) => s + Math.abs(t.weight), 0);
    const limit = Math.max(1, w) * (Math.sqrt(3) / 2) * (diag / ((1 << bits) - 1)) + 1e-6 * diag;
    for (let k = 0; k < SAMPLE_POINTS; k++) {
      const v = Math.floor(((k + 0.5) * V) / SAMPLE_POINTS);
      const d = Math.hypot(...[0, 1, 2].map((c) => frame[3 * v + c] - inst.samples[3 * k + c]));
      worst = Math.max(worst, d);
      ratio = Math.max(ratio, d / limit);
    }
    checked++;
  }
  return { worst, ratio, checked, diag, bits };
}

const sameTerms = (a, b) => a && b && a.length === b.length
  && a.every((t, i) => t.frame === b[i].frame && Math.abs(t.weight - b[i].weight) < 1e-6);

async function main() {
  const up = await setup('browser viewer weights', 'motexd-weights.log');
  if (!up) return;
  const { base, browser } = up;
  const { page, errors } = await openPage(browser);
  const basisRequests = [];
  page.on('request', (r) => { if (/\/v1\/textures\/[^/]+\/basis/.test(r.url())) basisRequests.push(r.url()); });
  const flag = (await (await fetch(`${base}/v1/textures`)).json()).textures.find((t) => t.id === 'flag');

  // 1. By default the viewer streams weights (the flag offers them) and plays them on the GPU.
  await page.goto(`${base}/?texture=flag`);
  let one = null;
  try {
    await page.waitForFunction(() => window.motexViewer?.ready === true
      && window.motexViewer.instances[0]?.framesApplied >= 30 && window.motexViewer.instances[0]?.morph, null, { timeout: 30_000 });
    [one] = await shown(page, 1);
    const ok = one.encoding === 'weights' && one.playback === 'gpu' && one.morph.targets === flag.frames;
    (ok ? pass : fail)('single mode plays encoding=weights on the GPU',
      `encodings offered ${JSON.stringify(flag.encodings)}, playing ${one.encoding}/${one.playback} (${one.why}), ${one.decoded} frames`);
  } catch (e) {
    [one] = await shown(page, 1).catch(() => [null]);
    fail('single mode plays encoding=weights on the GPU', `${e.message.split('\n')[0]}; ${JSON.stringify(one)}`);
  }

  // 2. The mesh's morph influences are the terms of the frame on screen, and the mesh moves.
  {
    let matched = 0, multi = 0, samples = 0;
    const seen = new Set();
    let bad = null;
    for (let k = 0; k < 20; k++) {
      const [s] = await shown(page, 1);
      samples++;
      if (sameTerms(s.morph?.active, s.terms)) matched++;
      else bad = bad || { active: s.morph?.active, terms: s.terms };
      if (s.terms?.length > 1) multi++;
      seen.add(s.samples.map((v) => v.toFixed(5)).join());
      await sleep(100);
    }
    const ok = matched === samples && seen.size >= 5;
    (ok ? pass : fail)('morph influences = the FRAME terms, and the mesh moves',
      `${matched}/${samples} samples matched (${multi} with several terms), ${seen.size} distinct positions${bad ? `; first mismatch ${JSON.stringify(bad)}` : ''}`);
  }

  // 3. What it draws equals pc2 of the same seed, within the Draco quantization of the basis.
  {
    const runs = [];
    for (let k = 0; k < 3; k++) {
      runs.push(...await shown(page, 1));
      await sleep(300);
    }
    const r = await against(base, 'flag', runs);
    const ok = r.checked === 3 && r.diag && r.ratio <= 1;
    (ok ? pass : fail)('single: drawn positions = pc2 of the same seed (within quantization)',
      `${r.checked} frames, worst ${r.worst.toExponential(2)} = ${r.ratio.toFixed(2)} of the limit (${r.bits}-bit, diagonal ${r.diag})`);
  }

  // 4. The overlay says weights on the GPU and a few dozen bytes per frame.
  {
    await sleep(300);   // the overlay refreshes every 250 ms
    const ov = await page.evaluate(() => ({ enc: document.getElementById('ov-encoding').textContent,
                                            bpf: document.getElementById('ov-frame-bytes').textContent }));
    const bytes = Number.parseFloat(ov.bpf);
    (/weights · GPU/.test(ov.enc) && / B$/.test(ov.bpf) && bytes > 36 && bytes <= 72 ? pass : fail)(
      'overlay: encoding and bytes per frame', `encoding "${ov.enc}", bytes/frame "${ov.bpf}"`);
  }

  // 4b. An on-demand transition (what a heatmap click asks for) lands in weights too: the
  // landing frame is its source frame alone.
  {
    const name = 'on-demand transition lands on the asked frame (weights)';
    try {
      const cur = await page.evaluate(() => window.motexViewer.instances[0].sourceFrame);
      const c = (cur + 60) % flag.frames;
      const t0 = await page.evaluate(() => performance.now());
      await page.evaluate((c) => window.motexViewer.requestTransition(0, c), c);
      const landed = await page.waitForFunction(({ c, t0 }) => {
        const i = window.motexViewer.instances[0];
        const t = i.lastOnDemandTransition;
        return t && t.to === c && t.at >= t0 ? { t, terms: i.shownTerms, index: i.positionsIndex } : null;
      }, { c, t0 }, { timeout: 5000, polling: 20 }).then((h) => h.jsonValue());
      // Polled every 20 ms, the landing frame is usually still the one on screen: then its terms are c alone.
      const alone = landed.index !== landed.t.index || sameTerms(landed.terms, [{ frame: c, weight: 1 }]);
      (alone ? pass : fail)(name, `asked ${c}, landed at stream index ${landed.t.index} after ${(landed.t.at - t0).toFixed(0)} ms; `
        + `terms then ${JSON.stringify(landed.terms)} (index ${landed.index})`);
    } catch (e) {
      fail(name, e.message.split('\n')[0]);
    }
  }

  // 5. A field of 16 on a weights texture plays on the GPU path (viewer_gpu_field.test.mjs has
  // the details): one multiplexed stream, and what the vertex shader forms (read back from the
  // GPU) equals pc2 of each instance's seed at the index it shows.
  const basisBefore = basisRequests.length;
  await page.selectOption('#mode', 'field');
  try {
    await page.waitForFunction((k) => {
      const v = window.motexViewer;
      const idx = v.fieldPath === 'gpu' && v.gpuField?.version ? v.gpuShownIndices() : null;
      return idx && idx.length === k && idx.every((i) => i >= 40);
    }, FIELD, { timeout: 30_000, polling: 250 });
    const f = await page.evaluate(() => window.motexViewer.gpuField);
    const fetched = basisRequests.length - basisBefore;
    (f.opens === 1 && f.count === FIELD && fetched <= 1 ? pass : fail)(`field of ${FIELD}: the GPU field, one stream`,
      `${f.count} instances, ${f.opens} multiplexed stream(s), basis fetched ${fetched}× more (the package's client: once per version)`);
    const all = await page.evaluate(() => window.motexViewer.gpuReadBack([0, 1, 2, 15]));
    const r = await against(base, 'flag', all);
    (r.checked === 4 && r.ratio <= 1 ? pass : fail)('field: drawn positions = pc2 of each seed (within quantization)',
      `${r.checked} instances read back from the GPU, worst ${r.worst.toExponential(2)} = ${r.ratio.toFixed(2)} of the limit`);
  } catch (e) {
    const f = await page.evaluate(() => window.motexViewer.gpuField).catch(() => null);
    fail(`field of ${FIELD}: the GPU field, one stream`, `${e.message.split('\n')[0]}; ${JSON.stringify(f)}`);
  }
  await page.screenshot({ path: join(artifacts, 'viewer-weights-field.png') }).catch(() => {});

  // 6. The encoding control: draco streams positions again (kilobytes per frame).
  await page.selectOption('#mode', 'single');
  await page.selectOption('#encoding', 'draco');
  try {
    await page.waitForFunction(() => window.motexViewer.instances[0]?.encoding === 'draco'
      && window.motexViewer.instances[0].framesApplied >= 10, null, { timeout: 20_000 });
    const [d] = await shown(page, 1);
    (d.bytesPerFrame > 1000 && !d.morph ? pass : fail)('encoding control switches to draco',
      `encoding ${d.encoding}, ${d.bytesPerFrame.toFixed(0)} bytes/frame (weights: ${one?.bytesPerFrame?.toFixed(0)})`);
  } catch (e) {
    fail('encoding control switches to draco', e.message.split('\n')[0]);
  }

  // 7. ?playback=cpu: the CPU fallback sums the basis and shows the same positions.
  await page.goto(`${base}/?texture=flag&playback=cpu`);
  try {
    await page.waitForFunction(() => window.motexViewer?.ready === true
      && window.motexViewer.instances[0]?.framesApplied >= 20 && window.motexViewer.instances[0]?.playback, null, { timeout: 30_000 });
    const runs = [];
    for (let k = 0; k < 3; k++) {
      runs.push(...await shown(page, 1));
      await sleep(300);
    }
    const r = await against(base, 'flag', runs);
    const ok = runs.every((i) => i.encoding === 'weights' && i.playback === 'cpu' && !i.morph) && r.checked === 3 && r.ratio <= 1;
    (ok ? pass : fail)('playback=cpu: weights summed on the CPU = pc2 (within quantization)',
      `${runs[0].playback} (${runs[0].why}), ${r.checked} frames, worst ${r.ratio.toFixed(2)} of the limit`);
  } catch (e) {
    fail('playback=cpu: weights summed on the CPU = pc2 (within quantization)', e.message.split('\n')[0]);
  }

  if (errors.length === 0) pass('no console errors');
  else fail('no console errors', `${errors.length}: ${errors.slice(0, 5).join(' | ')}`);
  return finish(0);
}

main().catch((e) => {
  fail('unexpected error', e.stack || String(e));
  finish(1);
});
