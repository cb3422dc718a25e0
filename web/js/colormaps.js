// Transfer functions as the editor holds them: colour stops [t, r, g, b]
// and opacity points [t, a], t in [0, 1] over the window lo..hi, values in
// [0, 1]; piecewise linear, end values continuing outside (as
// src/classify/colormap.c samples them).  The server takes them as
// ParaView colour-map preset JSON in `lut.colormap`.

// The server's built-in presets come in hello.presets as ParaView preset
// objects (the one copy of their control points is src/classify/colormap.c);
// until then, and for a name the server did not describe, the editor shows
// this grey ramp.
const RAMP = [[0, 0], [1, 1]];
const GREY = { colors: [[0, 0, 0, 0], [1, 1, 1, 1]], opacity: RAMP };

export function clone(tf) {
  return { name: tf.name, colors: tf.colors.map((p) => p.slice()), opacity: tf.opacity.map((p) => p.slice()) };
}

// Value of a piecewise-linear function at x; pts sorted by x, pts[k][0] = x,
// component c at pts[k][c].  Equal x make a step, the right value holding.
export function evalAt(pts, x, c) {
  const n = pts.length;
  if (!n) return 0;
  if (x < pts[0][0]) return pts[0][c];
  if (x >= pts[n - 1][0]) return pts[n - 1][c];
  let lo = 0, hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (pts[mid][0] <= x) lo = mid; else hi = mid;
  }
  const a = pts[lo], b = pts[lo + 1];
  const w = b[0] > a[0] ? (x - a[0]) / (b[0] - a[0]) : 1;
  return a[c] + w * (b[c] - a[c]);
}

export function colorAt(tf, t) {
  return [1, 2, 3].map((c) => evalAt(tf.colors, t, c));
}

export function opacityAt(tf, t) {
  return evalAt(tf.opacity, t, 1);
}

// The editor's form of the preset `name` of hello.presets (ParaView objects;
// a bare name, as older servers sent, has no points).  `unknown`: the server
// described no such preset; the grey ramp stands in until edited.
export function fromPreset(name, serverPresets = []) {
  const p = serverPresets.find((x) => x && typeof x === 'object' && (x.Name ?? x.name) === name);
  if (p && Array.isArray(p.RGBPoints)) {
    try { return { ...fromParaView(p).tf, name }; } catch { /* fall through: shown as grey */ }
  }
  return { ...clone(GREY), name, unknown: true };
}

const r6 = (x) => Math.round(x * 1e6) / 1e6;

// ParaView preset JSON (an array with one entry) with x from x0 to x1:
// [0, 1] for the server (it maps the colour points' range onto the
// window), the data window for a file that ParaView should read in data
// units.
export function toParaView(tf, { x0 = 0, x1 = 1, name } = {}) {
  const X = (t) => r6(x0 + t * (x1 - x0));
  return [{
    Name: name || tf.name || 'shearcast',
    ColorSpace: 'RGB',
    RGBPoints: tf.colors.flatMap(([t, r, g, b]) => [X(t), r6(r), r6(g), r6(b)]),
    Points: tf.opacity.flatMap(([t, a]) => [X(t), r6(a), 0.5, 0]),
  }];
}

// One entry of a ParaView preset file (an object or an array of them),
// normalized the way the server reads it: the colour points' x range
// becomes t in [0, 1]; opacity points in the same units, the curve cut at
// t = 0 and 1 (beyond, the server's table never reaches).  Returns {tf,
// names} or throws with a readable message.
export function fromParaView(json, entryName) {
  const entries = Array.isArray(json) ? json : [json];
  const names = entries.map((e, i) => (e && typeof e.Name === 'string' ? e.Name : `entry ${i}`));
  let entry = entries[0];
  if (entryName !== undefined) {
    const i = names.indexOf(entryName);
    if (i < 0) throw new Error(`no entry named "${entryName}"`);
    entry = entries[i];
  }
  if (!entry || typeof entry !== 'object') throw new Error('not a ParaView colour-map preset (expected an object or an array of objects)');
  const rgb = entry.RGBPoints;
  if (!Array.isArray(rgb)) {
    throw new Error(entry.IndexedColors ? 'indexed colour maps are not supported (no RGBPoints)' : 'missing RGBPoints');
  }
  if (rgb.length < 8 || rgb.some((v) => typeof v !== 'number' || !Number.isFinite(v))) {
    throw new Error('RGBPoints needs at least 2 points of 4 numbers each');
  }
  const colorsRaw = [];
  for (let k = 0; k + 3 < rgb.length; k += 4) colorsRaw.push([rgb[k], rgb[k + 1], rgb[k + 2], rgb[k + 3]]);
  for (let k = 1; k < colorsRaw.length; k++) {
    if (colorsRaw[k][0] < colorsRaw[k - 1][0]) throw new Error(`RGBPoints x values decrease at point ${k}`);
  }
  for (const p of colorsRaw) {
    if (p.slice(1).some((v) => v < 0 || v > 1)) throw new Error('RGBPoints colour components must be in [0, 1]');
  }
  const xmin = colorsRaw[0][0], xmax = colorsRaw[colorsRaw.length - 1][0];
  const span = xmax - xmin;
  const T = (x) => (span > 0 ? (x - xmin) / span : 0);
  const colors = colorsRaw.map(([x, r, g, b]) => [T(x), r, g, b]);
  if (span <= 0) { colors.length = 1; colors.push([1, ...colors[0].slice(1)]); colors[0][0] = 0; }
  let opacity = RAMP.map((p) => p.slice());
  const pts = entry.Points;
  if (Array.isArray(pts) && pts.length >= 4) {
    const raw = [];
    for (let k = 0; k + 1 < pts.length; k += 4) {
      if (typeof pts[k] !== 'number' || typeof pts[k + 1] !== 'number') throw new Error('Points must be numbers');
      if (pts[k + 1] < 0 || pts[k + 1] > 1) throw new Error('Points opacities must be in [0, 1]');
      raw.push([T(pts[k]), pts[k + 1]]);
    }
    for (let k = 1; k < raw.length; k++) if (raw[k][0] < raw[k - 1][0]) throw new Error(`Points x values decrease at point ${k}`);
    const inside = raw.filter(([t]) => t > 0 && t < 1);
    opacity = [[0, evalAt(raw, 0, 1)], ...inside, [1, evalAt(raw, 1, 1)]];
  }
  return { tf: { name: names[entries.indexOf(entry)], colors, opacity }, names };
}

export function hex([r, g, b]) {
  const h = (v) => Math.round(Math.max(0, Math.min(1, v)) * 255).toString(16).padStart(2, '0');
  return `#${h(r)}${h(g)}${h(b)}`;
}

export function parseHex(s) {
  const m = /^#?([0-9a-f]{2})([0-9a-f]{2})([0-9a-f]{2})$/i.exec(s);
  return m ? [1, 2, 3].map((i) => parseInt(m[i], 16) / 255) : null;
}
