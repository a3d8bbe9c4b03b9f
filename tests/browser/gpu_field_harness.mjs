// The page server of gpu_field.test.mjs and bench/bench_gpu_field.mjs: a second origin serving
// the motex-client package, three and gpu_field_page.mjs as plain ES modules (no build step).
import { createReadStream, existsSync, statSync } from 'node:fs';
import http from 'node:http';
import { createRequire } from 'node:module';
import { dirname, extname, join, normalize, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
export const repo = resolve(here, '..', '..');
const pkg = join(repo, 'clients', 'js');
export const { chromium } = createRequire(join(pkg, 'package.json'))('playwright-core');

export const PAGE = `<!doctype html><html><head><meta charset="utf-8"><title>motex gpu field</title>
<script type="importmap">{"imports": {"motex-client": "/pkg/src/index.js", "motex-client/three": "/pkg/src/three.js",
  "three": "/three/build/three.module.js"}}</script>
<script src="/three/examples/jsm/libs/draco/draco_decoder.js"></script></head>
<body style="margin:0;background:#1c2026"><script type="module" src="/page/gpu_field_page.mjs"></script></body></html>`;

/** A static server (a second origin) for the page, the package and three. */
export function startPageServer() {
  const roots = { '/pkg/': pkg, '/three/': join(pkg, 'node_modules', 'three'), '/page/': here };
  const types = { '.js': 'text/javascript', '.mjs': 'text/javascript' };
  const server = http.createServer((req, res) => {
    const path = decodeURIComponent(new URL(req.url, 'http://x').pathname);
    if (path === '/favicon.ico') {
      res.writeHead(204);
      return res.end();
    }
    if (path === '/') {
      res.writeHead(200, { 'content-type': 'text/html' });
      return res.end(PAGE);
    }
    for (const [prefix, root] of Object.entries(roots)) {
      if (!path.startsWith(prefix)) continue;
      const file = normalize(join(root, path.slice(prefix.length)));
      if (!file.startsWith(root) || !existsSync(file) || !statSync(file).isFile()) break;
      res.writeHead(200, { 'content-type': types[extname(file)] || 'application/octet-stream' });
      return createReadStream(file).pipe(res);
    }
    res.writeHead(404);
    res.end();
  });
  return new Promise((r) => server.listen(0, '127.0.0.1', () => r(server)));
}

export const CHROMIUM_ARGS = ['--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking',
  '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-background-timer-throttling'];

