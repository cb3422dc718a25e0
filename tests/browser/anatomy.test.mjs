// Browser tests of the patient's orientation in the page (issue 13): the
// orientation letters on the 3-D view's edges, the six named-view buttons,
// the linked slice views (crosshair, window by dragging, their letters),
// and an axe-core run with the slices shown.  Real chromium against a real
// `shearcast serve` on loopback, as client.test.mjs.
//
// The volume is written here: a head (an ellipsoid of 60) with a bright
// marker (250) in the patient's right-anterior-superior corner, stored LPS
// (both in-plane axes reversed, the sform saying so), so a page that
// ignored the transform would show the marker on the wrong side.
//
//   node tests/browser/anatomy.test.mjs [path/to/shearcast]

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { preflight } from './preflight.mjs';
import { frames, settled, serverState, stillPNG, decodePNG, writeLpsNifti } from './page.mjs';

const { bin, artifacts, axePath } = preflight();
const { serve, launch } = await import('./brain-page.mjs');

// ---- the volume ---------------------------------------------------------
// RAS grid (r0, r1, r2) at 1 mm, centred: x = r0 − (NX−1)/2, ...; stored
// LPS: file index (a, b, c) = (NX−1−r0, NY−1−r1, r2).
const [NX, NY, NZ] = [40, 48, 36];
const MARK = { x: [28, 34], y: [34, 41], z: [25, 31] };   // RAS grid ranges
const mm = (r, n) => r - (n - 1) / 2;
const MARK_MM = { x: (mm(28, NX) + mm(34, NX)) / 2, y: (mm(34, NY) + mm(41, NY)) / 2, z: (mm(25, NZ) + mm(31, NZ)) / 2 };

function anatomy(r0, r1, r2) {
  if (r0 >= MARK.x[0] && r0 <= MARK.x[1] && r1 >= MARK.y[0] && r1 <= MARK.y[1] && r2 >= MARK.z[0] && r2 <= MARK.z[1]) return 250;
  const x = mm(r0, NX) / 19, y = mm(r1, NY) / 23, z = mm(r2, NZ) / 17;
  return x * x + y * y + z * z <= 1 ? 60 : 0;
}

function writeLPS(file) {
  writeLpsNifti(file, NX, NY, NZ, anatomy);
}

// ---- page helpers (as client.test.mjs) ------------------------------------
let tmp, data, server, url, browser, context, page;
const pageErrors = [];

async function newPage(ctx) {
  const p = await ctx.newPage();
  p.on('pageerror', (e) => pageErrors.push(e.message));
  p.on('console', (m) => { if (m.type() === 'error') pageErrors.push(`console: ${m.text()}`); });
  return p;
}
async function shot(p, name) { await p.screenshot({ path: path.join(artifacts, `anatomy-${name}.png`) }); }



// The centre of the pixels at least `min` of the brightest (the marker),
// relative to the image centre: x right, y down, in pixels.
function brightCentre(img, frac = 0.9) {
  let max = 0;
  for (let i = 0; i < img.data.length; i += 4) max = Math.max(max, img.data[i] + img.data[i + 1] + img.data[i + 2]);
  let n = 0, sx = 0, sy = 0;
  for (let y = 0; y < img.h; y++) for (let x = 0; x < img.w; x++) {
    const i = 4 * (y * img.w + x);
    if (img.data[i] + img.data[i + 1] + img.data[i + 2] >= frac * max) { n++; sx += x; sy += y; }
  }
  return { n, x: sx / n - img.w / 2, y: sy / n - img.h / 2 };
}

const edges = (p, box = '#viewer') => p.$$eval(`${box} .orient[data-edge]`, (es) => Object.fromEntries(es.map((e) => [e.dataset.edge, e.textContent])));

// `shearcast render` for a session state with a named view: the handlers,
// the non-default parameters of the active ones, the colour map by --tf.
function renderArgs(state, handlers, view, out) {
  const args = ['render', path.join(data, state.volume), '-o', out, '--size', `${state.size[0]}x${state.size[1]}`,
    '--view', view, '--mode', state.handlers.integrate, '--resample', state.handlers.resample,
    '--warp', state.handlers.warp, '--shade', state.handlers.shade, '--classify', state.handlers.classify];
  if (state.zoom) args.push('--zoom', String(state.zoom));
  if (state.engine) args.push('--engine', state.engine);
  const active = new Set(Object.entries(state.handlers).map(([s, h]) => `${s}.${h}`));
  for (const stage of handlers.stages) for (const h of stage.handlers) {
    if (!active.has(`${stage.name}.${h.name}`)) continue;
    for (const prm of h.params) {
      const key = `${h.name}.${prm.name}`;
      const v = state.params[key] ?? state.params[`${stage.name}.${key}`];
      if (v === null || v === undefined || v === prm.default) continue;
      if (key === 'lut.colormap') { args.push('--tf', v); continue; }
      args.push('--set', `${key}=${v}`);
    }
  }
  return args;
}

// MIP in grey over the data range: the marker is the brightest thing in
// every view, the head a dim grey.
async function plainMip(p) {
  const since = await frames(p);
  await p.selectOption('select[data-stage="integrate"]', 'mip');
  await p.selectOption('#tf-preset', 'grey');
  await p.click('#win-auto');
  await settled(p, { since });
}

async function openVolume(p, name) {
  const since = await frames(p);
  await p.selectOption('#volume-select', name);
  await p.click('#volume-open');
  await p.waitForFunction((n) => window.shearcast.volumeOpen && window.shearcast.model.volume?.name === n && window.shearcast.model.space, name, { timeout: 30000 });
  await settled(p, { since });
}

before(async () => {
  tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'sc-anatomy-'));
  data = path.join(tmp, 'data');
  fs.mkdirSync(data);
  writeLPS(path.join(data, 'head-lps.nii'));
  ({ server, url } = serve(bin, data));
  url = await url;
  browser = await launch(['--disable-gpu', '--disable-sync', '--disable-default-apps']);
  context = await browser.newContext({ viewport: { width: 1280, height: 860 }, deviceScaleFactor: 1 });
  page = await newPage(context);
  await page.goto(url);
  await page.waitForFunction(() => window.shearcast?.hello, null, { timeout: 30000 });
  await openVolume(page, 'head-lps.nii');
  await plainMip(page);
});

after(async () => {
  await browser?.close();
  if (server) {
    const done = new Promise((r) => server.once('exit', (code, sig) => r({ code, sig })));
    server.kill('SIGTERM');
    assert.deepEqual(await done, { code: 0, sig: null }, 'shearcast serve exits 0 on SIGTERM');
  }
  fs.rmSync(tmp, { recursive: true, force: true });
});

// The radiologist's expectation for each named view (issue 13): the letter
// on each edge.
const EXPECT = {
  anterior: { left: 'R', right: 'L', top: 'S', bottom: 'I' },
  posterior: { left: 'L', right: 'R', top: 'S', bottom: 'I' },
  left: { left: 'A', right: 'P', top: 'S', bottom: 'I' },
  right: { left: 'P', right: 'A', top: 'S', bottom: 'I' },
  superior: { left: 'L', right: 'R', top: 'A', bottom: 'P' },
  inferior: { left: 'R', right: 'L', top: 'A', bottom: 'P' },
};
const KEYS = { right: '1', left: '2', anterior: '3', posterior: '4', superior: '5', inferior: '6' };

test('hello carries the library\'s named views; the volume says it is in patient space', async () => {
  const views = await page.evaluate(() => window.shearcast.hello.views);
  assert.deepEqual(views.map((v) => v.name), ['anterior', 'posterior', 'left', 'right', 'superior', 'inferior']);
  // the CLI parses the same names: `render --view NAME` is tested against these angles below
  assert.equal(await page.evaluate(() => window.shearcast.model.space), 'patient');
  assert.equal(await page.evaluate(() => window.shearcast.model.info.orientation), 'LPS');
  const labels = await page.$$eval('#view-buttons button', (b) => b.map((x) => [x.textContent.trim()[0], x.querySelector('.sr')?.textContent]));
  assert.deepEqual(labels.map((l) => l[0]), ['R', 'L', 'A', 'P', 'S', 'I'], 'the buttons show the named views\' letters');
  assert.ok(labels.every((l) => /view$/.test(l[1] || '')), 'each has its whole name for a screen reader');
  assert.ok(await page.$eval('#orient-note', (e) => e.hidden), 'no voxel-axes note for an oriented volume');
});

for (const [name, want] of Object.entries(EXPECT)) {
  test(`the ${name} button: the picture of \`shearcast render --view ${name}\`, the letters a radiologist expects, the marker on the R/A/S sides`, async () => {
    const since = await frames(page);
    await page.click(`#view-buttons button[data-view="${name}"]`);
    await settled(page, { since });
    const st = await serverState(page);
    const named = await page.evaluate((n) => window.shearcast.hello.views.find((v) => v.name === n).view, name);
    assert.deepEqual(st.view, named, 'the server has the named view\'s angles');
    // the same picture as the CLI's --view NAME, byte for byte (a still is
    // what shearcast render writes for the same state)
    const out = path.join(tmp, `cli-${name}.png`);
    const handlers = await page.evaluate(() => window.shearcast.hello.handlers);
    execFileSync(bin, renderArgs(st, handlers, name, out));
    const still = await stillPNG(page);
    assert.ok(still.equals(fs.readFileSync(out)), `the page's still equals shearcast render --view ${name}`);
    // the letters
    assert.deepEqual(await edges(page), want, `letters of the ${name} view`);
    // the marker sits towards the edges lettered R, A or S
    const img = await decodePNG(page, still);
    const c = brightCentre(img);
    assert.ok(c.n > 4, 'the marker is visible');
    const e = await edges(page);
    const horiz = c.x < 0 ? e.left : e.right, vert = c.y < 0 ? e.top : e.bottom;
    assert.ok(Math.abs(c.x) > 5 && Math.abs(c.y) > 5, `the marker is off-centre (${c.x.toFixed(1)}, ${c.y.toFixed(1)})`);
    assert.match(horiz, /^[RAS]$/, `horizontally the marker is on the ${c.x < 0 ? 'left' : 'right'}, lettered ${horiz}`);
    assert.match(vert, /^[RAS]$/, `vertically the marker is on the ${c.y < 0 ? 'top' : 'bottom'}, lettered ${vert}`);
    if (name === 'anterior') await shot(page, 'anterior');
    // the key does the same
    await page.click(`#view-buttons button[data-view="superior"]`);
    await page.focus('#viewer-canvas');
    await page.keyboard.press(KEYS[name]);
    await page.waitForFunction((v) => JSON.stringify(window.shearcast.model.view) === JSON.stringify(v), named, { timeout: 10000 });
  });
}

test('letters follow the camera: an oblique view gets two letters, a roll turns them', async () => {
  let since = await frames(page);
  await page.evaluate(() => window.shearcast.setView([30, 0, 0]));
  await settled(page, { since });
  // Ry(30°): the screen's right is 0.87 x + 0.5 z
  assert.deepEqual(await edges(page), { left: 'LI', right: 'RS', top: 'A', bottom: 'P' });
  since = await frames(page);
  await page.evaluate(() => window.shearcast.setView([0, 0, 90]));
  await settled(page, { since });
  // Rz(90°): the screen's right is −y, its top +x
  assert.deepEqual(await edges(page), { left: 'A', right: 'P', top: 'R', bottom: 'L' }, 'superior rolled 90°');
  assert.match(await page.$eval('#viewer .orient-sr', (e) => e.textContent), /left edge anterior, right edge posterior, top right, bottom left/);
});

test('a volume without orientation: voxel-axis letters and a note, axis-view buttons', async () => {
  const since = await frames(page);
  await page.selectOption('#volume-select', 'demo:shepp-logan');
  await page.click('#volume-open');
  await page.waitForFunction(() => window.shearcast.model.space === 'voxel', null, { timeout: 30000 });
  await settled(page, { since });
  await page.click('#view-buttons button[data-view-key="5"]');
  await page.waitForFunction(() => JSON.stringify(window.shearcast.model.view) === '[0,0,0]');
  assert.deepEqual(await edges(page), { left: '−i', right: '+i', top: '+j', bottom: '−j' });
  assert.equal(await page.$eval('#orient-note', (e) => (e.hidden ? '' : e.textContent)), 'voxel axes: the file has no patient orientation');
  const labels = await page.$$eval('#view-buttons button', (b) => b.map((x) => x.textContent));
  assert.deepEqual(labels, ['+x', '−x', '+y', '−y', '+z', '−z']);
  await page.click('#view-buttons button[data-view-key="1"]');
  await page.waitForFunction(() => JSON.stringify(window.shearcast.model.view) === '[-90,0,0]', null, { timeout: 10000 });
  await openVolume(page, 'head-lps.nii');
  await plainMip(page);
});

// ---- slices ----------------------------------------------------------------

const paneInfo = (p) => p.evaluate(() => window.shearcast.slices.panes.map((x) => ({
  plane: x.plane, header: x.header, inflight: x.inflight, error: x.error,
})));

async function slicesQuiet(p, since = 0) {
  await p.waitForFunction((since) => {
    const s = window.shearcast.slices;
    return s.replies >= since + 1 && s.panes.every((x) => x.header && !x.inflight && !x.dirty);
  }, since, { timeout: 30000, polling: 50 });
}
const replies = (p) => p.evaluate(() => window.shearcast.slices.replies || 0);

// Bright (marker) pixels drawn in a pane's canvas.
async function brightInPane(p, plane) {
  return p.evaluate((plane) => {
    const pane = window.shearcast.slices.pane(plane);
    const d = pane.ctx.getImageData(0, 0, pane.canvas.width, pane.canvas.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] > 200 && d[i + 1] > 200 && d[i + 2] > 200) n++;
    return n;
  }, plane);
}

test('the slice views: axial, coronal and sagittal in the radiological layout, with their letters', async () => {
  await page.click('#layout-slices');
  assert.equal(await page.getAttribute('#layout-slices', 'aria-pressed'), 'true');
  await slicesQuiet(page);
  const panes = await paneInfo(page);
  assert.deepEqual(panes.map((x) => x.plane), ['axial', 'coronal', 'sagittal']);
  assert.deepEqual(await edges(page, '.slice-view[data-plane="axial"]'), { left: 'R', right: 'L', top: 'A', bottom: 'P' });
  assert.deepEqual(await edges(page, '.slice-view[data-plane="coronal"]'), { left: 'R', right: 'L', top: 'S', bottom: 'I' });
  assert.deepEqual(await edges(page, '.slice-view[data-plane="sagittal"]'), { left: 'A', right: 'P', top: 'S', bottom: 'I' });
  // through the centre: the marker is in none of them
  for (const x of panes) {
    assert.equal(x.header.position, 0, `${x.plane} through the centre`);
    assert.equal(await brightInPane(page, x.plane), 0, `no marker in the ${x.plane} slice through the centre`);
  }
  // each is `shearcast slice` of the same plane and window, byte for byte
  for (const x of panes) {
    const out = path.join(tmp, `slice-${x.plane}.png`);
    execFileSync(bin, ['slice', path.join(data, 'head-lps.nii'), '-o', out, '--plane', x.plane,
      '--window', x.header.window.join(',')]);
    const png = Buffer.from(await page.evaluate((pl) => {
      const u = window.shearcast.slices.pane(pl).png;
      let s = '';
      for (let i = 0; i < u.length; i += 0x8000) s += String.fromCharCode(...u.subarray(i, i + 0x8000));
      return btoa(s);
    }, x.plane), 'base64');
    assert.ok(png.equals(fs.readFileSync(out)), `the ${x.plane} view is shearcast slice --plane ${x.plane}`);
  }
  // the 3-D view is still there, narrower, and still renders
  const size = await page.evaluate(() => window.shearcast.model.size);
  assert.ok(size[0] > 200, `the 3-D view keeps ${size[0]} px`);
  await shot(page, 'slices');
});

test('a click on the axial slice moves the crosshair: the coronal and sagittal slices follow to the marker', async () => {
  // the axial slice at the marker's height first (the wheel steps through it)
  let since = await replies(page);
  const steps = Math.round(MARK_MM.z);
  const ax = page.locator('.slice-view[data-plane="axial"] canvas');
  await ax.focus();
  for (let i = 0; i < steps; i++) await page.keyboard.press('ArrowUp');
  await page.waitForFunction((z) => window.shearcast.slices.pane('axial').header?.position === z, steps, { timeout: 30000 });
  await slicesQuiet(page, since);
  assert.ok(await brightInPane(page, 'axial') > 0, 'the axial slice at the marker\'s height shows it');
  // where the marker's centre is drawn in the axial pane
  const at = await page.evaluate(([x, y]) => {
    const s = window.shearcast.slices, p = s.pane('axial');
    const q = s.toImage(p, [x, y, p.header.position]), L = s.layout(p);
    const r = p.canvas.getBoundingClientRect(), k = r.width / p.canvas.width;
    return { x: r.left + (L.ox + (q[0] + 0.5) * L.s) * k, y: r.top + (L.oy + (q[1] + 0.5) * L.s) * k };
  }, [MARK_MM.x, MARK_MM.y]);
  since = await replies(page);
  await page.mouse.click(at.x, at.y);
  await page.waitForFunction(() => {
    const s = window.shearcast.slices;
    return s.pane('coronal').header && s.pane('sagittal').header && Math.abs(s.pane('coronal').header.position - s.cross[1]) < 1e-9 &&
      Math.abs(s.pane('sagittal').header.position - s.cross[0]) < 1e-9 && s.cross[0] > 0;
  }, null, { timeout: 30000 });
  await slicesQuiet(page, since);
  const cross = await page.evaluate(() => window.shearcast.slices.cross);
  assert.ok(Math.abs(cross[0] - MARK_MM.x) < 1 && Math.abs(cross[1] - MARK_MM.y) < 1, `the crosshair at the marker: ${cross}`);
  assert.equal(cross[2], steps, 'the axial plane keeps its position');
  for (const pl of ['coronal', 'sagittal']) assert.ok(await brightInPane(page, pl) > 0, `the ${pl} slice now shows the marker`);
  // in the coronal slice the marker is on the screen's left (the patient's
  // right) and up (superior), where its letters say
  const cor = await page.evaluate(() => {
    const p = window.shearcast.slices.pane('coronal');
    const d = p.ctx.getImageData(0, 0, p.canvas.width, p.canvas.height).data;
    let n = 0, sx = 0, sy = 0;
    for (let y = 0; y < p.canvas.height; y++) for (let x = 0; x < p.canvas.width; x++) {
      const i = 4 * (y * p.canvas.width + x);
      if (d[i] > 200 && d[i + 1] > 200 && d[i + 2] > 200) { n++; sx += x; sy += y; }
    }
    return { x: sx / n - p.canvas.width / 2, y: sy / n - p.canvas.height / 2 };
  });
  assert.ok(cor.x < 0 && cor.y < 0, `coronal: the marker towards R (left) and S (top): ${JSON.stringify(cor)}`);
  await shot(page, 'crosshair');
});

test('dragging on a slice sets the window of all three (left–right: width, up–down: level)', async () => {
  const before = await page.evaluate(() => window.shearcast.slices.window.slice());
  const box = await page.locator('.slice-view[data-plane="sagittal"] canvas').boundingBox();
  const mean = (pl) => page.evaluate((pl) => {
    const p = window.shearcast.slices.pane(pl);
    const d = p.ctx.getImageData(0, 0, p.canvas.width, p.canvas.height).data;
    let s = 0;
    for (let i = 0; i < d.length; i += 4) s += d[i];
    return s / (d.length / 4);
  }, pl);
  const m0 = await mean('axial');
  // narrower: half the pane's width to the left takes half the data range off
  let since = await replies(page);
  const cx = box.x + box.width * 0.75, cy = box.y + box.height / 2;
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  for (let i = 1; i <= 10; i++) await page.mouse.move(cx - (box.width / 2) * (i / 10), cy);
  await page.mouse.up();
  await page.waitForFunction(() => window.shearcast.slices.panes.every((p) => p.header && !p.inflight && !p.dirty &&
    JSON.stringify(p.header.window) === JSON.stringify(window.shearcast.slices.window)), null, { timeout: 30000 });
  await slicesQuiet(page, since);
  const w1 = await page.evaluate(() => window.shearcast.slices.window.slice());
  const span = 250; // the data range 0..250
  assert.ok(Math.abs((w1[1] - w1[0]) - ((before[1] - before[0]) - span / 2)) < span * 0.02, `width ${before[1] - before[0]} → ${w1[1] - w1[0]}`);
  assert.ok(Math.abs((w1[0] + w1[1]) / 2 - (before[0] + before[1]) / 2) < span * 0.01, 'the level stays');
  const cross = await page.evaluate(() => window.shearcast.slices.cross.slice());
  // every pane shows its reply's window, and the picture changed: the head
  // (60) is now below the window (black)
  const m1 = await mean('axial');
  assert.ok(m1 < m0 * 0.8, `the axial slice got darker: mean ${m0.toFixed(1)} → ${m1.toFixed(1)}`);
  // up–down: the level (down: a higher level, darker)
  since = await replies(page);
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  for (let i = 1; i <= 5; i++) await page.mouse.move(cx, cy + (box.height / 5) * (i / 5));
  await page.mouse.up();
  await page.waitForFunction(() => window.shearcast.slices.panes.every((p) => p.header && !p.inflight && !p.dirty &&
    JSON.stringify(p.header.window) === JSON.stringify(window.shearcast.slices.window)), null, { timeout: 30000 });
  const w2 = await page.evaluate(() => window.shearcast.slices.window.slice());
  assert.ok(Math.abs((w2[1] - w2[0]) - (w1[1] - w1[0])) < 1e-6, 'the width stays');
  assert.ok((w2[0] + w2[1]) / 2 > (w1[0] + w1[1]) / 2 + span * 0.15, `the level went up: ${w1} → ${w2}`);
  assert.deepEqual(await page.evaluate(() => window.shearcast.slices.cross.slice()), cross, 'a drag does not move the crosshair');
  assert.match(await page.$eval('.slice-view[data-plane="axial"] .slice-caption', (e) => e.value), /W \d/);
  await shot(page, 'window');
});

test('axe-core finds no serious or critical violations with the slices shown, in either theme', async () => {
  await page.addScriptTag({ path: axePath });
  for (const scheme of ['light', 'dark']) {
    await page.emulateMedia({ colorScheme: scheme });
    const found = await page.evaluate(async () => {
      const r = await window.axe.run(document, { resultTypes: ['violations'] });
      return r.violations.filter((v) => v.impact === 'serious' || v.impact === 'critical')
        .map((v) => `${v.id} (${v.impact}): ${v.help} — ${v.nodes.slice(0, 4).map((n) => n.target.join(' ')).join('; ')}`);
    });
    assert.deepEqual(found, [], `${scheme} theme`);
  }
  await page.emulateMedia({ colorScheme: 'light' });
  // and the slices go away again
  await page.keyboard.press('Escape');
  await page.focus('#viewer-canvas');
  await page.keyboard.press('l');
  assert.equal(await page.getAttribute('#layout-slices', 'aria-pressed'), 'false');
  assert.ok(await page.$eval('#slices', (e) => e.hidden));
});

test('no script errors in the page', () => {
  const real = pageErrors.filter((e) => !/WebSocket|ERR_CONNECTION_REFUSED|Failed to load resource/.test(e));
  assert.deepEqual(real, []);
});
