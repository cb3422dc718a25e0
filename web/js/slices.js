// The linked slice views: axial, coronal and sagittal reformats from the
// server (docs/protocol.md, `slice`) in the radiological layout, one
// crosshair in patient millimetres shared by the three (a click in one
// moves the other two), one window for the three (drag: left–right the
// width, up–down the level), the wheel or the arrow keys step through a
// plane.  Each reply carries its geometry (the patient point of pixel
// (0, 0) and the steps of a column and a row), so the page keeps no copy
// of the layout: hello.planes only names the planes.

import { sliceEdges, showEdges } from './anatomy.js';
import { regionOutline } from './region.js';
import { el, fmt } from './ui.js';

const CLICK_PX = 4;   // a press that moves less is a click

const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];

export class SliceViews {
  // callbacks: send(msg) -> id or null; volumeOpen(); region() -> {g,
  // crop, planes} (the region to outline, region.js); label(value) ->
  // {name} or null
  constructor(container, callbacks) {
    this.container = container;
    this.cb = callbacks;
    this.panes = [];
    this.cross = [NaN, NaN, NaN];   // RAS mm (voxel space: index × spacing)
    this.window = null;             // [lo, hi]; null: the data range
    this.range = null;              // the volume's data range
    this.visible = false;
    this.volume = 0;                // bumps with each volume: stale replies go
    this.probeFlight = null;        // {id, volume} of the probe on its way
    this.probeWant = null;          // {pane, point, what}: the one to ask next
    this.labelLook = null;          // setLabelLook
    this.observer = new ResizeObserver(() => this.redrawAll());
  }

  // The planes of hello.planes ([{name, col, row}]): one pane each.
  build(planes) {
    this.container.replaceChildren();
    this.panes = [];
    for (const p of planes || []) {
      // The plane's normal: the patient axis its screen axes leave out.
      const normal = [0, 1, 2].find((a) => !p.col[a] && !p.row[a]);
      const title = p.name[0].toUpperCase() + p.name.slice(1);
      const canvas = el('canvas', {
        class: 'slice-canvas', tabindex: '0', role: 'img',
        'aria-label': `${title} slice. Click to move the crosshair there, drag to change the window (left–right: width, up–down: level), wheel or arrow keys to step through the slices.`,
      });
      const caption = el('output', { class: 'slice-caption', 'aria-live': 'off' });
      // the voxel under the pointer (or at the crosshair): value, label name
      const probe = el('output', { class: 'slice-probe', 'aria-live': 'polite' });
      const box = el('div', { class: 'slice-box' }, canvas,
        ...['top', 'bottom', 'left', 'right'].map((e) => el('span', { class: `orient orient-${e}`, dataset: { edge: e }, 'aria-hidden': 'true' })),
        el('span', { class: 'orient-sr sr' }), probe);
      const fig = el('figure', { class: 'slice-view', dataset: { plane: p.name } }, box, el('figcaption', {}, el('span', { class: 'slice-name' }, title), ' ', caption));
      this.container.append(fig);
      const pane = { plane: p.name, title, normal, canvas, ctx: canvas.getContext('2d'), box, caption, probe, header: null, bitmap: null, inflight: null, dirty: false, error: '', outline: null };
      this.bind(pane);
      this.observer.observe(box);
      this.panes.push(pane);
    }
  }

  pane(plane) { return this.panes.find((p) => p.plane === plane); }

  // A new volume: the crosshair and the window start again (the centre,
  // the data range).
  reset(range) {
    this.volume++;
    this.cross = [NaN, NaN, NaN];
    this.window = null;
    this.range = range || null;
    for (const p of this.panes) {
      p.header = null;
      p.bitmap?.close?.();
      p.bitmap = null;
      p.inflight = null;
      p.dirty = false;
      p.error = '';
      p.probe.value = '';
      showEdges(p.box, null);
      this.redraw(p);
    }
    this.probeWant = null;
    if (this.visible) this.requestAll();
  }

  show(on) {
    this.visible = on;
    this.container.hidden = !on;
    if (on) { this.redrawAll(); this.requestAll(); }
  }

  requestAll() { for (const p of this.panes) this.request(p); }

  // What colours the slices: null (their grey window) or, while the session
  // colours by label, a text that changes with its label parameters (the
  // slices are asked for again when it does).
  setLabelLook(look) {
    if (look === this.labelLook) return;
    this.labelLook = look;
    this.requestAll();
  }

  // At most one request in flight per pane: a change meanwhile asks again
  // when its reply comes, for the state then.
  request(p) {
    if (!this.visible || !this.cb.volumeOpen?.()) return;
    if (p.inflight !== null) { p.dirty = true; return; }
    const pos = this.cross[p.normal];
    const msg = { type: 'slice', plane: p.plane, position: Number.isFinite(pos) ? pos : null, window: this.window ? this.window.slice() : null };
    // a label map shown by label: the session's label colours
    if (this.labelLook) msg.classify = 'labels';
    const id = this.cb.send(msg);
    if (id === null || id === undefined) return;
    p.inflight = { id, volume: this.volume };
    p.dirty = false;
  }

  owns(id) { return this.panes.some((p) => p.inflight?.id === id); }

  // A slice reply (a binary SCF1 message with header type "slice").
  async onSlice(header, image) {
    const p = this.panes.find((x) => x.inflight?.id === header.id);
    if (!p) return;
    const stale = p.inflight.volume !== this.volume;
    let bitmap = null;
    if (!stale) {
      try {
        bitmap = await createImageBitmap(new Blob([image], { type: 'image/png' }), { colorSpaceConversion: 'none', premultiplyAlpha: 'none' });
      } catch { p.error = 'the slice could not be decoded'; }
    }
    p.inflight = null;
    if (bitmap) {
      p.bitmap?.close?.();
      p.bitmap = bitmap;
      p.header = header;
      p.png = image; // the server's PNG as it came (for tests and a save)
      p.error = '';
      if (!Number.isFinite(this.cross[p.normal])) this.cross[p.normal] = header.position;
      if (!this.window && Array.isArray(header.window)) this.window = header.window.slice();
      showEdges(p.box, sliceEdges(header.col, header.row, header.space), `the ${p.plane} slice`);
      this.redrawAll();
      this.replies = (this.replies || 0) + 1;
    }
    if (p.dirty || stale) this.request(p);
  }

  // An error answering a pane's request: said under the pane.
  onError(msg) {
    if (this.probeFlight && msg.id === this.probeFlight.id) {
      const p = this.probeFlight.pane;
      this.probeFlight = null;
      p.probe.value = msg.message || msg.code;
      this.sendProbe();
      return true;
    }
    const p = this.panes.find((x) => x.inflight?.id === msg.id);
    if (!p) return false;
    p.inflight = null;
    p.error = msg.message || msg.code;
    this.caption(p);
    if (p.dirty) this.request(p);
    return true;
  }

  caption(p) {
    const h = p.header;
    const axis = h && h.space === 'voxel' ? 'ijk'[p.normal] : 'xyz'[p.normal];
    const pos = this.cross[p.normal];
    let text = h ? `${axis} = ${fmt(pos, 5)} mm` : '';
    if (this.labelLook) text += ' · label colours';
    else if (this.window) text += ` · W ${fmt(this.window[1] - this.window[0], 4)} L ${fmt((this.window[0] + this.window[1]) / 2, 4)}`;
    if (p.error) text = p.error;
    p.caption.value = text;
    p.caption.classList.toggle('error-text', !!p.error);
  }

  redrawAll() { for (const p of this.panes) this.redraw(p); }

  // The image fitted into the pane (aspect kept, square pixels of
  // pixel_mm), and the crosshair.
  layout(p) {
    const c = p.canvas, h = p.header;
    if (!h) return null;
    const s = Math.min(c.width / h.width, c.height / h.height);
    return { s, ox: (c.width - h.width * s) / 2, oy: (c.height - h.height * s) / 2 };
  }

  redraw(p) {
    const r = p.box.getBoundingClientRect();
    const dpr = Math.min(window.devicePixelRatio || 1, 2);
    const w = Math.max(1, Math.round(r.width * dpr)), ht = Math.max(1, Math.round(r.height * dpr));
    if (p.canvas.width !== w || p.canvas.height !== ht) { p.canvas.width = w; p.canvas.height = ht; }
    const { ctx, canvas } = p;
    ctx.fillStyle = '#000';
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    const L = this.layout(p);
    if (p.bitmap && L) {
      ctx.imageSmoothingEnabled = false;
      ctx.drawImage(p.bitmap, L.ox, L.oy, p.header.width * L.s, p.header.height * L.s);
      const q = this.toImage(p, this.cross);
      if (q) {
        ctx.strokeStyle = '#35d46b';
        ctx.lineWidth = Math.max(1, dpr);
        ctx.setLineDash([6 * dpr, 4 * dpr]);
        const x = L.ox + (q[0] + 0.5) * L.s, y = L.oy + (q[1] + 0.5) * L.s;
        ctx.beginPath();
        ctx.moveTo(x, L.oy); ctx.lineTo(x, L.oy + p.header.height * L.s);
        ctx.moveTo(L.ox, y); ctx.lineTo(L.ox + p.header.width * L.s, y);
        ctx.stroke();
        ctx.setLineDash([]);
      }
      // the region kept (crop box and clip planes) where it meets this plane
      const r = this.cb.region?.();
      p.outline = r ? regionOutline(p.header, r.g, r.crop, r.planes) : null;
      if (p.outline) {
        ctx.strokeStyle = '#ffd54a';
        ctx.lineWidth = Math.max(1, dpr) * 1.5;
        ctx.beginPath();
        p.outline.forEach(([u, v], i) => {
          const x = L.ox + (u + 0.5) * L.s, y = L.oy + (v + 0.5) * L.s;
          if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y);
        });
        ctx.closePath();
        ctx.stroke();
      }
    }
    this.caption(p);
  }

  // ---- the voxel under the pointer (docs/protocol.md, `probe`) -------------
  // The centre of the pixel under a pointer event (the point a nearest
  // slice samples there), or null outside the image.
  pixelPoint(p, e) {
    const L = this.layout(p), h = p.header;
    if (!L) return null;
    const r = p.canvas.getBoundingClientRect();
    const k = p.canvas.width / (r.width || 1);
    const u = Math.round(((e.clientX - r.left) * k - L.ox) / L.s - 0.5), v = Math.round(((e.clientY - r.top) * k - L.oy) / L.s - 0.5);
    if (u < 0 || v < 0 || u >= h.width || v >= h.height) return null;
    return [0, 1, 2].map((a) => h.origin[a] + u * h.col[a] + v * h.row[a]);
  }

  // Asks what lies at point q of pane p (what: 'pointer' or 'crosshair'):
  // one probe on its way at a time, the latest point next.
  probeAt(p, q, what) {
    if (!q || !this.cb.volumeOpen?.()) { p.probe.value = ''; return; }
    this.probeWant = { pane: p, point: q, what };
    if (!this.probeFlight) this.sendProbe();
  }

  sendProbe() {
    const w = this.probeWant;
    this.probeWant = null;
    if (!w) return;
    const id = this.cb.send({ type: 'probe', point: w.point });
    if (id === null || id === undefined) return;
    this.probeFlight = { id, volume: this.volume, ...w };
  }

  // A probe reply: the value and label name in its pane.
  onProbe(msg) {
    const f = this.probeFlight;
    if (!f || msg.id !== f.id) return;
    this.probeFlight = null;
    if (f.volume === this.volume && (f.what !== 'pointer' || f.pane.hovered)) {
      f.pane.probe.value = this.probeText(msg, f.what);
      f.pane.probe.dataset.value = msg.inside ? String(msg.value) : '';
      this.probes = (this.probes || 0) + 1;
    }
    this.sendProbe();
  }

  probeText(msg, what) {
    if (!msg.inside) return `${what === 'crosshair' ? 'crosshair' : 'pointer'} outside the volume`;
    const l = this.cb.label?.(msg.value);
    const at = `(${msg.index.join(', ')})`;
    return l ? `${l.name} · label ${msg.value} ${at}` : `value ${fmt(msg.value, 6)} ${at}`;
  }

  // Image coordinates (column, row; pixel centres at integers) of patient
  // point c, from the reply's geometry.
  toImage(p, c) {
    const h = p.header;
    if (!h || c.some((x, a) => !Number.isFinite(x) && a !== p.normal)) return null;
    const d = [0, 1, 2].map((a) => (a === p.normal ? 0 : c[a] - h.origin[a]));
    return [dot(d, h.col) / dot(h.col, h.col), dot(d, h.row) / dot(h.row, h.row)];
  }

  // The patient point under a pointer event (null outside the image).
  toPatient(p, e) {
    const L = this.layout(p), h = p.header;
    if (!L) return null;
    const r = p.canvas.getBoundingClientRect();
    const k = p.canvas.width / (r.width || 1);
    const u = ((e.clientX - r.left) * k - L.ox) / L.s - 0.5, v = ((e.clientY - r.top) * k - L.oy) / L.s - 0.5;
    if (u < -0.5 || v < -0.5 || u > h.width - 0.5 || v > h.height - 0.5) return null;
    return [0, 1, 2].map((a) => h.origin[a] + u * h.col[a] + v * h.row[a]);
  }

  // The crosshair to point q (this pane's plane keeps its position): the
  // other planes follow.
  moveCross(p, q) {
    for (let a = 0; a < 3; a++) if (a !== p.normal) this.cross[a] = q[a];
    this.redrawAll();
    for (const o of this.panes) if (o !== p) this.request(o);
  }

  // The crosshair's point as pane p shows it (its plane at its position).
  crossPoint(p) {
    const h = p.header;
    if (!h) return null;
    const c = this.cross.map((x, a) => (Number.isFinite(x) ? x : a === p.normal ? h.position : NaN));
    return c.every(Number.isFinite) ? c : null;
  }

  // One step (pixel_mm) along a pane's normal, within the volume.
  step(p, n) {
    const h = p.header;
    if (!h) return;
    const [lo, hi] = h.range;
    const cur = Number.isFinite(this.cross[p.normal]) ? this.cross[p.normal] : h.position;
    this.cross[p.normal] = Math.min(hi, Math.max(lo, cur + n * h.pixel_mm));
    this.redrawAll();
    this.request(p);
    this.probeAt(p, this.crossPoint(p), 'crosshair');
  }

  setWindow(w) {
    this.window = w.slice();
    this.redrawAll();
    this.requestAll();
  }

  bind(p) {
    const c = p.canvas;
    let press = null;
    c.addEventListener('pointerdown', (e) => {
      if (e.button !== 0 && e.pointerType === 'mouse') return;
      c.focus({ preventScroll: true });
      c.setPointerCapture(e.pointerId);
      const w = this.window || (this.range ? [this.range.min, this.range.max] : null);
      press = { x: e.clientX, y: e.clientY, moved: false, w0: w, cross: e.shiftKey };
    });
    c.addEventListener('pointermove', (e) => {
      if (!press) { p.hovered = true; this.probeAt(p, this.pixelPoint(p, e), 'pointer'); return; }
      const dx = e.clientX - press.x, dy = e.clientY - press.y;
      if (!press.moved && Math.hypot(dx, dy) < CLICK_PX) return;
      press.moved = true;
      if (press.cross) {   // shift-drag: the crosshair follows the pointer
        const q = this.toPatient(p, e);
        if (q) this.moveCross(p, q);
        return;
      }
      if (!press.w0) return;
      // the window: the data range's width per pane width (right: wider),
      // per pane height for the level (up: brighter, a lower level)
      const r = c.getBoundingClientRect();
      const span = this.range ? this.range.max - this.range.min : press.w0[1] - press.w0[0];
      const width = Math.max(span * 1e-3, (press.w0[1] - press.w0[0]) + (dx / (r.width || 1)) * span);
      const level = (press.w0[0] + press.w0[1]) / 2 + (dy / (r.height || 1)) * span;
      this.setWindow([level - width / 2, level + width / 2]);
    });
    const end = (e) => {
      if (!press) return;
      const was = press;
      press = null;
      if (!was.moved && e.type === 'pointerup') {
        const q = this.toPatient(p, e);
        if (q) this.moveCross(p, q);
      }
    };
    c.addEventListener('pointerup', end);
    c.addEventListener('pointercancel', end);
    c.addEventListener('pointerleave', () => {
      p.hovered = false;
      if (this.probeWant?.pane === p) this.probeWant = null;
      p.probe.value = '';
    });
    c.addEventListener('wheel', (e) => {
      e.preventDefault();
      this.step(p, e.deltaY < 0 ? 1 : -1);
    }, { passive: false });
    c.addEventListener('keydown', (e) => {
      const n = { ArrowUp: 1, ArrowRight: 1, PageUp: 10, ArrowDown: -1, ArrowLeft: -1, PageDown: -10 }[e.key];
      if (!n || e.ctrlKey || e.metaKey || e.altKey) return;
      e.preventDefault();
      e.stopPropagation();   // not the 3-D view's rotation
      this.step(p, e.shiftKey ? 10 * n : n);
    });
  }
}
