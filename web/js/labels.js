// The label table of a label map (the `volume` reply's `labels`: value,
// name, colour; docs/rendering.md, "Label maps"): names for the slice
// views' hover readout, and a list with a visibility switch per label that
// edits the labels classifier's `labels.hide` (values and ranges, "0,5-7").
// The session's labels.hide is the one truth (the Options panel shows the
// same text): the switches are drawn from it, and a switch changes only
// its own value in it, so ranges typed elsewhere ("150-250") stay.

import { el } from './ui.js';

// "0,5-7,12" → sorted, merged [[lo, hi], ...]; null when it does not parse.
export function parseRanges(text) {
  if (typeof text !== 'string') return null;
  const out = [];
  for (const part of text.split(',').map((s) => s.trim()).filter(Boolean)) {
    const m = /^(-?\d+)(?:\s*-\s*(-?\d+))?$/.exec(part);
    if (!m) return null;
    const a = Number(m[1]), b = m[2] === undefined ? a : Number(m[2]);
    if (b < a) return null;
    out.push([a, b]);
  }
  return merge(out);
}

function merge(ranges) {
  const r = ranges.slice().sort((x, y) => x[0] - y[0]);
  const out = [];
  for (const [a, b] of r) {
    const last = out[out.length - 1];
    if (last && a <= last[1] + 1) last[1] = Math.max(last[1], b);
    else out.push([a, b]);
  }
  return out;
}

export const formatRanges = (r) => r.map(([a, b]) => (a === b ? `${a}` : `${a}-${b}`)).join(',');
export const inRanges = (r, v) => r.some(([a, b]) => v >= a && v <= b);

// The ranges with v shown (taken out) or hidden (put in).
export function withValue(r, v, hidden) {
  if (hidden) return merge([...r, [v, v]]);
  const out = [];
  for (const [a, b] of r) {
    if (v < a || v > b) { out.push([a, b]); continue; }
    if (a < v) out.push([a, v - 1]);
    if (v < b) out.push([v + 1, b]);
  }
  return out;
}

export class LabelsPanel {
  // callbacks: send(key, value, final), useLabels() (select the labels
  // classifier); key: the protocol's key of labels.hide
  constructor(panel, parts, callbacks) {
    this.panel = panel;
    this.parts = parts;   // {list, filter, showAll, hideAll, note, use}
    this.cb = callbacks;
    this.table = null;
    this.byValue = new Map();
    this.hide = '0';
    this.key = 'labels.hide';
    parts.filter.addEventListener('input', () => this.applyFilter());
    parts.showAll.addEventListener('click', () => this.setAll(false));
    parts.hideAll.addEventListener('click', () => this.setAll(true));
    parts.use.addEventListener('click', () => this.cb.useLabels());
    this.setTable(null);
  }

  // A name for value v: {value, name, rgb} or null.
  lookup(v) { return Number.isInteger(v) ? this.byValue.get(v) || null : null; }

  setTable(labels) {
    this.table = Array.isArray(labels) && labels.length ? labels : null;
    this.byValue = new Map((this.table || []).map((l) => [l.value, l]));
    this.panel.hidden = !this.table;
    this.parts.filter.value = '';
    this.parts.list.replaceChildren(...(this.table || []).map((l) => {
      const id = `label-${l.value}`;
      const box = el('input', { type: 'checkbox', id, dataset: { value: String(l.value) } });
      box.addEventListener('change', () => this.toggle(l.value, !box.checked));
      const [r, g, b] = l.rgb || [0, 0, 0];
      return el('li', { dataset: { value: String(l.value), name: l.name.toLowerCase() } },
        el('label', { for: id, class: 'check' }, box,
          el('span', { class: 'label-swatch', style: `background: rgb(${r}, ${g}, ${b})`, 'aria-hidden': 'true' }),
          el('span', { class: 'label-value' }, String(l.value)), ' ', l.name));
    }));
    this.show();
  }

  // The session's state: its labels.hide and classifier.
  update(params, classifier) {
    if (params && this.key in params && typeof params[this.key] === 'string') this.hide = params[this.key];
    this.classifier = classifier;
    this.show();
  }

  show() {
    const r = parseRanges(this.hide) || [];
    for (const box of this.parts.list.querySelectorAll('input[type="checkbox"]')) box.checked = !inRanges(r, Number(box.dataset.value));
    const off = this.classifier && this.classifier !== 'labels';
    this.parts.note.textContent = off ? `The ${this.classifier} classifier colours by a window: these switches act on the labels classifier.` : '';
    this.parts.use.hidden = !off;
  }

  toggle(v, hidden) {
    const r = parseRanges(this.hide);
    if (!r) return;   // text the server refused would not be ours to edit
    this.send(formatRanges(withValue(r, v, hidden)));
  }

  setAll(hidden) {
    let r = parseRanges(this.hide) || [];
    for (const l of this.table || []) r = withValue(r, l.value, hidden);
    this.send(formatRanges(r));
  }

  send(text) {
    this.hide = text;
    this.show();
    this.cb.send(this.key, text, true);
  }

  applyFilter() {
    const f = this.parts.filter.value.trim().toLowerCase();
    for (const li of this.parts.list.children) li.hidden = !!f && !li.dataset.name.includes(f) && li.dataset.value !== f;
  }
}
