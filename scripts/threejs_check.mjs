#!/usr/bin/env node
// Loads a gaitcap .glb in three.js (GLTFLoader + AnimationMixer, npm `three` pinned in scripts/package.json)
// inside headless Debian Chromium (driven by playwright-core), and compares bone world positions with the
// reference joint positions (tests/golden/reference/joints.json, metres, Y up: three.js uses the same axes).
//
// The page and the files are served by a small HTTP server on 127.0.0.1 (a free port), started and stopped
// here; nothing else is fetched. Checks:
// - the file loads, has one animation clip, and every joint is a THREE.Bone bound to the skinned mesh's skeleton;
// - every track of the clip is keyed at exactly the captured source frames' times (index / fps, frame 20 missing);
// - at the time of every captured frame (mixer.setTime), every bone's world position equals the reference within
//   1 mm, and projected through the file's camera (three.js's OrthographicCamera/PerspectiveCamera from the glTF
//   camera) lands on the reference pixel within 0.01 px, in an image of camera.json's size.
//
// Usage: node scripts/threejs_check.mjs [FILE.glb] [--reference joints.json] [--every N]
// Exit 0 when every check passes, 1 when one fails (messages name file, frame and joint), 2 when the browser or
// the page could not run.
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '..');
const TOLERANCE_M = 1e-3;
const TIME_TOLERANCE_S = 1e-5;
const TOLERANCE_PX = 0.01;
const CHROMIUM = process.env.GAITCAP_CHROMIUM || '/usr/bin/chromium';
const CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-quic'];

function parseArgs(argv) {
  const out = { file: path.join(root, 'tests/golden/normative/walk.glb'),
    reference: path.join(root, 'tests/golden/reference/joints.json'), every: 1 };
  for (let i = 0; i < argv.length; i++) {
    if (argv[i] === '--reference') out.reference = argv[++i];
    else if (argv[i] === '--every') out.every = Number(argv[++i]);
    else if (argv[i].startsWith('--')) throw new Error(`unknown option ${argv[i]}`);
    else out.file = argv[i];
  }
  if (!(out.every >= 1)) throw new Error('--every needs a positive integer');
  return out;
}

const PAGE = `<!doctype html><html><head><meta charset="utf-8"><title>gaitcap three.js check</title>
<script type="importmap">{"imports": {"three": "/three/build/three.module.js", "three/addons/": "/three/examples/jsm/"}}</script>
<script type="module">
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
window.sampleBones = async (url, times) => {
  const gltf = await new GLTFLoader().loadAsync(url);
  const scene = gltf.scene;
  const bones = {};
  const skinned = [];
  scene.traverse((o) => { if (o.isBone) bones[o.name] = o; if (o.isSkinnedMesh) skinned.push(o); });
  const clips = gltf.animations.map((c) => ({ name: c.name, duration: c.duration,
    tracks: c.tracks.map((t) => ({ name: t.name, times: Array.from(t.times) })) }));
  const skeletonBones = skinned.length ? skinned[0].skeleton.bones.map((b) => b.name) : [];
  const samples = [];
  if (gltf.animations.length) {
    const mixer = new THREE.AnimationMixer(scene);
    const action = mixer.clipAction(gltf.animations[0]);
    action.setLoop(THREE.LoopOnce, 1);
    action.clampWhenFinished = true;  // the last key's time equals the duration: hold it, do not wrap to 0
    const v = new THREE.Vector3();
    const camera = gltf.cameras[0];
    for (const t of times) {
      action.reset().play();
      mixer.setTime(t);
      scene.updateMatrixWorld(true);
      if (camera) camera.updateProjectionMatrix();
      const pos = {};
      const ndc = {};
      for (const [name, bone] of Object.entries(bones)) {
        pos[name] = bone.getWorldPosition(v).toArray();
        if (camera) ndc[name] = v.project(camera).toArray();
      }
      samples.push({ t, pos, ndc });
    }
  }
  const cameras = gltf.cameras.map((c) => c.type);
  return { revision: THREE.REVISION, bones: Object.keys(bones), skinned: skinned.length, skeletonBones, clips, samples,
    cameras };
};
window.pageReady = true;
</script></head><body>gaitcap three.js check</body></html>`;

function serve(file) {
  const routes = [['/three/', path.join(root, 'scripts/node_modules/three/')], ['/data/', path.dirname(file) + '/']];
  const types = { '.js': 'text/javascript', '.mjs': 'text/javascript', '.glb': 'model/gltf-binary',
    '.gltf': 'model/gltf+json', '.bin': 'application/octet-stream', '.html': 'text/html' };
  const server = http.createServer((req, res) => {
    const url = decodeURIComponent(new URL(req.url, 'http://127.0.0.1').pathname);
    if (url === '/' || url === '/index.html') {
      res.writeHead(200, { 'content-type': 'text/html' });
      res.end(PAGE);
      return;
    }
    for (const [prefix, dir] of routes) {
      if (!url.startsWith(prefix)) continue;
      const target = path.resolve(dir, url.slice(prefix.length));
      if (!target.startsWith(dir) || !fs.existsSync(target) || !fs.statSync(target).isFile()) break;
      res.writeHead(200, { 'content-type': types[path.extname(target)] || 'application/octet-stream' });
      fs.createReadStream(target).pipe(res);
      return;
    }
    res.writeHead(404);
    res.end('not found');
  });
  return new Promise((resolve) => server.listen(0, '127.0.0.1', () => resolve(server)));
}

function compare(file, ref, result, every, image) {
  const failures = [];
  const captured = ref.frames.map((f) => f.index);
  const fps = ref.fps;
  if (result.clips.length !== 1) failures.push(`${file}: ${result.clips.length} animation clips, expected 1`);
  const missingBones = ref.joints.filter((j) => !result.bones.includes(j));
  if (missingBones.length) failures.push(`${file}: joints not loaded as THREE.Bone: ${missingBones.join(', ')}`);
  if (result.skinned < 1) failures.push(`${file}: no SkinnedMesh (the stick figure) bound to the bones`);
  const unbound = ref.joints.filter((j) => !result.skeletonBones.includes(j));
  if (result.skinned >= 1 && unbound.length) failures.push(`${file}: joints missing from the skeleton: ${unbound.join(', ')}`);
  for (const clip of result.clips.slice(0, 1)) {
    for (const track of clip.tracks) {
      const ok = track.times.length === captured.length &&
        track.times.every((t, k) => Math.abs(t - captured[k] / fps) <= TIME_TOLERANCE_S);
      if (!ok) {
        const frames = track.times.map((t) => Math.round(t * fps * 1000) / 1000);
        failures.push(`${file}: track ${track.name} is keyed at frames ${JSON.stringify(frames.slice(0, 25))}` +
          `${frames.length > 25 ? '...' : ''} (${frames.length} keys), expected the ${captured.length} captured frames`);
      }
    }
  }
  if (result.cameras.length !== 1) failures.push(`${file}: ${result.cameras.length} cameras, expected the source camera`);
  let max = 0;
  let worst = ['-', '-'];
  let maxPx = 0;
  let worstPx = ['-', '-'];
  const sampled = ref.frames.filter((_, k) => k % every === 0);
  result.samples.forEach((s, k) => {
    const frame = sampled[k];
    ref.joints.forEach((name, j) => {
      const got = s.pos[name];
      if (!got) return;
      const want = frame.world_m[j];
      const err = Math.hypot(got[0] - want[0], got[1] - want[1], got[2] - want[2]);
      if (!(err <= max)) { max = Number.isFinite(err) ? err : Infinity; worst = [frame.index, name]; }
      if (!(err <= TOLERANCE_M)) {
        failures.push(`${file}: frame ${frame.index} (t=${s.t.toFixed(4)} s) joint ${name}: got ` +
          `[${got.map((x) => x.toFixed(6))}], want [${want.map((x) => x.toFixed(6))}], error ` +
          `${(err * 1e3).toFixed(3)} mm > ${TOLERANCE_M * 1e3} mm`);
      }
      const ndc = s.ndc[name];
      if (!ndc) return;
      const px = [(ndc[0] + 1) * 0.5 * image.width, (1 - ndc[1]) * 0.5 * image.height];
      const wantPx = frame.pixel[j];
      const errPx = Math.hypot(px[0] - wantPx[0], px[1] - wantPx[1]);
      if (!(errPx <= maxPx)) { maxPx = Number.isFinite(errPx) ? errPx : Infinity; worstPx = [frame.index, name]; }
      if (!(errPx <= TOLERANCE_PX)) {
        failures.push(`${file}: camera: frame ${frame.index} joint ${name}: projects to ` +
          `[${px.map((x) => x.toFixed(4))}] px, want [${wantPx.map((x) => x.toFixed(4))}], error ` +
          `${errPx.toFixed(4)} px > ${TOLERANCE_PX} px`);
      }
    });
  });
  return { failures, max, worst, maxPx, worstPx, frames: result.samples.length };
}

async function main() {
  const args = parseArgs(process.argv.slice(2));
  const file = path.resolve(args.file);
  const ref = JSON.parse(fs.readFileSync(args.reference, 'utf8'));
  const cam = JSON.parse(fs.readFileSync(path.join(path.dirname(file), 'camera.json'), 'utf8'));
  const image = { width: cam.image_width, height: cam.image_height };
  const sampled = ref.frames.filter((_, k) => k % args.every === 0);
  const times = sampled.map((f) => f.index / ref.fps);
  const server = await serve(file);
  const userData = fs.mkdtempSync(path.join(os.tmpdir(), 'gaitcap-chromium-'));
  let browser;
  try {
    browser = await chromium.launchPersistentContext(userData, { executablePath: CHROMIUM, headless: true,
      args: CHROMIUM_ARGS, timeout: 60000 });
    const page = browser.pages()[0] || await browser.newPage();
    const pageErrors = [];
    page.on('pageerror', (e) => pageErrors.push(String(e)));
    page.on('console', (m) => { if (m.type() === 'error') pageErrors.push(m.text()); });
    const base = `http://127.0.0.1:${server.address().port}`;
    await page.goto(`${base}/`, { waitUntil: 'load' });
    await page.waitForFunction(() => window.pageReady === true, null, { timeout: 30000 });
    let result;
    try {
      result = await page.evaluate(([url, ts]) => window.sampleBones(url, ts),
        [`${base}/data/${encodeURIComponent(path.basename(file))}`, times]);
    } catch (e) {
      console.error(`FAIL ${file}: three.js could not load or play it: ${e.message.split('\n')[0]}`);
      for (const m of pageErrors) console.error(`  page: ${m}`);
      return 1;
    }
    const version = await browser.browser()?.version?.() ?? 'chromium';
    const { failures, max, worst, maxPx, worstPx, frames } = compare(file, ref, result, args.every, image);
    console.log(`${file} (three.js r${result.revision} GLTFLoader + AnimationMixer in Chromium ${version}): ` +
      `${failures.length ? `FAIL (${failures.length} problems)` : 'ok'}; ${frames} frames, ${result.bones.length} bones, ` +
      `max error ${(max * 1e3).toFixed(4)} mm at frame ${worst[0]} joint ${worst[1]}; through the ` +
      `${result.cameras.join(', ')}: max ${maxPx.toFixed(4)} px at frame ${worstPx[0]} joint ${worstPx[1]}`);
    for (const m of failures.slice(0, 20)) console.error(`  ${m}`);
    if (failures.length > 20) console.error(`  ... and ${failures.length - 20} more`);
    console.log(`threejs_check: ${failures.length ? 'FAIL' : 'PASS'} ${file}`);
    return failures.length ? 1 : 0;
  } finally {
    if (browser) await browser.close();
    server.close();
    fs.rmSync(userData, { recursive: true, force: true });
  }
}

main().then((code) => process.exit(code), (err) => {
  console.error(`threejs_check: could not run: ${err && err.stack ? err.stack : err}`);
  process.exit(2);
});
