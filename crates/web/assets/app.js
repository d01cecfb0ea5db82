// The editor: opens a project file (scene .inb, curve JSON or morph JSON), keeps its text
// with undo/redo, saves (with conflict detection) and autosaves. Values are always computed
// by the Rust server.
import { ApiError, getJson, post } from './api.js';
import { CurveEditor, color } from './curves.js';
import { ScriptEditor } from './script.js';
import { MorphPanel } from './morph.js';

const $ = (id) => document.getElementById(id);
const status = (msg, cls = '') => { const s = $('status'); s.textContent = msg; s.className = cls; };

window.__ready = false;
window.__roundTrips = [];
window.__evalTimes = [];

const INTERPS = ['linear', 'step', 'smooth', 'sine', 'quad', 'cubic', 'quart', 'quint', 'expo', 'circ', 'back', 'bounce', 'elastic'];
const CURVE_INTERPS = ['CONSTANT', 'LINEAR', 'BEZIER', 'SINE', 'QUAD', 'CUBIC', 'QUART', 'QUINT', 'EXPO', 'CIRC', 'BACK', 'BOUNCE', 'ELASTIC'];
const EASINGS = ['AUTO', 'EASE_IN', 'EASE_OUT', 'EASE_IN_OUT'];
const HANDLES = ['FREE', 'ALIGNED', 'VECTOR', 'AUTO', 'AUTO_CLAMPED'];
const INB_HANDLES = ['free', 'aligned', 'vector', 'auto', 'auto_clamped'];
const EXTRAPS = ['CONSTANT', 'LINEAR', 'CYCLE', 'CYCLE_OFFSET', 'OSCILLATE'];
const INB_EASES = ['sine', 'quad', 'cubic', 'quart', 'quint', 'expo', 'circ', 'back', 'bounce', 'elastic'];
const INB_EASE_MODES = ['in', 'out', 'inout'];
const INB_EXTRAPS = ['constant', 'linear', 'cycle', 'cycle_offset', 'oscillate'];

const doc = { path: '', kind: '', text: '', etag: '', saved: '' };
const undo = [], redo = [];
let lastPush = 0;

function pushUndo(prev, coalesce = false) {
  const now = performance.now();
  if (coalesce && now - lastPush < 800 && undo.length) { lastPush = now; return; }
  lastPush = now;
  if (undo[undo.length - 1] !== prev) undo.push(prev);
  if (undo.length > 500) undo.shift();
  redo.length = 0;
}

let autosaveTimer = null;
function changed() {
  const dirty = doc.text !== doc.saved;
  status(dirty ? 'unsaved changes' : 'saved', dirty ? 'dirty' : '');
  clearTimeout(autosaveTimer);
  if (dirty) autosaveTimer = setTimeout(() => post('/api/autosave', { path: doc.path, text: doc.text }).catch(() => {}), 1000);
}

// ---------------------------------------------------------------- scene (.inb)
let script, sceneCurves, preview = null, visible = null, last = null;
let evalBusy = false, evalAgain = false;
let dragBase = null, dragBusy = false, dragPending = null, dragTimer = null;
let gltfTimer = null, lastOkText = '';

function sceneModel(r) {
  const byName = new Map(r.channels.map((c) => [c.name, c]));
  const curves = [];
  const names = r.all_channels;
  names.forEach((name, ci) => {
    if (!visible.has(name) || !byName.has(name)) return;
    const samples = r.frames.map((f, i) => [f, byName.get(name).samples[i]]);
    const handles = r.curves[name] || [];
    const keys = [];
    for (const st of r.statements) {
      const comp = st.channels.indexOf(name);
      if (comp < 0) continue;
      st.keys.forEach((k, ki) => {
        if (k.frame === null || k.values[comp] === null) return;
        const h = handles.find((h) => h.co[0] === k.frame);
        const smooth = h && h.interpolation === 'BEZIER';
        // Handles are draggable; on a key of several channels the drag writes that channel's part.
        keys.push({ t: k.frame, v: k.values[comp], hl: smooth ? h.handle_left : null, hr: smooth ? h.handle_right : null,
          editable: st.editable, handles: smooth && st.editable,
          types: h ? [h.handle_left_type, h.handle_right_type] : null,
          ref: `${st.index}:${ki}:${comp}`, stmt: st.index, key: ki, comp, interp: st.interp, nkeys: st.keys.length, channel: name,
          ease: k.ease, extrapolate: st.extrapolate });
      });
    }
    curves.push({ name, color: color(ci), samples, keys, addable: true });
  });
  return { curves };
}

let listedNames = '';
function channelList(r) {
  const ul = $('channels');
  const key = r.all_channels.join('\n') + '|' + [...visible].join('\n');
  if (key === listedNames) return;
  listedNames = key;
  ul.replaceChildren(...r.all_channels.map((n, i) => {
    const li = document.createElement('li');
    const sw = document.createElement('span'); sw.className = 'sw'; sw.style.background = color(i);
    li.append(sw, n);
    li.dataset.channel = n;
    if (visible.has(n)) li.classList.add('on');
    li.addEventListener('click', () => { if (visible.has(n)) visible.delete(n); else visible.add(n); evalScene(); });
    return li;
  }));
}

function applySceneResult(r) {
  if (r.text !== undefined && r.text !== doc.text) {
    doc.text = r.text;
    // While dragging, the source view is refreshed once at the end (cheaper per move).
    if (dragBase === null) script.text = r.text;
    changed();
  }
  if (!r.all_channels && last) r.all_channels = last.all_channels;
  if (!r.ok) { script.setDiagnostics(r.diagnostics || []); status('the scene has errors', 'error'); clearTimeout(gltfTimer); return; }
  script.setDiagnostics([]);
  last = r;
  lastOkText = doc.text;
  if (visible === null) {
    const keyed = new Set(r.statements.flatMap((s) => s.channels));
    visible = new Set(r.all_channels.filter((c) => keyed.has(c)).slice(0, 12));
  }
  channelList(r);
  sceneCurves.setModel(sceneModel(r));
  const tl = $('timeline');
  tl.min = String(r.settings.start); tl.max = String(r.settings.end);
  $('eval-time').textContent = `evaluated in ${r.server_ms.toFixed(1)} ms`;
  window.__lastEval = r;
}

async function evalScene() {
  if (evalBusy) { evalAgain = true; return; }
  evalBusy = true;
  const t0 = performance.now();
  try {
    const r = await post('/api/scene', { path: doc.path, text: doc.text, channels: visible ? [...visible] : null });
    if (!evalAgain) {
      applySceneResult(r);
      window.__evalTimes.push(performance.now() - t0);
      if (r.ok) scheduleGltf();
    }
  } catch (e) { status(e.message, 'error'); }
  evalBusy = false;
  if (evalAgain) { evalAgain = false; evalScene(); }
}

function scheduleGltf() {
  clearTimeout(gltfTimer);
  gltfTimer = setTimeout(loadGltf, 250);
}

async function loadGltf() {
  if (dragBase !== null || !last || !last.ok) return;
  try {
    if (!preview) {
      const m = await import('./preview.js');
      preview = new m.Preview($('view3d'), (node, point, delta) => sceneEdit({ op: 'lattice_point', node, point, delta }));
    }
    const text = lastOkText;
    const buf = await post('/api/gltf', { path: doc.path, text }, 'buffer');
    await preview.load(buf, last.settings);
    preview.showCages($('show-cages').checked);
    preview.setCages(await post('/api/cages', { path: doc.path, text }));
    preview.setFrame(+$('timeline').value);
    window.__previewReady = true;
  } catch (e) { status(`3D preview: ${e.message}`, 'error'); }
}

async function sendDrag() {
  if (dragBusy || !dragPending) return;
  const { edit, url, t0 } = dragPending;
  dragPending = null;
  dragBusy = true;
  try {
    const body = doc.kind === 'scene'
      ? { path: doc.path, text: dragBase, edit, channels: [...visible], names: false }
      : { text: dragBase, edit };
    const r = await post(url, body);
    if (doc.kind === 'scene') applySceneResult(r); else applyCurveResult(r);
    window.__roundTrips.push(performance.now() - t0);
    if (r.server_ms !== undefined) (window.__serverMs = window.__serverMs || []).push(r.server_ms);
  } catch (e) { status(e.message, 'error'); }
  dragBusy = false;
  if (dragPending) sendDrag();
  else if (dragEnded) finishDrag();
}

let dragEnded = false;
function startDrag() { if (dragBase === null) { dragBase = doc.text; dragEnded = false; } }
function finishDrag() {
  if (dragBase !== null && dragBase !== doc.text) pushUndo(dragBase);
  dragBase = null; dragEnded = false;
  if (doc.kind === 'scene') { script.text = doc.text; scheduleGltf(); }
}

function occupied(k, t) {
  // Another key of the same statement's channels at frame t?
  const st = last.statements.find((s) => s.index === k.stmt);
  return !!st && st.keys.some((o, i) => i !== k.key && o.frame === t);
}

// Edits from the panels (and the 3D preview) in flight: `busy()` until their result is shown
// and the panel rebuilt.
let editsBusy = 0;
async function sceneEdit(edit) {
  editsBusy++;
  try {
    const prev = doc.text;
    const r = await post('/api/scene/edit', { path: doc.path, text: doc.text, edit, channels: [...visible] });
    pushUndo(prev);
    applySceneResult(r);
    // The key panel shows the edited clauses.
    if (r.ok) sceneProps(sceneCurves.selectedKeys());
    scheduleGltf();
  } catch (e) {
    status(e.message, 'error');
    // A refused control-point drag: the cage goes back to the scene's.
    if (preview) preview.setFrame(preview.frame);
  } finally { editsBusy--; }
}

function sceneProps(keys) {
  const p = $('keyprops');
  p.replaceChildren();
  const k = keys.find((k) => k.editable);
  if (!k) return;
  const lab = document.createElement('label');
  lab.textContent = `key ${k.channel} @ ${k.t}: interpolation `;
  const sel = document.createElement('select');
  sel.id = 'key-interp';
  for (const i of INTERPS) { const o = document.createElement('option'); o.value = o.textContent = i; sel.append(o); }
  sel.value = k.interp;
  sel.addEventListener('change', () => sceneEdit({ op: 'interp', stmt: k.stmt, key: k.key, name: sel.value }));
  lab.append(sel);
  const all = document.createElement('button');
  all.textContent = 'for the whole statement';
  all.addEventListener('click', () => sceneEdit({ op: 'interp', stmt: k.stmt, name: sel.value }));
  p.append(lab, all);
  // Per-key Penner easing (the key's `ease` clause) and the statement's extrapolation.
  const ease = k.ease || { family: '(none)', mode: 'inout' };
  const setEase = (family, mode) => sceneEdit(family === '(none)'
    ? { op: 'ease', stmt: k.stmt, key: k.key }
    : { op: 'ease', stmt: k.stmt, key: k.key, family, mode });
  p.append(
    selectBox('key-ease', ' ease ', ['(none)', ...INB_EASES], ease.family, (v) => setEase(v, ease.mode)),
    selectBox('key-ease-mode', ' ', INB_EASE_MODES, ease.mode, (v) => { if (ease.family !== '(none)') setEase(ease.family, v); }),
  );
  const ex = k.extrapolate || { pre: 'constant', post: 'constant' };
  p.append(
    selectBox('key-extrap-pre', ' extrapolate before ', INB_EXTRAPS, ex.pre, (v) => sceneEdit({ op: 'extrapolate', stmt: k.stmt, pre: v, post: ex.post })),
    selectBox('key-extrap-post', ' after ', INB_EXTRAPS, ex.post, (v) => sceneEdit({ op: 'extrapolate', stmt: k.stmt, pre: ex.pre, post: v })),
  );
  if (k.handles && k.types) {
    const cur = k.types[0] === k.types[1] ? k.types[0].toLowerCase() : '';
    const opts = cur && !INB_HANDLES.includes(cur) ? [cur, ...INB_HANDLES] : INB_HANDLES;
    const hs = selectBox('key-handles', ' handles ', cur ? opts : ['(mixed)', ...opts], cur || '(mixed)',
      (v) => { if (v !== '(mixed)') sceneEdit({ op: 'handle_type', stmt: k.stmt, key: k.key, comp: k.comp, name: v }); });
    p.append(hs);
  } else {
    const note = document.createElement('span');
    note.className = 'hint';
    note.textContent = 'handles shape smooth (Bézier) keys';
    p.append(note);
  }
}

function initScene() {
  script = new ScriptEditor($('script'), $('highlight'), $('diagnostics'), (text) => {
    pushUndo(doc.text, true);
    doc.text = text;
    changed();
    evalScene();
  });
  sceneCurves = new CurveEditor($('curves'), {
    onDrag(kind, k, side, t, v) {
      startDrag();
      let edit;
      if (kind === 'handle') edit = { op: 'handle', stmt: k.stmt, key: k.key, comp: k.comp, side, t, v };
      else edit = { op: 'move', stmt: k.stmt, key: k.key, comp: k.comp, frame: occupied(k, t) ? k.t : t, value: v };
      dragPending = { url: '/api/scene/edit', edit, t0: performance.now() };
      sendDrag();
    },
    onDragEnd() { dragEnded = true; if (!dragBusy && !dragPending) finishDrag(); },
    onAdd(c, t, v) {
      if (sceneCurves.model.curves.find((x) => x.name === c.name).keys.some((k) => k.t === t)) return;
      sceneEdit({ op: 'add', channel: c.name, frame: t, value: v });
    },
    async onDelete(keys) {
      const seen = new Set();
      const list = keys.filter((k) => { const id = `${k.stmt}:${k.key}`; if (seen.has(id)) return false; seen.add(id); return true; })
        .sort((a, b) => b.stmt - a.stmt || b.key - a.key);
      const prev = doc.text;
      let text = doc.text, r = null;
      try {
        for (const k of list) {
          r = await post('/api/scene/edit', { path: doc.path, text, edit: { op: 'delete', stmt: k.stmt, key: k.key }, channels: [...visible] });
          text = r.text;
        }
        pushUndo(prev);
        if (r) applySceneResult(r);
        scheduleGltf();
      } catch (e) { status(e.message, 'error'); }
    },
    onSelect: sceneProps,
  });
  const tl = $('timeline');
  tl.addEventListener('input', () => setFrame(+tl.value));
  $('play').addEventListener('click', togglePlay);
  $('show-cages').addEventListener('change', () => { if (preview) preview.showCages($('show-cages').checked); });
}

function setFrame(f) {
  $('frame-label').textContent = String(f);
  $('timeline').value = String(f);
  sceneCurves.frame = f; sceneCurves.draw();
  if (preview) preview.setFrame(f);
}

let playing = false;
function togglePlay() {
  playing = !playing;
  $('play').textContent = playing ? 'Stop' : 'Play';
  if (!playing || !last) return;
  const { fps, start, end } = last.settings;
  let t0 = null;
  const step = (now) => {
    if (!playing) return;
    if (t0 === null) t0 = now - (+$('timeline').value - start) / fps * 1000;
    const f = start + Math.floor((now - t0) / 1000 * fps) % Math.max(1, end - start + 1);
    setFrame(f);
    requestAnimationFrame(step);
  };
  requestAnimationFrame(step);
}

// ---------------------------------------------------------------- curve JSON
let curveEd, curveLast = null;

function applyCurveResult(r) {
  if (r.text !== doc.text) { doc.text = r.text; changed(); }
  curveLast = r;
  const keys = r.keys.map((k, i) => ({ t: k.co[0], v: k.co[1], hl: k.handle_left, hr: k.handle_right, editable: true,
    handles: k.interpolation === 'BEZIER', ref: String(i), index: i, data: k }));
  curveEd.setModel({ curves: [{ name: doc.path, color: color(0), samples: r.samples, keys, addable: true }] });
  curveProps(curveEd.selectedKeys());
  window.__lastCurve = r;
}

async function curveEdit(edit) {
  try {
    const prev = doc.text;
    const r = await post('/api/curve/edit', { text: doc.text, edit });
    pushUndo(prev);
    applyCurveResult(r);
  } catch (e) { status(e.message, 'error'); }
}

function selectBox(id, label, options, value, onChange) {
  const lab = document.createElement('label');
  lab.textContent = label;
  const s = document.createElement('select');
  s.id = id;
  // A value the list does not offer (an `extrapolate sloped 0.5` written in the text) is shown too.
  for (const o of options.includes(value) ? options : [value, ...options]) { const e = document.createElement('option'); e.value = e.textContent = o; s.append(e); }
  s.value = value;
  s.addEventListener('change', () => onChange(s.value));
  lab.append(s);
  return lab;
}

function curveProps(keys) {
  const p = $('curveprops');
  p.replaceChildren();
  if (!curveLast) return;
  const ex = curveLast.extrapolation;
  p.append(
    selectBox('extrap-before', 'before ', EXTRAPS, ex.before, (v) => curveEdit({ op: 'extrapolation', before: v })),
    selectBox('extrap-after', 'after ', EXTRAPS, ex.after, (v) => curveEdit({ op: 'extrapolation', after: v })),
  );
  const k = keys[0];
  if (!k) return;
  const d = k.data, i = k.index;
  const set = (field) => (v) => curveEdit({ op: 'set_key', index: i, field, value: v });
  p.append(
    selectBox('curve-interp', `key ${i} @ ${+k.t.toFixed(3)}: interpolation `, CURVE_INTERPS, d.interpolation, set('interpolation')),
    selectBox('curve-easing', 'easing ', EASINGS, d.easing, set('easing')),
    selectBox('curve-hl', 'left handle ', HANDLES, d.handle_left_type, set('handle_left_type')),
    selectBox('curve-hr', 'right handle ', HANDLES, d.handle_right_type, set('handle_right_type')),
  );
}

function initCurve() {
  curveEd = new CurveEditor($('curves-full'), {
    onDrag(kind, k, side, t, v) {
      startDrag();
      const edit = kind === 'key' ? { op: 'move_key', index: k.index, t, v } : { op: 'move_handle', index: k.index, side, t, v };
      if (kind === 'key' && curveLast.keys.some((o, j) => j !== k.index && o.co[0] === t)) edit.t = k.t;
      dragPending = { url: '/api/curve/edit', edit, t0: performance.now() };
      sendDrag();
    },
    onDragEnd() { dragEnded = true; if (!dragBusy && !dragPending) finishDrag(); },
    onAdd(_c, t, v) { if (!curveLast.keys.some((k) => k.co[0] === t)) curveEdit({ op: 'add_key', t, v }); },
    onDelete(keys) { curveEdit({ op: 'delete_keys', indices: keys.map((k) => k.index) }); },
    onSelect: curveProps,
  });
}

// ---------------------------------------------------------------- morph
let morphPanel;
function initMorph() {
  morphPanel = new MorphPanel({
    a: $('morph-a'), b: $('morph-b'), out: $('morph-out'), t: $('morph-t'), tLabel: $('morph-t-label'),
    del: $('morph-delete'), play: $('morph-play'), count: $('morph-count'), gridTools: $('grid-tools'),
    keySel: $('morph-key'), keyTools: $('key-tools'), keyFrame: $('morph-key-frame'), addKey: $('morph-add-key'), delKey: $('morph-del-key'),
    addRow: $('grid-add-row'), addCol: $('grid-add-col'), delRow: $('grid-del-row'), delCol: $('grid-del-col'),
  }, (text) => { pushUndo(doc.text); doc.text = text; changed(); });
}

// ---------------------------------------------------------------- documents
async function refresh() {
  if (doc.kind === 'scene') { script.text = doc.text; await evalScene(); }
  else if (doc.kind === 'curve') { applyCurveResult(await post('/api/curve', { text: doc.text })); }
  else if (doc.kind === 'morph') { morphPanel.setText(doc.text); }
}

async function open(path) {
  const d = await getJson(`/api/doc?path=${encodeURIComponent(path)}`);
  Object.assign(doc, { path, kind: d.kind, text: d.text, etag: d.etag, saved: d.text });
  undo.length = 0; redo.length = 0; visible = null; last = null; curveLast = null; window.__previewReady = false;
  if (curveEd) curveEd.framed = false;
  if (sceneCurves) sceneCurves.framed = false;
  for (const v of ['scene-view', 'curve-view', 'morph-view']) $(v).classList.add('hidden');
  $(`${d.kind === 'image' ? 'morph' : d.kind}-view`).classList.remove('hidden');
  if (d.autosave !== null && d.autosave !== undefined) {
    doc.text = d.autosave;
    status('restored unsaved work from the autosave file', 'dirty');
  } else status('opened');
  if (d.kind === 'scene') { script.text = doc.text; await evalScene(); }
  else if (d.kind === 'curve') { applyCurveResult(await post('/api/curve', { text: doc.text })); }
  else if (d.kind === 'morph') { morphPanel.open(path, doc.text); }
  if (d.autosave) changed();
}

async function save(force = false, etag = doc.etag) {
  try {
    const text = doc.text;
    const r = await post('/api/save', { path: doc.path, text, etag, force });
    doc.etag = r.etag; doc.saved = text;
    changed();
  } catch (e) {
    if (e instanceof ApiError && e.status === 409) {
      const c = $('conflict');
      c.classList.remove('hidden');
      c.dataset.diskEtag = e.body.disk_etag;
      c.diskText = e.body.disk_text;
      status('conflict: the file changed on disk', 'error');
    } else status(e.message, 'error');
  }
}

function initConflict() {
  const c = $('conflict');
  $('conflict-cancel').addEventListener('click', () => c.classList.add('hidden'));
  $('conflict-overwrite').addEventListener('click', () => { c.classList.add('hidden'); save(false, c.dataset.diskEtag); });
  $('conflict-reload').addEventListener('click', () => {
    c.classList.add('hidden');
    pushUndo(doc.text);
    doc.text = c.diskText; doc.saved = c.diskText; doc.etag = c.dataset.diskEtag;
    changed();
    refresh();
  });
}

function doUndo() { if (!undo.length) return; redo.push(doc.text); doc.text = undo.pop(); changed(); refresh(); }
function doRedo() { if (!redo.length) return; undo.push(doc.text); doc.text = redo.pop(); changed(); refresh(); }

async function main() {
  initScene(); initCurve(); initMorph(); initConflict();
  $('undo').addEventListener('click', doUndo);
  $('redo').addEventListener('click', doRedo);
  $('save').addEventListener('click', () => save());
  window.addEventListener('keydown', (e) => {
    if (!(e.ctrlKey || e.metaKey)) return;
    if (e.key === 's') { e.preventDefault(); save(); }
    else if (e.key === 'z' || e.key === 'Z') {
      if (document.activeElement === $('script') && !e.shiftKey) return; // the textarea's own undo
      e.preventDefault();
      if (e.shiftKey) doRedo(); else doUndo();
    }
  });
  const p = await getJson('/api/project');
  const sel = $('file');
  sel.replaceChildren(...p.files.filter((f) => f.kind !== 'image').map((f) => {
    const o = document.createElement('option'); o.value = f.path; o.textContent = `${f.path} (${f.kind})`; return o;
  }));
  sel.addEventListener('change', () => open(sel.value));
  const first = p.open || (p.files.find((f) => f.kind !== 'image') || {}).path;
  if (first) { sel.value = first; await open(first); }
  window.__firstPaint = performance.now();
  window.__ready = true;
}

window.__editor = { doc, undo: doUndo, redo: doRedo, save, open, sceneCurves: () => sceneCurves, curveEditor: () => curveEd, preview: () => preview,
  busy: () => dragBusy || dragPending !== null || dragBase !== null || evalBusy || editsBusy > 0 };
main().catch((e) => status(e.message, 'error'));
