// Loads a .glb with three.js' GLTFLoader under Node (no browser, no WebGL): what a three.js app
// gets from `motex synth -o x.glb`.
//   node tests/node/three_glb.mjs FILE.glb [--targets N] [--duration SECONDS] [--repeat R]
// Prints one JSON line: morph targets, animation duration, weights-track keys, parse ms (median
// of R parses). With --targets / --duration, exits 1 when they differ (duration within 1e-4 s).
// Exits 77 (skipped) when three is not installed in tests/node (npm ci there).
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
const file = args[0];
const opt = (name) => { const i = args.indexOf(name); return i > 0 ? Number(args[i + 1]) : undefined; };
if (!file) { console.error('usage: node three_glb.mjs FILE.glb [--targets N] [--duration S] [--repeat R]'); process.exit(2); }

let GLTFLoader;
try {
    ({ GLTFLoader } = await import(path.join(here, 'node_modules/three/examples/jsm/loaders/GLTFLoader.js')));
} catch (e) {
    console.log(`SKIPPED: missing ${path.join(here, 'node_modules', 'three')} (${e.message})`);
    process.exit(77);
}

const bytes = readFileSync(file);
const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
const parse = () => new Promise((resolve, reject) => new GLTFLoader().parse(buffer, '', resolve, reject));

const repeat = opt('--repeat') ?? 1;
const times = [];
let gltf;
for (let r = 0; r < repeat; ++r) {
    const t0 = performance.now();
    gltf = await parse();
    times.push(performance.now() - t0);
}
times.sort((a, b) => a - b);

let mesh = null;
gltf.scene.traverse((o) => { if (o.isMesh && !mesh) mesh = o; });
const targets = mesh?.geometry.morphAttributes.position?.length ?? 0;
const normals = mesh?.geometry.morphAttributes.normal?.length ?? 0;
const clip = gltf.animations[0];
const track = clip?.tracks.find((t) => t.name.endsWith('.morphTargetInfluences'));
const result = {
    file: path.basename(file), targets, normal_targets: normals, vertices: mesh?.geometry.attributes.position.count ?? 0,
    duration: clip?.duration ?? 0, keys: track?.times.length ?? 0, interpolation: track?.getInterpolation(),
    parse_ms: Number(times[Math.floor(times.length / 2)].toFixed(1)),
};
console.log(JSON.stringify(result));

let ok = !!mesh;
const want_targets = opt('--targets'), want_duration = opt('--duration');
if (want_targets !== undefined && targets !== want_targets) { console.error(`morph targets ${targets}, expected ${want_targets}`); ok = false; }
if (want_duration !== undefined && !(Math.abs(result.duration - want_duration) < 1e-4)) {
    console.error(`duration ${result.duration}, expected ${want_duration}`); ok = false;
}
// Every key holds one weight per target (what three's morph influences track needs).
if (track && track.values.length !== track.times.length * targets) { console.error('weights track size mismatch'); ok = false; }
process.exit(ok ? 0 : 1);
