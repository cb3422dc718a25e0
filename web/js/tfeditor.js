// The transfer-function editor: the volume's histogram (linear or log)
// under the editable opacity curve, a colour bar with colour stops, and
// the window lo..hi that maps t in [0, 1] onto data values.

import { clone, colorAt, opacityAt, hex, parseHex, fromPreset, fromParaView, toParaView } from './colormaps.js';
import { cssVar, fitCanvas, fmt } from './ui.js';

const PAD = 6;        // left and right margin of the plot, CSS pixels
const BAND = 14;      // height of the window band at the top
const HIT = 9;        // pick radius for points

export class TFEditor {
  // callbacks: onChange(tf, final), onWindow([lo, hi] | null, final)
  constructor(els, callbacks) {
    this.els = els;
    this.cb = callbacks;
    this.tf = fromPreset('grey');
    this.hist = null;
    this.range = [0, 1];        // data range (volume info or histogram)
    this.window = null;         // [lo, hi]; null: auto = the data range
    this.sel = null;            // {kind: 'opacity' | 'color', index}
    this.drag = null;
    this.log = els.log.checked;

    const c = els.canvas, bar = els.colorbar;
    c.addEventListener('pointerdown', (e) => this.plotDown(e));
    c.addEventListener('pointermove', (e) => this.move(e));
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
    els.ptX.addEventListener('change', () => this.editSelected({ t: Number(els.ptX.value) }));
    els.ptY.addEventListener('change', () => this.editSelected({ a: Number(els.ptY.value) }));
    els.ptColor.addEventListener('input', () => this.editSelected({ color: els.ptColor.value }, false));
    els.ptColor.addEventListener('change', () => this.editSelected({ color: els.ptColor.value }, true));
    els.ptDelete.addEventListener('click', () => this.sel && this.deletePoint(this.sel.kind, this.sel.index));
    new ResizeObserver(() => this.draw()).observe(c);
    this.draw();
  }

  // ---- state from outside ----------------------------------------------

  setTF(tf, { emit = false } = {}) {
    this.tf = clone(tf);
    this.sel = null;
    this.draw();
    if (emit) this.cb.onChange?.(this.tf, true);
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
    this.draw();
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

  xOfT(t, w) {
    const [lo, hi] = this.effectiveWindow;
    return this.xOfValue(lo + t * (hi - lo), w);
  }

  tOfX(x, w) {
    const [lo, hi] = this.effectiveWindow;
    if (!(hi > lo)) return 0;
    return Math.max(0, Math.min(1, (this.valueOfX(x, w) - lo) / (hi - lo)));
  }

  yOfA(a, h) { return h - 4 - a * (h - 4 - BAND - 4); }
  aOfY(y, h) { return Math.max(0, Math.min(1, (h - 4 - y) / (h - 4 - BAND - 4))); }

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
      this.moveOpacity(d.index, this.tOfX(p.x, p.w), this.aOfY(p.y, p.h));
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
      this.windowTo(lo, hi, false);
      d.moved = true;
    } else if (d.kind === 'level') {
      // Horizontal: level (the centre); vertical: width (up narrows).
      const dv = this.valueOfX(p.x, p.w) - this.valueOfX(d.x, p.w);
      const width = Math.max((d.hi - d.lo) * Math.exp((p.y - d.y) * 0.01), (this.range[1] - this.range[0]) * 1e-3 || 1e-6);
      const centre = (d.lo + d.hi) / 2 + dv;
      this.windowTo(centre - width / 2, centre + width / 2, false);
      d.moved = true;
    }
  }

  up(e) {
    const d = this.drag;
    if (!d) return;
    this.drag = null;
    try { d.canvas.releasePointerCapture(e.pointerId); } catch { /* not captured */ }
    if (d.kind === 'window' || d.kind === 'level') {
      if (d.moved) this.cb.onWindow?.(this.effectiveWindow.slice(), true);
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

  windowTo(lo, hi, final) {
    this.window = [lo, hi];
    this.draw();
    this.cb.onWindow?.([lo, hi], final);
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

  moveOpacity(i, t, a) {
    const pts = this.tf.opacity;
    const lo = i > 0 ? pts[i - 1][0] : 0, hi = i < pts.length - 1 ? pts[i + 1][0] : 1;
    pts[i] = [Math.max(lo, Math.min(hi, t)), Math.max(0, Math.min(1, a))];
    this.tf.name = 'custom';
    this.select('opacity', i);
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
      if (this.tf.opacity.length <= 1) return;
      this.tf.opacity.splice(i, 1);
    } else {
      const pts = this.tf.colors;
      if (i === 0 || i === pts.length - 1 || pts.length <= 2) return;
      pts.splice(i, 1);
    }
    this.tf.name = 'custom';
    this.sel = null;
    this.updateFields();
    this.draw();
    this.emit(true);
  }

  editSelected({ t, a, color }, final = true) {
    const s = this.sel;
    if (!s) return;
    if (s.kind === 'opacity') {
      const [t0, a0] = this.tf.opacity[s.index];
      this.moveOpacity(s.index, Number.isFinite(t) ? t : t0, Number.isFinite(a) ? a : a0);
    } else {
      if (Number.isFinite(t)) this.moveColor(s.index, t);
      const rgb = color && parseHex(color);
      if (rgb) { this.tf.colors[s.index].splice(1, 3, ...rgb); this.tf.name = 'custom'; }
      this.select('color', s.index);
    }
    this.emit(final);
  }

  select(kind, index) {
    this.sel = index === null || index < 0 ? null : { kind, index };
    this.updateFields();
    this.draw();
  }

  updateFields() {
    const { ptX, ptY, ptColor, ptDelete } = this.els;
    const s = this.sel;
    ptX.disabled = ptY.disabled = ptColor.disabled = ptDelete.disabled = !s;
    if (!s) { ptX.value = ptY.value = ''; return; }
    if (s.kind === 'opacity') {
      const [t, a] = this.tf.opacity[s.index];
      ptX.value = fmt(t, 3); ptY.value = fmt(a, 3);
      ptColor.disabled = true;
      ptColor.value = hex(colorAt(this.tf, t));
    } else {
      const [t, r, g, b] = this.tf.colors[s.index];
      ptX.value = fmt(t, 3); ptY.value = '';
      ptY.disabled = true;
      ptColor.value = hex([r, g, b]);
      const end = s.index === 0 || s.index === this.tf.colors.length - 1;
      ptX.disabled = end;
      ptDelete.disabled = end;
    }
  }

  key(e, kind) {
    const pts = kind === 'opacity' ? this.tf.opacity : this.tf.colors;
    let s = this.sel && this.sel.kind === kind ? this.sel.index : -1;
    const step = e.shiftKey ? 0.1 : 0.01;
    const k = e.key;
    if (k === '[' || k === ']') {
      s = s < 0 ? 0 : (s + (k === ']' ? 1 : pts.length - 1)) % pts.length;
      this.select(kind, s);
    } else if ((k === 'Insert' || k === 'n' || k === 'a') && !e.ctrlKey && !e.metaKey) {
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
    this.draw();
    this.cb.onChange?.(this.tf, final);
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

  importJSON(text) {
    const json = JSON.parse(text);
    const { tf, names } = fromParaView(json);
    this.setTF(tf);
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
    // Window band and the window's shade.
    const xl = this.xOfValue(lo, w), xh = this.xOfValue(hi, w);
    ctx.fillStyle = cssVar('--plot-window');
    ctx.fillRect(xl, 0, xh - xl, h);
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
      const y0 = h - 4, span = h - 4 - BAND - 4;
      for (let b = 0; b < n; b++) {
        const c = hist.counts[b];
        if (!c) continue;
        const v = this.log ? Math.log1p(c) / top : Math.min(1, c / top);
        const x0 = this.xOfValue(hist.min + b * bw, w), x1 = this.xOfValue(hist.min + (b + 1) * bw, w);
        ctx.fillRect(x0, y0 - v * span, Math.max(1, x1 - x0), v * span);
      }
    }

    // Opacity curve: flat beyond the window (t clamps), linear between.
    const pts = this.tf.opacity;
    ctx.strokeStyle = cssVar('--plot-curve');
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(PAD, this.yOfA(opacityAt(this.tf, 0), h));
    ctx.lineTo(xl, this.yOfA(opacityAt(this.tf, 0), h));
    for (const [t, a] of pts) ctx.lineTo(this.xOfT(t, w), this.yOfA(a, h));
    ctx.lineTo(xh, this.yOfA(opacityAt(this.tf, 1), h));
    ctx.lineTo(w - PAD, this.yOfA(opacityAt(this.tf, 1), h));
    ctx.stroke();
    pts.forEach(([t, a], i) => {
      const sel = this.sel?.kind === 'opacity' && this.sel.index === i;
      ctx.beginPath();
      ctx.arc(this.xOfT(t, w), this.yOfA(a, h), sel ? 6 : 4.5, 0, 2 * Math.PI);
      ctx.fillStyle = hex(colorAt(this.tf, t));
      ctx.fill();
      ctx.lineWidth = sel ? 2.5 : 1.5;
      ctx.strokeStyle = sel ? cssVar('--focus') : cssVar('--fg');
      ctx.stroke();
    });
    const aria = `Opacity curve, ${pts.length} points; window ${fmt(lo)} to ${fmt(hi)}` +
      (this.sel?.kind === 'opacity' ? `; selected point ${this.sel.index + 1}: t ${fmt(pts[this.sel.index][0], 3)}, opacity ${fmt(pts[this.sel.index][1], 3)}` : '');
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
    this.els.colorbar.setAttribute('aria-label', `Colour bar, ${this.tf.colors.length} colour stops` +
      (this.sel?.kind === 'color' ? `; selected stop ${this.sel.index + 1} at t ${fmt(this.tf.colors[this.sel.index][0], 3)}, ${hex(this.tf.colors[this.sel.index].slice(1))}` : ''));
  }
}
