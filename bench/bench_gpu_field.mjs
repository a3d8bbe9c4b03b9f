#!/usr/bin/env node
// Field playback in headless Chromium (software GL: relative figures only), one run, one motexd:
// rendered fps and renderer main-thread CPU ms per rendered frame for 16 / 256 / 1,024 flag
// instances, GPU weights path (MotexGpuField: one weights mux, terms as instanced attributes)
// vs today's CPU path (one draco mux, every instance Draco-decoded into a MotexField); then
// bytes per second per instance on the wire for each encoding (a mux under Node).
//
//   node bench/bench_gpu_field.mjs [path/to/motexd] [--frames 60] [--markdown]
//
// Each frame is waited for (a 1-pixel readPixels) so fps is what the (software) GPU draws. CPU ms:
// Chromium's TaskDuration (CDP Performance.getMetrics) of the page's main thread over the
// measured frames minus the time it waited for the GPU, per frame: stream reading, Draco
// decoding, update() and render() submission all count.
import { makeWorkdir, startMotexd } from '../clients/js/test/harness.mjs';
import { MotexClient } from '../clients/js/src/index.js';
import { CHROMIUM_ARGS, chromium, startPageServer } from '../tests/browser/gpu_field_harness.mjs';

const args = process.argv.slice(2);
const opt = (name, dflt) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : dflt; };
if (args[0] && !args[0].startsWith('--')) process.env.MOTEXD = args[0];
const FRAMES = Number(opt('--frames', 5));   // software GL: a 1,024 field takes seconds a frame
const COUNTS = [16, 256, 1024];
const FPS = 30;

async function metric(cdp, name) {
  const { metrics } = await cdp.send('Performance.getMetrics');
  return metrics.find((m) => m.name === name)?.value ?? 0;
}

async function measure(browser, base, origin, K, mode) {
  const page = await browser.newPage({ viewport: { width: 960, height: 540 } });
  const problems = [];
  page.on('pageerror', (e) => problems.push(e.message));
  await page.goto(`${origin}/`);
  await page.waitForFunction(() => window.ready === true);
  await page.evaluate((o) => window.startField(o), { base, K, seed: 1000, mode, fps: FPS });
  const w = await page.evaluate(() => window.renderFrames(2));   // warm-up: programs compiled, streams flowing
  const cdp = await page.context().newCDPSession(page);
  await cdp.send('Performance.enable');
  const task0 = await metric(cdp, 'TaskDuration');
  const r = await page.evaluate((n) => window.renderFrames(n), FRAMES);
  const task1 = await metric(cdp, 'TaskDuration');
  await page.evaluate(() => window.stopField());
  await page.close();
  if (problems.length) throw new Error(`${mode} K=${K}: ${problems.join('; ')}`);
  // Main-thread busy time minus the time it only waited for the GPU process to draw.
  // Per second as well: a slow (software) frame makes "per rendered frame" carry more stream ticks.
  const busyMs = (task1 - task0) * 1000 - r.gpuWaitMs;
  const seconds = r.wallMs / 1000;
  return { K, mode, fps: r.frames / seconds, cpuMs: busyMs / r.frames, cpuMsPerS: busyMs / seconds,
           jsMs: r.cpuMs / r.frames, waitMs: r.gpuWaitMs / r.frames, calls: r.calls,
           played: (r.streamFrames - w.streamFrames) / K / seconds, connects: r.connects };
}

// Wire bytes per instance per second of a mux of 16 instances, each encoding, ~3 s each.
async function wireRates(base) {
  const out = [];
  for (const encoding of ['draco', 'delta', 'weights']) {
    const mux = new MotexClient({ baseUrl: base }).muxStream({ texture: 'flag', instances: 16, seed: 1, encoding, fps: FPS });
    mux.start();
    await mux.once('hello');
    const b0 = mux.stats.bytes, f0 = mux.stats.frames, t0 = performance.now();
    await new Promise((r) => setTimeout(r, 3000));
    const seconds = (performance.now() - t0) / 1000;
    const bytes = mux.stats.bytes - b0, frames = mux.stats.frames - f0;
    mux.stop();
    out.push({ encoding, perInstance: bytes / seconds / 16, perFrame: bytes / frames });
  }
  return out;
}

const pages = await startPageServer();
const origin = `http://127.0.0.1:${pages.address().port}`;
const work = makeWorkdir();
const d = await startMotexd(work, ['--cors-origins', origin]);
const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', headless: true, args: CHROMIUM_ARGS });
try {
  const rows = [];
  for (const K of COUNTS) {
    for (const mode of ['gpu', 'cpu']) {
      const r = await measure(browser, d.base, origin, K, mode);
      rows.push(r);
      console.error(`K=${K} ${mode}: ${r.fps.toFixed(1)} fps, ${r.cpuMs.toFixed(1)} ms CPU/frame (update+render ${r.jsMs.toFixed(1)}, GPU wait ${r.waitMs.toFixed(1)}), ${r.calls} draw call(s)`);
    }
  }
  const wire = await wireRates(d.base);
  console.log(`| instances | path | rendered fps | main-thread CPU ms / rendered frame | of which update + render | CPU ms / s | GPU wait ms / frame | stream frames / s / instance (of ${FPS}) | draw calls |`);
  console.log(`|---:|---|---:|---:|---:|---:|---:|---:|---:|`);
  for (const r of rows) {
    const path = r.mode === 'gpu' ? 'GPU weights (MotexGpuField)' : 'CPU Draco decode (MotexField)';
    console.log(`| ${r.K} | ${path} | ${r.fps.toFixed(2)} | ${r.cpuMs.toFixed(1)} | ${r.jsMs.toFixed(1)} | ${r.cpuMsPerS.toFixed(0)} | ${r.waitMs.toFixed(0)} | ${r.played.toFixed(1)} | ${r.calls} |`);
  }
  console.log('');
  console.log(`| encoding | bytes / s per instance (${FPS} fps) | bytes / frame on the wire |`);
  console.log(`|---|---:|---:|`);
  for (const w of wire) console.log(`| ${w.encoding} | ${Math.round(w.perInstance)} | ${w.perFrame.toFixed(1)} |`);
} finally {
  await browser.close();
  await d.stop();
  pages.close();
  work.remove();
}
