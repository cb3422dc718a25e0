// Orientation letters (docs/rendering.md, patient space): which way of the
// patient (RAS: +x right, +y anterior, +z superior) each edge of a picture
// faces.  The 3-D view's edges come from the camera (R = fromView(view):
// row 0 is the object direction towards the screen's right, row 1 towards
// its top); a slice's from the col and row axes its reply carries.  A volume
// without an orientation is rendered in voxel space: its letters name the
// voxel axes (+i, −j, ...) instead.

import { fromView } from './rotation.js';

const PATIENT = [['R', 'L'], ['A', 'P'], ['S', 'I']];   // +axis, −axis
const VOXEL = [['+i', '−i'], ['+j', '−j'], ['+k', '−k']];
const WORDS = { R: 'right', L: 'left', A: 'anterior', P: 'posterior', S: 'superior', I: 'inferior' };

// The letters of direction d (object space): its components of at least
// MIN of its length, largest first ("L", "LA" for a view turned 30°).
export const MIN = 0.25;
export function letters(d, space = 'patient') {
  const n = Math.hypot(d[0], d[1], d[2]) || 1;
  const names = space === 'patient' ? PATIENT : VOXEL;
  return [0, 1, 2]
    .filter((a) => Math.abs(d[a]) / n >= MIN)
    .sort((a, b) => Math.abs(d[b]) - Math.abs(d[a]))
    .map((a) => names[a][d[a] > 0 ? 0 : 1])
    .join('');
}

// Words for a screen reader: "L" → "left", "+i" stays.
export function spoken(text) {
  return [...text].map((c) => WORDS[c] || c).join(' ').replace(/([+−]) /g, '$1');
}

const neg = (v) => v.map((x) => -x);

// The four edges of the 3-D view for camera view ([az, el, roll]).
export function viewEdges(view, space = 'patient') {
  const R = fromView(view);
  const right = [R[0], R[1], R[2]], up = [R[3], R[4], R[5]];
  return { left: letters(neg(right), space), right: letters(right, space), top: letters(up, space), bottom: letters(neg(up), space) };
}

// The four edges of a slice: col is the patient direction of its +column
// (rightwards), row of its +row (downwards).
export function sliceEdges(col, row, space = 'patient') {
  return { left: letters(neg(col), space), right: letters(col, space), top: letters(neg(row), space), bottom: letters(row, space) };
}

// Shows edges in the four .orient elements of box (data-edge = left, ...),
// and a sentence in its .sr element.
export function showEdges(box, edges, what = 'the image') {
  for (const e of box.querySelectorAll('.orient[data-edge]')) e.textContent = edges ? edges[e.dataset.edge] : '';
  const sr = box.querySelector('.orient-sr');
  if (sr) {
    sr.textContent = edges
      ? `Orientation of ${what}: left edge ${spoken(edges.left)}, right edge ${spoken(edges.right)}, top ${spoken(edges.top)}, bottom ${spoken(edges.bottom)}.`
      : '';
  }
}
