// Validates a .glb with the Khronos glTF-Validator: `node tests/gltf_validate.mjs FILE.glb`.
// The validator is found under $MOTEX_GLTF_VALIDATOR_DIR/node_modules (default: this script's
// tests/node, where scripts/install-deps.sh installs it with `npm ci`). Exits 1 and prints the messages on errors.
import { createRequire } from 'node:module';
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const file = process.argv[2];
if (!file) {
    console.error('usage: node gltf_validate.mjs FILE.glb');
    process.exit(2);
}
const root = process.env.MOTEX_GLTF_VALIDATOR_DIR || path.join(path.dirname(fileURLToPath(import.meta.url)), 'node');
const validator = createRequire(path.join(path.resolve(root), 'package.json'))('gltf-validator');

const report = await validator.validateBytes(new Uint8Array(readFileSync(file)));
const { numErrors, numWarnings, messages } = report.issues;
for (const m of messages) console.log(`${m.severity === 0 ? 'error' : 'note'} ${m.code} ${m.pointer ?? ''}: ${m.message}`);
console.log(`${file}: ${numErrors} errors, ${numWarnings} warnings`);
process.exit(numErrors > 0 ? 1 : 0);
