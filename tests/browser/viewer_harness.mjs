// The browser viewer tests' common part (viewer.test.mjs, viewer_weights.test.mjs): PASS/FAIL
// lines, the REAL motexd on a fresh temp library with --demo serving web/dist, headless Chromium
// (software WebGL), cleanup, and the exit code (0/1, 77 = skipped when Chromium is absent).

import { spawn } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync, createWriteStream, readdirSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

export const repo = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const webDir = join(repo, 'web');
export const webRoot = join(webDir, 'dist');
export const artifacts = resolve(process.env.MOTEX_ARTIFACTS || join(repo, 'build', 'test-artifacts'));
const OVERALL_TIMEOUT_MS = Number(process.env.MOTEX_BROWSER_TIMEOUT_MS || 120_000);

const results = [];
let title = 'browser viewer';
let daemon = null;
let browser = null;
let tmp = null;
let finished = false;

export function pass(name, detail = '') {
  results.push({ name, ok: true });
  console.log(`PASS ${name}${detail ? `: ${detail}` : ''}`);
}
export function fail(name, detail) {
  results.push({ name, ok: false });
  console.log(`FAIL ${name}: ${detail}`);
}
export function log(msg) {
  console.log(`     ${msg}`);
}
export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

function findMotexd() {
  const given = process.argv[2] || process.env.MOTEXD;
  if (given) return resolve(given);
  const builds = readdirSync(repo).filter((d) => d.startsWith('build')).map((d) => join(repo, d, 'server', 'motexd'));
  return builds.find((p) => existsSync(p)) || null;
}

async function cleanup() {
  if (browser) {
    const b = browser;
    browser = null;
    await Promise.race([b.close().catch(() => {}), sleep(5000)]);
  }
  if (daemon && daemon.exitCode === null && daemon.signalCode === null) {
    const d = daemon;
    d.kill('SIGTERM');
    const exited = await Promise.race([new Promise((r) => d.once('exit', () => r(true))), sleep(7000).then(() => false)]);
    if (!exited) d.kill('SIGKILL');
  }
  daemon = null;
  if (tmp) rmSync(tmp, { recursive: true, force: true });
  tmp = null;
}

// Exit 77 = skipped for ctest (SKIP_RETURN_CODE); scripts/test.sh fails the run if the path exists.
async function skipMissing(path) {
  finished = true;
  await cleanup();
  console.log(`SKIPPED: missing ${path}`);
  process.exit(77);
}

export async function finish(code) {
  if (finished) return;
  finished = true;
  await cleanup();
  const passed = results.filter((r) => r.ok).length;
  const failed = results.length - passed + (code !== 0 && results.every((r) => r.ok) ? 1 : 0);
  console.log(`${title}: ${passed} passed, ${failed} failed`);
  process.exit(failed ? 1 : code);
}

async function startDaemon(motexd, logName) {
  tmp = mkdtempSync(join(tmpdir(), 'motex-viewer-'));
  const library = join(tmp, 'library');
  mkdirSync(library);
  const portFile = join(tmp, 'port');
  const logPath = join(artifacts, logName);
  const out = createWriteStream(logPath);
  const args = ['--library', library, '--port', '0', '--port-file', portFile, '--demo', '--web-root', webRoot];
  log(`starting ${motexd} ${args.join(' ')}`);
  daemon = spawn(motexd, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  daemon.stdout.pipe(out);
  daemon.stderr.pipe(out);
  let exited = null;
  daemon.once('exit', (code, signal) => { exited = { code, signal }; });
  daemon.once('error', (e) => { exited = { error: e.message }; });
  const deadline = Date.now() + 60_000;   // the demo textures are built at start
  while (Date.now() < deadline) {
    if (exited) throw new Error(`motexd exited early (${JSON.stringify(exited)}); see ${logPath}`);
    if (existsSync(portFile)) {
      const port = Number.parseInt(readFileSync(portFile, 'utf8'), 10);
      if (port > 0) {
        const base = `http://127.0.0.1:${port}`;
        try {
          const r = await fetch(`${base}/v1/textures`);
          if (r.ok) {
            const ids = ((await r.json()).textures || []).map((t) => t.id);
            if (ids.includes('flag')) return { base, ids, library };
          }
        } catch {
          // not listening yet
        }
      }
    }
    await sleep(200);
  }
  throw new Error(`motexd did not serve the "flag" texture within 60 s; see ${logPath}`);
}

/**
 * Everything before the first check: motexd (log in artifacts/`logName`) and Chromium. Returns
 * {base, browser, library (the daemon's library directory)}, or null after finish() (setup failed) — exits 77 when Chromium is missing.
 */
export async function setup(name, logName) {
  title = name;
  const overall = setTimeout(() => {
    fail('overall', `timed out after ${OVERALL_TIMEOUT_MS / 1000} s`);
    finish(1);
  }, OVERALL_TIMEOUT_MS);
  overall.unref?.();
  for (const sig of ['SIGINT', 'SIGTERM']) process.on(sig, () => { fail('overall', `got ${sig}`); finish(1); });

  mkdirSync(artifacts, { recursive: true });
  const motexd = findMotexd();
  if (!motexd || !existsSync(motexd)) {
    fail('setup', `motexd not found (give its path as argument or MOTEXD=...; looked in ${repo}/build*/server/motexd)`);
    return finish(1);
  }
  if (!existsSync(join(webRoot, 'index.html'))) {
    fail('setup', `${webRoot}/index.html missing: run \`npm ci && npm run build\` in web/`);
    return finish(1);
  }
  let chromium;
  try {
    ({ chromium } = createRequire(join(webDir, 'package.json'))('playwright-core'));
  } catch (e) {
    fail('setup', `playwright-core not installed in web/node_modules (run \`npm ci\` in web/): ${e.message}`);
    return finish(1);
  }
  const chromiumPath = process.env.CHROMIUM || '/usr/bin/chromium';
  if (!existsSync(chromiumPath)) return skipMissing(chromiumPath);   // apt-get install -y chromium

  let base, library;
  try {
    ({ base, library } = await startDaemon(motexd, logName));
    pass('motexd starts', `${base}, demo textures ready`);
  } catch (e) {
    fail('motexd starts', e.message);
    return finish(1);
  }
  browser = await chromium.launch({
    executablePath: chromiumPath,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
           '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
           '--disable-renderer-backgrounding', '--disable-background-timer-throttling'],
  });
  return { base, browser, library };
}

/** A page that collects console errors, page errors and unexpected failed requests. */
export async function openPage(browser) {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()} (${m.location()?.url || ''})`); });
  page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
  // ERR_ABORTED on the viewer's own requests is the page cancelling them (a switch of encoding
  // or mode rebuilds the instances and aborts what they had in flight, session creation too).
  page.on('requestfailed', (r) => {
    if (!/transition|frames|stream|\/v1\/sessions$/.test(r.url()) || r.failure()?.errorText !== 'net::ERR_ABORTED') {
      errors.push(`request failed: ${r.url()} ${r.failure()?.errorText}`);
    }
  });
  return { page, errors };
}
