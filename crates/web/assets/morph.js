// The morph panel: images A and B side by side with their feature lines (the morph project
// JSON's "pairs", centre coordinates), drawn, moved and deleted with the mouse; a preview at
// any t computed by the Rust morph crate, and playback of the sequence. Mesh-warp projects
// show their two grids: points are dragged, rows and columns added and removed. Animated
// projects ("keys") are edited key by key; keys are added (a copy of the selected one at a
// new frame) and removed.
import { fileUrl, post } from './api.js';

export class MorphPanel {
  constructor(els, onChange) {
    this.els = els; this.onChange = onChange;
    this.project = null; this.path = ''; this.sel = -1; this.drag = null;
    this.imgs = [new Image(), new Image()];
    for (const im of this.imgs) im.addEventListener('load', () => this.draw());
    for (const [side, cv] of [[0, els.a], [1, els.b]]) {
      cv.addEventListener('mousedown', (e) => this.down(side, e));
      cv.tabIndex = 0;
      cv.addEventListener('keydown', (e) => { if (e.key === 'Delete' || e.key === 'Backspace') { this.remove(); e.preventDefault(); } });
    }
    window.addEventListener('mousemove', (e) => this.move(e));
    window.addEventListener('mouseup', () => this.up());
    els.t.addEventListener('input', () => this.preview());
    els.del.addEventListener('click', () => this.remove());
    els.play.addEventListener('click', () => this.play());
    els.keySel.addEventListener('change', () => this.selectKey(+els.keySel.value));
    els.addKey.addEventListener('click', () => this.addKey(+els.keyFrame.value));
    els.delKey.addEventListener('click', () => this.deleteKey());
    els.addRow.addEventListener('click', () => this.gridEdit('addRow'));
    els.addCol.addEventListener('click', () => this.gridEdit('addCol'));
    els.delRow.addEventListener('click', () => this.gridEdit('delRow'));
    els.delCol.addEventListener('click', () => this.gridEdit('delCol'));
    this.pending = false; this.again = false;
    this.gsel = null; // the selected grid point { r, c }
    this.key = 0; // the edited key of an animated project
  }

  // Rows and columns of a mesh-warp grid, on both grids at once (they keep one topology).
  // Adding splits the cells after the selected point's row (column; before it for the last),
  // through the midpoints, so the warp is unchanged but for the new freedom. Removing takes
  // out the selected interior row (column); the boundary ones stay, and at least 2 remain.
  gridEdit(op) {
    if (!this.mesh || !this.gsel) return;
    const { r, c } = this.gsel;
    const mid = (p, q) => [+((p[0] + q[0]) / 2).toFixed(4), +((p[1] + q[1]) / 2).toFixed(4)];
    const grids = this.all().flatMap((k) => [k.src_mesh, k.dst_mesh]);
    const ny = grids[0].length, nx = grids[0][0].length;
    if (op === 'addRow') {
      const a = r < ny - 1 ? r : r - 1;
      for (const g of grids) g.splice(a + 1, 0, g[a].map((p, j) => mid(p, g[a + 1][j])));
      this.gsel = { r: a + 1, c };
    } else if (op === 'addCol') {
      const a = c < nx - 1 ? c : c - 1;
      for (const g of grids) for (const row of g) row.splice(a + 1, 0, mid(row[a], row[a + 1]));
      this.gsel = { r, c: a + 1 };
    } else if (op === 'delRow') {
      if (r === 0 || r === ny - 1 || ny <= 2) return;
      for (const g of grids) g.splice(r, 1);
      this.gsel = null;
    } else if (op === 'delCol') {
      if (c === 0 || c === nx - 1 || nx <= 2) return;
      for (const g of grids) for (const row of g) row.splice(c, 1);
      this.gsel = null;
    }
    this.draw();
    this.onChange(this.text());
    this.preview();
  }

  // Adds a key at `frame`: a copy of the selected key's lines or grids (so the keys still
  // correspond), placed in frame order. Refused (with a note) for a frame that is not a
  // finite number or already has a key.
  addKey(frame) {
    if (!this.keyed) return;
    const keys = this.project.keys;
    if (!Number.isFinite(frame) || keys.some((k) => +k.frame === frame)) {
      this.els.count.textContent = `${this.countText()} — no new key: frame ${this.els.keyFrame.value || '(empty)'} ${Number.isFinite(frame) ? 'already has one' : 'is not a number'}`;
      return;
    }
    const copy = JSON.parse(JSON.stringify(keys[this.key]));
    copy.frame = frame;
    let at = keys.findIndex((k) => +k.frame > frame);
    if (at < 0) at = keys.length;
    keys.splice(at, 0, copy);
    this.key = at; this.sel = -1; this.gsel = null;
    this.changedKeys();
  }

  // Removes the selected key (one always stays).
  deleteKey() {
    if (!this.keyed || this.project.keys.length < 2) return;
    this.project.keys.splice(this.key, 1);
    this.key = Math.min(this.key, this.project.keys.length - 1); this.sel = -1; this.gsel = null;
    this.changedKeys();
  }

  changedKeys() {
    this.keyList();
    this.draw();
    this.onChange(this.text());
    this.preview();
  }

  open(path, text) {
    this.path = path;
    this.project = JSON.parse(text);
    this.key = 0;
    this.modes();
    if (!this.mesh && !this.keyed && !Array.isArray(this.project.pairs)) this.project.pairs = [];
    this.readOnly = !this.mesh && !Array.isArray(this.cur().pairs); // keys of neither kind
    this.keyList();
    const dir = path.includes('/') ? path.slice(0, path.lastIndexOf('/') + 1) : '';
    const im = this.project.images || {};
    if (im.a) this.imgs[0].src = fileUrl(dir + im.a);
    if (im.b) this.imgs[1].src = fileUrl(dir + im.b);
    this.sel = -1;
    this.gsel = null;
    this.els.gridTools.classList.toggle('hidden', !this.mesh);
    this.els.del.classList.toggle('hidden', this.mesh || this.readOnly);
    this.draw();
    this.preview();
  }

  text() { return JSON.stringify(this.project, null, 2) + '\n'; }

  setText(text) {
    this.project = JSON.parse(text);
    this.modes();
    this.keyList();
    const g = this.mesh && this.cur().src_mesh;
    if (this.gsel && (!g || !g[this.gsel.r] || !g[this.gsel.r][this.gsel.c])) this.gsel = null;
    this.draw(); this.preview();
  }

  // Canvas pixel -> image centre coordinates.
  pos(side, e) {
    const cv = side ? this.els.b : this.els.a, im = this.imgs[side];
    const r = cv.getBoundingClientRect();
    const sx = (im.naturalWidth || cv.width) / r.width, sy = (im.naturalHeight || cv.height) / r.height;
    return [(e.clientX - r.left) * sx - 0.5, (e.clientY - r.top) * sy - 0.5];
  }

  // An animated project ("keys") is edited one key at a time: the selected key's lines or
  // grids are drawn and dragged; lines are added and removed, and grid rows and columns, in
  // every key at once (the keys must correspond).
  modes() {
    const p = this.project;
    this.keyed = !Array.isArray(p.pairs) && !Array.isArray(p.src_mesh) && Array.isArray(p.keys) && p.keys.length > 0;
    if (this.keyed && !(this.key < p.keys.length)) this.key = 0;
    const c = this.cur();
    this.mesh = Array.isArray(c.src_mesh) && Array.isArray(c.dst_mesh);
  }

  cur() { return this.keyed ? this.project.keys[this.key] : this.project; }
  all() { return this.keyed ? this.project.keys : [this.project]; }

  keyList() {
    const sel = this.els.keySel;
    sel.classList.toggle('hidden', !this.keyed);
    this.els.keyTools.classList.toggle('hidden', !this.keyed);
    if (!this.keyed) return;
    // The suggested frame of a new key: after the last one.
    const last = this.project.keys[this.project.keys.length - 1];
    this.els.keyFrame.value = String(Math.floor(+last.frame || 0) + 1);
    sel.replaceChildren(...this.project.keys.map((k, i) => {
      const o = document.createElement('option'); o.value = String(i); o.textContent = `key ${i + 1} @ frame ${k.frame}`; return o;
    }));
    sel.value = String(this.key);
  }

  selectKey(i) {
    this.key = i; this.sel = -1; this.gsel = null;
    this.draw(); this.preview();
  }

  line(side, i) { const p = this.cur().pairs[i]; return side ? p.dst : p.src; }

  down(side, e) {
    if (!this.project || this.readOnly) return;
    const [x, y] = this.pos(side, e);
    const tol = 6 * ((this.imgs[side].naturalWidth || 256) / 256);
    if (this.mesh) {
      // Grid points: drag the nearest one (the grid's topology is fixed).
      const g = side ? this.cur().dst_mesh : this.cur().src_mesh;
      let best = null, bd = tol;
      g.forEach((row, r) => row.forEach((p, c) => { const d = Math.hypot(p[0] - x, p[1] - y); if (d < bd) { bd = d; best = { r, c }; } }));
      if (best) { this.drag = { side, grid: true, ...best, moved: false }; this.gsel = best; }
      this.draw();
      e.preventDefault();
      return;
    }
    // An endpoint?
    for (let i = 0; i < this.cur().pairs.length; i++) {
      const l = this.line(side, i);
      for (let j = 0; j < 2; j++) {
        if (Math.hypot(l[j][0] - x, l[j][1] - y) < tol) {
          this.sel = i; this.drag = { side, i, j, moved: false }; this.draw(); e.preventDefault(); return;
        }
      }
    }
    // A line body: select it.
    for (let i = 0; i < this.cur().pairs.length; i++) {
      const [p, q] = this.line(side, i);
      const dx = q[0] - p[0], dy = q[1] - p[1], L = dx * dx + dy * dy;
      const u = L ? Math.max(0, Math.min(1, ((x - p[0]) * dx + (y - p[1]) * dy) / L)) : 0;
      if (Math.hypot(p[0] + u * dx - x, p[1] + u * dy - y) < tol) { this.sel = i; this.draw(); return; }
    }
    // Draw a new line on A (its partner on B starts at the same place).
    if (side === 0) {
      const pt = [+x.toFixed(2), +y.toFixed(2)];
      for (const k of this.all()) k.pairs.push({ src: [pt, [...pt]], dst: [[...pt], [...pt]] });
      this.sel = this.cur().pairs.length - 1;
      this.drag = { side: 0, i: this.sel, j: 1, moved: false, fresh: true };
      this.draw();
    }
    e.preventDefault();
  }

  move(e) {
    const d = this.drag;
    if (!d) return;
    const [x, y] = this.pos(d.side, e);
    const pt = [+x.toFixed(2), +y.toFixed(2)];
    if (d.grid) {
      (d.side ? this.cur().dst_mesh : this.cur().src_mesh)[d.r][d.c] = pt;
      d.moved = true;
      this.draw();
      return;
    }
    const p = this.cur().pairs[d.i];
    (d.side ? p.dst : p.src)[d.j] = pt;
    if (d.fresh) {
      // A new line is drawn in every key alike.
      for (const k of this.all()) { k.pairs[d.i].src[d.j] = [...pt]; k.pairs[d.i].dst[d.j] = [...pt]; }
    }
    d.moved = true;
    this.draw();
  }

  up() {
    const d = this.drag;
    this.drag = null;
    if (!d) return;
    if (d.fresh) {
      const [a, b] = this.cur().pairs[d.i].src;
      if (Math.hypot(a[0] - b[0], a[1] - b[1]) < 2) { for (const k of this.all()) k.pairs.splice(d.i, 1); this.sel = -1; this.draw(); return; }
    }
    if (d.moved) { this.onChange(this.text()); this.preview(); }
  }

  remove() {
    if (this.sel < 0 || !this.project || this.mesh || this.readOnly) return;
    for (const k of this.all()) k.pairs.splice(this.sel, 1);
    this.sel = -1;
    this.draw();
    this.onChange(this.text());
    this.preview();
  }

  countText() {
    const c = this.cur();
    return (this.mesh
      ? `${c.src_mesh.length}×${(c.src_mesh[0] || []).length} grid points`
      : this.readOnly ? 'no lines or grids to edit (preview only)' : `${c.pairs.length} line pair(s)`)
      + (this.keyed ? ` in each of ${this.project.keys.length} keys` : '');
  }

  draw() {
    if (!this.project) return;
    const c = this.cur();
    this.els.count.textContent = this.countText();
    for (const side of [0, 1]) {
      const cv = side ? this.els.b : this.els.a, g = cv.getContext('2d'), im = this.imgs[side];
      const w = im.naturalWidth || cv.width, h = im.naturalHeight || cv.height;
      g.clearRect(0, 0, cv.width, cv.height);
      if (im.complete && im.naturalWidth) g.drawImage(im, 0, 0, cv.width, cv.height);
      const sx = cv.width / w, sy = cv.height / h;
      if (this.mesh) {
        const grid = side ? c.dst_mesh : c.src_mesh;
        const X = (p) => (p[0] + 0.5) * sx, Y = (p) => (p[1] + 0.5) * sy;
        g.strokeStyle = '#4fc3f7'; g.lineWidth = 1;
        for (const row of grid) { g.beginPath(); row.forEach((p, i) => (i ? g.lineTo(X(p), Y(p)) : g.moveTo(X(p), Y(p)))); g.stroke(); }
        for (let c = 0; c < (grid[0] || []).length; c++) { g.beginPath(); grid.forEach((row, i) => (i ? g.lineTo(X(row[c]), Y(row[c])) : g.moveTo(X(row[c]), Y(row[c])))); g.stroke(); }
        g.fillStyle = '#fff';
        for (const row of grid) for (const p of row) g.fillRect(X(p) - 2.5, Y(p) - 2.5, 5, 5);
        const s = this.gsel && grid[this.gsel.r] && grid[this.gsel.r][this.gsel.c];
        if (s) { g.fillStyle = '#ffeb3b'; g.fillRect(X(s) - 4, Y(s) - 4, 8, 8); }
        continue;
      }
      (c.pairs || []).forEach((_, i) => {
        const [p, q] = this.line(side, i);
        g.strokeStyle = i === this.sel ? '#ffeb3b' : '#4fc3f7'; g.lineWidth = 2;
        g.beginPath(); g.moveTo((p[0] + 0.5) * sx, (p[1] + 0.5) * sy); g.lineTo((q[0] + 0.5) * sx, (q[1] + 0.5) * sy); g.stroke();
        g.fillStyle = '#fff'; g.fillRect((p[0] + 0.5) * sx - 3, (p[1] + 0.5) * sy - 3, 6, 6);
        g.fillStyle = '#f55'; g.fillRect((q[0] + 0.5) * sx - 3, (q[1] + 0.5) * sy - 3, 6, 6);
        g.fillStyle = '#fff'; g.font = '10px sans-serif'; g.fillText(String(i + 1), (p[0] + 0.5) * sx + 4, (p[1] + 0.5) * sy - 4);
      });
    }
  }

  async preview() {
    if (!this.project || (!this.mesh && !this.readOnly && !this.cur().pairs.length)) return;
    if (this.pending) { this.again = true; return; }
    this.pending = true;
    const t = +this.els.t.value;
    this.els.tLabel.textContent = t.toFixed(2);
    try {
      const frame = this.keyed ? Math.max(0, Math.round(+this.project.keys[this.key].frame || 0)) : 0;
      const blob = await post('/api/morph', { path: this.path, text: this.text(), t, frame }, 'blob');
      // Decoded before it is shown, and the old image released only then: revoking the URL
      // of an image still loading aborts its request.
      const url = URL.createObjectURL(blob);
      const pre = new Image();
      pre.src = url;
      await pre.decode().catch(() => {});
      const old = this.els.out.src;
      this.els.out.src = url;
      if (old && old.startsWith('blob:')) setTimeout(() => URL.revokeObjectURL(old), 1000);
      this.els.out.dataset.t = String(t);
    } catch (e) {
      this.els.out.removeAttribute('src');
      this.els.count.textContent += ` — ${e.message}`;
    }
    this.pending = false;
    if (this.again) { this.again = false; this.preview(); }
  }

  async play() {
    for (let k = 0; k <= 10; k++) {
      this.els.t.value = String(k / 10);
      await this.preview();
    }
  }
}
