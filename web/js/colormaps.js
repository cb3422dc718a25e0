// Transfer functions as the editor holds them: colour stops [t, r, g, b]
// and opacity points [t, a], t in [0, 1] over the window lo..hi, values in
// [0, 1]; piecewise linear, end values continuing outside (as
// src/classify/colormap.c samples them).  The server takes them as
// ParaView colour-map preset JSON in `lut.colormap`.

// The control points of the server's built-in presets, so that the editor
// can show (and start editing from) a preset that hello.presets names.  A
// copy of the tables in src/classify/colormap.c; a preset the server has
// and this table lacks is still selectable (sent by name) and shown as a
// grey ramp until edited.  hello.presets entries that are objects with
// RGBPoints (ParaView form) take precedence over this table.
const H = (v) => v / 255;
const RAMP = [[0, 0], [1, 1]];
export const BUILTIN = {
  grey: { colors: [[0, 0, 0, 0], [1, 1, 1, 1]], opacity: RAMP },
  hot: { colors: [[0, 0, 0, 0], [0.365079, 1, 0, 0], [0.746032, 1, 1, 0], [1, 1, 1, 1]], opacity: RAMP },
  viridis: {
    colors: [
      [0x44, 0x01, 0x54], [0x48, 0x1A, 0x6C], [0x47, 0x2F, 0x7D], [0x41, 0x44, 0x87],
      [0x39, 0x56, 0x8C], [0x31, 0x68, 0x8E], [0x2A, 0x78, 0x8E], [0x23, 0x88, 0x8E],
      [0x1F, 0x98, 0x8B], [0x22, 0xA8, 0x84], [0x35, 0xB7, 0x79], [0x54, 0xC5, 0x68],
      [0x7A, 0xD1, 0x51], [0xA5, 0xDB, 0x36], [0xD2, 0xE2, 0x1B], [0xFD, 0xE7, 0x25],
    ].map(([r, g, b], k) => [k / 15, H(r), H(g), H(b)]),
    opacity: RAMP,
  },
  bone: {
    colors: [[0, 0, 0, 0], [0.365079, 0.319444, 0.319444, 0.444444],
      [0.746032, 0.652778, 0.777778, 0.777778], [1, 1, 1, 1]],
    opacity: RAMP,
  },
  'cool-warm': {
    colors: [[0, 59, 76, 192], [0.125, 98, 130, 234], [0.25, 141, 176, 254], [0.375, 184, 208, 249],
      [0.5, 221, 221, 221], [0.625, 245, 196, 173], [0.75, 244, 154, 123], [0.875, 222, 96, 77],
      [1, 180, 4, 38]].map(([t, r, g, b]) => [t, H(r), H(g), H(b)]),
    opacity: [[0, 1], [0.5, 0], [1, 1]],
  },
  'ct-bone': {
    colors: [[0, 0, 0, 0], [0.38, 0.55, 0.25, 0.15], [0.433, 0.9, 0.82, 0.68], [0.667, 1, 1, 0.9], [1, 1, 1, 1]],
    opacity: [[0, 0], [0.38, 0], [0.433, 0.35], [0.667, 0.8], [1, 1]],
  },
  'ct-soft-tissue': {
    colors: [[0, 0, 0, 0], [0.15, 0.55, 0.45, 0.2], [0.35, 0.6, 0.3, 0.2], [0.5, 0.8, 0.35, 0.3],
      [0.7, 0.95, 0.6, 0.5], [1, 1, 0.95, 0.9]],
    opacity: [[0, 0], [0.15, 0], [0.35, 0.05], [0.5, 0.25], [0.7, 0.5], [1, 0.9]],
  },
  'ct-muscle': {
    colors: [[0, 0, 0, 0], [0.25, 0.5, 0.2, 0.15], [0.4, 0.75, 0.25, 0.2], [0.5, 0.9, 0.4, 0.3],
      [0.75, 0.95, 0.85, 0.75], [1, 1, 1, 1]],
    opacity: [[0, 0], [0.25, 0], [0.4, 0.4], [0.5, 0.6], [0.75, 0.8], [1, 1]],
  },
  'mr-default': {
    colors: [[0, 0, 0, 0], [0.1, 0.1, 0.1, 0.1], [0.4, 0.55, 0.5, 0.45], [0.7, 0.85, 0.8, 0.75], [1, 1, 1, 1]],
    opacity: [[0, 0], [0.1, 0], [0.4, 0.3], [0.7, 0.6], [1, 0.8]],
  },
  'mr-angio': {
    colors: [[0, 0, 0, 0], [0.35, 0.3, 0, 0], [0.55, 0.85, 0.15, 0.05], [0.8, 1, 0.7, 0.3], [1, 1, 1, 0.9]],
    opacity: [[0, 0], [0.35, 0], [0.55, 0.3], [0.8, 0.8], [1, 1]],
  },
};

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

export function fromPreset(name, serverPresets = []) {
  const fromServer = serverPresets.find((p) => typeof p === 'object' && p && (p.name ?? p.Name) === name);
  if (fromServer && Array.isArray(fromServer.RGBPoints)) return { ...fromParaView(fromServer).tf, name };
  const b = BUILTIN[name];
  if (!b) return { name, colors: BUILTIN.grey.colors.map((p) => p.slice()), opacity: RAMP.map((p) => p.slice()), unknown: true };
  return { name, colors: b.colors.map((p) => p.slice()), opacity: b.opacity.map((p) => p.slice()) };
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
