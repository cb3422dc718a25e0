// The crop box and the clip planes (docs/rendering.md, "Crop and clip"):
// six sliders over the voxel index ranges and up to six planes, each a
// normal (a patient axis, or the direction towards the viewer), a distance
// in mm from the volume's centre, a side and an on/off switch.  They edit
// the pipeline's own parameters region.crop and region.clip, which the
// Options panel shows as text too: the text in the session's state is the
// one truth, and this panel is rebuilt from it whenever it differs from
// what the panel would send (docs/client.md).
//
// Coordinates are the server's (protocol.md, `slice` and `probe`): patient
// millimetres p = to_patient·[i j k 1] for a volume with a transform,
// otherwise p = (i·sx, j·sy, k·sz); the slice replies use the same ones,
// so the region's outline is drawn on the slice views from their geometry.

import { el, fmt } from './ui.js';
import { fromView } from './rotation.js';

export const MAX_PLANES = 6;   // the server's SC_MAX_CLIP: it refuses a seventh

const AXES_PATIENT = [['x', 'R–L (x)'], ['y', 'A–P (y)'], ['z', 'S–I (z)']];
const AXES_VOXEL = [['x', 'i (x)'], ['y', 'j (y)'], ['z', 'k (z)']];
const UNIT = { x: [1, 0, 0], y: [0, 1, 0], z: [0, 0, 1] };
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const num = (x) => Number(x.toPrecision(10));   // stable text for the state

// The index → patient transform of a volume's info: 3 rows of 4.
export function patientMatrix(info) {
  if (Array.isArray(info?.to_patient) && info.to_patient.length === 3) return info.to_patient.map((r) => r.slice(0, 4));
  const s = info?.spacing || [1, 1, 1];
  return [[s[0], 0, 0, 0], [0, s[1], 0, 0], [0, 0, s[2], 0]];
}

function invert3(M) {
  const [a, b, c] = M[0], [d, e, f] = M[1], [g, h, k] = M[2];
  const det = a * (e * k - f * h) - b * (d * k - f * g) + c * (d * h - e * g);
  if (!(Math.abs(det) > 1e-300)) return null;
  return [[(e * k - f * h) / det, (c * h - b * k) / det, (b * f - c * e) / det],
    [(f * g - d * k) / det, (a * k - c * g) / det, (c * d - a * f) / det],
    [(d * h - e * g) / det, (b * g - a * h) / det, (a * e - b * d) / det]];
}

const apply = (M, q) => [0, 1, 2].map((r) => M[r][0] * q[0] + M[r][1] * q[1] + M[r][2] * q[2] + M[r][3]);

// The volume's geometry for the region: transform, inverse, dims, centre.
export function volumeGeometry(info) {
  if (!Array.isArray(info?.dims)) return null;
  const M = patientMatrix(info), Mi = invert3(M);
  if (!Mi) return null;
  const dims = info.dims.slice(0, 3);
  return { M, Mi, dims, centre: apply(M, dims.map((n) => (n - 1) / 2)) };
}

// n·(p − centre) over the corners of the voxels' edges (index −½ … n − ½).
export function extentAlong(g, n) {
  let lo = Infinity, hi = -Infinity;
  for (let c = 0; c < 8; c++) {
    const q = [0, 1, 2].map((a) => ((c >> a) & 1 ? g.dims[a] - 0.5 : -0.5));
    const p = apply(g.M, q), d = dot(n, p) - dot(n, g.centre);
    lo = Math.min(lo, d); hi = Math.max(hi, d);
  }
  return [lo, hi];
}

// "I0,I1,J0,J1,K0,K1" → six integers, or null ("" or not six integers).
export function parseCrop(text) {
  if (typeof text !== 'string' || !text.trim()) return null;
  const v = text.split(',').map((s) => Number(s.trim()));
  return v.length === 6 && v.every((x) => Number.isInteger(x)) ? v : null;
}

// "NX,NY,NZ,D;..." → [[n, D], ...] (planes that do not parse are left out:
// the server refused them already).
export function parseClip(text) {
  if (typeof text !== 'string' || !text.trim()) return [];
  return text.split(';').map((part) => part.split(',').map((s) => Number(s.trim())))
    .filter((v) => v.length === 4 && v.every(Number.isFinite) && (v[0] || v[1] || v[2]))
    .map((v) => [v.slice(0, 3), v[3]]);
}

// The half-planes a·u + b·v <= c of a slice (its reply's geometry: pixel
// (u, v) at origin + u·col + v·row) that the region keeps, and their
// intersection with the image as a convex polygon of [u, v] (pixel
// centres at integers); null when nothing is cut.
export function regionOutline(header, g, crop, planes) {
  if (!header || !g || (!crop && !planes.length)) return null;
  const O = header.origin, C = header.col, R = header.row;
  const halves = [];
  // index axis a of p: Mi·(p − t), linear in (u, v)
  const t = g.M.map((r) => r[3]);
  for (let a = 0; a < 3; a++) {
    const m = g.Mi[a];
    const base = m[0] * (O[0] - t[0]) + m[1] * (O[1] - t[1]) + m[2] * (O[2] - t[2]);
    const du = dot(m, C), dv = dot(m, R);
    const lo = crop ? crop[2 * a] - 0.5 : -0.5, hi = crop ? crop[2 * a + 1] + 0.5 : g.dims[a] - 0.5;
    halves.push([du, dv, hi - base], [-du, -dv, base - lo]);
  }
  for (const [n, D] of planes) halves.push([dot(n, C), dot(n, R), D - dot(n, O)]);
  let poly = [[-0.5, -0.5], [header.width - 0.5, -0.5], [header.width - 0.5, header.height - 0.5], [-0.5, header.height - 0.5]];
  for (const [a, b, c] of halves) {
    const out = [];
    for (let i = 0; i < poly.length; i++) {
      const P = poly[i], Q = poly[(i + 1) % poly.length];
      const fp = a * P[0] + b * P[1] - c, fq = a * Q[0] + b * Q[1] - c;
      if (fp <= 0) out.push(P);
      if ((fp < 0 && fq > 0) || (fp > 0 && fq < 0)) {
        const s = fp / (fp - fq);
        out.push([P[0] + s * (Q[0] - P[0]), P[1] + s * (Q[1] - P[1])]);
      }
    }
    poly = out;
    if (!poly.length) break;
  }
  return poly;
}

let uid = 0;

export class RegionPanel {
  // callbacks: send(key, value, final); view() -> [az, el, roll]
  constructor(root, callbacks) {
    this.root = root;
    this.cb = callbacks;
    this.g = null;
    this.space = 'patient';
    this.crop = null;            // six integers, or null: the whole volume
    this.planes = [];            // {axis: 'x'|'y'|'z'|'view'|'custom', n, offset, flip, on}
    this.sent = { crop: '', clip: '' };
    this.build();
  }

  build() {
    const cropRows = ['i', 'j', 'k'].map((ax, a) => {
      const mk = (end) => {
        const id = `crop-${ax}${end}-${++uid}`;
        const name = `${ax.toUpperCase()}${end}`;
        const what = end ? `last ${ax} index kept` : `first ${ax} index kept`;
        const input = el('input', { type: 'range', id, min: '0', max: '0', step: '1', value: '0', dataset: { crop: String(2 * a + end) }, 'aria-label': `${name}: ${what}`, title: `${name}: the ${what} (region.crop)` });
        input.addEventListener('input', () => this.onCrop(2 * a + end, false));
        input.addEventListener('change', () => this.onCrop(2 * a + end, true));
        return input;
      };
      const lo = mk(0), hi = mk(1);
      const out = el('output', { class: 'readout crop-readout', 'aria-hidden': 'true' });
      return { lo, hi, out, row: el('div', { class: 'crop-axis' }, el('span', { class: 'crop-name', 'aria-hidden': 'true' }, ax), lo, hi, out) };
    });
    this.cropRows = cropRows;
    this.cropReset = el('button', { type: 'button', title: 'Keep the whole volume (region.crop empty)', onclick: () => this.resetCrop() }, 'Reset crop');
    this.addButton = el('button', { type: 'button', title: `Add a clip plane (at most ${MAX_PLANES})`, onclick: () => this.addPlane() }, 'Add plane');
    this.clipReset = el('button', { type: 'button', title: 'Remove every clip plane (region.clip empty)', onclick: () => this.resetClip() }, 'Remove all');
    this.planeList = el('div', { class: 'clip-planes' });
    this.note = el('p', { class: 'hint' });
    this.root.replaceChildren(
      el('fieldset', { class: 'crop' }, el('legend', {}, 'Crop box (voxel indices, inclusive)'),
        ...cropRows.map((r) => r.row), el('div', { class: 'row' }, this.cropReset)),
      el('fieldset', { class: 'clip' }, el('legend', {}, 'Clip planes'),
        this.planeList, el('div', { class: 'row' }, this.addButton, this.clipReset)),
      this.note);
    this.showCrop();
  }

  // A new volume (its info): slider ranges and the axis names.
  setVolume(info, space) {
    this.g = volumeGeometry(info);
    this.space = space || 'patient';
    this.cropRows.forEach((r, a) => {
      const n = this.g ? this.g.dims[a] : 1;
      for (const s of [r.lo, r.hi]) { s.max = String(Math.max(0, n - 1)); s.disabled = !this.g; }
    });
    this.planes = [];
    this.crop = null;
    this.sent = { crop: '', clip: '' };
    this.note.textContent = this.g ? '' : 'Open a volume to crop or clip it.';
    this.showCrop();
    this.showPlanes();
  }

  // The session's params (state): rebuilt from the text where it differs
  // from what this panel sent.
  update(params) {
    if (!params) return;
    const crop = params['region.crop'] ?? '', clip = params['region.clip'] ?? '';
    if (crop !== this.sent.crop) {
      this.sent.crop = crop;
      this.crop = parseCrop(crop);
      this.showCrop();
    }
    if (clip !== this.sent.clip && clip !== this.clipText()) {
      this.sent.clip = clip;
      this.planes = parseClip(clip).map(([n, D]) => this.planeFrom(n, D));
      this.showPlanes();
    } else {
      this.sent.clip = clip;
    }
  }

  // ---- crop ----------------------------------------------------------------
  cropValues() { return this.crop || (this.g ? this.g.dims.flatMap((n) => [0, n - 1]) : [0, 0, 0, 0, 0, 0]); }

  cropText(v) {
    if (!this.g || !v) return '';
    const whole = v.every((x, q) => x === (q % 2 ? this.g.dims[q >> 1] - 1 : 0));
    return whole ? '' : v.join(',');
  }

  onCrop(q, final) {
    if (!this.g) return;
    const v = this.cropValues().slice();
    const r = this.cropRows[q >> 1];
    v[q] = Number((q % 2 ? r.hi : r.lo).value);
    // the other end gives way: an empty range is not a crop
    if (q % 2 === 0 && v[q] > v[q + 1]) v[q + 1] = v[q];
    if (q % 2 === 1 && v[q] < v[q - 1]) v[q - 1] = v[q];
    this.setCrop(v, final);
  }

  setCrop(v, final = true) {
    const text = this.cropText(v);
    this.crop = text ? v : null;
    this.showCrop();
    if (text === this.sent.crop && !final) return;
    this.sent.crop = text;
    this.cb.send('region.crop', text, final);
  }

  resetCrop() { this.setCrop(null, true); }

  showCrop() {
    const v = this.cropValues();
    this.cropRows.forEach((r, a) => {
      r.lo.value = String(v[2 * a]);
      r.hi.value = String(v[2 * a + 1]);
      r.lo.setAttribute('aria-valuetext', `${v[2 * a]}`);
      r.hi.setAttribute('aria-valuetext', `${v[2 * a + 1]}`);
      r.out.value = `${v[2 * a]}–${v[2 * a + 1]}`;
    });
    this.cropReset.disabled = !this.crop;
  }

  // ---- clip planes -----------------------------------------------------------
  // A plane of the state's text as this panel shows it: an axis (and a side)
  // when its normal is one, else a fixed normal ("custom").
  planeFrom(n, D) {
    const len = Math.hypot(...n);
    const u = n.map((x) => x / len), d = D / len;
    const axis = ['x', 'y', 'z'].find((a) => Math.abs(Math.abs(dot(u, UNIT[a])) - 1) < 1e-9);
    const flip = !!axis && dot(u, UNIT[axis]) < 0;
    const nn = axis ? UNIT[axis] : u;
    const c = this.g ? dot(nn, this.g.centre) : 0;
    // flip keeps (−n)·p <= −D: the same plane, its other side
    return { axis: axis || 'custom', n: nn, offset: (flip ? -d : d) - c, flip, on: true };
  }

  // The view's direction towards the viewer in patient space (row 2 of R).
  viewNormal() {
    const R = fromView(this.cb.view());
    return [R[6], R[7], R[8]].map((x) => (Math.abs(x) < 1e-12 ? 0 : x));
  }

  normalOf(p) { return p.axis === 'view' ? this.viewNormal() : p.axis === 'custom' ? p.n : UNIT[p.axis]; }

  planeText(p) {
    const n = this.normalOf(p), D = (this.g ? dot(n, this.g.centre) : 0) + p.offset;
    const s = p.flip ? -1 : 1;
    return [...n.map((x) => num(s * x) + 0), num(s * D) + 0].join(',');
  }

  clipText() { return this.planes.filter((p) => p.on).map((p) => this.planeText(p)).join(';'); }

  sendClip(final) {
    const text = this.clipText();
    if (text === this.sent.clip && !final) return;
    this.sent.clip = text;
    this.cb.send('region.clip', text, final);
  }

  addPlane() {
    if (this.planes.length >= MAX_PLANES || !this.g) return;
    // through the centre, cutting away the side towards the viewer
    this.planes.push({ axis: 'view', n: this.viewNormal(), offset: 0, flip: false, on: true });
    this.showPlanes();
    this.sendClip(true);
    this.planeList.lastElementChild?.querySelector('select')?.focus();
  }

  resetClip() {
    this.planes = [];
    this.showPlanes();
    this.sendClip(true);
  }

  // The camera moved: planes that face the viewer follow it.
  viewChanged(final) {
    if (!this.planes.some((p) => p.on && p.axis === 'view')) return;
    this.showPlanes(true);
    this.sendClip(final);
  }

  showPlanes(rangesOnly = false) {
    if (!rangesOnly) this.planeList.replaceChildren(...this.planes.map((p, i) => this.planeRow(p, i)));
    for (const row of this.planeList.children) row.refresh?.();
    this.addButton.disabled = !this.g || this.planes.length >= MAX_PLANES;
    this.clipReset.disabled = !this.planes.length;
  }

  planeRow(p, i) {
    const k = ++uid, name = `Plane ${i + 1}`;
    const axes = this.space === 'voxel' ? AXES_VOXEL : AXES_PATIENT;
    const on = el('input', { type: 'checkbox', id: `clip-on-${k}`, checked: p.on, title: `${name}: cut the volume with it` });
    const sel = el('select', { id: `clip-axis-${k}`, title: `${name}: its normal, a ${this.space === 'voxel' ? 'voxel' : 'patient'} axis or the direction towards the viewer (follows the camera)` },
      ...axes.map(([v, t]) => el('option', { value: v }, t)),
      el('option', { value: 'view' }, 'towards the viewer'),
      p.axis === 'custom' ? el('option', { value: 'custom' }, `custom (${p.n.map((x) => fmt(x, 3)).join(', ')})`) : null);
    sel.value = p.axis;
    const flip = el('input', { type: 'checkbox', id: `clip-flip-${k}`, checked: p.flip, title: `${name}: keep the other side of the plane` });
    const dist = el('input', { type: 'range', id: `clip-d-${k}`, step: 'any', title: `${name}: where the plane lies, mm from the volume's centre along its normal` });
    const out = el('output', { class: 'readout', for: dist.id });
    const remove = el('button', { type: 'button', class: 'clip-remove', 'aria-label': `Remove ${name.toLowerCase()}`, title: `Remove ${name.toLowerCase()}` }, '✕');
    const row = el('fieldset', { class: 'clip-plane', dataset: { plane: String(i) } },
      el('legend', {}, el('label', { class: 'check', for: on.id }, on, name)),
      el('div', { class: 'row' }, el('label', { for: sel.id }, 'normal'), sel, remove),
      el('div', { class: 'row clip-d' }, el('label', { for: dist.id }, 'distance'), dist, out),
      el('div', { class: 'row' }, el('label', { class: 'check', for: flip.id }, flip, 'flip (keep the other side)')));
    row.refresh = () => {
      const [lo, hi] = this.g ? extentAlong(this.g, this.normalOf(p)) : [0, 0];
      dist.min = String(lo); dist.max = String(hi);
      dist.step = String((hi - lo) / 400 || 1);
      p.offset = Math.min(hi, Math.max(lo, p.offset));
      dist.value = String(p.offset);
      const text = `${fmt(p.offset, 4)} mm`;
      out.value = text;
      dist.setAttribute('aria-valuetext', `${text} from the centre`);
      dist.disabled = sel.disabled = flip.disabled = !p.on;
    };
    on.addEventListener('change', () => { p.on = on.checked; row.refresh(); this.sendClip(true); });
    sel.addEventListener('change', () => {
      p.axis = sel.value;
      if (p.axis !== 'custom') p.n = this.normalOf(p);
      row.refresh();
      this.sendClip(true);
    });
    flip.addEventListener('change', () => { p.flip = flip.checked; this.sendClip(true); });
    dist.addEventListener('input', () => { p.offset = Number(dist.value); row.refresh(); this.sendClip(false); });
    dist.addEventListener('change', () => { p.offset = Number(dist.value); row.refresh(); this.sendClip(true); });
    remove.addEventListener('click', () => {
      this.planes.splice(this.planes.indexOf(p), 1);
      this.showPlanes();
      this.sendClip(true);
      (this.planeList.querySelector('select') || this.addButton).focus();
    });
    return row;
  }
}
