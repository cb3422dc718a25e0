// The contract's camera: R = Rz(roll)·Rx(el)·Ry(az), eye e = R·p, viewer at
// e.z = +inf, e.x right, e.y up (shared/CONTRACT.md, include/shearcast/view.h).
// Matrices are row-major arrays of 9 numbers.

const DEG = Math.PI / 180;

export function mul(A, B) {
  const C = new Array(9);
  for (let r = 0; r < 3; r++)
    for (let c = 0; c < 3; c++)
      C[3 * r + c] = A[3 * r] * B[c] + A[3 * r + 1] * B[3 + c] + A[3 * r + 2] * B[6 + c];
  return C;
}

export function fromView([az, el, roll]) {
  const a = az * DEG, b = el * DEG, c = roll * DEG;
  const Ry = [Math.cos(a), 0, Math.sin(a), 0, 1, 0, -Math.sin(a), 0, Math.cos(a)];
  const Rx = [1, 0, 0, 0, Math.cos(b), -Math.sin(b), 0, Math.sin(b), Math.cos(b)];
  const Rz = [Math.cos(c), -Math.sin(c), 0, Math.sin(c), Math.cos(c), 0, 0, 0, 1];
  return mul(Rz, mul(Rx, Ry));
}

// Inverse of fromView.  With s = sin, c = cos:
//   R[2][*] = (−cb·sa, sb, cb·ca), R[0][1] = −sc·cb, R[1][1] = cc·cb,
// so el = asin(R21), az = atan2(−R20, R22), roll = atan2(−R01, R11).  At
// el = ±90° (cb = 0) az and roll turn about the same axis: roll is taken as
// 0 and az = atan2(R02, R00).  Angles are rounded to 1e-9 degrees so that
// the axis views come out as exact integers.
export function toView(R) {
  const clean = (x) => {
    const r = Math.round(x * 1e6) / 1e6;
    return Object.is(r, -0) ? 0 : r;
  };
  const s = Math.max(-1, Math.min(1, R[7]));
  const el = Math.asin(s);
  let az, roll;
  if (Math.abs(s) > 1 - 1e-12) {
    roll = 0;
    az = Math.atan2(R[2], R[0]);
  } else {
    az = Math.atan2(-R[6], R[8]);
    roll = Math.atan2(-R[1], R[4]);
  }
  return [clean(az / DEG), clean(el / DEG), clean(roll / DEG)];
}

// Rotation by angle (radians) about the unit axis (x, y, z) (Rodrigues).
export function axisAngle([x, y, z], angle) {
  const c = Math.cos(angle), s = Math.sin(angle), t = 1 - c;
  return [
    t * x * x + c, t * x * y - s * z, t * x * z + s * y,
    t * x * y + s * z, t * y * y + c, t * y * z - s * x,
    t * x * z - s * y, t * y * z + s * x, t * z * z + c,
  ];
}

// Re-orthonormalizes R (Gram–Schmidt on its rows) against drift after many
// small rotations.
export function orthonormalize(R) {
  const r0 = [R[0], R[1], R[2]], r1 = [R[3], R[4], R[5]];
  const norm = (v) => { const n = Math.hypot(...v) || 1; return v.map((x) => x / n); };
  const a = norm(r0);
  const d = a[0] * r1[0] + a[1] * r1[1] + a[2] * r1[2];
  const b = norm([r1[0] - d * a[0], r1[1] - d * a[1], r1[2] - d * a[2]]);
  const c = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  return [...a, ...b, ...c];
}

// Shoemake's arcball: a point of the viewport (x right, y up, both in units
// of the ball's radius) lifted onto the unit sphere, or onto its rim when
// outside, so that dragging along the rim rolls.
function onBall(x, y) {
  const d = x * x + y * y;
  if (d <= 1) return [x, y, Math.sqrt(1 - d)];
  const n = Math.sqrt(d);
  return [x / n, y / n, 0];
}

// The eye-space rotation that a drag from (x0, y0) to (x1, y1) makes
// (coordinates as for onBall).  The new camera is trackball(...)·R: the
// object turns with the pointer, its front following the drag.
export function trackball(x0, y0, x1, y1) {
  const p = onBall(x0, y0), q = onBall(x1, y1);
  const axis = [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]];
  const n = Math.hypot(...axis);
  if (n < 1e-12) return [1, 0, 0, 0, 1, 0, 0, 0, 1];
  const dot = Math.max(-1, Math.min(1, p[0] * q[0] + p[1] * q[1] + p[2] * q[2]));
  return axisAngle(axis.map((v) => v / n), Math.acos(dot));
}

// The six axis views: the view whose front faces the given object axis.
// The object direction towards the viewer is R's third row:
// Ry(az) gives (−sin az, 0, cos az), Rx(el) (0, sin el, cos el).
export const AXIS_VIEWS = {
  '+x': [-90, 0, 0],
  '-x': [90, 0, 0],
  '+y': [0, 90, 0],
  '-y': [0, -90, 0],
  '+z': [0, 0, 0],
  '-z': [180, 0, 0],
};

// sc_fit_zoom: the bounding sphere of the box of voxel centres (slabs of 1)
// fits the smaller image side.
export function fitZoom(dims, spacing, width, height) {
  let d2 = 0;
  for (let a = 0; a < 3; a++) {
    const n = dims[a];
    const ext = (n <= 1 ? 1 : n - 1) * Math.abs(spacing?.[a] || 1);
    d2 += ext * ext;
  }
  const diam = Math.sqrt(d2);
  return diam > 0 ? Math.min(width, height) / diam : 1;
}
