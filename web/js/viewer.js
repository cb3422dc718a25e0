// The image display: a canvas at the panel's size in device pixels, the
// frames drawn 1:1, and the camera controls (trackball drag, wheel and
// pinch zoom, shift-drag or two-finger pan, double-click reset).

import { fromView, toView, trackball, mul, orthonormalize } from './rotation.js';

// The frames asked for: at most 2 device pixels per CSS pixel (a phone's 3×
// costs 2.25 times the pixels of 2× and looks the same at that size) and
// at most 4 megapixels in all.
export const MAX_DENSITY = 2;
export const MAX_PIXELS = 4 << 20;

export class Viewer {
  // callbacks: onResize(w, h), onView(view, final), onZoom(factor, final),
  // onPan(dx, dy, final) in device pixels, onReset(), onGestureEnd() (a drag
  // or a wheel zoom has ended: its final values were sent just before)
  constructor(container, canvas, callbacks) {
    this.container = container;
    this.canvas = canvas;
    this.cb = callbacks;
    this.ctx = canvas.getContext('2d', { alpha: false });
    this.view = [0, 0, 0];
    this.zoom = 1;            // relative to the fit zoom
    this.maxSize = 4096;
    this.size = [0, 0];
    this.pointers = new Map();
    this.drag = null;
    this.lastBitmap = null;
    this.frameTimes = [];
    this.panEnabled = false;

    this.observer = new ResizeObserver(() => this.measure());
    this.observer.observe(container);
    window.addEventListener('resize', () => this.measure());
    this.measure();

    canvas.addEventListener('pointerdown', (e) => this.pointerDown(e));
    canvas.addEventListener('pointermove', (e) => this.pointerMove(e));
    canvas.addEventListener('pointerup', (e) => this.pointerUp(e));
    canvas.addEventListener('pointercancel', (e) => this.pointerUp(e));
    canvas.addEventListener('wheel', (e) => this.wheel(e), { passive: false });
    canvas.addEventListener('dblclick', (e) => { e.preventDefault(); this.cb.onReset?.(); });
    canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  }

  // The canvas backing store: the container's CSS size times the device
  // pixel ratio (at most MAX_DENSITY), bounded by the server's max_image
  // and MAX_PIXELS (aspect kept).
  measure() {
    const r = this.container.getBoundingClientRect();
    const dpr = Math.min(window.devicePixelRatio || 1, MAX_DENSITY);
    let w = Math.max(1, Math.round(r.width * dpr));
    let h = Math.max(1, Math.round(r.height * dpr));
    const s = Math.min(1, this.maxSize / Math.max(w, h), Math.sqrt(MAX_PIXELS / (w * h)));
    if (s < 1) { w = Math.max(1, Math.floor(w * s)); h = Math.max(1, Math.floor(h * s)); }
    this.canvas.style.width = `${w / dpr / s}px`;
    this.canvas.style.height = `${h / dpr / s}px`;
    this.density = dpr * s; // canvas pixels per CSS pixel
    if (w === this.size[0] && h === this.size[1]) return;
    this.size = [w, h];
    this.canvas.width = w;
    this.canvas.height = h;
    this.redraw();
    this.cb.onResize?.(w, h);
  }

  setMaxSize(n) {
    if (n > 0 && n !== this.maxSize) { this.maxSize = n; this.size = [0, 0]; this.measure(); }
  }

  // Draws a decoded frame.  Frames of the current size go 1:1 (the exact
  // pixels of the server's image); with fill (a frame the server rendered
  // smaller for a slow link) it is stretched over the whole canvas; others
  // (a resize in flight) are scaled to fit.
  show(bitmap, fill = false) {
    if (this.lastBitmap && this.lastBitmap !== bitmap) this.lastBitmap.close?.();
    this.lastBitmap = bitmap;
    this.lastFill = fill;
    const now = performance.now();
    this.frameTimes.push(now);
    while (this.frameTimes.length && this.frameTimes[0] < now - 1000) this.frameTimes.shift();
    this.redraw();
  }

  fps() {
    const now = performance.now();
    while (this.frameTimes.length && this.frameTimes[0] < now - 1000) this.frameTimes.shift();
    return this.frameTimes.length;
  }

  redraw() {
    const { ctx, canvas } = this;
    const b = this.lastBitmap;
    ctx.fillStyle = '#000';
    if (!b) { ctx.fillRect(0, 0, canvas.width, canvas.height); return; }
    if (b.width === canvas.width && b.height === canvas.height) {
      ctx.drawImage(b, 0, 0);
      return;
    }
    ctx.imageSmoothingEnabled = true;
    if (this.lastFill) {
      ctx.drawImage(b, 0, 0, canvas.width, canvas.height);
      return;
    }
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    const s = Math.min(canvas.width / b.width, canvas.height / b.height);
    const w = b.width * s, h = b.height * s;
    ctx.drawImage(b, (canvas.width - w) / 2, (canvas.height - h) / 2, w, h);
  }

  clear() {
    this.lastBitmap?.close?.();
    this.lastBitmap = null;
    this.redraw();
  }

  // Viewport point in trackball units: x right, y up, the ball's radius
  // half the smaller side.
  ballPoint(e) {
    const r = this.canvas.getBoundingClientRect();
    const rad = Math.max(1, Math.min(r.width, r.height) / 2);
    return [(e.clientX - r.left - r.width / 2) / rad, -(e.clientY - r.top - r.height / 2) / rad];
  }

  pointerDown(e) {
    if (e.button !== 0 && e.pointerType === 'mouse') return;
    this.canvas.focus({ preventScroll: true });
    this.canvas.setPointerCapture(e.pointerId);
    this.pointers.set(e.pointerId, { x: e.clientX, y: e.clientY });
    if (this.pointers.size === 2) {
      // Second finger: a pinch (zoom) and two-finger drag (pan) replace
      // the rotation.
      this.endDrag(false);
      const [a, b] = [...this.pointers.values()];
      this.drag = { kind: 'pinch', dist: Math.hypot(a.x - b.x, a.y - b.y) || 1, zoom: this.zoom, cx: (a.x + b.x) / 2, cy: (a.y + b.y) / 2 };
      return;
    }
    if (this.pointers.size > 2) return;
    if (e.shiftKey && this.panEnabled) {
      this.drag = { kind: 'pan', x: e.clientX, y: e.clientY };
    } else {
      this.drag = { kind: 'rotate', p0: this.ballPoint(e), R0: fromView(this.view), moved: false };
    }
  }

  pointerMove(e) {
    if (!this.pointers.has(e.pointerId)) return;
    this.pointers.set(e.pointerId, { x: e.clientX, y: e.clientY });
    const d = this.drag;
    if (!d) return;
    if (d.kind === 'rotate') {
      const p = this.ballPoint(e);
      if (!d.moved && Math.hypot(p[0] - d.p0[0], p[1] - d.p0[1]) < 0.004) return;
      d.moved = true;
      const R = orthonormalize(mul(trackball(d.p0[0], d.p0[1], p[0], p[1]), d.R0));
      this.view = toView(R);
      this.cb.onView?.(this.view, false);
    } else if (d.kind === 'pan') {
      const k = this.density || 1;
      const dx = (e.clientX - d.x) * k, dy = (e.clientY - d.y) * k;
      d.x = e.clientX; d.y = e.clientY;
      d.moved = true;
      this.cb.onPan?.(dx, dy, false);
    } else if (d.kind === 'pinch' && this.pointers.size >= 2) {
      const [a, b] = [...this.pointers.values()];
      const dist = Math.hypot(a.x - b.x, a.y - b.y) || 1;
      const cx = (a.x + b.x) / 2, cy = (a.y + b.y) / 2;
      if (this.panEnabled && (cx !== d.cx || cy !== d.cy)) {
        const k = this.density || 1;
        this.cb.onPan?.((cx - d.cx) * k, (cy - d.cy) * k, false);
        d.cx = cx; d.cy = cy;
        d.panned = true;
      }
      if (Math.abs(dist / d.dist - 1) > 0.02 || d.zoomed) {
        this.setZoom(d.zoom * dist / d.dist, false);
        d.zoomed = true;
      }
      d.moved = true;
    }
  }

  pointerUp(e) {
    if (!this.pointers.has(e.pointerId)) return;
    this.pointers.delete(e.pointerId);
    this.endDrag(true);
  }

  endDrag(final) {
    const d = this.drag;
    this.drag = null;
    if (!d || !d.moved || !final) return;
    if (d.kind === 'rotate') this.cb.onView?.(this.view, true);
    else if (d.kind === 'pan') this.cb.onPan?.(0, 0, true);
    else if (d.kind === 'pinch') {
      if (d.panned) this.cb.onPan?.(0, 0, true);
      if (d.zoomed || !d.panned) this.cb.onZoom?.(this.zoom, true);
    }
    this.cb.onGestureEnd?.();
  }

  get dragging() { return this.drag !== null; }

  wheel(e) {
    e.preventDefault();
    const unit = e.deltaMode === 1 ? 16 : e.deltaMode === 2 ? 400 : 1;
    const dy = Math.max(-400, Math.min(400, e.deltaY * unit));
    this.setZoom(this.zoom * Math.exp(-dy * 0.0015), false);
    clearTimeout(this.wheelTimer);
    this.wheelTimer = setTimeout(() => { this.wheelTimer = null; this.cb.onZoom?.(this.zoom, true); this.cb.onGestureEnd?.(); }, 200);
  }

  // A wheel zoom whose final value is not sent yet.
  get wheeling() { return !!this.wheelTimer; }

  setZoom(f, final = true) {
    f = Math.max(0.05, Math.min(64, f));
    // Snap to exactly 1 (the server's own fit zoom) when close.
    if (Math.abs(f - 1) < 0.01) f = 1;
    this.zoom = f;
    this.cb.onZoom?.(f, final);
  }

  setView(view, final = true) {
    this.view = view.slice();
    this.cb.onView?.(this.view, final);
  }

  // Rotates by `deg` degrees about an eye axis (0 x: tilt, 1 y: turn,
  // 2 z: roll), as a keyboard trackball.
  rotateEye(axis, deg) {
    const a = deg * Math.PI / 180, c = Math.cos(a), s = Math.sin(a);
    const Q = axis === 0 ? [1, 0, 0, 0, c, -s, 0, s, c]
      : axis === 1 ? [c, 0, s, 0, 1, 0, -s, 0, c]
        : [c, -s, 0, s, c, 0, 0, 0, 1];
    this.setView(toView(orthonormalize(mul(Q, fromView(this.view)))), true);
  }
}
