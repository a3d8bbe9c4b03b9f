// ctest k8s_manifests: the Kubernetes manifests in docker/k8s, checked offline.
//   node tests/node/k8s_check.mjs SOURCE_DIR
// Each kustomization (docker/k8s and its object-store overlay) is rendered here (the subset of
// kustomize they use: resources, secret/configMap generators, images, labels, JSON 6902 and
// delete patches), then every object is checked three ways:
//   1. the Kubernetes OpenAPI schemas (npm kubernetes-models: types, required fields, enums);
//   2. no unknown field (the same package's TypeScript types, through tsc's excess-property
//      check: a typo such as `imagePullPolice` passes the JSON schemas but not this);
//   3. what this project promises an operator: the "restricted" pod security fields, a pinned
//      image tag equal to the project version, requests, a PodDisruptionBudget, topology spread,
//      and references that resolve (secrets, config maps, claims, the Service behind an Ingress).
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';
import jsonpatch from 'fast-json-patch';
import YAML from 'yaml';

const require = createRequire(import.meta.url);
const here = path.dirname(fileURLToPath(import.meta.url));
const src = process.argv[2];
if (!src) throw new Error('usage: k8s_check.mjs SOURCE_DIR');
const k8sDir = path.join(src, 'docker/k8s');
const failures = [];
const fail = (where, msg) => failures.push(`${where}: ${msg}`);

function docs(file) {
    return YAML.parseAllDocuments(fs.readFileSync(file, 'utf8')).map((d) => {
        if (d.errors.length) throw new Error(`${file}: ${d.errors[0].message}`);
        return d.toJS();
    }).filter(Boolean);
}

// ---- a kustomize subset ------------------------------------------------------------------------
function render(dir) {
    const k = docs(path.join(dir, 'kustomization.yaml'))[0];
    let out = [];
    for (const r of k.resources ?? []) {
        const p = path.join(dir, r);
        const objs = fs.statSync(p).isDirectory() ? render(p) : docs(p).map((o) => ({ ...o, __file: p }));
        out.push(...objs);
    }
    const fileData = (spec) => {
        const [key, rel] = spec.includes('=') ? spec.split('=') : [path.basename(spec), spec];
        const p = path.join(dir, rel);
        // Generator inputs are secrets the operator makes (make-secrets.sh): not in a checkout.
        return [key, fs.existsSync(p) ? fs.readFileSync(p).toString('base64') : Buffer.from('x').toString('base64')];
    };
    for (const g of k.secretGenerator ?? [])
        out.push({ apiVersion: 'v1', kind: 'Secret', metadata: { name: g.name }, type: 'Opaque',
                   data: Object.fromEntries((g.files ?? []).map(fileData)), __file: `${dir} secretGenerator` });
    for (const g of k.configMapGenerator ?? [])
        out.push({ apiVersion: 'v1', kind: 'ConfigMap', metadata: { name: g.name },
                   data: Object.fromEntries((g.literals ?? []).map((l) => [l.slice(0, l.indexOf('=')), l.slice(l.indexOf('=') + 1)])),
                   __file: `${dir} configMapGenerator` });
    for (const p of k.patches ?? []) {
        const body = docs(path.join(dir, p.path))[0];
        if (Array.isArray(body)) {   // JSON 6902 on the target
            const targets = out.filter((o) => o.kind === p.target?.kind && o.metadata?.name === p.target?.name);
            if (targets.length !== 1) throw new Error(`${p.path}: target ${JSON.stringify(p.target)} matches ${targets.length}`);
            const errs = jsonpatch.validate(body, targets[0]);
            if (errs) throw new Error(`${p.path}: ${errs.message}`);
            jsonpatch.applyPatch(targets[0], body, true, true);
        } else if (body.$patch === 'delete') {
            const before = out.length;
            out = out.filter((o) => !(o.kind === body.kind && o.metadata?.name === body.metadata?.name));
            if (out.length !== before - 1) throw new Error(`${p.path}: deletes nothing`);
        } else {
            throw new Error(`${p.path}: only JSON 6902 and $patch: delete are rendered here`);
        }
    }
    for (const img of k.images ?? [])
        for (const o of out)
            for (const c of podSpec(o) ? containers(podSpec(o)) : [])
                if (c.image.split(':')[0] === img.name) c.image = `${img.newName ?? img.name}:${img.newTag}`;
    for (const l of k.labels ?? [])
        for (const o of out) o.metadata.labels = { ...(o.metadata.labels ?? {}), ...l.pairs };
    return out;
}
const podSpec = (o) => o.spec?.template?.spec;
const containers = (spec) => [...(spec.initContainers ?? []), ...spec.containers];

// ---- 1 + 2: schemas and unknown fields -----------------------------------------------------------
function modelPath(o) {
    const [group, version] = o.apiVersion.includes('/') ? o.apiVersion.split('/') : [null, o.apiVersion];
    return `kubernetes-models/${group ? group + '/' : ''}${version}/${o.kind}`;
}
async function checkSchemas(objs, label, tsc) {
    const ts = [];
    for (const [i, o] of objs.entries()) {
        const where = `${label} ${o.kind}/${o.metadata?.name} (${o.__file})`;
        const { __file, ...obj } = o;
        let mod;
        try { mod = await import(modelPath(o)); } catch { fail(where, `no schema for ${o.apiVersion} ${o.kind}`); continue; }
        try { new mod[o.kind](obj).validate(); } catch (e) { fail(where, `schema: ${e.message}`); }
        ts.push(`import type { I${o.kind} as T${i} } from "${modelPath(o)}";\nexport const r${i}: T${i} = ${JSON.stringify(obj, null, 1)};`);
    }
    if (!tsc) return;
    const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'k8s-check-'));
    const file = path.join(dir, 'manifests.ts');
    fs.writeFileSync(file, ts.join('\n'));
    fs.symlinkSync(path.join(here, 'node_modules'), path.join(dir, 'node_modules'));   // the types, from here
    try {
        execFileSync(process.execPath, [require.resolve('typescript/bin/tsc'), '--noEmit', '--strict', '--skipLibCheck',
            '--module', 'nodenext', '--moduleResolution', 'nodenext', file], { encoding: 'utf8' });
    } catch (e) {
        fail(label, `unknown or mistyped fields (tsc):\n${(e.stdout || e.message).split('\n').slice(0, 20).join('\n')}`);
    }
    fs.rmSync(dir, { recursive: true, force: true });
}

// ---- 3: what the project promises -----------------------------------------------------------------
function checkPolicy(objs, label, version) {
    const find = (kind, name) => objs.find((o) => o.kind === kind && o.metadata.name === name);
    const deployments = objs.filter((o) => o.kind === 'Deployment');
    if (!deployments.length) fail(label, 'no Deployment');
    for (const d of deployments) {
        const where = `${label} Deployment/${d.metadata.name}`;
        const spec = podSpec(d), psc = spec.securityContext ?? {};
        for (const c of containers(spec)) {
            const sc = c.securityContext ?? {}, at = `${where} container ${c.name}`;
            if (sc.allowPrivilegeEscalation !== false) fail(at, 'allowPrivilegeEscalation must be false');
            if (!(sc.capabilities?.drop ?? []).includes('ALL')) fail(at, 'capabilities must drop ALL');
            if (!(sc.runAsNonRoot ?? psc.runAsNonRoot)) fail(at, 'runAsNonRoot must be true');
            if ((sc.seccompProfile ?? psc.seccompProfile)?.type !== 'RuntimeDefault') fail(at, 'seccompProfile must be RuntimeDefault');
            const tag = c.image.includes(':') ? c.image.split(':').pop() : '';
            if (!tag || tag === 'latest') fail(at, `image ${c.image} must have a pinned tag`);
            if (!c.resources?.requests?.cpu || !c.resources?.requests?.memory) fail(at, 'cpu and memory requests must be set');
            for (const e of c.envFrom ?? [])
                if (e.configMapRef && !find('ConfigMap', e.configMapRef.name)) fail(at, `configMap ${e.configMapRef.name} is not in the manifests`);
        }
        const motexd = spec.containers.find((c) => c.name === 'motexd');
        if (!motexd) fail(where, 'no motexd container');
        else if (motexd.image !== `motexd:${version}`) fail(where, `motexd image ${motexd.image}, expected motexd:${version} (CMakeLists.txt project version)`);
        if (!(spec.topologySpreadConstraints ?? []).some((t) => t.topologyKey === 'kubernetes.io/hostname')) fail(where, 'no topology spread over nodes');
        for (const v of spec.volumes ?? []) {
            if (v.secret && !find('Secret', v.secret.secretName)) fail(where, `secret ${v.secret.secretName} is not in the manifests`);
            if (v.persistentVolumeClaim && !find('PersistentVolumeClaim', v.persistentVolumeClaim.claimName))
                fail(where, `claim ${v.persistentVolumeClaim.claimName} is not in the manifests`);
        }
        for (const c of containers(spec))
            for (const m of c.volumeMounts ?? [])
                if (!(spec.volumes ?? []).some((v) => v.name === m.name)) fail(`${where} container ${c.name}`, `mount of unknown volume ${m.name}`);
        const labels = d.spec.template.metadata.labels;
        const matches = (sel) => Object.entries(sel ?? {}).every(([k, v]) => labels[k] === v);
        if (!objs.some((o) => o.kind === 'PodDisruptionBudget' && matches(o.spec.selector?.matchLabels))) fail(where, 'no PodDisruptionBudget selects its pods');
        const svc = objs.find((o) => o.kind === 'Service' && matches(o.spec.selector));
        if (!svc) fail(where, 'no Service selects its pods');
    }
    for (const ing of objs.filter((o) => o.kind === 'Ingress')) {
        const where = `${label} Ingress/${ing.metadata.name}`;
        const a = ing.metadata.annotations ?? {};
        if (a['nginx.ingress.kubernetes.io/proxy-buffering'] !== 'off') fail(where, 'proxy buffering must be off (paced streams)');
        if (Number(a['nginx.ingress.kubernetes.io/proxy-read-timeout'] ?? 0) < 600) fail(where, 'read timeout must be long (endless streams)');
        for (const r of ing.spec.rules)
            for (const p of r.http.paths) {
                const s = find('Service', p.backend.service.name);
                if (!s) fail(where, `backend service ${p.backend.service.name} is not in the manifests`);
                else if (!s.spec.ports.some((q) => q.name === p.backend.service.port.name || q.port === p.backend.service.port.number))
                    fail(where, `service ${s.metadata.name} has no port ${JSON.stringify(p.backend.service.port)}`);
            }
    }
}

async function checkTree(root, { tsc = true } = {}) {
    failures.length = 0;
    const version = /project\(motex VERSION ([0-9.]+)/.exec(fs.readFileSync(path.join(root, 'CMakeLists.txt'), 'utf8'))?.[1];
    const dir = path.join(root, 'docker/k8s');
    for (const [label, d] of [['docker/k8s', dir], ['docker/k8s/object-store', path.join(dir, 'object-store')]]) {
        let objs;
        try { objs = render(d); } catch (e) { fail(label, `render: ${e.message}`); continue; }
        await checkSchemas(objs, label, tsc);
        checkPolicy(objs, label, version);
        if (root === src) console.log(`${label}: ${objs.length} objects (${objs.map((o) => o.kind).join(', ')})`);
    }
    return [...failures];
}

const found = await checkTree(src);
if (found.length) {
    console.error(found.join('\n'));
    process.exit(1);
}
// The checker must be able to fail: each of these edits of a copy must be caught, by its message.
const mutations = [
    ['deployment.yaml', 'imagePullPolicy: IfNotPresent', 'imagePullPolice: IfNotPresent', /imagePullPolice/],
    ['deployment.yaml', 'allowPrivilegeEscalation: false', 'allowPrivilegeEscalation: true', /allowPrivilegeEscalation must be false/],
    ['deployment.yaml', 'drop: ["ALL"]', 'drop: ["NET_RAW"]', /must drop ALL/],
    ['deployment.yaml', 'replicas: 3', 'replicas: three', /replicas must be integer/],
    ['kustomization.yaml', 'newTag: "0.1.0"', 'newTag: "latest"', /pinned tag/],
    ['pdb.yaml', 'matchLabels: { app.kubernetes.io/name: motexd }', 'matchLabels: { app.kubernetes.io/name: other }', /no PodDisruptionBudget/],
    ['ingress.yaml', 'proxy-buffering: "off"', 'proxy-buffering: "on"', /buffering must be off/],
    ['object-store/sync-sidecar.yaml', 'secretName: motex-rclone', 'secretName: motex-rclone-typo', /secret motex-rclone-typo is not in the manifests/],
];
for (const [file, from, to, expect] of mutations) {
    const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'k8s-mut-'));
    fs.cpSync(path.join(src, 'docker/k8s'), path.join(tmp, 'docker/k8s'), { recursive: true });
    fs.copyFileSync(path.join(src, 'CMakeLists.txt'), path.join(tmp, 'CMakeLists.txt'));
    const f = path.join(tmp, 'docker/k8s', file);
    const text = fs.readFileSync(f, 'utf8');
    if (!text.includes(from)) throw new Error(`self-test: ${file} has no "${from}" any more: update the mutation`);
    fs.writeFileSync(f, text.replace(from, to));
    const got = await checkTree(tmp, { tsc: expect.source === 'imagePullPolice' });
    fs.rmSync(tmp, { recursive: true, force: true });
    if (!got.some((m) => expect.test(m))) {
        console.error(`self-test: ${file}: "${from}" -> "${to}" was not caught as ${expect}; got:\n${got.join('\n')}`);
        process.exit(1);
    }
}
console.log(`k8s manifests: ok (and ${mutations.length} broken copies caught)`);
