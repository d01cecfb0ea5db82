// The curve editor: channels as curves over frames, keys and handles, box-select, zoom and
// pan, frame snapping. It draws what the model gives (values computed by the Rust server)
// and reports edits through the callbacks; it never computes curve values itself.
//
// model = { curves: [{ name, color, samples: [[t, v], ...], keys: [key...] }] }
// key   = { t, v, hl: [t, v] | null, hr: [t, v] | null, editable, handles: bool, ref }
// callbacks: onDrag(kind, key, side, t, v) (kind 'key' | 'handle', while dragging),
//            onDragEnd(), onAdd(curve, t, v), onDelete(keys), onSelect(keys)

const PALETTE = ['#e8735a', '#5ab0e8', '#8fd36b', '#d9b84a', '#c37be0', '#4fd1c5', '#f08fb0', '#a0a0ff'];
export const color = (i) => PALETTE[i % PALETTE.length];

export class CurveEditor {
  constructor(canvas, callbacks) {
    this.c = canvas;
    this.g = canvas.getContext('2d');
    this.cb = callbacks;
    this.model = { curves: [] };
    this.view = { t0: 0, t1: 100, v0: -1, v1: 1 };
    this.selected = new Set(); // key refs as strings
    this.drag = null;
    this.framed = false;
    this.frame = null; // current-frame marker
    canvas.tabIndex = 0;
    canvas.addEventListener('mousedown', (e) => this.down(e));
    window.addEventListener('mousemove', (e) => this.move(e));
    window.addEventListener('mouseup', (e) => this.up(e));
    canvas.addEventListener('dblclick', (e) => this.dbl(e));
    canvas.addEventListener('wheel', (e) => this.wheel(e), { passive: false });
    canvas.addEventListener('contextmenu', (e) => e.preventDefault());
    canvas.addEventListener('keydown', (e) => this.key(e));
  }

  setModel(model) {
    this.model = model;
    if (!this.framed) { this.frameAll(); this.framed = true; }
    this.draw();
  }

  frameAll() {
    let t0 = Infinity, t1 = -Infinity, v0 = Infinity, v1 = -Infinity;
    for (const c of this.model.curves) {
      for (const [t, v] of c.samples) { t0 = Math.min(t0, t); t1 = Math.max(t1, t); v0 = Math.min(v0, v); v1 = Math.max(v1, v); }
      for (const k of c.keys) { v0 = Math.min(v0, k.v); v1 = Math.max(v1, k.v); }
    }
    if (!isFinite(t0)) { t0 = 0; t1 = 100; v0 = -1; v1 = 1; }
    if (t1 - t0 < 1) t1 = t0 + 1;
    if (v1 - v0 < 1e-6) { v0 -= 1; v1 += 1; }
    const pt = (t1 - t0) * 0.05, pv = (v1 - v0) * 0.12;
    this.view = { t0: t0 - pt, t1: t1 + pt, v0: v0 - pv, v1: v1 + pv };
    this.draw();
  }

  // Frame/value <-> canvas pixels.
  x(t) { return (t - this.view.t0) / (this.view.t1 - this.view.t0) * this.c.width; }
  y(v) { return this.c.height - (v - this.view.v0) / (this.view.v1 - this.view.v0) * this.c.height; }
  t(x) { return this.view.t0 + x / this.c.width * (this.view.t1 - this.view.t0); }
  v(y) { return this.view.v0 + (this.c.height - y) / this.c.height * (this.view.v1 - this.view.v0); }

  pos(e) {
    const r = this.c.getBoundingClientRect();
    return [(e.clientX - r.left) * this.c.width / r.width, (e.clientY - r.top) * this.c.height / r.height];
  }

  // What is under the pointer: a handle of a selected key, a key, or nothing.
  hit(px, py) {
    let best = null, bd = 7;
    for (const c of this.model.curves) {
      for (const k of c.keys) {
        if (this.selected.has(k.ref) && k.handles) {
          for (const side of ['hl', 'hr']) {
            const h = k[side];
            if (!h) continue;
            const d = Math.hypot(this.x(h[0]) - px, this.y(h[1]) - py);
            if (d < bd) { bd = d; best = { kind: 'handle', key: k, side: side === 'hl' ? 'left' : 'right', curve: c }; }
          }
        }
        const d = Math.hypot(this.x(k.t) - px, this.y(k.v) - py);
        if (d < bd) { bd = d; best = { kind: 'key', key: k, curve: c }; }
      }
    }
    return best;
  }

  allKeys() { return this.model.curves.flatMap((c) => c.keys); }
  selectedKeys() { return this.allKeys().filter((k) => this.selected.has(k.ref)); }

  down(e) {
    this.c.focus();
    const [px, py] = this.pos(e);
    if (e.button === 2 || e.button === 1) {
      this.drag = { kind: 'pan', px, py, view: { ...this.view } };
      e.preventDefault();
      return;
    }
    const h = this.hit(px, py);
    if (h && h.kind === 'handle') {
      this.drag = { kind: 'handle', key: h.key, side: h.side, moved: false };
    } else if (h) {
      if (!e.shiftKey && !this.selected.has(h.key.ref)) this.selected.clear();
      this.selected.add(h.key.ref);
      this.cb.onSelect && this.cb.onSelect(this.selectedKeys());
      this.drag = h.key.editable ? { kind: 'key', key: h.key, moved: false, px, py } : null;
    } else {
      if (!e.shiftKey) this.selected.clear();
      this.drag = { kind: 'box', x0: px, y0: py, x1: px, y1: py };
      this.cb.onSelect && this.cb.onSelect(this.selectedKeys());
    }
    this.draw();
    e.preventDefault();
  }

  snapFrame(t) { return Math.round(t); }

  move(e) {
    if (!this.drag) return;
    const [px, py] = this.pos(e);
    const d = this.drag;
    if (d.kind === 'pan') {
      const dt = (px - d.px) / this.c.width * (d.view.t1 - d.view.t0);
      const dv = (py - d.py) / this.c.height * (d.view.v1 - d.view.v0);
      this.view = { t0: d.view.t0 - dt, t1: d.view.t1 - dt, v0: d.view.v0 + dv, v1: d.view.v1 + dv };
      this.draw();
    } else if (d.kind === 'box') {
      d.x1 = px; d.y1 = py;
      this.draw();
    } else if (d.kind === 'key') {
      if (!d.moved && Math.hypot(px - d.px, py - d.py) < 3) return;
      d.moved = true;
      // Frame-accurate: keys snap to whole frames; values to 1/1000 of the view (Alt: free).
      const t = this.snapFrame(this.t(px));
      const step = Math.pow(10, Math.floor(Math.log10((this.view.v1 - this.view.v0) / 1000)));
      const v = e.altKey ? this.v(py) : Math.round(this.v(py) / step) * step;
      this.cb.onDrag('key', d.key, null, t, +v.toPrecision(12));
    } else if (d.kind === 'handle') {
      d.moved = true;
      const t = +this.t(px).toPrecision(12), v = +this.v(py).toPrecision(12);
      this.cb.onDrag('handle', d.key, d.side, t, v);
    }
  }

  up() {
    const d = this.drag;
    this.drag = null;
    if (!d) return;
    if (d.kind === 'box') {
      const [xa, xb] = [Math.min(d.x0, d.x1), Math.max(d.x0, d.x1)];
      const [ya, yb] = [Math.min(d.y0, d.y1), Math.max(d.y0, d.y1)];
      for (const k of this.allKeys()) {
        const x = this.x(k.t), y = this.y(k.v);
        if (x >= xa && x <= xb && y >= ya && y <= yb) this.selected.add(k.ref);
      }
      this.cb.onSelect && this.cb.onSelect(this.selectedKeys());
      this.draw();
    } else if ((d.kind === 'key' || d.kind === 'handle') && d.moved) {
      this.cb.onDragEnd();
    }
  }

  dbl(e) {
    const [px, py] = this.pos(e);
    if (this.hit(px, py)) return;
    // Add on the curve nearest to the pointer.
    const t = this.snapFrame(this.t(px));
    let best = null, bd = Infinity;
    for (const c of this.model.curves) {
      if (!c.addable) continue;
      let near = null, nd = Infinity;
      for (const s of c.samples) { const dd = Math.abs(s[0] - t); if (dd < nd) { nd = dd; near = s; } }
      const d = near ? Math.abs(this.y(near[1]) - py) : Infinity;
      if (d < bd) { bd = d; best = c; }
    }
    if (best) this.cb.onAdd(best, t, +this.v(py).toPrecision(6));
  }

  wheel(e) {
    e.preventDefault();
    const [px, py] = this.pos(e);
    const f = Math.exp(e.deltaY * 0.0015);
    const t = this.t(px), v = this.v(py);
    const zt = !e.ctrlKey, zv = !e.shiftKey;
    const vw = this.view;
    this.view = {
      t0: zt ? t - (t - vw.t0) * f : vw.t0, t1: zt ? t + (vw.t1 - t) * f : vw.t1,
      v0: zv ? v - (v - vw.v0) * f : vw.v0, v1: zv ? v + (vw.v1 - v) * f : vw.v1,
    };
    this.draw();
  }

  key(e) {
    if (e.key === 'Delete' || e.key === 'Backspace') {
      const ks = this.selectedKeys().filter((k) => k.editable);
      if (ks.length) { this.cb.onDelete(ks); this.selected.clear(); }
      e.preventDefault();
    } else if (e.key === 'f' || e.key === 'F') {
      this.frameAll();
    }
  }

  grid() {
    const g = this.g, w = this.c.width, h = this.c.height;
    const nice = (span, n) => { const r = span / n, p = Math.pow(10, Math.floor(Math.log10(r))); const m = r / p; return (m < 2 ? 1 : m < 5 ? 2 : 5) * p; };
    g.strokeStyle = '#25272b'; g.fillStyle = '#667'; g.lineWidth = 1; g.font = '10px sans-serif';
    const st = Math.max(1, nice(this.view.t1 - this.view.t0, 10));
    for (let t = Math.ceil(this.view.t0 / st) * st; t <= this.view.t1; t += st) {
      const x = Math.round(this.x(t)) + 0.5; g.beginPath(); g.moveTo(x, 0); g.lineTo(x, h); g.stroke(); g.fillText(String(+t.toFixed(3)), x + 2, h - 3);
    }
    const sv = nice(this.view.v1 - this.view.v0, 6);
    for (let v = Math.ceil(this.view.v0 / sv) * sv; v <= this.view.v1; v += sv) {
      const y = Math.round(this.y(v)) + 0.5; g.beginPath(); g.moveTo(0, y); g.lineTo(w, y); g.stroke(); g.fillText(String(+v.toFixed(6)), 2, y - 2);
    }
  }

  draw() {
    const g = this.g;
    g.clearRect(0, 0, this.c.width, this.c.height);
    this.grid();
    if (this.frame !== null) {
      const x = this.x(this.frame); g.strokeStyle = '#3a6'; g.beginPath(); g.moveTo(x, 0); g.lineTo(x, this.c.height); g.stroke();
    }
    for (const c of this.model.curves) {
      g.strokeStyle = c.color; g.lineWidth = 1.5; g.beginPath();
      c.samples.forEach(([t, v], i) => (i ? g.lineTo(this.x(t), this.y(v)) : g.moveTo(this.x(t), this.y(v))));
      g.stroke();
      for (const k of c.keys) {
        const sel = this.selected.has(k.ref);
        if (sel && (k.hl || k.hr)) {
          g.strokeStyle = k.handles ? '#ccc' : '#666'; g.lineWidth = 1;
          for (const h of [k.hl, k.hr]) {
            if (!h) continue;
            g.beginPath(); g.moveTo(this.x(k.t), this.y(k.v)); g.lineTo(this.x(h[0]), this.y(h[1])); g.stroke();
            g.fillStyle = k.handles ? '#ddd' : '#666';
            g.beginPath(); g.arc(this.x(h[0]), this.y(h[1]), 3.5, 0, 7); g.fill();
          }
        }
        g.fillStyle = sel ? '#fff' : k.editable ? c.color : '#777';
        g.fillRect(this.x(k.t) - 4, this.y(k.v) - 4, 8, 8);
        g.strokeStyle = '#000'; g.strokeRect(this.x(k.t) - 4, this.y(k.v) - 4, 8, 8);
      }
    }
    const d = this.drag;
    if (d && d.kind === 'box') {
      g.strokeStyle = '#8af'; g.setLineDash([4, 3]);
      g.strokeRect(Math.min(d.x0, d.x1), Math.min(d.y0, d.y1), Math.abs(d.x1 - d.x0), Math.abs(d.y1 - d.y0));
      g.setLineDash([]);
    }
  }
}
