// three.js check of `inbetween render --format gltf` (issue 5, optional; not part of CI):
// loads the GLB in headless Chromium with three.js's GLTFLoader, plays every animation with an
// AnimationMixer, and compares each object's local transform at sampled frames with the
// channel values `inbetween eval` prints (probe points p' = T·R·S·p, R in the object's
// rotation order; time 0 of the glTF is the scene's first frame).
//
//   node threejs_check.mjs --glb out/scene.glb --eval eval.json --fps 24 --start 1 \
//        [--order xyz] [--tol 1e-4] [--vendor crates/web/assets/vendor]
//
// Needs playwright-core (PLAYWRIGHT_CORE_MODULES, or crates/web/e2e/node_modules) and Debian's
// chromium (CHROMIUM_PATH, default /usr/bin/chromium). Prints one line per object and exits 0
// when every sample is within --tol (relative to max(1, |value|)), 1 otherwise, 2 on usage.
import { createServer } from "node:http";
import { readFileSync, existsSync } from "node:fs";
import { createRequire } from "node:module";
import path from "node:path";

const args = Object.fromEntries(
  process.argv.slice(2).reduce((acc, a, i, all) => (a.startsWith("--") ? [...acc, [a.slice(2), all[i + 1]]] : acc), []),
);
const here = path.dirname(new URL(import.meta.url).pathname);
const root = path.resolve(here, "../..");
const vendor = path.resolve(args.vendor ?? path.join(root, "crates/web/assets/vendor"));
if (!args.glb || !args.eval || !existsSync(args.glb) || !existsSync(args.eval)) {
  console.error("usage: node threejs_check.mjs --glb FILE.glb --eval EVAL.json --fps N --start F");
  process.exit(2);
}
const fps = Number(args.fps ?? 24);
const start = Number(args.start ?? 1);
const tol = Number(args.tol ?? 1e-4);
const order = (args.order ?? "xyz").toLowerCase();
const evalJson = JSON.parse(readFileSync(args.eval, "utf8"));

const modules = process.env.PLAYWRIGHT_CORE_MODULES ?? path.join(root, "crates/web/e2e/node_modules");
const require = createRequire(path.join(modules, "noop.js"));
let chromium;
try {
  ({ chromium } = require("playwright-core"));
} catch (e) {
  console.error(`playwright-core not found in ${modules}: npm install playwright-core (${e.message})`);
  process.exit(2);
}

const page = `<!doctype html><meta charset="utf-8"><script type="importmap">
{"imports": {"three": "/vendor/three.module.min.js", "three/addons/": "/vendor/addons/"}}
</script><script type="module">
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
window.sample = async (times) => {
  const gltf = await new GLTFLoader().loadAsync("/scene.glb");
  const mixer = new THREE.AnimationMixer(gltf.scene);
  // Once and clamped: a looping action would wrap the last frame back to the first.
  for (const clip of gltf.animations) {
    const a = mixer.clipAction(clip);
    a.setLoop(THREE.LoopOnce, 1);
    a.clampWhenFinished = true;
    a.play();
  }
  const out = {};
  for (const t of times) {
    mixer.setTime(t);
    gltf.scene.traverse((o) => {
      if (!o.name) return;
      (out[o.name] ??= []).push({ p: o.position.toArray(), q: o.quaternion.toArray(), s: o.scale.toArray() });
    });
  }
  return out;
};
window.ready = true;
</script>`;

const server = createServer((req, res) => {
  const url = decodeURIComponent(req.url.split("?")[0]);
  let file = null;
  if (url === "/") return res.end(page);
  if (url === "/favicon.ico") { res.statusCode = 204; return res.end(); }
  if (url === "/scene.glb") file = path.resolve(args.glb);
  else if (url.startsWith("/vendor/")) file = path.join(vendor, path.normalize(url.slice(8)));
  if (!file || !file.startsWith(vendor) && file !== path.resolve(args.glb) || !existsSync(file)) {
    res.statusCode = 404;
    return res.end();
  }
  res.setHeader("content-type", file.endsWith(".js") ? "text/javascript" : "application/octet-stream");
  res.end(readFileSync(file));
});
await new Promise((r) => server.listen(0, "127.0.0.1", r));
const port = server.address().port;
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM_PATH ?? "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
const errors = [];
let code = 0;
try {
  const p = await browser.newPage();
  p.on("pageerror", (e) => errors.push(String(e)));
  p.on("console", (m) => m.type() === "error" && errors.push(m.text()));
  await p.goto(`http://127.0.0.1:${port}/`);
  await p.waitForFunction(() => window.ready === true);
  const frames = evalJson.frames;
  const times = frames.map((f) => (f - start) / fps);
  const got = await p.evaluate((t) => window.sample(t), times);
  const ch = evalJson.channels;
  const objects = [...new Set(Object.keys(ch).map((k) => k.split(".")[0]))];
  const rad = Math.PI / 180;
  const qmul = (a, b) => [
    a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
    a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
    a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
    a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2],
  ];
  const axisQ = (axis, deg) => {
    const h = (deg * rad) / 2;
    const q = [0, 0, 0, Math.cos(h)];
    q["xyz".indexOf(axis)] = Math.sin(h);
    return q;
  };
  const rotate = (q, v) => {
    const p = qmul(qmul(q, [...v, 0]), [-q[0], -q[1], -q[2], q[3]]);
    return p.slice(0, 3);
  };
  const apply = (t, q, s, v) => rotate(q, v.map((x, i) => x * s[i])).map((x, i) => x + t[i]);
  const probes = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]];
  for (const name of objects) {
    const g = got[name];
    if (!g) {
      console.log(`${name}: MISSING in the glTF`);
      code = 1;
      continue;
    }
    const v = (c, k, d) => (ch[`${name}.${c}`] ?? [])[k] ?? d;
    let worst = 0;
    frames.forEach((_, k) => {
      const t = [v("tx", k, 0), v("ty", k, 0), v("tz", k, 0)];
      const s = [v("sx", k, 1), v("sy", k, 1), v("sz", k, 1)];
      // Order "xyz": X is applied first, so q = qz · qy · qx.
      let q = [0, 0, 0, 1];
      for (const a of order) q = qmul(axisQ(a, v(`r${a}`, k, 0)), q);
      for (const pr of probes) {
        const want = apply(t, q, s, pr);
        const have = apply(g[k].p, g[k].q, g[k].s, pr);
        want.forEach((w, i) => {
          worst = Math.max(worst, Math.abs(w - have[i]) / Math.max(1, Math.abs(w)));
        });
      }
    });
    if (process.env.DEBUG) for (const k of [0, 5, 9, frames.length - 1]) console.log(name, frames[k], JSON.stringify(g[k]));
    const ok = worst <= tol;
    if (!ok) code = 1;
    console.log(`${name}: ${frames.length} frames, worst relative difference ${worst.toExponential(2)} ${ok ? "PASS" : "FAIL"}`);
  }
  if (errors.length) {
    console.log(`console/page errors: ${errors.join(" | ")}`);
    code = 1;
  }
} finally {
  await browser.close();
  server.close();
}
process.exit(code);
