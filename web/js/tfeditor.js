// The transfer-function editor: the volume's histogram (linear or log)
// under the editable opacity curve, a colour bar with colour stops, the
// window lo..hi that maps t in [0, 1] onto data values, and a table of the
// opacity points in data units.  Every finished edit is a step of the
// undo history (Ctrl+Z, Ctrl+Shift+Z / Ctrl+Y).
//
// Points are kept as the server takes them, t in [0, 1] over the window;
// everything a person reads or types is in data units: the axis ticks, the
// hover readout, the table.  A typed value that cannot be a point (not a
// number, outside the window, an opacity outside [0, 1]) is refused with a
// message, never clamped.

import { clone, colorAt, opacityAt, hex, parseHex, fromParaView, toParaView } from './colormaps.js';
import { cssVar, fitCanvas, fmt, el, niceTicks } from './ui.js';

const PAD = 6;        // left and right margin of the plot, CSS pixels
const BAND = 14;      // height of the window band at the top
const AXIS = 16;      // height of the value axis at the bottom
const HIT = 9;        // pick radius for points
const HISTORY = 200;  // undo steps kept

// The "most of the volume is opaque" warning (docs/architecture.md, "The
// browser client"): more than OPAQUE_SHARE of the voxels outside the
// histogram's first bin (the data minimum: air, the background, padding)
// get a curve opacity of at least OPAQUE.
export const OPAQUE = 0.9;
export const OPAQUE_SHARE = 0.5;

export class TFEditor {
  // callbacks: onChange(tf, final), onWindow([lo, hi] | null, final),
  // onHistory() (after undo and redo)
  constructor(els, callbacks) {
    this.els = els;
    this.cb = callbacks;
    this.tf = { name: 'grey', colors: [[0, 0, 0, 0], [1, 1, 1, 1]], opacity: [[0, 0], [1, 1]] };
    this.hist = null;
    this.range = [0, 1];        // data range (volume info or histogram)
    this.window = null;         // [lo, hi]; null: auto = the data range
    this.sel = null;            // {kind: 'opacity' | 'color', index}
    this.drag = null;
    this.log = els.log.checked;
    this.history = [this.snapshot()];
    this.pos = 0;

    const c = els.canvas, bar = els.colorbar;
    c.addEventListener('pointerdown', (e) => this.plotDown(e));
    c.addEventListener('pointermove', (e) => { this.move(e); this.hover(e); });
    c.addEventListener('pointerleave', () => { if (!this.drag) els.readout.value = ''; });
    c.addEventListener('pointerup', (e) => this.up(e));
    c.addEventListener('pointercancel', (e) => this.up(e));
    c.addEventListener('dblclick', (e) => this.plotDouble(e));
    c.addEventListener('keydown', (e) => this.key(e, 'opacity'));
    c.addEventListener('contextmenu', (e) => { e.preventDefault(); const h = this.hitOpacity(e); if (h >= 0) this.deletePoint('opacity', h); });
    bar.addEventListener('pointerdown', (e) => this.barDown(e));
    bar.addEventListener('pointermove', (e) => this.move(e));
    bar.addEventListener('pointerup', (e) => this.up(e));
    bar.addEventListener('pointercancel', (e) => this.up(e));
    bar.addEventListener('dblclick', (e) => this.barDouble(e));
    bar.addEventListener('keydown', (e) => this.key(e, 'color'));
    els.log.addEventListener('change', () => { this.log = els.log.checked; this.draw(); });
    els.stopValue.addEventListener('change', () => this.typeStop());
    els.ptColor.addEventListener('input', () => this.editStopColor(false));
    els.ptColor.addEventListener('change', () => this.editStopColor(true));
    els.ptDelete.addEventListener('click', () => this.sel && this.deletePoint(this.sel.kind, this.sel.index));
    els.addPoint.addEventListener('click', () => this.addPoint());
    els.undo.addEventListener('click', () => this.undo());
    els.redo.addEventListener('click', () => this.redo());
    for (const f of [els.winLo, els.winHi]) f.addEventListener('change', () => this.typeWindow());
    els.winAuto.addEventListener('click', () => this.userWindow(null));
    new ResizeObserver(() => this.draw()).observe(c);
    this.draw();
  }

  // ---- state from outside (the server, a reconnect): not an edit --------

  // emit: it is an edit after all (replaceTF: undoable, sent).
  setTF(tf, { emit = false } = {}) {
    if (emit) { this.replaceTF(tf); return; }
    this.tf = clone(tf);
    this.sel = null;
    this.rebase();
  }

  setHistogram(h) {
    this.hist = h;
    if (h && Number.isFinite(h.min) && Number.isFinite(h.max)) this.range = [h.min, h.max];
    this.draw();
  }

  setRange(min, max) {
    if (Number.isFinite(min) && Number.isFinite(max)) this.range = [min, max];
    this.draw();
  }

  setWindow(w) {
    this.window = w && Number.isFinite(w[0]) && Number.isFinite(w[1]) ? [w[0], w[1]] : null;
    this.rebase();
  }

  get effectiveWindow() {
    return this.window || this.range;
  }

  // The data axis of the plot: the data range, widened to show the window.
  axis() {
    const [lo, hi] = this.effectiveWindow;
    let a = Math.min(this.range[0], lo), b = Math.max(this.range[1], hi);
    if (!(b > a)) { a -= 0.5; b += 0.5; }
    return [a, b];
  }

  valueOfT(t) {
    const [lo, hi] = this.effectiveWindow;
    return lo + t * (hi - lo);
  }

  // ---- undo history --------------------------------------------------------
  // One entry per finished edit: the colour map and the window.  State that
  // comes from outside replaces the current entry (it is not an edit).

  snapshot() {
    return { tf: clone(this.tf), window: this.window ? this.window.slice() : null };
  }

  static same(a, b) { return JSON.stringify(a) === JSON.stringify(b); }

  // A new volume: its state is the first entry; nothing before it.
  resetHistory() {
    this.history = [this.snapshot()];
    this.pos = 0;
    this.refresh();
  }

  rebase() {
    this.history[this.pos] = this.snapshot();
    this.refresh();
  }

  commit() {
    const s = this.snapshot();
    if (TFEditor.same(s, this.history[this.pos])) return;
    this.history.length = this.pos + 1;
    this.history.push(s);
    if (this.history.length > HISTORY) this.history.shift();
    this.pos = this.history.length - 1;
    this.refresh();
  }

  get canUndo() { return this.pos > 0; }
  get canRedo() { return this.pos < this.history.length - 1; }

  undo() { if (this.canUndo) this.restore(this.pos - 1); }
  redo() { if (this.canRedo) this.restore(this.pos + 1); }

  restore(pos) {
    const from = this.history[this.pos], to = this.history[pos];
    this.pos = pos;
    this.tf = clone(to.tf);
    this.window = to.window ? to.window.slice() : null;
    this.sel = null;
    this.message('');
    this.refresh();
    if (!TFEditor.same(from.window, to.window)) this.cb.onWindow?.(this.window ? this.window.slice() : null, true);
    if (!TFEditor.same(from.tf, to.tf)) this.cb.onChange?.(this.tf, true);
    this.cb.onHistory?.();
  }

  // An edit made somewhere else that belongs to this history (a preset
  // chosen from a menu, an imported file).
  replaceTF(tf) {
    this.tf = clone(tf);
    this.sel = null;
    this.message('');
    this.commit();
    this.refresh();
    this.cb.onChange?.(this.tf, true);
  }

  // The current curve was edited by hand (not a preset or a file as it came).
  get edited() { return this.tf.name === 'custom'; }

  // ---- coordinates -------------------------------------------------------

  geom(canvas) {
    const r = canvas.getBoundingClientRect();
    return { w: r.width, h: r.height, left: r.left, top: r.top };
  }

  xOfValue(v, w) {
    const [a, b] = this.axis();
    return PAD + (v - a) / (b - a) * (w - 2 * PAD);
  }

  valueOfX(x, w) {
    const [a, b] = this.axis();
    return a + (x - PAD) / (w - 2 * PAD) * (b - a);
  }

  xOfT(t, w) { return this.xOfValue(this.valueOfT(t), w); }

  tOfValue(v) {
    const [lo, hi] = this.effectiveWindow;
    if (!(hi > lo)) return 0;
    return Math.max(0, Math.min(1, (v - lo) / (hi - lo)));
  }

  tOfX(x, w) { return this.tOfValue(this.valueOfX(x, w)); }

  yOfA(a, h) { return h - 4 - AXIS - a * (h - 8 - AXIS - BAND); }
  aOfY(y, h) { return Math.max(0, Math.min(1, (h - 4 - AXIS - y) / (h - 8 - AXIS - BAND))); }

  local(e, canvas) {
    const g = this.geom(canvas);
    return { x: e.clientX - g.left, y: e.clientY - g.top, w: g.w, h: g.h };
  }

  hitOpacity(e) {
    const p = this.local(e, this.els.canvas);
    let best = -1, bd = HIT;
    this.tf.opacity.forEach(([t, a], i) => {
      const d = Math.hypot(this.xOfT(t, p.w) - p.x, this.yOfA(a, p.h) - p.y);
      if (d <= bd) { bd = d; best = i; }
    });
    return best;
  }

  hitColor(e) {
    const p = this.local(e, this.els.colorbar);
    let best = -1, bd = HIT;
    this.tf.colors.forEach(([t], i) => {
      const d = Math.abs(this.xOfT(t, p.w) - p.x);
      if (d <= bd) { bd = d; best = i; }
    });
    return best;
  }

  // The histogram bin of a data value: its count, or null.
  countAt(v) {
    const h = this.hist;
    if (!h?.counts?.length || !(h.max > h.min) || v < h.min || v > h.max) return null;
    const n = h.counts.length;
    return h.counts[Math.min(n - 1, Math.floor((v - h.min) / (h.max - h.min) * n))];
  }

  // What is under the pointer: value, the curve's opacity there, voxels.
  hover(e) {
    const p = this.local(e, this.els.canvas);
    const v = this.valueOfX(p.x, p.w);
    const a = opacityAt(this.tf, this.tOfValue(v));
    const n = this.countAt(v);
    this.els.readout.value = `value ${fmt(v)} · opacity ${a.toFixed(2)}${n === null ? '' : ` · ${n.toLocaleString('en')} voxels`}`;
  }

  // ---- pointer -----------------------------------------------------------

  plotDown(e) {
    if (e.button !== 0) return;
    const c = this.els.canvas;
    c.focus({ preventScroll: true });
    const p = this.local(e, c);
    const [lo, hi] = this.effectiveWindow;
    const capture = () => c.setPointerCapture(e.pointerId);
    if (e.shiftKey) {
      this.drag = { kind: 'level', x: p.x, y: p.y, lo, hi, canvas: c };
      capture();
      return;
    }
    if (p.y < BAND + 2) {
      const xl = this.xOfValue(lo, p.w), xh = this.xOfValue(hi, p.w);
      const edge = Math.abs(p.x - xl) < 6 ? 'lo' : Math.abs(p.x - xh) < 6 ? 'hi' : (p.x > xl && p.x < xh ? 'move' : null);
      if (edge) {
        this.drag = { kind: 'window', edge, x: p.x, lo, hi, canvas: c };
        capture();
        return;
      }
    }
    let i = this.hitOpacity(e);
    if (i < 0) i = this.insertOpacity(this.tOfX(p.x, p.w), this.aOfY(p.y, p.h));
    this.select('opacity', i);
    this.drag = { kind: 'opacity', index: i, canvas: c, moved: false };
    capture();
    this.emit(false);
  }

  barDown(e) {
    if (e.button !== 0) return;
    const bar = this.els.colorbar;
    bar.focus({ preventScroll: true });
    const p = this.local(e, bar);
    let i = this.hitColor(e);
    if (i < 0) {
      const t = this.tOfX(p.x, p.w);
      i = this.insertColor(t, colorAt(this.tf, t));
      this.emit(true);
    }
    this.select('color', i);
    this.drag = { kind: 'color', index: i, canvas: bar };
    bar.setPointerCapture(e.pointerId);
  }

  move(e) {
    const d = this.drag;
    if (!d) return;
    const p = this.local(e, d.canvas);
    if (d.kind === 'opacity') {
      d.index = this.moveOpacity(d.index, this.tOfX(p.x, p.w), this.aOfY(p.y, p.h));
      d.moved = true;
      this.emit(false);
    } else if (d.kind === 'color') {
      if (this.moveColor(d.index, this.tOfX(p.x, p.w))) { d.moved = true; this.emit(false); }
    } else if (d.kind === 'window') {
      const dv = this.valueOfX(p.x, p.w) - this.valueOfX(d.x, p.w);
      let { lo, hi } = d;
      const min = (this.range[1] - this.range[0]) * 1e-3 || 1e-6;
      if (d.edge === 'lo') lo = Math.min(lo + dv, hi - min);
      else if (d.edge === 'hi') hi = Math.max(hi + dv, lo + min);
      else { lo += dv; hi += dv; }
      this.windowTo([lo, hi], false);
      d.moved = true;
    } else if (d.kind === 'level') {
      // Horizontal: level (the centre); vertical: width (up narrows).
      const dv = this.valueOfX(p.x, p.w) - this.valueOfX(d.x, p.w);
      const width = Math.max((d.hi - d.lo) * Math.exp((p.y - d.y) * 0.01), (this.range[1] - this.range[0]) * 1e-3 || 1e-6);
      const centre = (d.lo + d.hi) / 2 + dv;
      this.windowTo([centre - width / 2, centre + width / 2], false);
      d.moved = true;
    }
  }

  up(e) {
    const d = this.drag;
    if (!d) return;
    this.drag = null;
    try { d.canvas.releasePointerCapture(e.pointerId); } catch { /* not captured */ }
    if (d.kind === 'window' || d.kind === 'level') {
      if (d.moved) this.windowTo(this.effectiveWindow.slice(), true);
    } else {
      this.emit(true);
    }
  }

  plotDouble(e) {
    const i = this.hitOpacity(e);
    if (i >= 0) this.deletePoint('opacity', i);
  }

  barDouble(e) {
    const i = this.hitColor(e);
    if (i < 0) return;
    this.select('color', i);
    const input = this.els.ptColor;
    if (input.showPicker) { try { input.showPicker(); return; } catch { /* needs activation */ } }
    input.click();
  }

  // ---- the window ----------------------------------------------------------

  windowTo(w, final) {
    this.window = w ? [w[0], w[1]] : null;
    if (final) this.commit(); else this.draw();
    this.showWindowFields();
    this.cb.onWindow?.(this.window ? this.window.slice() : null, final);
  }

  // The window from a person (the fields, Auto, the Options panel).
  userWindow(w) {
    this.message('');
    this.windowTo(w, true);
  }

  typeWindow() {
    const { winLo, winHi } = this.els;
    const lo = this.parseNumber(winLo, 'window from');
    const hi = lo === null ? null : this.parseNumber(winHi, 'window to');
    if (lo === null || hi === null) { this.showWindowFields(); return; }
    if (!(lo < hi)) {
      this.reject(lo === hi ? winHi : winLo, `window: from (${fmt(lo, 6)}) must be below to (${fmt(hi, 6)})`);
      this.showWindowFields();
      return;
    }
    this.userWindow([lo, hi]);
  }

  showWindowFields() {
    const [lo, hi] = this.effectiveWindow;
    const { winLo, winHi } = this.els;
    for (const [f, v] of [[winLo, lo], [winHi, hi]]) {
      if (document.activeElement === f && f.getAttribute('aria-invalid') === 'true') continue;
      f.value = fmt(v, 6);
    }
  }

  // ---- typed values: accepted, or refused with a message ---------------------

  message(text) {
    this.els.message.textContent = text;
    if (!text) for (const f of this.els.panel.querySelectorAll('[aria-invalid="true"]')) f.removeAttribute('aria-invalid');
  }

  // Refuses what was typed in field: the message says why, the field is
  // marked invalid, the state is unchanged.
  reject(field, text) {
    this.message('');
    field.setAttribute('aria-invalid', 'true');
    this.els.message.textContent = text;
    return null;
  }

  parseNumber(field, what) {
    const s = field.value.trim();
    const v = Number(s);
    if (!s || !Number.isFinite(v)) return this.reject(field, `${what}: "${field.value}" is not a number`);
    return v;
  }

  // A data value typed for a point: inside the window, or refused.
  parseValue(field, what) {
    const v = this.parseNumber(field, what);
    if (v === null) return null;
    const [lo, hi] = this.effectiveWindow;
    if (v < lo || v > hi) {
      return this.reject(field, `${what}: ${fmt(v, 6)} is outside the window ${fmt(lo, 6)} … ${fmt(hi, 6)}; widen the window first`);
    }
    return v;
  }

  parseOpacity(field) {
    const a = this.parseNumber(field, 'opacity');
    if (a === null) return null;
    if (a < 0 || a > 1) return this.reject(field, `opacity: ${fmt(a, 6)} is out of range: an opacity is between 0 and 1`);
    return a;
  }

  // A row of the table changed: point i gets (value, opacity, colour).
  typePoint(i, field) {
    const row = this.els.points.rows[i];
    if (!row) return;
    const [vf, af] = [row.querySelector('.pt-value'), row.querySelector('.pt-opacity')];
    let v = this.valueOfT(this.tf.opacity[i][0]), a = this.tf.opacity[i][1];
    if (field === vf) { v = this.parseValue(vf, `point ${i + 1} value`); if (v === null) { this.updateTable(true); return; } }
    if (field === af) { a = this.parseOpacity(af); if (a === null) { this.updateTable(true); return; } }
    this.message('');
    const j = this.placeOpacity(i, this.tOfValue(v), a);
    this.select('opacity', j);
    this.emit(true);
    // A new value can move the point past others: the focus goes with it.
    if (j !== i) this.els.points.rows[j]?.querySelector(`.${field.classList[0]}`)?.focus();
  }

  typePointColor(i, input, final) {
    const rgb = parseHex(input.value);
    if (!rgb) return;
    this.setColorAt(this.tf.opacity[i][0], rgb);
    this.emit(final);
  }

  typeStop() {
    const s = this.sel;
    if (!s || s.kind !== 'color') return;
    const v = this.parseValue(this.els.stopValue, 'colour stop');
    if (v === null) { this.updateFields(); return; }
    this.message('');
    const pts = this.tf.colors, t = this.tOfValue(v);
    const lo = pts[s.index - 1]?.[0] ?? 0, hi = pts[s.index + 1]?.[0] ?? 1;
    if (t < lo || t > hi) {
      this.reject(this.els.stopValue, `colour stop: ${fmt(v, 6)} would pass its neighbours (${fmt(this.valueOfT(lo), 6)} … ${fmt(this.valueOfT(hi), 6)}); add a new stop instead`);
      this.updateFields();
      return;
    }
    this.moveColor(s.index, t);
    this.emit(true);
  }

  editStopColor(final) {
    const s = this.sel;
    const rgb = parseHex(this.els.ptColor.value);
    if (!s || s.kind !== 'color' || !rgb) return;
    this.tf.colors[s.index].splice(1, 3, ...rgb);
    this.tf.name = 'custom';
    this.emit(final);
  }

  // ---- editing -----------------------------------------------------------

  insertOpacity(t, a) {
    const pts = this.tf.opacity;
    let i = pts.findIndex((p) => p[0] > t);
    if (i < 0) i = pts.length;
    pts.splice(i, 0, [t, a]);
    this.tf.name = 'custom';
    return i;
  }

  insertColor(t, rgb) {
    const pts = this.tf.colors;
    let i = pts.findIndex((p) => p[0] > t);
    if (i <= 0) i = i === 0 ? 1 : pts.length - 1; // the ends stay at t = 0 and 1
    pts.splice(i, 0, [t, ...rgb]);
    this.tf.name = 'custom';
    return i;
  }

  // The colour at t becomes rgb: the stop there, or a new one.
  setColorAt(t, rgb) {
    const pts = this.tf.colors;
    let i = pts.findIndex((p) => Math.abs(p[0] - t) < 1e-9);
    if (i < 0) i = this.insertColor(t, rgb);
    pts[i].splice(1, 3, ...rgb);
    this.tf.name = 'custom';
  }

  // Dragging: a point stays between its neighbours.
  moveOpacity(i, t, a) {
    const pts = this.tf.opacity;
    const lo = i > 0 ? pts[i - 1][0] : 0, hi = i < pts.length - 1 ? pts[i + 1][0] : 1;
    pts[i] = [Math.max(lo, Math.min(hi, t)), Math.max(0, Math.min(1, a))];
    this.tf.name = 'custom';
    this.select('opacity', i);
    return i;
  }

  // Typing: a point goes where its value says; returns its new index.
  placeOpacity(i, t, a) {
    const pts = this.tf.opacity;
    const p = [t, a];
    pts.splice(i, 1);
    let j = pts.findIndex((q) => q[0] > t);
    if (j < 0) j = pts.length;
    pts.splice(j, 0, p);
    this.tf.name = 'custom';
    return j;
  }

  addPoint() {
    const pts = this.tf.opacity;
    let t = 0.5;
    if (pts.length) {
      // Halfway along the widest gap (the ends count as gaps too).
      const xs = [0, ...pts.map((p) => p[0]), 1];
      let best = 0;
      for (let k = 0; k + 1 < xs.length; k++) if (xs[k + 1] - xs[k] > xs[best + 1] - xs[best]) best = k;
      t = (xs[best] + xs[best + 1]) / 2;
    }
    const i = this.insertOpacity(t, opacityAt(this.tf, t));
    this.select('opacity', i);
    this.emit(true);
    this.els.points.rows[i]?.querySelector('.pt-value')?.focus();
  }

  // Colour stops keep t = 0 and t = 1 at the ends: the server maps the
  // colour points' range onto the window.
  moveColor(i, t) {
    const pts = this.tf.colors;
    if (i === 0 || i === pts.length - 1) return false;
    pts[i][0] = Math.max(pts[i - 1][0], Math.min(pts[i + 1][0], t));
    this.tf.name = 'custom';
    this.select('color', i);
    return true;
  }

  deletePoint(kind, i) {
    if (kind === 'opacity') {
      if (this.tf.opacity.length <= 1) { this.message('the curve keeps at least one point'); return; }
      this.tf.opacity.splice(i, 1);
    } else {
      const pts = this.tf.colors;
      if (i === 0 || i === pts.length - 1 || pts.length <= 2) return;
      pts.splice(i, 1);
    }
    this.tf.name = 'custom';
    this.sel = null;
    this.emit(true);
  }

  select(kind, index) {
    this.sel = index === null || index < 0 ? null : { kind, index };
    this.refresh();
  }

  // The colour-stop row (the opacity points are the table's).
  updateFields() {
    const { stop, stopValue, ptColor, ptDelete } = this.els;
    const s = this.sel;
    stop.hidden = !(s && s.kind === 'color');
    if (stop.hidden) return;
    const [t, r, g, b] = this.tf.colors[s.index];
    if (stopValue.getAttribute('aria-invalid') !== 'true') stopValue.value = fmt(this.valueOfT(t), 6);
    ptColor.value = hex([r, g, b]);
    const end = s.index === 0 || s.index === this.tf.colors.length - 1;
    stopValue.disabled = end;
    ptDelete.disabled = end;
  }

  // The table of opacity points, in data units.  Rows are rebuilt when
  // their number changes; otherwise their fields are updated in place
  // (not the one being typed in, unless `all`).
  updateTable(all = false) {
    const body = this.els.points;
    const pts = this.tf.opacity;
    if (body.rows.length !== pts.length) {
      const focus = body.contains(document.activeElement) ? document.activeElement.className : null;
      body.replaceChildren(...pts.map((_, i) => this.row(i)));
      if (focus && this.sel?.kind === 'opacity') body.rows[this.sel.index]?.querySelector(`.${focus.split(' ')[0]}`)?.focus();
    }
    pts.forEach(([t, a], i) => {
      const row = body.rows[i];
      const [vf, af, cf] = [row.querySelector('.pt-value'), row.querySelector('.pt-opacity'), row.querySelector('.pt-color')];
      const keep = (f) => !all && document.activeElement === f;
      if (!keep(vf)) vf.value = fmt(this.valueOfT(t), 6);
      if (!keep(af)) af.value = fmt(a, 4);
      cf.value = hex(colorAt(this.tf, t));
      row.classList.toggle('selected', this.sel?.kind === 'opacity' && this.sel.index === i);
    });
  }

  row(i) {
    const n = i + 1;
    const vf = el('input', { type: 'number', step: 'any', class: 'pt-value', 'aria-label': `point ${n} value` });
    const af = el('input', { type: 'number', step: '0.01', min: '0', max: '1', class: 'pt-opacity', 'aria-label': `point ${n} opacity` });
    const cf = el('input', { type: 'color', class: 'pt-color', 'aria-label': `point ${n} colour`, title: 'the colour at this value (sets a colour stop there)' });
    const del = el('button', { type: 'button', class: 'pt-delete', 'aria-label': `remove point ${n}`, title: 'Remove this point' }, '✕');
    vf.addEventListener('change', () => this.typePoint(i, vf));
    af.addEventListener('change', () => this.typePoint(i, af));
    cf.addEventListener('input', () => this.typePointColor(i, cf, false));
    cf.addEventListener('change', () => this.typePointColor(i, cf, true));
    del.addEventListener('click', () => this.deletePoint('opacity', i));
    for (const f of [vf, af]) f.addEventListener('focus', () => { if (this.sel?.kind !== 'opacity' || this.sel.index !== i) { this.sel = { kind: 'opacity', index: i }; this.draw(); this.updateTable(); } });
    return el('tr', {}, el('td', {}, vf), el('td', {}, af), el('td', {}, cf), el('td', {}, del));
  }

  key(e, kind) {
    const pts = kind === 'opacity' ? this.tf.opacity : this.tf.colors;
    let s = this.sel && this.sel.kind === kind ? this.sel.index : -1;
    const step = e.shiftKey ? 0.1 : 0.01;
    const k = e.key;
    if (e.ctrlKey || e.metaKey) return; // undo and redo: the page's
    if (k === '[' || k === ']') {
      s = s < 0 ? 0 : (s + (k === ']' ? 1 : pts.length - 1)) % pts.length;
      this.select(kind, s);
    } else if (k === 'Insert' || k === 'n' || k === 'a') {
      const i = s >= 0 ? s : 0;
      const t = i < pts.length - 1 ? (pts[i][0] + pts[i + 1][0]) / 2 : Math.max(0, pts[i][0] - 0.05);
      const idx = kind === 'opacity' ? this.insertOpacity(t, opacityAt(this.tf, t)) : this.insertColor(t, colorAt(this.tf, t));
      this.select(kind, idx);
      this.emit(true);
    } else if (s < 0) {
      if (k.startsWith('Arrow')) { this.select(kind, 0); e.preventDefault(); }
      return;
    } else if (k === 'Delete' || k === 'Backspace') {
      this.deletePoint(kind, s);
    } else if (k === 'ArrowLeft' || k === 'ArrowRight') {
      const dt = k === 'ArrowLeft' ? -step : step;
      if (kind === 'opacity') this.moveOpacity(s, pts[s][0] + dt, pts[s][1]);
      else this.moveColor(s, pts[s][0] + dt);
      this.emit(true);
    } else if ((k === 'ArrowUp' || k === 'ArrowDown') && kind === 'opacity') {
      this.moveOpacity(s, pts[s][0], pts[s][1] + (k === 'ArrowUp' ? step : -step));
      this.emit(true);
    } else if (k === 'Enter' && kind === 'color') {
      this.els.ptColor.click();
    } else {
      return;
    }
    e.preventDefault();
    e.stopPropagation();
  }

  emit(final) {
    if (final) this.commit(); else this.refresh();
    this.cb.onChange?.(this.tf, final);
  }

  // Everything that shows the state: plot, bar, fields, table, warning,
  // the undo buttons.
  refresh() {
    this.draw();
    this.updateFields();
    this.updateTable();
    this.showWindowFields();
    this.els.undo.disabled = !this.canUndo;
    this.els.redo.disabled = !this.canRedo;
    this.warn();
  }

  // ---- the opaque-volume warning -------------------------------------------

  // The share of the voxels outside the first histogram bin that the curve
  // makes (nearly) opaque, or null without a histogram.
  opaqueShare() {
    const h = this.hist;
    if (!h?.counts?.length || !(h.max > h.min)) return null;
    const n = h.counts.length, bw = (h.max - h.min) / n;
    let total = 0, opaque = 0;
    for (let b = 1; b < n; b++) {
      const c = h.counts[b];
      if (!c) continue;
      total += c;
      if (opacityAt(this.tf, this.tOfValue(h.min + (b + 0.5) * bw)) >= OPAQUE) opaque += c;
    }
    return total ? opaque / total : null;
  }

  warn() {
    const share = this.opaqueShare();
    const w = this.els.warning;
    const on = share !== null && share > OPAQUE_SHARE;
    w.hidden = !on;
    w.textContent = on
      ? `⚠ ${Math.round(100 * share)} % of the volume (the voxels above its lowest values) gets opacity ≥ ${OPAQUE}: ` +
        'in emission–absorption the picture is a solid block. Lower the curve or narrow the window.'
      : '';
  }

  // The server's form: t in [0, 1].
  serverJSON() {
    return JSON.stringify(toParaView(this.tf, { name: this.tf.name }));
  }

  // A file for ParaView: x in data units over the window.
  exportJSON() {
    const [lo, hi] = this.effectiveWindow;
    return JSON.stringify(toParaView(this.tf, { x0: lo, x1: hi, name: this.tf.name }), null, 2);
  }

  // A file read: an edit (undoable), sent at once.
  importJSON(text) {
    const json = JSON.parse(text);
    const { tf, names } = fromParaView(json);
    this.replaceTF(tf);
    return { tf: this.tf, names };
  }

  // ---- drawing -----------------------------------------------------------

  draw() {
    this.drawPlot();
    this.drawBar();
  }

  drawPlot() {
    const { ctx, width: w, height: h } = fitCanvas(this.els.canvas);
    ctx.clearRect(0, 0, w, h);
    const [lo, hi] = this.effectiveWindow;
    const bottom = h - AXIS;
    // Window band and the window's shade.
    const xl = this.xOfValue(lo, w), xh = this.xOfValue(hi, w);
    ctx.fillStyle = cssVar('--plot-window');
    ctx.fillRect(xl, 0, xh - xl, bottom);
    ctx.fillStyle = cssVar('--plot-curve');
    ctx.globalAlpha = 0.35;
    ctx.fillRect(xl, 2, xh - xl, BAND - 4);
    ctx.globalAlpha = 1;
    ctx.fillRect(xl - 1.5, 0, 3, BAND);
    ctx.fillRect(xh - 1.5, 0, 3, BAND);

    // Histogram.
    const hist = this.hist;
    if (hist && hist.counts?.length) {
      const n = hist.counts.length;
      const sorted = hist.counts.slice().sort((a, b) => b - a);
      // Linear scale: a background bin far above the rest is clipped so
      // that the tissue's peaks stay visible.
      const top = this.log ? Math.log1p(sorted[0]) : (sorted[0] > 4 * (sorted[1] || 0) ? (sorted[1] || 1) * 1.2 : sorted[0] || 1);
      ctx.fillStyle = cssVar('--plot-hist');
      const bw = (hist.max - hist.min) / n;
      const y0 = bottom - 4, span = bottom - 8 - BAND;
      for (let b = 0; b < n; b++) {
        const c = hist.counts[b];
        if (!c) continue;
        const v = this.log ? Math.log1p(c) / top : Math.min(1, c / top);
        const x0 = this.xOfValue(hist.min + b * bw, w), x1 = this.xOfValue(hist.min + (b + 1) * bw, w);
        ctx.fillRect(x0, y0 - v * span, Math.max(1, x1 - x0), v * span);
      }
    }

    // The value axis: ticks at round data values.
    const [a, b] = this.axis();
    ctx.fillStyle = cssVar('--muted');
    ctx.strokeStyle = cssVar('--border');
    ctx.lineWidth = 1;
    ctx.font = '10px system-ui, sans-serif';
    ctx.textBaseline = 'top';
    ctx.beginPath();
    ctx.moveTo(PAD, bottom + 0.5);
    ctx.lineTo(w - PAD, bottom + 0.5);
    const ticks = niceTicks(a, b, Math.max(2, Math.floor(w / 45)));
    for (const v of ticks) {
      const x = Math.round(this.xOfValue(v, w)) + 0.5;
      ctx.moveTo(x, bottom);
      ctx.lineTo(x, bottom + 4);
      const label = fmt(v);
      const tw = ctx.measureText(label).width;
      ctx.fillText(label, Math.max(0, Math.min(w - tw, x - tw / 2)), bottom + 5);
    }
    ctx.stroke();
    this.ticks = ticks;

    // Opacity curve: flat beyond the window (t clamps), linear between.
    const pts = this.tf.opacity;
    ctx.strokeStyle = cssVar('--plot-curve');
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(PAD, this.yOfA(opacityAt(this.tf, 0), h));
    ctx.lineTo(xl, this.yOfA(opacityAt(this.tf, 0), h));
    for (const [t, op] of pts) ctx.lineTo(this.xOfT(t, w), this.yOfA(op, h));
    ctx.lineTo(xh, this.yOfA(opacityAt(this.tf, 1), h));
    ctx.lineTo(w - PAD, this.yOfA(opacityAt(this.tf, 1), h));
    ctx.stroke();
    pts.forEach(([t, op], i) => {
      const sel = this.sel?.kind === 'opacity' && this.sel.index === i;
      ctx.beginPath();
      ctx.arc(this.xOfT(t, w), this.yOfA(op, h), sel ? 6 : 4.5, 0, 2 * Math.PI);
      ctx.fillStyle = hex(colorAt(this.tf, t));
      ctx.fill();
      ctx.lineWidth = sel ? 2.5 : 1.5;
      ctx.strokeStyle = sel ? cssVar('--focus') : cssVar('--fg');
      ctx.stroke();
    });
    const s = this.sel?.kind === 'opacity' ? pts[this.sel.index] : null;
    const aria = `Opacity curve, ${pts.length} points; window ${fmt(lo)} to ${fmt(hi)}` +
      (s ? `; selected point ${this.sel.index + 1}: value ${fmt(this.valueOfT(s[0]))}, opacity ${fmt(s[1], 3)}` : '');
    this.els.canvas.setAttribute('aria-label', aria);
  }

  drawBar() {
    const { ctx, width: w, height: h } = fitCanvas(this.els.colorbar);
    ctx.clearRect(0, 0, w, h);
    const [lo, hi] = this.effectiveWindow;
    const bh = h - 8;
    for (let x = 0; x < Math.ceil(w); x++) {
      const v = this.valueOfX(x + 0.5, w);
      const t = hi > lo ? Math.max(0, Math.min(1, (v - lo) / (hi - lo))) : (v >= lo ? 1 : 0);
      ctx.fillStyle = hex(colorAt(this.tf, t));
      ctx.fillRect(x, 0, 1, bh);
    }
    this.tf.colors.forEach(([t, r, g, b], i) => {
      const x = this.xOfT(t, w);
      const sel = this.sel?.kind === 'color' && this.sel.index === i;
      ctx.beginPath();
      ctx.moveTo(x, bh - 7);
      ctx.lineTo(x - 5, h - 1);
      ctx.lineTo(x + 5, h - 1);
      ctx.closePath();
      ctx.fillStyle = hex([r, g, b]);
      ctx.fill();
      ctx.lineWidth = sel ? 2.5 : 1.2;
      ctx.strokeStyle = sel ? cssVar('--focus') : cssVar('--fg');
      ctx.stroke();
    });
    const s = this.sel?.kind === 'color' ? this.tf.colors[this.sel.index] : null;
    this.els.colorbar.setAttribute('aria-label', `Colour bar, ${this.tf.colors.length} colour stops` +
      (s ? `; selected stop ${this.sel.index + 1} at value ${fmt(this.valueOfT(s[0]))}, ${hex(s.slice(1))}` : ''));
  }
}
