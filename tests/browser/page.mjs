import fs from 'node:fs';

// What the browser tests ask of the page (window.shearcast, the test hook
// of web/app.js), in one place: the frame count, a settled still, the
// server's state, the last still's PNG bytes; and what they decode and
// write: a PNG through the browser, an LPS test volume.

export const frames = (p) => p.evaluate(() => window.shearcast.frames);

// Waits until the page is quiet and its last frame is a still newer than
// frame `since` that answers the page's last set.
export async function settled(p, { since = 0, timeout = 60000 } = {}) {
  await p.waitForFunction((since) => {
    const s = window.shearcast, h = s.lastHeader;
    return s.quiet && h && h.quality === 'still' && s.frames > since && (h.id === null || h.id >= s.lastSetId);
  }, since, { timeout, polling: 50 });
}

// The server's state, asked for on the page's own connection.
export async function serverState(p) {
  return p.evaluate(() => new Promise((resolve, reject) => {
    const ws = window.shearcast.conn.ws, id = `test-get-${Math.random()}`;
    const onmsg = (ev) => {
      if (typeof ev.data !== 'string') return;
      const m = JSON.parse(ev.data);
      if (m.type === 'state' && m.id === id) { ws.removeEventListener('message', onmsg); resolve(m); }
    };
    ws.addEventListener('message', onmsg);
    ws.send(JSON.stringify({ type: 'get', id }));
    setTimeout(() => reject(new Error('no state reply')), 30000);
  }));
}

// The PNG bytes of the last still the page received.
export async function stillPNG(p) {
  return Buffer.from(await p.evaluate(() => {
    const u = window.shearcast.lastStill;
    let s = '';
    for (let i = 0; i < u.length; i += 0x8000) s += String.fromCharCode(...u.subarray(i, i + 0x8000));
    return btoa(s);
  }), 'base64');
}

// A PNG decoded by the page's browser (the viewer's own decoder):
// {w, h, data (RGBA)}.
export async function decodePNG(p, bytes) {
  const r = await p.evaluate(async (b64) => {
    const bin = atob(b64);
    const u = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) u[i] = bin.charCodeAt(i);
    const bmp = await createImageBitmap(new Blob([u], { type: 'image/png' }), { colorSpaceConversion: 'none', premultiplyAlpha: 'none' });
    const c = new OffscreenCanvas(bmp.width, bmp.height);
    const x = c.getContext('2d');
    x.drawImage(bmp, 0, 0);
    const d = x.getImageData(0, 0, bmp.width, bmp.height).data;
    let s = '';
    for (let i = 0; i < d.length; i += 0x8000) s += String.fromCharCode(...d.subarray(i, i + 0x8000));
    return { w: bmp.width, h: bmp.height, b64: btoa(s) };
  }, Buffer.from(bytes).toString('base64'));
  return { w: r.w, h: r.h, data: Buffer.from(r.b64, 'base64') };
}

// A uint8 NIfTI-1 volume of nx x ny x nz voxels stored LPS (the first two
// axes reversed against RAS, sform_code 1, the centre at the origin):
// voxel (a, b, c) holds value(nx - 1 - a, ny - 1 - b, c), value taking RAS
// indices.
export function writeLpsNifti(file, nx, ny, nz, value) {
  const h = Buffer.alloc(352);
  h.writeInt32LE(348, 0);
  h.writeInt16LE(3, 40);
  [nx, ny, nz, 1, 1, 1, 1].forEach((n, i) => h.writeInt16LE(n, 42 + 2 * i));
  h.writeInt16LE(2, 70);    // uint8
  h.writeInt16LE(8, 72);
  [1, 1, 1, 1].forEach((v, i) => h.writeFloatLE(v, 76 + 4 * i));
  h.writeFloatLE(352, 108);
  h.writeInt16LE(1, 254);   // sform_code: scanner
  const srow = [-1, 0, 0, (nx - 1) / 2, 0, -1, 0, (ny - 1) / 2, 0, 0, 1, -(nz - 1) / 2];
  srow.forEach((v, i) => h.writeFloatLE(v, 280 + 4 * i));
  h.write('n+1\0', 344, 'latin1');
  const d = Buffer.alloc(nx * ny * nz);
  for (let c = 0; c < nz; c++) for (let b = 0; b < ny; b++) for (let a = 0; a < nx; a++) d[a + nx * (b + ny * c)] = value(nx - 1 - a, ny - 1 - b, c);
  fs.writeFileSync(file, Buffer.concat([h, d]));
}
