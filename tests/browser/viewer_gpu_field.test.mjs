#!/usr/bin/env node
// Browser test of the viewer's field on the GPU against the REAL motexd, in headless Chromium:
//
//   node tests/browser/viewer_gpu_field.test.mjs [path/to/motexd]      (or MOTEXD=path/to/motexd)
//
// A field of 256 flag instances (the flag offers encoding=weights) must be ONE multiplexed
// stream (the page's own requests are counted: one POST /v1/textures/flag/streams, no
// per-instance stream), drawn by ONE draw call (renderer.info of the field alone), every instance
// advancing; a real click on the heatmap makes the selected instance (a session instance of the
// mux) land on the clicked frame; a new selection reopens the mux once with every instance's
// cursor (no instance restarts) and the click steers the new one; a click in the 3D view selects
// an instance; pause freezes the field; a restart with a new seed plays a new field; a
// texture replaced in the library (a new version, another mesh) is followed (new basis, new
// heatmap), a texture removed shows the banner. Without weights, the per-instance field (≤ 64);
// with a basis the GPU's textures cannot hold, the same, with the reason in the banner.

import { copyFileSync, renameSync, rmSync } from 'node:fs';
import { join } from 'node:path';
import { artifacts, fail, finish, openPage, pass, setup, sleep } from './viewer_harness.mjs';

const K = 256;

const field = (page) => page.evaluate(() => window.motexViewer.gpuField);
const shownIndices = (page) => page.evaluate(() => window.motexViewer.gpuShownIndices());

/** Clicks the heatmap column of frame `to`; resolves with the landing, or throws when none comes
 *  within 8 s of the last click (12 s in all: up to two clicks of 2 s each, then 8 s). */
// A click the page never turned into a request (seen under load, about one run in five on a
// busy 2-core machine: pendingRequest stayed null, no transition asked) is clicked once more,
// at a point computed again; the result says so. A request that never lands still fails.
async function clickAndLand(page, to) {
  const t0 = await page.evaluate(() => performance.now());
  let clicks = 0;
  while (clicks < 2) {
    ++clicks;
    const p = await page.evaluate((c) => window.motexViewer.heatmapPoint(c), to);
    await page.mouse.click(p.x, p.y);
    const asked = await page.waitForFunction(({ to, t0 }) => {
      const s = window.motexViewer.gpuField?.instance;
      return s?.pendingRequest?.to === to || (s?.lastOnDemandTransition?.to === to && s.lastOnDemandTransition.at >= t0);
    }, { to, t0 }, { timeout: 2000, polling: 20 }).then(() => true, () => false);
    if (asked) break;
  }
  const h = await page.waitForFunction(({ to, t0 }) => {
    const s = window.motexViewer.gpuField?.instance;
    const t = s?.lastOnDemandTransition;
    return t && t.to === to && t.at >= t0 ? { t, index: s.index, session: s.session } : null;
  }, { to, t0 }, { timeout: 8000, polling: 20 });
  const landed = await h.jsonValue();
  // The landing frame the field drew: the clicked source frame alone.
  const terms = landed.t.terms || [];
  landed.exact = terms.length === 1 && terms[0].frame === to && Math.abs(terms[0].weight - 1) < 1e-6;
  return { ...landed, t0, clicks };
}

async function main() {
  const up = await setup('browser viewer gpu field', 'motexd-gpu-field.log');
  if (!up) return;
  const { base, browser, library } = up;
  const { page, errors } = await openPage(browser);
  const requests = { mux: [], single: [], sessions: 0 };
  page.on('request', (r) => {
    const path = new URL(r.url()).pathname;
    if (/^\/v1\/textures\/[^/]+\/streams$/.test(path)) requests.mux.push(`${r.method()} ${path}`);
    else if (/^\/v1\/sessions\/[^/]+\/(stream|frames)$/.test(path)) requests.single.push(path);
    else if (path === '/v1/sessions' && r.method() === 'POST') requests.sessions++;
  });
  const flag = (await (await fetch(`${base}/v1/textures/flag`)).json());
  const frames = flag.frames;

  // 1. Field mode with K instances on a weights texture: the GPU path, every instance playing.
  await page.goto(`${base}/?texture=flag&mode=field&count=${K}`);
  try {
    await page.waitForFunction((k) => {
      const v = window.motexViewer;
      const idx = v?.ready && v.fieldPath === 'gpu' && v.gpuField?.version ? v.gpuShownIndices() : null;
      return idx && idx.length === k && idx.every((i) => i >= 0);
    }, K, { timeout: 20_000, polling: 100 });
    const f = await field(page);
    pass(`field of ${K} plays on the GPU path`, `${f.count} instances, version ${f.version}, maxTextureSize ${f.maxTextureSize}`);
  } catch (e) {
    const f = await field(page).catch(() => null);
    const path = await page.evaluate(() => window.motexViewer?.fieldPath).catch(() => null);
    fail(`field of ${K} plays on the GPU path`, `${e.message.split('\n')[0]}; path ${path}; ${JSON.stringify(f)}`);
    return finish(1);
  }

  // 2. One multiplexed stream for all of them, no per-instance stream.
  {
    const f = await field(page);
    const ok = requests.mux.length === 1 && requests.single.length === 0 && f.opens === 1 && requests.sessions === 1;
    (ok ? pass : fail)('one multiplexed stream carries every instance',
      `${requests.mux.length} mux requests (${requests.mux.join(', ')}), ${requests.single.length} per-instance streams, `
      + `${requests.sessions} session (the selected instance), ${f.connects} connects`);
  }

  // 3. One draw call: the field alone draws with one call; the frame with the ground grid two.
  {
    const calls = await page.evaluate(() => window.motexViewer.gpuFieldDrawCalls());
    const scene = await page.evaluate(() => window.motexViewer.renderCalls);
    (calls === 1 && scene !== null && scene <= 2 ? pass : fail)(`the field of ${K} is one draw call`,
      `field alone ${calls} call(s), whole frame ${scene} (ground grid + field)`);
  }

  // The topology mesh was decoded by the WebAssembly Draco decoder (the asm.js one is the fallback).
  {
    const build = await page.evaluate(() => window.motexViewer.dracoBuild);
    (build === 'wasm' ? pass : fail)('the topology was decoded by the WebAssembly Draco decoder', `decoder build: ${build}`);
  }

  // 4. Frames advance for every instance; the selected one is highlighted.
  {
    const a = await shownIndices(page);
    await sleep(1000);
    const b = await shownIndices(page);
    const moved = b.filter((x, i) => x >= a[i] + 5).length;
    const back = b.filter((x, i) => x < a[i]).length;
    const f = await field(page);
    (moved === K && back === 0 ? pass : fail)('every instance advances',
      `${moved}/${K} advanced ≥ 5 frames in 1 s (median +${b.map((x, i) => x - a[i]).sort((x, y) => x - y)[K >> 1]}), ${back} went back`);
    const differs = f.selectedColor && f.otherColor && f.selectedColor.some((c, i) => Math.abs(c - f.otherColor[i]) > 0.05);
    (differs ? pass : fail)('the selected instance has its own colour',
      `selected ${JSON.stringify(f.selectedColor)}, next ${JSON.stringify(f.otherColor)}`);
  }
  await page.screenshot({ path: join(artifacts, 'viewer-gpu-field.png') }).catch(() => {});

  // 5. A heatmap click: the selected instance (a session instance) lands on the clicked frame.
  try {
    const s = (await field(page)).instance;
    const to = (s.sourceFrame + Math.floor(frames / 2)) % frames;
    const landed = await clickAndLand(page, to);
    (landed.exact && landed.index === 0 && landed.session ? pass : fail)(
      'heatmap click: the selected instance lands on the clicked frame',
      `instance ${landed.index} (session ${landed.session}) asked ${to}, landed at stream index ${landed.t.index} `
      + `after ${(landed.t.at - landed.t0).toFixed(0)} ms (${landed.clicks} click(s)), drawn terms ${JSON.stringify(landed.t.terms)}`);
  } catch (e) {
    fail('heatmap click: the selected instance lands on the clicked frame',
      `${e.message.split('\n')[0]}; ${JSON.stringify((await field(page).catch(() => null))?.instance)}`);
  }

  // 6. A new selection reopens the mux once, from every instance's cursor (nobody restarts), and
  // the heatmap steers the new selected instance.
  try {
    const before = await shownIndices(page);
    await page.evaluate(() => window.motexViewer.select(7));
    await page.waitForFunction(() => {
      const f = window.motexViewer.gpuField;
      return f.opens === 2 && f.instance.index === 7 && f.instance.session && f.instance.streamIndex >= 0;
    }, null, { timeout: 8000, polling: 50 });
    await sleep(500);
    const after = await shownIndices(page);
    const back = after.filter((x, i) => x < before[i]).length;
    const f = await field(page);
    (requests.mux.length === 2 && requests.mux[1].startsWith('POST') && back === 0 && requests.single.length === 0 ? pass : fail)(
      'a new selection reopens the one stream from the cursors',
      `${requests.mux.length} mux requests (${requests.mux.join(', ')}), ${back} instances went back, opens ${f.opens}`);
    const to = (f.instance.sourceFrame + Math.floor(frames / 3)) % frames;
    const landed = await clickAndLand(page, to);
    (landed.exact && landed.index === 7 ? pass : fail)('heatmap click steers the newly selected instance',
      `instance ${landed.index} asked ${to}, landed after ${(landed.t.at - landed.t0).toFixed(0)} ms (${landed.clicks} click(s)), drawn terms ${JSON.stringify(landed.t.terms)}`);
  } catch (e) {
    fail('a new selection reopens the one stream from the cursors', `${e.message.split('\n')[0]}; ${JSON.stringify(await field(page).catch(() => null))}`);
  }

  // 6b. A click on an instance in the 3D view selects it (the ray meets the field's grid).
  {
    const target = 3 * 16 + 9;   // row 3, column 9 of the 16 × 16 grid
    const p = await page.evaluate((i) => window.motexViewer.gpuInstancePoint(i), target);
    await page.mouse.click(p.x, p.y);
    let sel = null;
    try {
      await page.waitForFunction((i) => window.motexViewer.selected === i && window.motexViewer.gpuField.instance.session, target, { timeout: 8000 });
      sel = target;
    } catch {
      sel = await page.evaluate(() => window.motexViewer.selected);
    }
    (sel === target ? pass : fail)('a click on an instance selects it', `clicked instance ${target} at (${p.x.toFixed(0)}, ${p.y.toFixed(0)}), selected ${sel}`);
  }

  // 7. Pause freezes the field (its stream closed); play resumes it.
  {
    await page.evaluate(() => window.motexViewer.setPaused(true));
    await sleep(400);
    const a = await shownIndices(page);
    await sleep(600);
    const b = await shownIndices(page);
    await page.evaluate(() => window.motexViewer.setPaused(false));
    let resumed = false;
    try {
      await page.waitForFunction((b) => window.motexViewer.gpuShownIndices().every((x, i) => x > b[i]), b, { timeout: 8000, polling: 100 });
      resumed = true;
    } catch { /* reported below */ }
    const frozen = b.every((x, i) => x === a[i]);
    (frozen && resumed ? pass : fail)('pause freezes the field, play resumes every instance',
      `frozen ${frozen}, resumed ${resumed}, ${requests.mux.length} mux requests`);
  }

  // 7b. Restart with another seed (a new field, its own material and basis textures): plays again.
  try {
    const muxBefore = requests.mux.length;
    await page.evaluate(() => window.motexViewer.setSeed('5'));
    await page.waitForFunction((k) => {
      const v = window.motexViewer;
      const idx = v.gpuField?.version && v.gpuField.opens === 1 ? v.gpuShownIndices() : null;
      return idx && idx.length === k && idx.every((i) => i >= 0);
    }, K, { timeout: 15_000, polling: 100 });
    const calls = await page.evaluate(() => window.motexViewer.gpuFieldDrawCalls());
    const f = await field(page);
    (calls === 1 && requests.mux.length === muxBefore + 1 && f.instance.seed === String(5 + f.selected) ? pass : fail)('restart with a new seed: a new field plays',
      `${requests.mux.length - muxBefore} new mux request(s), ${calls} draw call(s), selected instance ${f.selected} has seed ${f.instance.seed} (5 + ${f.selected})`);
  } catch (e) {
    fail('restart with a new seed: a new field plays', `${e.message.split('\n')[0]}; ${JSON.stringify(await field(page).catch(() => null))}`);
  }

  // 8. The flag replaced by another mesh (tree.mtex written over flag.mtex in the library): the
  // field follows the new version (its basis uploaded, every instance playing it), still one
  // stream at a time, and the heatmap shows the new texture.
  {
    const name = 'a replaced texture: the field plays the new version';
    const opensBefore = (await field(page)).opens;
    const tmp = join(library, '.flag.mtex.tmp');
    copyFileSync(join(library, 'tree.mtex'), tmp);
    renameSync(tmp, join(library, 'flag.mtex'));   // atomic, as an upload does
    try {
      const h = await page.waitForFunction((old) => {
        const v = window.motexViewer;
        const f = v.gpuField;
        const idx = f?.version && f.version !== old ? v.gpuShownIndices() : null;
        return idx && idx.every((i) => i >= 0) && v.version === f.version ? { version: f.version, heatmap: v.version, frames: v.frames } : null;
      }, (await field(page)).version, { timeout: 15_000, polling: 200 });
      const got = await h.jsonValue();
      const now = (await (await fetch(`${base}/v1/textures/flag`)).json());
      const f = await field(page);
      (got.version === now.version && got.frames === now.frames && f.opens === opensBefore + 1 && requests.single.length === 0 ? pass : fail)(name,
        `version ${got.version} (served ${now.version}), heatmap of ${got.frames} frames, ${f.opens - opensBefore} reopen(s)`);
    } catch (e) {
      fail(name, `${e.message.split('\n')[0]}; ${JSON.stringify(await field(page).catch(() => null))}`);
    }
  }

  if (errors.length === 0) pass('no console errors');
  else fail('no console errors', `${errors.length}: ${errors.slice(0, 5).join(' | ')}`);

  // 9. The texture removed: the banner says so (after the console check: the retries' 404s are
  // logged by the browser).
  {
    rmSync(join(library, 'flag.mtex'));
    try {
      const h = await page.waitForFunction(() => {
        const b = window.motexViewer.banner;
        return b.visible && /removed/.test(b.text) ? b.text : null;
      }, null, { timeout: 10_000, polling: 200 });
      pass('a removed texture: the banner says so', await h.jsonValue());
    } catch (e) {
      fail('a removed texture: the banner says so', `${e.message.split('\n')[0]}; ${JSON.stringify(await page.evaluate(() => window.motexViewer.banner))}`);
    }
  }
  // 10. Without weights (encoding=delta asked for, the tree texture) the field is the
  // per-instance path, capped at 64, and the banner says why.
  try {
    await page.evaluate(async () => {
      const v = window.motexViewer;
      v.setEncoding('delta');
      v.setCount(100);
      await v.selectTexture('tree');
    });
    const h = await page.waitForFunction(() => {
      const v = window.motexViewer;
      return v.texture === 'tree' && v.fieldPath === 'instances' && v.banner.visible ? { count: v.count, banner: v.banner.text } : null;
    }, null, { timeout: 10_000, polling: 100 });
    const got = await h.jsonValue();
    (got.count === 64 && /100 instances need encoding=weights/.test(got.banner) ? pass : fail)(
      'no weights: the per-instance field, capped at 64', `${got.count} instances, banner "${got.banner}"`);
  } catch (e) {
    fail('no weights: the per-instance field, capped at 64', e.message.split('\n')[0]);
  }
  // 11. A basis the GPU's textures cannot hold (?gpuTextureLimit=1 pretends so): the field falls
  // back to the per-instance path and the banner says why.
  try {
    await page.evaluate(() => {
      const v = window.motexViewer;
      v.setGpuTextureLimit(1);
      v.setEncoding('auto');   // the tree offers weights: the GPU field first
    });
    const h = await page.waitForFunction(() => {
      const v = window.motexViewer;
      return v.fieldPath === 'instances' && /maxTextureSize is 1/.test(v.banner.text) ? { count: v.count, banner: v.banner.text } : null;
    }, null, { timeout: 10_000, polling: 100 });
    const got = await h.jsonValue();
    const wentGpu = await page.evaluate(() => window.motexViewer.bannerHistory.some((b) => b.source === 'gpu-field'));
    (got.count === 64 && wentGpu ? pass : fail)('a basis too big for the GPU: the per-instance field instead',
      `${got.count} instances, banner "${got.banner}"`);
  } catch (e) {
    fail('a basis too big for the GPU: the per-instance field instead',
      `${e.message.split('\n')[0]}; ${JSON.stringify(await page.evaluate(() => window.motexViewer.banner))}`);
  }
  return finish(0);
}

main().catch((e) => {
  fail('unexpected error', e.stack || String(e));
  finish(1);
});
