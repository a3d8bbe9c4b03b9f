// Builds web/dist: the viewer sources plus the parts of three.js it imports, for motexd to serve
// at "/" (same origin, no CDN, works offline). No bundler: index.html carries an import map.
//
//   npm ci && npm run build      (from web/)
import { cpSync, existsSync, mkdirSync, readFileSync, readdirSync, rmSync, statSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const src = join(here, 'src');
const dist = join(here, 'dist');
const three = join(here, 'node_modules', 'three');

if (!existsSync(join(three, 'package.json'))) {
  console.error('build: node_modules/three is missing; run `npm ci` in web/ first');
  process.exit(1);
}

// The default Draco decoder (draco_decoder.js / .wasm / draco_wasm_wrapper.js), not the gltf/
// variant: only the default one decodes point clouds, and every streamed frame is a point cloud.
const vendored = [
  'build/three.module.js',
  'build/three.core.js',          // three.module.js imports it
  'examples/jsm/controls/OrbitControls.js',
  'examples/jsm/loaders/DRACOLoader.js',
  'examples/jsm/libs/draco/draco_decoder.js',
  'examples/jsm/libs/draco/draco_decoder.wasm',
  'examples/jsm/libs/draco/draco_wasm_wrapper.js',
];

rmSync(dist, { recursive: true, force: true });
mkdirSync(dist, { recursive: true });

let files = 0;
let bytes = 0;
for (const name of readdirSync(src)) {
  cpSync(join(src, name), join(dist, name), { recursive: true });
  files++;
  bytes += statSync(join(src, name)).size;
}
for (const rel of vendored) {
  const from = join(three, rel);
  if (!existsSync(from)) {
    console.error(`build: ${from} not found (three.js layout changed?)`);
    process.exit(1);
  }
  const to = join(dist, 'vendor', 'three', rel);
  mkdirSync(dirname(to), { recursive: true });
  cpSync(from, to);
  files++;
  bytes += statSync(from).size;
}
// The motex-client package (clients/js) from the source tree: plain ES modules, copied as they are.
const client = join(here, '..', 'clients', 'js', 'src');
for (const name of readdirSync(client)) {
  cpSync(join(client, name), join(dist, 'vendor', 'motex-client', name));
  files++;
  bytes += statSync(join(client, name)).size;
}
const version = JSON.parse(readFileSync(join(three, 'package.json'), 'utf8')).version;
console.log(`build: web/dist ready (${files} files, ${(bytes / 1e6).toFixed(2)} MB, three ${version})`);
