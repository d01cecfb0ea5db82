#!/usr/bin/env node
// End-to-end tests of `inbetween serve` in headless Debian chromium (playwright-core).
//
// On a temporary copy of the fixtures: open the editor, drag a key and a key's handle of a
// scene and check what `inbetween eval` reports after saving; drag a handle of one channel of a vector key and check
// `inbetween eval` against the Bézier of the written handle; set an .inb key's easing and extrapolation from the panel
// and check `inbetween eval` against the closed forms; drag a handle of a curve file and check `inbetween
// curve eval`; see a lattice's cage in the 3D preview move and drag one of its control points; type a script error and see it inline; draw a feature line in the morph
// panel and see the preview; drag a grid point and add and remove grid columns and rows; add and remove keys of an animated project; compare a screenshot with a committed reference (tolerance);
// assert zero console errors; measure first paint and the drag round trips.
//
// env: INBETWEEN_BIN (the binary; required), CHROMIUM_PATH (default /usr/bin/chromium),
//      UPDATE_REFERENCE=1 (rewrite the reference screenshot),
//      INBETWEEN_E2E_PERF=warn (report the performance targets instead of failing on them).
import { execFileSync, spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import zlib from 'node:zlib';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const BIN = process.env.INBETWEEN_BIN;
if (!BIN || !fs.existsSync(BIN)) { console.error('set INBETWEEN_BIN to the inbetween binary'); process.exit(2); }
const CHROMIUM = process.env.CHROMIUM_PATH || '/usr/bin/chromium';
const PERF_WARN = process.env.INBETWEEN_E2E_PERF === 'warn';

let failures = 0;
function check(cond, what) {
  if (cond) console.log(`ok   ${what}`);
  else { console.log(`FAIL ${what}`); failures++; }
}
function perf(value, limit, what) {
  const line = `${what}: ${value.toFixed(1)} ms (target ≤ ${limit} ms)`;
  if (value <= limit) console.log(`ok   ${line}`);
  else if (PERF_WARN) console.log(`WARN ${line}`);
  else { console.log(`FAIL ${line}`); failures++; }
}

// ------------------------------------------------------------------ fixtures
function crc32(buf) {
  let c, crc = 0xffffffff;
  for (let n = 0; n < buf.length; n++) {
    c = (crc ^ buf[n]) & 0xff;
    for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    crc = (crc >>> 8) ^ c;
  }
  return (crc ^ 0xffffffff) >>> 0;
}
function png(w, h, pixel) {
  const raw = Buffer.alloc((w * 3 + 1) * h);
  for (let y = 0; y < h; y++) {
    raw[y * (w * 3 + 1)] = 0;
    for (let x = 0; x < w; x++) raw.set(pixel(x, y), y * (w * 3 + 1) + 1 + x * 3);
  }
  const chunk = (type, data) => {
    const len = Buffer.alloc(4); len.writeUInt32BE(data.length);
    const td = Buffer.concat([Buffer.from(type), data]);
    const crc = Buffer.alloc(4); crc.writeUInt32BE(crc32(td));
    return Buffer.concat([len, td, crc]);
  };
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(w, 0); ihdr.writeUInt32BE(h, 4); ihdr[8] = 8; ihdr[9] = 2;
  return Buffer.concat([Buffer.from([137, 80, 78, 71, 13, 10, 26, 10]), chunk('IHDR', ihdr),
    chunk('IDAT', zlib.deflateSync(raw)), chunk('IEND', Buffer.alloc(0))]);
}

const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'inb-e2e-'));
fs.cpSync(path.join(here, 'fixtures'), dir, { recursive: true });
fs.writeFileSync(path.join(dir, 'a.png'), png(64, 64, (x, y) => (Math.hypot(x - 24, y - 32) < 14 ? [230, 80, 60] : [20, 30, 60])));
fs.writeFileSync(path.join(dir, 'b.png'), png(64, 64, (x, y) => (Math.abs(x - 40) < 12 && Math.abs(y - 32) < 12 ? [60, 200, 90] : [20, 30, 60])));
{
  // A 100-channel scene: 100 objects with three smooth keys each on ty.
  let s = '# 100 channels for the drag round-trip measurement\nframes 1..120\n';
  for (let i = 0; i < 100; i++) s += `object o${i}\n`;
  for (let i = 0; i < 100; i++) s += `key o${i}.ty 0 at 1, ${(i % 7) + 1} at 60, 0 at 120 interp smooth\n`;
  fs.writeFileSync(path.join(dir, 'big100.inb'), s);
}

// ------------------------------------------------------------------ server
const server = spawn(BIN, ['serve', path.join(dir, 'ball.inb'), '--no-open', '--port', '0'], { stdio: ['ignore', 'pipe', 'pipe'] });
const url = await new Promise((resolve, reject) => {
  let out = '';
  server.stdout.on('data', (d) => { out += d; const m = out.match(/(http:\/\/\S+)/); if (m) resolve(m[1]); });
  server.on('exit', (c) => reject(new Error(`serve exited with ${c}`)));
  setTimeout(() => reject(new Error('no URL from serve')), 10000);
});
console.log(`server: ${url.replace(/token=\w+/, 'token=…')}`);

const browser = await chromium.launch({
  executablePath: CHROMIUM, headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-dev-shm-usage',
    '--disable-background-networking', '--disable-component-update', '--disable-sync', '--disable-quic', '--no-first-run',
    '--no-default-browser-check', '--mute-audio'],
});
const consoleErrors = [];
let page;
try {
  page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));
  page.on('response', (r) => { if (r.status() >= 400) consoleErrors.push(`HTTP ${r.status()} ${r.request().method()} ${r.url().replace(/token=\w+/, 'token=…')}`); });
  page.on('requestfailed', (r) => consoleErrors.push(`requestfailed: ${r.url()} ${r.failure() && r.failure().errorText}`));

  // ---------------------------------------------------------------- first paint
  // A navigation can stall while chromium starts its processes on a loaded machine: retry once.
  try { await page.goto(url, { waitUntil: 'domcontentloaded', timeout: 30000 }); }
  catch (e) { console.log(`info navigation retried: ${e.message.split('\n')[0]}`); await page.goto(url, { waitUntil: 'domcontentloaded', timeout: 60000 }); }
  await page.waitForFunction(() => window.__ready === true, null, { timeout: 15000 });
  const firstPaint = await page.evaluate(() => window.__firstPaint);
  await page.waitForFunction(() => window.__previewReady === true, null, { timeout: 15000 });
  const previewPaint = await page.evaluate(() => performance.now());
  perf(firstPaint, 1000, 'first paint (page load to curves and script shown)');
  console.log(`info 3D preview ready after ${previewPaint.toFixed(0)} ms`);

  // Scrub the timeline: the ball node of the glTF preview is where the scene puts it.
  await page.fill('#timeline', '6');
  await page.dispatchEvent('#timeline', 'input');
  const scrub = await page.evaluate(() => {
    let ball = null;
    window.__editor.preview().root.traverse((o) => { if (o.name === 'ball') ball = o; });
    const ty = window.__lastEval.channels.find((c) => c.name === 'ball.ty').samples[5];
    return { y: ball.position.y, ty };
  });
  check(Math.abs(scrub.y - scrub.ty) < 1e-4, `3D preview at frame 6 (scrubbed): ball y = ${scrub.y.toFixed(5)}, scene ty = ${scrub.ty.toFixed(5)}`);

  const idle = () => page.waitForFunction(() => !window.__editor.busy(), null, { timeout: 10000 });
  // Page coordinates of a point of a curve editor canvas.
  const at = (which, t, v) => page.evaluate(([which, t, v]) => {
    const ed = which === 'scene' ? window.__editor.sceneCurves() : window.__editor.curveEditor();
    const r = ed.c.getBoundingClientRect();
    return [r.left + ed.x(t) * r.width / ed.c.width, r.top + ed.y(v) * r.height / ed.c.height];
  }, [which, t, v]);
  const drag = async (from, to, steps = 12) => {
    await page.mouse.move(from[0], from[1]);
    await page.mouse.down();
    for (let i = 1; i <= steps; i++) {
      await page.mouse.move(from[0] + (to[0] - from[0]) * i / steps, from[1] + (to[1] - from[1]) * i / steps);
      await page.waitForTimeout(16);
    }
    await page.mouse.up();
    await idle();
  };
  const save = async () => {
    await page.click('#save');
    await page.waitForFunction(() => document.getElementById('status').textContent === 'saved', null, { timeout: 5000 });
  };

  // ---------------------------------------------------------------- drag a key, then eval
  // ball.ty: 0 at 1, 10 at 11, 0 at 21 (smooth). Drag the middle key to frame 9, value ~14.
  const k1 = await at('scene', 11, 10);
  const target = await at('scene', 9, 14);
  await drag(k1, target);
  const moved = await page.evaluate(() => {
    const st = window.__lastEval.statements[0];
    return { frame: st.keys[1].frame, value: st.keys[1].values[0], text: window.__editor.doc.text };
  });
  check(moved.frame === 9, `key dragged to frame 9 (frame-accurate snapping): ${moved.frame}`);
  check(Math.abs(moved.value - 14) < 0.2, `key dragged to value ≈ 14: ${moved.value}`);
  check(moved.text.includes(`${moved.value} at 9, 0 at 21 interp smooth`) && moved.text.startsWith('# A bouncing ball'),
    'only the dragged numbers changed in the .inb text');
  await save();
  const ev = JSON.parse(execFileSync(BIN, ['eval', path.join(dir, 'ball.inb'), '--frames', '9', '--channels', 'ball.ty']));
  check(ev.channels['ball.ty'][0] === moved.value, `inbetween eval reports ball.ty(9) = ${ev.channels['ball.ty'][0]} (the dragged value)`);
  const shown = await page.evaluate(() => window.__lastEval.channels.find((c) => c.name === 'ball.ty').samples[8]);
  check(shown === ev.channels['ball.ty'][0], 'the editor shows the same value as inbetween eval');

  // ---------------------------------------------------------------- undo / redo
  await page.click('#undo');
  await idle();
  check(await page.evaluate(() => window.__lastEval.statements[0].keys[1].frame) === 11, 'undo restores the key');
  await page.click('#redo');
  await idle();
  check(await page.evaluate(() => window.__lastEval.statements[0].keys[1].frame) === 9, 'redo moves it again');

  // ---------------------------------------------------------------- drag a handle of an .inb key, then eval
  // The key at frame 9 (auto-clamped): its right handle dragged up; both become aligned.
  const evalAt = (f) => JSON.parse(execFileSync(BIN, ['eval', path.join(dir, 'ball.inb'), '--frames', String(f), '--channels', 'ball.ty'])).channels['ball.ty'][0];
  const before12 = evalAt(12);
  await page.evaluate(() => window.__editor.sceneCurves().frameAll()); // the dragged key is above the first view
  const k9 = await at('scene', 9, moved.value);
  await page.mouse.click(k9[0], k9[1]);
  const hr9 = await page.evaluate(() => window.__lastEval.curves['ball.ty'].find((k) => k.co[0] === 9).handle_right);
  await page.evaluate(() => { window.__roundTrips.length = 0; });
  await drag(await at('scene', hr9[0], hr9[1]), await at('scene', hr9[0] + 1, hr9[1] + 3), 10);
  const hd = await page.evaluate(() => ({ text: window.__editor.doc.text, k: window.__lastEval.curves['ball.ty'].find((k) => k.co[0] === 9),
    shown: window.__lastEval.channels.find((c) => c.name === 'ball.ty').samples[11], rts: window.__roundTrips.slice() }));
  const clause = hd.text.match(/ at 9 handles aligned \(([-\d.]+), ([-\d.]+)\) \(([-\d.]+), ([-\d.]+)\), 0 at 21 interp smooth\n/);
  check(!!clause && hd.text.startsWith('# A bouncing ball') && hd.text.split('\n').length === 5,
    `handle drag writes only the key's clause: "${(hd.text.match(/ at 9 handles[^,]*/) || [''])[0]}"`);
  check(hd.k.handle_right_type === 'ALIGNED' && hd.k.handle_right[1] > hr9[1] + 2 && clause && Math.abs(hd.k.handle_right[1] - moved.value - Number(clause[4])) < 1e-9,
    `right handle at ${JSON.stringify(hd.k.handle_right)} (was ${JSON.stringify(hr9)}), types ${hd.k.handle_left_type}/${hd.k.handle_right_type}`);
  await save();
  const after12 = evalAt(12);
  check(after12 === hd.shown && after12 > before12 + 0.1, `inbetween eval reports ball.ty(12) = ${after12} (was ${before12}), as the editor shows`);
  hd.rts.sort((a, b) => a - b);
  console.log(`info handle drag round trip (.inb key): median ${hd.rts[hd.rts.length >> 1].toFixed(1)} ms, max ${hd.rts[hd.rts.length - 1].toFixed(1)} ms over ${hd.rts.length} moves`);
  // Undo brings back the key without a clause.
  await page.click('#undo');
  await idle();
  check(await page.evaluate(() => !window.__editor.doc.text.includes('handles')), 'undo removes the handle edit');
  await page.click('#redo');
  await idle();

  // ---------------------------------------------------------------- add, box-select, delete, zoom
  const valueAt16 = await page.evaluate(() => window.__lastEval.channels.find((c) => c.name === 'ball.ty').samples[15]);
  const add = await at('scene', 16, valueAt16);
  await page.mouse.dblclick(add[0], add[1]);
  await page.waitForFunction(() => window.__lastEval.statements[0].keys.length === 4, null, { timeout: 5000 });
  await idle();
  check(await page.evaluate(() => /0 at 21, [-\d.]+ at 16 interp smooth/.test(window.__editor.doc.text)), 'double-click adds a key at frame 16 (appended to the statement)');
  const b0 = await at('scene', 15, valueAt16 + 2), b1 = await at('scene', 17, valueAt16 - 2);
  await page.mouse.move(b0[0], b0[1]); await page.mouse.down(); await page.mouse.move(b1[0], b1[1], { steps: 4 }); await page.mouse.up();
  check(await page.evaluate(() => window.__editor.sceneCurves().selectedKeys().map((k) => k.t).join()) === '16', 'box-select picks exactly the new key');
  await page.keyboard.press('Delete');
  await page.waitForFunction(() => window.__lastEval.statements[0].keys.length === 3, null, { timeout: 5000 });
  await idle();
  check(await page.evaluate(() => !/at 16/.test(window.__editor.doc.text)), 'Delete removes it from the text');
  const span0 = await page.evaluate(() => { const v = window.__editor.sceneCurves().view; return v.t1 - v.t0; });
  await page.mouse.move(add[0], add[1]);
  await page.mouse.wheel(0, -300);
  const span1 = await page.evaluate(() => { const v = window.__editor.sceneCurves().view; return v.t1 - v.t0; });
  check(span1 < span0 * 0.8, `wheel zooms in (${span0.toFixed(1)} → ${span1.toFixed(1)} frames visible)`);
  await page.keyboard.press('f');

  // ---------------------------------------------------------------- easing and extrapolation of an .inb key
  // The key at frame 1 gets quad-in easing from the panel; the statement cycles after its last key.
  const V = moved.value;
  const beforeEase = await page.evaluate(() => window.__editor.doc.text);
  const k1at = await at('scene', 1, 0);
  await page.mouse.click(k1at[0], k1at[1]);
  await page.selectOption('#key-ease', 'quad');
  // The mode is chosen on the panel rebuilt for the quad easing (the old one's family is none).
  await page.waitForFunction(() => document.getElementById('key-ease').value === 'quad' && window.__editor.doc.text.includes('0 at 1 ease quad inout,'), null, { timeout: 5000 }).catch(() => {});
  await idle();
  await page.selectOption('#key-ease-mode', 'in');
  await page.waitForFunction(() => window.__editor.doc.text.includes('0 at 1 ease quad in,'), null, { timeout: 5000 }).catch(() => {});
  await idle();
  await page.selectOption('#key-extrap-post', 'cycle');
  // The panel's edit may start after `idle()` first looks: wait for its text, then for the
  // evaluation that follows it.
  const expectedEase = beforeEase.replace('0 at 1,', '0 at 1 ease quad in,').replace('0 at 21 interp smooth\n', '0 at 21 interp smooth extrapolate post cycle\n');
  await page.waitForFunction((t) => window.__editor.doc.text === t, expectedEase, { timeout: 5000 }).catch(() => {});
  // Frame 24 holds 0 without the cycle and is positive with it.
  await page.waitForFunction(() => window.__lastEval.channels.find((c) => c.name === 'ball.ty').samples[23] > 0, null, { timeout: 5000 }).catch(() => {});
  await idle();
  const ez = await page.evaluate(() => ({ text: window.__editor.doc.text,
    shown: window.__lastEval.channels.find((c) => c.name === 'ball.ty').samples }));
  check(ez.text === expectedEase,
    `the panel writes only the ease and extrapolate clauses: "${ez.text.split('\n')[3]}"`);
  await save();
  // Penner quad-in from 0 at frame 1 to V at frame 9: V·u²; the cycle repeats frames 1..21 after 21.
  const e5 = evalAt(5), e24 = evalAt(24);
  check(Math.abs(e5 - V * 0.25) < 1e-9, `inbetween eval: ball.ty(5) = ${e5} = ¼·${V} (quad in at the middle)`);
  check(Math.abs(e24 - V * 9 / 64) < 1e-9, `inbetween eval: ball.ty(24) = ${e24} = ball.ty(4) = (3/8)²·${V} (cycle)`);
  check(ez.shown[4] === e5 && ez.shown[23] === e24, 'the curve view shows the eased and cycled values');
  // Back to the previous text (the later checks expect it).
  for (let i = 0; i < 3; i++) { await page.click('#undo'); await idle(); }
  check(await page.evaluate(() => window.__editor.doc.text) === beforeEase, 'undo removes the clauses');
  await save();

  // ---------------------------------------------------------------- live script error
  await page.click('#script');
  await page.keyboard.press('Control+End');
  const typedAt = Date.now();
  await page.keyboard.type('\nkey ball.tz 1 at 1 interp wobbly');
  await page.waitForFunction(() => [...document.querySelectorAll('#diagnostics li.diag')].some((l) => l.textContent.includes('wobbly')), null, { timeout: 5000 });
  const liveMs = Date.now() - typedAt;
  const diag = await page.textContent('#diagnostics li.diag');
  const mark = await page.textContent('#highlight mark.err');
  check(/^6:27: unknown interpolation `wobbly`/.test(diag), `error shown with line:column — "${diag}"`);
  check(mark === 'wobbly', `error marked inline at its column: "${mark}"`);
  const evalTimes = await page.evaluate(() => window.__evalTimes.slice(-5));
  perf(Math.max(...evalTimes), 100, 're-evaluation after an edit (request to diagnostics shown, max of last 5)');
  console.log(`info typing to inline error: ${liveMs} ms (includes typing 33 characters)`);
  for (let i = 0; i < 33; i++) await page.keyboard.press('Backspace');
  await page.waitForFunction(() => document.querySelectorAll('#diagnostics li').length === 0, null, { timeout: 5000 });
  await idle();
  check(true, 'error cleared after deleting the line');

  // ---------------------------------------------------------------- curve file: handle drag
  await page.selectOption('#file', 'curve.json');
  await page.waitForFunction(() => window.__lastCurve && window.__editor.doc.path === 'curve.json', null, { timeout: 5000 });
  await page.waitForTimeout(100);
  // Screenshot of the curve editor right after opening, against the committed reference.
  const shot = await page.locator('#curves-full').screenshot();
  const refPath = path.join(here, 'reference', 'curve-editor.png');
  if (!fs.existsSync(refPath) || process.env.UPDATE_REFERENCE === '1') {
    fs.mkdirSync(path.dirname(refPath), { recursive: true });
    fs.writeFileSync(refPath, shot);
    console.log(`info reference screenshot written: ${refPath}`);
  }
  const diff = await page.evaluate(async ([a, b]) => {
    const load = (b64) => new Promise((res, rej) => { const i = new Image(); i.onload = () => res(i); i.onerror = rej; i.src = `data:image/png;base64,${b64}`; });
    const [ia, ib] = await Promise.all([load(a), load(b)]);
    if (ia.width !== ib.width || ia.height !== ib.height) return { size: true, frac: 1 };
    const c = document.createElement('canvas'); c.width = ia.width; c.height = ia.height;
    const g = c.getContext('2d');
    g.drawImage(ia, 0, 0); const da = g.getImageData(0, 0, c.width, c.height).data;
    g.clearRect(0, 0, c.width, c.height); g.drawImage(ib, 0, 0); const db = g.getImageData(0, 0, c.width, c.height).data;
    let bad = 0;
    for (let i = 0; i < da.length; i += 4) {
      if (Math.max(Math.abs(da[i] - db[i]), Math.abs(da[i + 1] - db[i + 1]), Math.abs(da[i + 2] - db[i + 2])) > 48) bad++;
    }
    return { size: false, frac: bad / (da.length / 4) };
  }, [shot.toString('base64'), fs.readFileSync(refPath).toString('base64')]);
  fs.mkdirSync(path.join(here, 'out'), { recursive: true });
  fs.writeFileSync(path.join(here, 'out', 'curve-editor.png'), shot);
  check(!diff.size && diff.frac <= 0.01, `screenshot matches the reference (${(diff.frac * 100).toFixed(3)} % of pixels differ by > 48, tolerance 1 %)`);

  const before = Number(execFileSync(BIN, ['curve', 'eval', path.join(dir, 'curve.json'), '--at', '14']).toString().match(/\[\s*14(?:\.0)?\s*,\s*([-\d.e]+)/)[1]);
  const key = await at('curve', 11, 10);
  await page.mouse.click(key[0], key[1]);
  const hr = await page.evaluate(() => window.__lastCurve.keys[1].handle_right);
  const from = await at('curve', hr[0], hr[1]);
  const to = await at('curve', hr[0] + 1, hr[1] + 4);
  await drag(from, to, 15);
  const curveRts = await page.evaluate(() => window.__roundTrips.slice(-15));
  const after = await page.evaluate(() => window.__lastCurve.keys[1]);
  check(after.handle_left_type === 'ALIGNED' && after.handle_right[1] > hr[1] + 3, `handle dragged: right handle ${JSON.stringify(after.handle_right)}, types ALIGNED`);
  await save();
  const curveOut = JSON.parse(execFileSync(BIN, ['curve', 'eval', path.join(dir, 'curve.json'), '--at', '14']));
  const shownCurve = await page.evaluate(() => window.__lastCurve.samples.find((s) => s[0] === 14)[1]);
  check(curveOut.samples[0][1] === shownCurve && curveOut.samples[0][1] > before,
    `inbetween curve eval reports v(14) = ${curveOut.samples[0][1]} (was ${before}), as the editor shows`);
  curveRts.sort((a, b) => a - b);
  console.log(`info handle drag round trip (curve file): median ${curveRts[curveRts.length >> 1].toFixed(1)} ms, max ${curveRts[curveRts.length - 1].toFixed(1)} ms over ${curveRts.length} moves`);

  // ---------------------------------------------------------------- 100 channels
  await page.selectOption('#file', 'big100.inb');
  await page.waitForFunction(() => window.__editor.doc.path === 'big100.inb' && window.__lastEval && window.__lastEval.all_channels.length >= 900, null, { timeout: 10000 });
  await idle();
  const n = await page.evaluate(() => window.__lastEval.statements.length);
  check(n === 100, `100 keyed channels loaded (${n} key statements)`);
  await page.evaluate(() => { window.__roundTrips.length = 0; window.__serverMs = []; });
  const bk = await at('scene', 60, 1);
  const bt = await at('scene', 64, 5);
  await drag(bk, bt, 30);
  const rts = await page.evaluate(() => window.__roundTrips.slice());
  const srv = (await page.evaluate(() => window.__serverMs.slice())).sort((a, b) => a - b);
  rts.sort((a, b) => a - b);
  const med = rts[rts.length >> 1], p90 = rts[Math.floor(rts.length * 0.9)];
  console.log(`info key drag round trip, 100-channel scene (server parse + compile + evaluate 100 channels × 120 frames, JSON, redraw): median ${med.toFixed(1)} ms, p90 ${p90.toFixed(1)} ms, max ${rts[rts.length - 1].toFixed(1)} ms over ${rts.length} moves; server part median ${srv[srv.length >> 1].toFixed(1)} ms`);
  perf(med, 30, 'drag round trip, 100-channel scene (median)');
  const ev100 = JSON.parse(execFileSync(BIN, ['eval', path.join(dir, 'big100.inb'), '--frames', '64', '--channels', 'o0.ty']));
  void ev100;
  // A handle drag in the same scene (the target): select the moved key, drag its right handle.
  const k64 = await page.evaluate(() => { const k = window.__lastEval.curves['o0.ty'].find((k) => k.co[0] !== 1 && k.co[0] !== 120); return [k.co, k.handle_right]; });
  const kp = await at('scene', k64[0][0], k64[0][1]);
  await page.mouse.click(kp[0], kp[1]);
  await page.evaluate(() => { window.__roundTrips.length = 0; window.__serverMs = []; });
  await drag(await at('scene', k64[1][0], k64[1][1]), await at('scene', k64[1][0] + 3, k64[1][1] + 1), 30);
  const hrts = (await page.evaluate(() => window.__roundTrips.slice())).sort((a, b) => a - b);
  const hsrv = (await page.evaluate(() => window.__serverMs.slice())).sort((a, b) => a - b);
  check(await page.evaluate(() => /handles aligned/.test(window.__editor.doc.text)), 'handle dragged in the 100-channel scene');
  console.log(`info handle drag round trip, 100-channel scene: median ${hrts[hrts.length >> 1].toFixed(1)} ms, p90 ${hrts[Math.floor(hrts.length * 0.9)].toFixed(1)} ms over ${hrts.length} moves; server part median ${hsrv[hsrv.length >> 1].toFixed(1)} ms`);
  perf(hrts[hrts.length >> 1], 30, 'handle drag round trip, 100-channel scene (median)');

  // ---------------------------------------------------------------- a handle of one channel of a vector key
  // vec.inb keys box.position with one shared `handles` clause. Dragging the right handle of
  // ty at frame 13 writes a part for ty alone (` y (…) (…)`); tx and tz keep the shared one.
  await page.selectOption('#file', 'vec.inb');
  await page.waitForFunction(() => window.__editor.doc.path === 'vec.inb' && window.__lastEval && window.__lastEval.curves['box.ty'], null, { timeout: 10000 });
  await idle();
  const vecText = await page.evaluate(() => window.__editor.doc.text);
  const ky = await at('scene', 13, 4);
  await page.mouse.click(ky[0], ky[1]);
  await page.waitForFunction(() => window.__editor.sceneCurves().selectedKeys().some((k) => k.channel === 'box.ty' && k.handles), null, { timeout: 5000 });
  await drag(await at('scene', 17, 4), await at('scene', 18, 6.5), 10);
  const vecClause = / at 13 handles \(-4, 0\) \(4, 0\) y \(-4, 0\) \(([-\d.e]+), ([-\d.e]+)\), \(0, 0, 0\) at 25 /;
  await page.waitForFunction((re) => new RegExp(re).test(window.__editor.doc.text), vecClause.source, { timeout: 5000 }).catch(() => {});
  await idle();
  const vt = await page.evaluate(() => window.__editor.doc.text);
  const vm = vt.match(vecClause);
  check(!!vm && vt === vecText.replace(' at 13 handles (-4, 0) (4, 0),', ` at 13 handles (-4, 0) (4, 0) y (-4, 0) (${vm && vm[1]}, ${vm && vm[2]}),`),
    `handle drag of one channel writes only that key's part for it: "${(vt.match(/ at 13 handles[^,]*,[^,]*/) || [''])[0]}"`);
  await save();
  if (vm) {
    // The ty segment from frame 13 to 25: Bézier (13, 4), (13 + a, 4 + b), (21, 0), (25, 0);
    // its frame is solved for by bisection (it is monotone), independently of the Rust code.
    const [a, b] = [Number(vm[1]), Number(vm[2])];
    const bez = (p, s) => (1 - s) ** 3 * p[0] + 3 * s * (1 - s) ** 2 * p[1] + 3 * s * s * (1 - s) * p[2] + s ** 3 * p[3];
    const tyAt = (f) => {
      let lo = 0, hi = 1;
      for (let i = 0; i < 200; i++) { const m = (lo + hi) / 2; if (bez([13, 13 + a, 21, 25], m) < f) lo = m; else hi = m; }
      return bez([4, 4 + b, 0, 0], (lo + hi) / 2);
    };
    const vev = JSON.parse(execFileSync(BIN, ['eval', path.join(dir, 'vec.inb'), '--frames', '16,19', '--channels', 'box.tx,box.ty,box.tz'])).channels;
    check(b > 1.5 && [16, 19].every((f, i) => Math.abs(vev['box.ty'][i] - tyAt(f)) < 1e-9),
      `inbetween eval: box.ty(16, 19) = ${vev['box.ty'].map((x) => x.toFixed(6))}, the Bézier of the dragged handle (${a}, ${b}): ${[16, 19].map((f) => tyAt(f).toFixed(6))}`);
    // tx and tz keep the shared handles at thirds: the Bernstein form of 6, 6, 0, 0 (and 2, 2, 0, 0) at s = (f − 13)/12.
    const third = (y, f) => bez([y, y, 0, 0], (f - 13) / 12);
    check([16, 19].every((f, i) => Math.abs(vev['box.tx'][i] - third(6, f)) < 1e-9 && Math.abs(vev['box.tz'][i] - third(2, f)) < 1e-9),
      `the other channels keep their handles: tx(16, 19) = ${vev['box.tx'].map((x) => x.toFixed(6))}, tz = ${vev['box.tz'].map((x) => x.toFixed(6))}`);
    const shownTy = await page.evaluate(() => window.__lastEval.channels.find((c) => c.name === 'box.ty').samples[15]);
    check(shownTy === vev['box.ty'][0], 'the editor shows the value inbetween eval reports');
  }

  // ---------------------------------------------------------------- lattice cage in the 3D preview
  await page.selectOption('#file', 'lattice.inb');
  await page.waitForFunction(() => window.__editor.doc.path === 'lattice.inb' && window.__lastEval, null, { timeout: 10000 });
  await page.evaluate(() => { window.__previewReady = false; });
  await page.waitForFunction(() => window.__previewReady === true && window.__editor.preview().cages.length === 1, null, { timeout: 20000 });
  // The world position of the cage's corner (1, 1, 1) and of the object at a frame.
  const cageAt = async (f) => {
    await page.fill('#timeline', String(f));
    await page.dispatchEvent('#timeline', 'input');
    return page.evaluate(() => {
      const p = window.__editor.preview();
      const c = p.cages[0].line;
      c.updateWorldMatrix(true, false);
      const a = c.geometry.getAttribute('position');
      const v = { x: a.getX(7), y: a.getY(7), z: a.getZ(7) };
      const w = c.localToWorld(new c.position.constructor(v.x, v.y, v.z));
      return { name: p.cages[0].name, segments: c.geometry.index.count / 2, visible: c.visible, parent: c.parent.name, world: [w.x, w.y, w.z] };
    });
  };
  const c1 = await cageAt(1), c11 = await cageAt(11);
  check(c1.name === 'blob.lat' && c1.segments === 12 && c1.visible && c1.parent === 'blob', `cage shown: ${c1.name}, ${c1.segments} segments, child of ${c1.parent}`);
  const near = (a, b) => a.every((x, i) => Math.abs(x - b[i]) < 1e-5);
  // Frame 1: corner at (1.5, 1.5, 1.5); frame 11: raised by 0.1·10 = 1, the object moved by 3·10/23.
  check(near(c1.world, [1.5, 1.5, 1.5]) && near(c11.world, [1.5 + 30 / 23, 2.5, 1.5]),
    `cage animated: corner at ${c1.world.map((x) => x.toFixed(4))} (frame 1), ${c11.world.map((x) => x.toFixed(4))} (frame 11)`);
  await page.click('#show-cages');
  check(await page.evaluate(() => window.__editor.preview().cages.every((c) => !c.line.visible)), 'the cage toggle hides it');
  await page.click('#show-cages');
  // Drag the cage's control point 0 (the corner at min, (−1.5, −1.5, −1.5)) at frame 1: the
  // node gets `p_0_0_0: (…)` and the server's cage puts the point at min plus that offset.
  const latText = await page.evaluate(() => window.__editor.doc.text);
  await page.fill('#timeline', '1');
  await page.dispatchEvent('#timeline', 'input');
  const cp = await page.evaluate(() => {
    const p = window.__editor.preview();
    const c = p.cages[0].line;
    c.updateWorldMatrix(true, false);
    const a = c.geometry.getAttribute('position');
    const w = c.localToWorld(new c.position.constructor(a.getX(0), a.getY(0), a.getZ(0))).project(p.camera);
    const r = p.canvas.getBoundingClientRect();
    return [r.left + (w.x + 1) / 2 * r.width, r.top + (1 - w.y) / 2 * r.height];
  });
  await page.evaluate(() => { window.__previewReady = false; });
  await drag(cp, [cp[0] + 40, cp[1] - 30], 8);
  const latRe = /, p_0_0_0: \(([-\d.e]+), ([-\d.e]+), ([-\d.e]+)\)\)/;
  await page.waitForFunction((re) => new RegExp(re).test(window.__editor.doc.text) && window.__previewReady === true
    && window.__editor.preview().cages.length === 1, latRe.source, { timeout: 20000 }).catch(() => {});
  const lt = await page.evaluate(() => ({ text: window.__editor.doc.text, p0: window.__editor.preview().cages[0].points[0].slice(0, 3) }));
  const lm = lt.text.match(latRe);
  const off = lm ? [1, 2, 3].map((i) => Number(lm[i])) : [0, 0, 0];
  check(!!lm && lt.text === latText.replace('p_1_1_1: (0, 0.1 * (frame - 1), 0))', `p_1_1_1: (0, 0.1 * (frame - 1), 0)${lm[0].slice(0, -1)})`),
    `control point dragged: only its offset argument was added ("${lm ? lm[0].slice(2, -1) : 'none'}")`);
  check(Math.hypot(...off) > 0.1 && near(lt.p0, off.map((d) => -1.5 + d)),
    `the server's cage puts point 0 at min + offset: ${lt.p0.map((x) => x.toFixed(4))}`);
  await save();
  check(fs.readFileSync(path.join(dir, 'lattice.inb'), 'utf8') === lt.text, 'the lattice scene saved with the offset');
  const cageShot = await page.locator('#view3d').screenshot();
  fs.writeFileSync(path.join(here, 'out', 'lattice.png'), cageShot);

  // ---------------------------------------------------------------- morph panel
  await page.selectOption('#file', 'morph.json');
  await page.waitForFunction(() => window.__editor.doc.path === 'morph.json', null, { timeout: 5000 });
  await page.waitForFunction(() => document.getElementById('morph-out').naturalWidth > 0, null, { timeout: 10000 });
  const box = await page.locator('#morph-a').boundingBox();
  const p0 = [box.x + box.width * 0.2, box.y + box.height * 0.3], p1 = [box.x + box.width * 0.5, box.y + box.height * 0.7];
  const srcBefore = await page.evaluate(() => document.getElementById('morph-out').src);
  await page.mouse.move(p0[0], p0[1]);
  await page.mouse.down();
  for (let i = 1; i <= 8; i++) await page.mouse.move(p0[0] + (p1[0] - p0[0]) * i / 8, p0[1] + (p1[1] - p0[1]) * i / 8);
  await page.mouse.up();
  await page.waitForFunction((s) => document.getElementById('morph-out').src !== s && document.getElementById('morph-out').naturalWidth > 0, srcBefore, { timeout: 10000 });
  check((await page.textContent('#morph-count')).startsWith('2 line pair'), 'a feature line was drawn (2 pairs now)');
  await page.fill('#morph-t', '0.25');
  await page.dispatchEvent('#morph-t', 'input');
  await page.waitForFunction(() => document.getElementById('morph-out').dataset.t === '0.25', null, { timeout: 10000 });
  check(true, 'preview at t = 0.25 computed by the server');
  await save();
  const mj = JSON.parse(fs.readFileSync(path.join(dir, 'morph.json'), 'utf8'));
  check(mj.pairs.length === 2 && mj.images.a === 'a.png' && mj.note === 'kept', 'morph project saved with the new line, other fields kept');
  const pt = mj.pairs[1].src;
  check(Math.abs(pt[0][0] - 12.3) < 1.5 && Math.abs(pt[1][1] - 44.3) < 1.5, `line endpoints in image coordinates: ${JSON.stringify(pt)}`);
  await page.screenshot({ path: path.join(here, 'out', 'morph.png') });

  // Grid points of a mesh-warp project: drag the middle point of B.
  await page.selectOption('#file', 'mesh.json');
  await page.waitForFunction(() => window.__editor.doc.path === 'mesh.json', null, { timeout: 5000 });
  await page.waitForFunction(() => document.getElementById('morph-out').naturalWidth > 0 && document.getElementById('morph-count').textContent.includes('grid'), null, { timeout: 10000 });
  const bb = await page.locator('#morph-b').boundingBox();
  const gsrc = await page.evaluate(() => document.getElementById('morph-out').src);
  const g0 = [bb.x + (40.5 / 64) * bb.width, bb.y + (32.5 / 64) * bb.height];
  await page.mouse.move(g0[0], g0[1]);
  await page.mouse.down();
  for (let i = 1; i <= 5; i++) await page.mouse.move(g0[0] - i * 4, g0[1] + i * 2);
  await page.mouse.up();
  await page.waitForFunction((s) => document.getElementById('morph-out').src !== s, gsrc, { timeout: 10000 });
  await save();
  const mesh = JSON.parse(fs.readFileSync(path.join(dir, 'mesh.json'), 'utf8'));
  check(mesh.dst_mesh[1][1][0] < 36 && mesh.src_mesh[1][1][0] === 24 && mesh.note === 'grid', `grid point moved on B: ${JSON.stringify(mesh.dst_mesh[1][1])}`);
  // The dragged point stays selected: a column after it, then its row removed (both grids).
  const gsrc2 = await page.evaluate(() => document.getElementById('morph-out').src);
  await page.click('#grid-add-col');
  await page.click('#grid-del-row');
  await page.waitForFunction((s) => document.getElementById('morph-out').src !== s && document.getElementById('morph-count').textContent.startsWith('2×4'), gsrc2, { timeout: 10000 });
  await save();
  const mesh2 = JSON.parse(fs.readFileSync(path.join(dir, 'mesh.json'), 'utf8'));
  const dims = (g) => `${g.length}×${g[0].length}`;
  check(dims(mesh2.src_mesh) === '2×4' && dims(mesh2.dst_mesh) === '2×4' && JSON.stringify(mesh2.src_mesh[0][2]) === '[47.25,0]'
    && JSON.stringify(mesh2.src_mesh[1][2]) === '[47.25,63]' && mesh2.note === 'grid',
    `grid column added through the midpoints and the middle row removed: ${dims(mesh2.src_mesh)}, new column ${JSON.stringify(mesh2.src_mesh.map((r) => r[2]))}`);

  // An animated line project: the second key's line moved on B, a new line in every key.
  await page.selectOption('#file', 'keys.json');
  await page.waitForFunction(() => window.__editor.doc.path === 'keys.json', null, { timeout: 5000 });
  await page.waitForFunction(() => document.getElementById('morph-out').naturalWidth > 0 && document.getElementById('morph-count').textContent.includes('keys'), null, { timeout: 10000 });
  check((await page.textContent('#morph-count')) === '1 line pair(s) in each of 2 keys', `keyed project editable: "${await page.textContent('#morph-count')}"`);
  await page.selectOption('#morph-key', '1');
  const kb = await page.locator('#morph-b').boundingBox();
  const ksrc = await page.evaluate(() => document.getElementById('morph-out').src);
  const e0 = [kb.x + (34.5 / 64) * kb.width, kb.y + (20.5 / 64) * kb.height];
  await page.mouse.move(e0[0], e0[1]);
  await page.mouse.down();
  for (let i = 1; i <= 5; i++) await page.mouse.move(e0[0] + i * 4, e0[1]);
  await page.mouse.up();
  const ka = await page.locator('#morph-a').boundingBox();
  const l0 = [ka.x + 0.6 * ka.width, ka.y + 0.2 * ka.height], l1 = [ka.x + 0.6 * ka.width, ka.y + 0.8 * ka.height];
  await page.mouse.move(l0[0], l0[1]);
  await page.mouse.down();
  for (let i = 1; i <= 6; i++) await page.mouse.move(l0[0], l0[1] + (l1[1] - l0[1]) * i / 6);
  await page.mouse.up();
  await page.waitForFunction((s) => document.getElementById('morph-out').src !== s, ksrc, { timeout: 10000 });
  await save();
  const kj = JSON.parse(fs.readFileSync(path.join(dir, 'keys.json'), 'utf8'));
  check(kj.keys[0].pairs[0].dst[0][0] === 30 && kj.keys[1].pairs[0].dst[0][0] > 36 && kj.keys[1].pairs[0].src[0][0] === 14,
    `only the selected key's endpoint moved: key 1 dst ${JSON.stringify(kj.keys[0].pairs[0].dst[0])}, key 2 dst ${JSON.stringify(kj.keys[1].pairs[0].dst[0])}`);
  check(kj.keys.every((k) => k.pairs.length === 2) && JSON.stringify(kj.keys[0].pairs[1]) === JSON.stringify(kj.keys[1].pairs[1]) && kj.note === 'keyed' && kj.frames === 3,
    `a new line was added to every key: ${JSON.stringify(kj.keys[1].pairs[1].src)}`);

  // Keys of the animated project: a copy of the selected key (frame 2) added at frame 1, then
  // the key at frame 0 removed; the file keeps its other fields.
  const kbefore = JSON.stringify(kj.keys[1].pairs);
  await page.fill('#morph-key-frame', '1');
  const ksrc2 = await page.evaluate(() => document.getElementById('morph-out').src);
  await page.click('#morph-add-key');
  await page.waitForFunction(() => document.getElementById('morph-key').options.length === 3, null, { timeout: 5000 });
  check(await page.evaluate(() => document.getElementById('morph-key').value) === '1', 'the new key is selected, in frame order');
  await page.selectOption('#morph-key', '0');
  await page.click('#morph-del-key');
  await page.waitForFunction((s) => document.getElementById('morph-key').options.length === 2 && document.getElementById('morph-out').src !== s, ksrc2, { timeout: 10000 });
  await page.fill('#morph-key-frame', '2');
  await page.click('#morph-add-key');
  check((await page.textContent('#morph-count')).includes('frame 2 already has one'), 'a key at an existing frame is refused');
  await save();
  const kj2 = JSON.parse(fs.readFileSync(path.join(dir, 'keys.json'), 'utf8'));
  check(JSON.stringify(kj2.keys.map((k) => k.frame)) === '[1,2]' && JSON.stringify(kj2.keys[0].pairs) === kbefore && JSON.stringify(kj2.keys[1].pairs) === kbefore
    && kj2.note === 'keyed' && kj2.frames === 3, `keys added and removed: frames ${JSON.stringify(kj2.keys.map((k) => k.frame))}, the new key a copy of the selected one`);

  check(consoleErrors.length === 0, `zero console errors${consoleErrors.length ? ': ' + consoleErrors.join(' | ') : ''}`);

  // ---------------------------------------------------------------- autosave and conflicts
  // (after the console check: the refused save is an HTTP 409, which chromium logs.)
  await page.selectOption('#file', 'ball.inb');
  await page.waitForFunction(() => window.__editor.doc.path === 'ball.inb' && window.__lastEval, null, { timeout: 5000 });
  await idle();
  await page.click('#script');
  await page.keyboard.press('Control+End');
  await page.keyboard.type('# unsaved note\n');
  await page.waitForTimeout(1500);
  const side = path.join(dir, '.ball.inb.autosave');
  check(fs.existsSync(side) && fs.readFileSync(side, 'utf8').endsWith('# unsaved note\n'), 'unsaved work autosaved to .ball.inb.autosave');
  fs.writeFileSync(path.join(dir, 'ball.inb'), 'object changed_elsewhere\n');
  await page.click('#save');
  await page.waitForSelector('#conflict:not(.hidden)', { timeout: 5000 });
  check(fs.readFileSync(path.join(dir, 'ball.inb'), 'utf8') === 'object changed_elsewhere\n', 'a file changed on disk is detected and not overwritten');
  await page.click('#conflict-overwrite');
  await page.waitForFunction(() => document.getElementById('status').textContent === 'saved', null, { timeout: 5000 });
  check(fs.readFileSync(path.join(dir, 'ball.inb'), 'utf8').endsWith('# unsaved note\n') && !fs.existsSync(side), 'overwrite after confirmation saves and removes the autosave file');
} catch (e) {
  console.log(`FAIL ${e.stack || e}`);
  if (consoleErrors.length) console.log(`info console errors so far: ${consoleErrors.join(' | ')}`);
  failures++;
  if (page) await page.screenshot({ path: path.join(here, 'out', 'failure.png') }).catch(() => {});
} finally {
  await browser.close();
  server.kill('SIGTERM');
  fs.rmSync(dir, { recursive: true, force: true });
}
console.log(failures ? `editor e2e: ${failures} failure(s)` : 'editor e2e: PASS');
process.exit(failures ? 1 : 0);
