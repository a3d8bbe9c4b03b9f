#!/usr/bin/env node
// The viewer's field mode in headless Chromium (software WebGL: relative figures only), one run,
// one motexd: for 16 / 256 / 1,024 flag instances on the GPU path (weights: one multiplexed
// stream, one MotexGpuField) and 64 on the per-instance path (encoding=delta), the streams the
// page opened, draw calls per frame, bytes/s, render fps and the time until every instance plays.
//
//   node bench/bench_viewer_field.mjs [path/to/motexd]      (needs web/dist, web/node_modules)
import { finish, openPage, pass, setup, sleep } from '../tests/browser/viewer_harness.mjs';
const up = await setup('measure', 'motexd-measure.log');
const { base, browser } = up;
const { page } = await openPage(browser);
for (const [K, extra] of [[16, ''], [256, ''], [1024, ''], [64, '&encoding=delta']]) {
  const reqs = { mux: 0, single: 0 };
  const on = (r) => { const p = new URL(r.url()).pathname; if (/streams$/.test(p)) reqs.mux++; else if (/\/v1\/sessions\/[^/]+\/(stream|frames)$/.test(p)) reqs.single++; };
  page.on('request', on);
  const t0 = Date.now();
  await page.goto(`${base}/?texture=flag&mode=field&count=${K}${extra}`);
  await page.waitForFunction(() => window.motexViewer?.ready, null, { timeout: 30000 });
  await page.waitForFunction(() => { const v = window.motexViewer; const i = v.gpuShownIndices(); return v.fieldPath === 'gpu' ? i && i.every((x) => x >= 0) : v.instances.every((x) => x.framesApplied > 0); }, null, { timeout: 60000 });
  const ready = Date.now() - t0;
  await sleep(4000);
  const m = await page.evaluate(() => ({ path: window.motexViewer.fieldPath, count: window.motexViewer.count, renderFps: window.motexViewer.renderFps, bps: window.motexViewer.bytesPerSecond, calls: window.motexViewer.renderCalls, fps: window.motexViewer.gpuField?.instance.measuredFps ?? window.motexViewer.instances[0].measuredFps }));
  pass(`K=${K}${extra}`, `${JSON.stringify(m)}, requests mux ${reqs.mux} per-instance ${reqs.single} (in ~${((Date.now() - t0) / 1000).toFixed(0)} s), all playing after ${ready} ms`);
  page.off('request', on);
}
finish(0);
