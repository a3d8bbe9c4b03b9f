#!/usr/bin/env node
// Browser test of the web viewer against the REAL motexd.
//
//   node tests/browser/viewer.test.mjs [path/to/motexd]        (or MOTEXD=path/to/motexd)
//
// Needs: web/node_modules (cd web && npm ci), web/dist (npm run build), /usr/bin/chromium.
// Starts motexd on a fresh temp library with --demo, opens the viewer in headless Chromium
// (software WebGL) and checks what a person would see. Artifacts (screenshots, motexd log) go to
// $MOTEX_ARTIFACTS or build/test-artifacts/. Prints one PASS/FAIL line per check and exits 0/1
// (77 = skipped when Chromium is absent). The harness: viewer_harness.mjs.

import { writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { artifacts, fail, finish, log, openPage, pass, setup, sleep } from './viewer_harness.mjs';

const FIELD = 16;

/** Pixel statistics of two screenshots, computed by the browser itself (no PNG decoder here). */
async function comparePngs(page, a, b, masks) {
  return page.evaluate(async ({ a, b, masks }) => {
    const load = async (b64) => createImageBitmap(await (await fetch(`data:image/png;base64,${b64}`)).blob());
    const [ia, ib] = await Promise.all([load(a), load(b)]);
    const w = ia.width;
    const h = ia.height;
    const pixels = (img) => {
      const c = new OffscreenCanvas(w, h);
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      return g.getImageData(0, 0, w, h).data;
    };
    const pa = pixels(ia);
    const pb = pixels(ib);
    const masked = (x, y) => masks.some((m) => x >= m.x && x < m.x + m.width && y >= m.y && y < m.y + m.height);
    const bg = [pa[0], pa[1], pa[2]];
    let n = 0;
    let differ = 0;
    let foreground = 0;
    const colours = new Set();
    for (let y = 0; y < h; y += 2) {
      for (let x = 0; x < w; x += 2) {
        if (masked(x, y)) continue;
        const i = (y * w + x) * 4;
        n++;
        const d = Math.abs(pa[i] - pb[i]) + Math.abs(pa[i + 1] - pb[i + 1]) + Math.abs(pa[i + 2] - pb[i + 2]);
        if (d > 24) differ++;
        const f = Math.abs(pa[i] - bg[0]) + Math.abs(pa[i + 1] - bg[1]) + Math.abs(pa[i + 2] - bg[2]);
        if (f > 60) foreground++;
        colours.add((pa[i] >> 3) << 10 | (pa[i + 1] >> 3) << 5 | (pa[i + 2] >> 3));
      }
    }
    return { n, differ: differ / n, foreground: foreground / n, colours: colours.size };
  }, { a: a.toString('base64'), b: b.toString('base64'), masks });
}

const snapshot = (page) => page.evaluate(() => {
  const v = window.motexViewer;
  return { mode: v.mode, texture: v.texture, frames: v.frames, count: v.count, instances: v.instances,
           banner: v.banner, decoder: v.decoder, streams: v.streams };
});

async function main() {
  const up = await setup('browser viewer', 'motexd.log');
  if (!up) return;
  const { base, browser } = up;
  const { page, errors: consoleErrors } = await openPage(browser);

  // The delta path (encoding=delta asked for: auto would pick weights, viewer_weights.test.mjs).
  // 1. The page loads, picks the flag and plays it on one mesh.
  await page.goto(`${base}/?texture=flag&encoding=delta`);
  try {
    await page.waitForFunction(() => window.motexViewer && window.motexViewer.ready === true, null, { timeout: 20_000 });
    await page.waitForFunction(() => window.motexViewer.instances[0]?.framesDecoded >= 30, null, { timeout: 20_000 });
    const s = await snapshot(page);
    pass('single mode plays', `texture ${s.texture}, ${s.instances[0].framesDecoded} frames decoded, source frame ${s.instances[0].sourceFrame}`);
  } catch (e) {
    const s = await snapshot(page).catch(() => null);
    fail('single mode plays', `${e.message.split('\n')[0]}; state ${JSON.stringify(s?.instances?.[0] ?? s)}`);
  }

  // 2. Field mode through the UI: 16 instances, each its own session and seed.
  await page.selectOption('#mode', 'field');
  let field = null;
  try {
    await page.waitForFunction((k) => window.motexViewer.count === k
      && window.motexViewer.instances.every((i) => i.framesDecoded >= 100), FIELD, { timeout: 45_000, polling: 250 });
    field = await snapshot(page);
    const decoded = field.instances.map((i) => i.framesDecoded);
    pass(`field of ${FIELD}: every instance decodes >= 100 frames`, `min ${Math.min(...decoded)}, max ${Math.max(...decoded)}`);
  } catch (e) {
    field = await snapshot(page).catch(() => null);
    fail(`field of ${FIELD}: every instance decodes >= 100 frames`,
         `${e.message.split('\n')[0]}; count ${field?.count}, decoded ${JSON.stringify(field?.instances?.map((i) => i.framesDecoded))}, `
         + `errors ${JSON.stringify(field?.instances?.map((i) => i.lastError).filter(Boolean).slice(0, 3))}`);
  }

  // 2b. The field streams delta frames (key + grid deltas), and what it shows is exact: sampled
  // vertices of the frame on screen equal the same stream index of a fresh frames?format=pc2
  // (raw float32) for the same seed, within the grid's error. Sessions start like a fresh stream
  // of their seed, and no on-demand transition has been asked for yet.
  {
    const SAMPLE_POINTS = 8;   // web/src/instance_mesh.js
    const r = await page.evaluate(() => window.motexViewer.instances.slice(0, 4).map((i) => ({
      seed: i.seed, index: i.frame?.index, samples: i.positionsSpread, encoding: i.encoding })));
    const diag = await (await fetch(`${base}/v1/textures/flag`)).json().then((d) => d.metadata?.stats?.diagonal ?? d.stats?.diagonal);
    let worst = 0, checked = 0, detail = '';
    for (const inst of r) {
      if (inst.index == null || !inst.samples.length) continue;
      const res = await fetch(`${base}/v1/textures/flag/frames?n=${inst.index + 1}&seed=${inst.seed}&format=pc2`);
      const buf = Buffer.from(await res.arrayBuffer());
      const V = buf.readInt32LE(16);
      const frame = new Float32Array(buf.buffer.slice(buf.byteOffset + 32 + inst.index * V * 12, buf.byteOffset + 32 + (inst.index + 1) * V * 12));
      for (let k = 0; k < SAMPLE_POINTS; k++) {
        const v = Math.floor(((k + 0.5) * V) / SAMPLE_POINTS);
        const d = Math.hypot(...[0, 1, 2].map((c) => frame[3 * v + c] - inst.samples[3 * k + c]));
        worst = Math.max(worst, d);
      }
      checked++;
    }
    const allDelta = r.every((i) => i.encoding === 'delta');
    const limit = 6e-4 * (diag || 1);   // the grid keeps every vertex within 5e-4 x diagonal
    detail = `encodings ${JSON.stringify([...new Set(r.map((i) => i.encoding))])}, ${checked} instances checked, `
      + `worst distance ${worst.toExponential(2)} (limit ${limit.toExponential(2)}, diagonal ${diag})`;
    (allDelta && checked >= 2 && diag && worst <= limit ? pass : fail)('field streams encoding=delta, exact to the grid', detail);
  }

  // 3. Two instances show different positions at the same moment.
  {
    let detail = 'never';
    let ok = false;
    for (let attempt = 0; attempt < 20 && !ok; attempt++) {
      const same = await page.evaluate(() => {
        const [a, b] = window.motexViewer.instances;   // read in one go: the same moment
        return { a: a.positionsSpread, b: b.positionsSpread, ca: a.positionsChecksum, cb: b.positionsChecksum,
                 fa: a.sourceFrame, fb: b.sourceFrame, seeds: [a.seed, b.seed] };
      });
      const diff = same.a.length && same.a.length === same.b.length
        ? Math.max(...same.a.map((v, i) => Math.abs(v - same.b[i]))) : 0;
      detail = `seeds ${same.seeds.join('/')}, source frames ${same.fa}/${same.fb}, max |Δ| ${diff.toExponential(2)}`;
      ok = diff > 1e-4 && same.ca !== same.cb;
      if (!ok) await sleep(250);
    }
    (ok ? pass : fail)('instances 0 and 1 differ at the same moment', detail);
  }

  // 4. A click on the heatmap at column c makes instance 0 land on frame c (ON_DEMAND). The
  // target is 2 s (reported); the check allows 6 s, as this runs beside other tests on 2 cores.
  {
    const name = 'heatmap click -> on-demand transition (target 2 s)';
    try {
      const info = await page.evaluate(() => ({ n: window.motexViewer.frames, cur: window.motexViewer.instances[0].sourceFrame,
                                                selected: window.motexViewer.selected }));
      const box = await page.locator('#heatmap canvas').boundingBox();
      if (!box || !info.n) throw new Error(`no heatmap (box ${JSON.stringify(box)}, frames ${info.n})`);
      const c = (Math.round(info.n / 2) + (info.cur === Math.round(info.n / 2) ? 7 : 0)) % info.n;
      const row = info.cur ?? 0;
      const x = box.x + ((c + 0.5) * box.width) / info.n;
      const y = box.y + ((row + 0.5) * box.height) / info.n;
      const t0 = await page.evaluate(() => performance.now());
      const posted = page.waitForResponse((r) => r.url().includes('/transition') && r.request().method() === 'POST', { timeout: 10000 });
      await page.mouse.click(x, y);
      const response = await posted;
      if (response.status() !== 202) throw new Error(`POST /transition answered ${response.status()}: ${await response.text()}`);
      const body = JSON.parse(response.request().postData() || '{}');
      if (body.to !== c) throw new Error(`the click at column ${c} asked for frame ${body.to}`);
      // The landing frame (ON_DEMAND, source_frame == c) must reach the page; when it is on
      // screen depends on how fast this machine renders, so that is only reported.
      const landed = await page.waitForFunction(({ c, t0 }) => {
        const t = window.motexViewer.instances[0].lastOnDemandReceived;
        return t && t.to === c && t.at >= t0 ? t : null;
      }, { c, t0 }, { timeout: 6000, polling: 20 }).then((h) => h.jsonValue());
      const shown = await page.waitForFunction(({ c, t0 }) => {
        const t = window.motexViewer.instances[0].lastOnDemandTransition;
        return t && t.to === c && t.at >= t0 ? t : null;
      }, { c, t0 }, { timeout: 3000, polling: 20 }).then((h) => h.jsonValue()).catch(() => null);
      pass(name, `clicked column ${c} (pixel ${x.toFixed(0)},${y.toFixed(0)}), landing frame ${landed.to} (stream index ${landed.index}) `
           + `arrived after ${(landed.at - t0).toFixed(0)} ms${landed.at - t0 > 2000 ? ' (over the 2 s target: a loaded machine?)' : ''}, `
           + `on screen ${shown ? `after ${(shown.at - t0).toFixed(0)} ms` : 'not within 3 s more'}`);
    } catch (e) {
      const s = await snapshot(page).catch(() => null);
      fail(name, `${e.message.split('\n')[0]}; instance 0: ${JSON.stringify(s?.instances?.[0] && {
        frame: s.instances[0].frame, last: s.instances[0].lastTransition, pending: s.instances[0].pendingRequest,
        live: s.instances[0].live, err: s.instances[0].lastError })}`);
    }
  }

  // 5. Two screenshots 1 s apart differ (the animation moves) and are not blank.
  {
    const name = 'screenshots 1 s apart differ and are not blank';
    try {
      const masks = await page.evaluate(() => ['#controls', '#overlay', '#heatmap', '#error-banner']
        .map((s) => document.querySelector(s)).filter((e) => e && !e.hidden)
        .map((e) => { const r = e.getBoundingClientRect(); return { x: r.x, y: r.y, width: r.width, height: r.height }; }));
      const a = await page.screenshot({ path: join(artifacts, 'viewer-1.png') });
      await sleep(1000);
      const b = await page.screenshot({ path: join(artifacts, 'viewer-2.png') });
      const st = await comparePngs(page, a, b, masks);
      const detail = `${(st.differ * 100).toFixed(1)}% of the 3D view changed, ${(st.foreground * 100).toFixed(1)}% not background, ${st.colours} colours`;
      if (st.differ > 0.002 && st.foreground > 0.05 && st.colours > 50) pass(name, detail);
      else fail(name, detail);
    } catch (e) {
      fail(name, e.message.split('\n')[0]);
    }
  }

  // 6. The overlay and the banner say what is going on.
  {
    const ov = await page.evaluate(() => ({
      fps: document.getElementById('ov-fps').textContent, bytes: document.getElementById('ov-bytes').textContent,
      frame: document.getElementById('ov-frame').textContent, tr: document.getElementById('ov-transitions').textContent,
      banner: window.motexViewer.banner,
    }));
    const ok = /\d/.test(ov.fps) && /\d/.test(ov.bytes) && /\d/.test(ov.frame) && !ov.banner.visible;
    (ok ? pass : fail)('overlay shows fps, bytes/s, frame, transitions; no error banner',
                       `fps "${ov.fps}", bytes/s "${ov.bytes}", frame "${ov.frame}", transitions "${ov.tr}"${ov.banner.visible ? `, banner "${ov.banner.text}"` : ''}`);
  }

  // A picture for the README.
  await page.screenshot({ path: join(artifacts, 'viewer.png') }).catch(() => {});
  log(`screenshots in ${artifacts}`);

  // 7. No console errors the whole time.
  if (consoleErrors.length === 0) pass('no console errors');
  else fail('no console errors', `${consoleErrors.length}: ${consoleErrors.slice(0, 5).join(' | ')}`);

  writeFileSync(join(artifacts, 'viewer-state.json'), JSON.stringify(await snapshot(page).catch(() => null), null, 1));
  return finish(0);
}

main().catch((e) => {
  fail('unexpected error', e.stack || String(e));
  finish(1);
});
