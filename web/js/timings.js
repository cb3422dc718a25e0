// The timings panel: the paper's table 2, live.  A stacked bar per frame
// (the last frames, newest on the right) of the per-handler times from the
// frame headers, and a table of the latest frame.

import { fitCanvas, cssVar, fmt } from './ui.js';

const PALETTE = ['#4e79a7', '#f28e2b', '#e15759', '#76b7b2', '#59a14f', '#edc948',
  '#b07aa1', '#ff9da7', '#9c755f', '#bab0ac'];
const KEEP = 48;

export class TimingsPanel {
  constructor(canvas, tbody) {
    this.canvas = canvas;
    this.tbody = tbody;
    this.frames = [];      // [{parts: [[name, ms]], quality}]
    this.colors = new Map();
    new ResizeObserver(() => this.draw()).observe(canvas);
  }

  color(name) {
    if (!this.colors.has(name)) this.colors.set(name, PALETTE[this.colors.size % PALETTE.length]);
    return this.colors.get(name);
  }

  // The parts of one frame: each handler, setup, overhead, encoding.
  static parts(t) {
    const parts = [];
    for (const [name, ms] of Object.entries(t.handlers || {})) if (Number.isFinite(ms)) parts.push([name, ms]);
    for (const k of ['setup_ms', 'overhead_ms', 'encode_ms']) {
      if (Number.isFinite(t[k])) parts.push([k.replace(/_ms$/, ''), t[k]]);
    }
    return parts;
  }

  add(header) {
    const t = header.timings;
    if (!t) return;
    this.frames.push({ parts: TimingsPanel.parts(t), quality: header.quality, t });
    if (this.frames.length > KEEP) this.frames.shift();
    this.draw();
    this.table(t);
  }

  table(t) {
    const parts = TimingsPanel.parts(t);
    const total = Number.isFinite(t.frame_ms) ? t.frame_ms : parts.reduce((s, [, ms]) => s + ms, 0);
    const rows = parts.map(([name, ms]) => {
      const tr = document.createElement('tr');
      const pct = total > 0 && name !== 'encode' ? `${fmt(100 * ms / total, 3)}` : '';
      tr.innerHTML = '<td><span class="swatch"></span></td><td></td><td></td>';
      tr.children[0].firstChild.style.background = this.color(name);
      tr.children[0].append(name);
      tr.children[1].textContent = ms.toFixed(2);
      tr.children[2].textContent = pct;
      return tr;
    });
    const extra = [['frame', t.frame_ms], ['wait', t.wait_ms]].filter(([, v]) => Number.isFinite(v)).map(([name, ms]) => {
      const tr = document.createElement('tr');
      tr.innerHTML = '<th scope="row"></th><td></td><td></td>';
      tr.children[0].textContent = name;
      tr.children[1].textContent = ms.toFixed(2);
      return tr;
    });
    if (Number.isFinite(t.bytes)) {
      const tr = document.createElement('tr');
      tr.innerHTML = '<th scope="row">bytes</th><td></td><td></td>';
      tr.children[1].textContent = String(t.bytes);
      extra.push(tr);
    }
    this.tbody.replaceChildren(...rows, ...extra);
  }

  draw() {
    const { ctx, width: w, height: h } = fitCanvas(this.canvas);
    ctx.clearRect(0, 0, w, h);
    if (!this.frames.length) return;
    const totals = this.frames.map((f) => f.parts.reduce((s, [, ms]) => s + ms, 0));
    // One slow frame (the first, a big still) should not flatten the rest:
    // the scale stops at three times the median, taller bars are clipped.
    const sorted = totals.slice().sort((a, b) => a - b);
    const median = sorted[sorted.length >> 1];
    const max = Math.max(1e-3, Math.min(sorted[sorted.length - 1], 3 * median || Infinity));
    const bw = w / KEEP;
    const x0 = w - this.frames.length * bw;
    this.frames.forEach((f, i) => {
      let y = h - 12;
      const scale = (h - 14) / max;
      for (const [name, ms] of f.parts) {
        const bh = Math.min(ms * scale, y - 2);
        if (bh <= 0) continue;
        ctx.fillStyle = this.color(name);
        ctx.fillRect(x0 + i * bw + 0.5, y - bh, Math.max(1, bw - 1), bh);
        y -= bh;
      }
      if (f.quality === 'still') {
        ctx.fillStyle = cssVar('--fg');
        ctx.fillRect(x0 + i * bw + 0.5, h - 4, Math.max(1, bw - 1), 2);
      }
    });
    ctx.fillStyle = cssVar('--muted');
    ctx.font = '10px system-ui, sans-serif';
    ctx.fillText(`${fmt(max, 3)} ms`, 3, 10);
    const last = this.frames[this.frames.length - 1];
    this.canvas.setAttribute('aria-label', `Per-handler times of the last ${this.frames.length} frames; the latest: ` +
      last.parts.map(([n, ms]) => `${n} ${ms.toFixed(1)} ms`).join(', '));
  }
}
