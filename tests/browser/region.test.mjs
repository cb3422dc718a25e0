// Browser tests of looking inside (issue 13): the crop box's sliders and
// the clip planes' controls (they change the picture and the session's
// region.crop / region.clip, the Options panel shows the same text, a
// reset gives back the uncut picture byte for byte, planes follow the
// camera when they face the viewer), the region's outline on the slice
// views, label names under the pointer on a slice (the server's probe),
// the per-label visibility switches (labels.hide), and axe-core on the new
// controls.  Real chromium against a real `shearcast serve` on loopback.
//
// The volume is written here: an ellipsoid split into octants, label
// 1 + (x > 0) + 2·(y > 0) + 4·(z > 0) in RAS millimetres from its centre
// (0 outside), stored LPS (both in-plane axes reversed, the sform saying
// so) so that a page or server that ignored the transform would name the
// wrong octant, with an ITK-SNAP table beside it (atlas.txt) naming each
// octant by its sides.
//
//   node tests/browser/region.test.mjs [path/to/shearcast]

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { preflight } from './preflight.mjs';
import { frames, settled, serverState, stillPNG, writeLpsNifti } from './page.mjs';

const { bin, artifacts, axePath } = preflight();
const { serve, launch } = await import('./brain-page.mjs');

// ---- the volume ---------------------------------------------------------
const [NX, NY, NZ] = [40, 48, 36];
const mm = (r, n) => r - (n - 1) / 2;   // RAS grid index → mm from the centre
const SIDES = [['left', 'right'], ['posterior', 'anterior'], ['inferior', 'superior']];
const octant = (x, y, z) => 1 + (x > 0) + 2 * (y > 0) + 4 * (z > 0);
const nameOf = (l) => [0, 1, 2].map((a) => SIDES[a][((l - 1) >> a) & 1]).join('_');

function label(r0, r1, r2) {
  const x = mm(r0, NX), y = mm(r1, NY), z = mm(r2, NZ);
  return (x / 19) ** 2 + (y / 23) ** 2 + (z / 17) ** 2 <= 1 ? octant(x, y, z) : 0;
}

function writeAtlas(dir) {
  writeLpsNifti(path.join(dir, 'atlas.nii'), NX, NY, NZ, label);
  // ITK-SNAP: IDX R G B A VIS MSH "NAME"
  const rows = ['0 0 0 0 0 0 0 "Clear Label"'];
  for (let l = 1; l <= 8; l++) rows.push(`${l} ${(l * 53) % 256} ${(l * 97) % 256} ${(l * 151) % 256} 1 1 1 "${nameOf(l)}"`);
  fs.writeFileSync(path.join(dir, 'atlas.txt'), `${rows.join('\n')}\n`);
}

// ---- page helpers (as anatomy.test.mjs) -----------------------------------
let tmp, data, server, url, browser, context, page;
const pageErrors = [];

async function shot(p, name) { await p.screenshot({ path: path.join(artifacts, `region-${name}.png`) }); }

// The number of pixels of the last still that are not black.
const litPixels = (p) => p.evaluate(async () => {
  const bmp = await createImageBitmap(new Blob([window.shearcast.lastStill], { type: 'image/png' }), { colorSpaceConversion: 'none', premultiplyAlpha: 'none' });
  const c = new OffscreenCanvas(bmp.width, bmp.height), x = c.getContext('2d');
  x.drawImage(bmp, 0, 0);
  const d = x.getImageData(0, 0, bmp.width, bmp.height).data;
  let n = 0;
  for (let i = 0; i < d.length; i += 4) if (d[i] || d[i + 1] || d[i + 2]) n++;
  return n;
});

// Runs fn (an action on the page), then waits for the still of its change.
async function after_(p, fn) {
  const since = await frames(p);
  await fn();
  await settled(p, { since });
}

const optionText = (p, key) => p.$eval(`.param[data-param="${key}"] input`, (e) => e.value);

before(async () => {
  tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'sc-region-'));
  data = path.join(tmp, 'data');
  fs.mkdirSync(data);
  writeAtlas(data);
  ({ server, url } = serve(bin, data));
  url = await url;
  browser = await launch(['--disable-gpu', '--disable-sync', '--disable-default-apps']);
  context = await browser.newContext({ viewport: { width: 1280, height: 900 }, deviceScaleFactor: 1 });
  page = await context.newPage();
  page.on('pageerror', (e) => pageErrors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') pageErrors.push(`console: ${m.text()}`); });
  await page.goto(url);
  await page.waitForFunction(() => window.shearcast?.hello, null, { timeout: 30000 });
  await after_(page, async () => {
    await page.selectOption('#volume-select', 'atlas.nii');
    await page.click('#volume-open');
    await page.waitForFunction(() => window.shearcast.volumeOpen && window.shearcast.model.volume?.name === 'atlas.nii', null, { timeout: 30000 });
  });
  // MIP in grey over the data range, seen from above
  await after_(page, async () => {
    await page.selectOption('select[data-stage="integrate"]', 'mip');
    await page.selectOption('#tf-preset', 'grey');
    await page.click('#win-auto');
    await page.evaluate(() => window.shearcast.setView([0, 0, 0]));
  });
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

let uncut;   // the still before any crop or clip

test('the crop sliders: the picture and region.crop change, the Options panel shows the same text, reset gives the uncut picture back', async () => {
  uncut = await stillPNG(page);
  const lit0 = await litPixels(page);
  assert.ok(lit0 > 500, `the atlas is visible (${lit0} pixels)`);
  // the sliders span the volume's indices
  const ranges = await page.$$eval('#region input[data-crop]', (es) => es.map((e) => [e.min, e.max, e.value].map(Number)));
  assert.deepEqual(ranges, [[0, 39, 0], [0, 39, 39], [0, 47, 0], [0, 47, 47], [0, 35, 0], [0, 35, 35]]);
  // I0 to 10 by the keyboard: ten steps right
  const i0 = page.locator('#region input[data-crop="0"]');
  await after_(page, async () => {
    await i0.focus();
    for (let n = 0; n < 10; n++) await i0.press('ArrowRight');
  });
  let st = await serverState(page);
  assert.equal(st.params['region.crop'], '10,39,0,47,0,35', 'the session crops i from 10');
  assert.equal(await optionText(page, 'region.crop'), '10,39,0,47,0,35', 'the Options panel shows the same crop');
  const cropped = await stillPNG(page);
  assert.ok(!cropped.equals(uncut), 'the picture changed');
  const lit1 = await litPixels(page);
  assert.ok(lit1 < lit0 && lit1 > lit0 / 3, `fewer pixels lit: ${lit0} → ${lit1}`);
  // K1 down to 20 (End then steps left): the box is cut from above too
  const k1 = page.locator('#region input[data-crop="5"]');
  await after_(page, async () => {
    await k1.focus();
    for (let n = 0; n < 15; n++) await k1.press('ArrowLeft');
  });
  st = await serverState(page);
  assert.equal(st.params['region.crop'], '10,39,0,47,0,20');
  // the Options panel's text is the same parameter: typing there moves the sliders
  await after_(page, async () => {
    const f = page.locator('.param[data-param="region.crop"] input');
    await f.fill('0,19,0,47,0,35');
    await f.press('Enter');
  });
  assert.deepEqual(await page.$$eval('#region input[data-crop]', (es) => es.map((e) => Number(e.value))), [0, 19, 0, 47, 0, 35],
    'the sliders follow the crop typed in the Options panel');
  assert.equal((await serverState(page)).params['region.crop'], '0,19,0,47,0,35');
  // a slider pushed past the other end takes it along (no empty range)
  await after_(page, async () => {
    await i0.focus();
    await i0.press('End');
  });
  assert.equal((await serverState(page)).params['region.crop'], '39,39,0,47,0,35', 'I0 = 39 pushes I1 to 39');
  await shot(page, 'crop');
  // reset: the whole volume, the uncut picture byte for byte
  await after_(page, () => page.click('#region button:text("Reset crop")'));
  assert.equal((await serverState(page)).params['region.crop'], '');
  assert.equal(await optionText(page, 'region.crop'), '');
  assert.ok((await stillPNG(page)).equals(uncut), 'after the reset the still is the uncut one, byte for byte');
});

test('the crop box on the slice views: its outline is the box where it meets each plane', async () => {
  // the slices beside it make the 3-D view narrower: its uncut picture again
  await after_(page, () => page.click('#layout-slices'));
  await page.waitForFunction(() => window.shearcast.slices.panes.every((p) => p.header && !p.inflight), null, { timeout: 30000 });
  uncut = await stillPNG(page);
  const i0 = page.locator('#region input[data-crop="0"]'), j1 = page.locator('#region input[data-crop="3"]');
  await after_(page, async () => {
    await i0.focus();
    for (let n = 0; n < 10; n++) await i0.press('ArrowRight');
    await j1.focus();
    for (let n = 0; n < 8; n++) await j1.press('ArrowLeft');
  });
  assert.equal((await serverState(page)).params['region.crop'], '10,39,0,39,0,35');
  const boxes = await page.evaluate(() => Object.fromEntries(window.shearcast.slices.panes.map((p) => {
    const o = p.outline;
    if (!o) return [p.plane, null];
    const us = o.map((q) => q[0]), vs = o.map((q) => q[1]);
    return [p.plane, [Math.min(...us), Math.max(...us), Math.min(...vs), Math.max(...vs)].map((x) => Math.round(x * 1e6) / 1e6)];
  })));
  // stored LPS: file i runs along −x, j along −y; the axial view's columns
  // run along −x (column u is i) and its rows along −y (row v is j)
  assert.deepEqual(boxes.axial, [9.5, 39.5, -0.5, 39.5], 'axial: i 10..39, j 0..39 in pixels');
  // coronal: columns −x (i), rows −z (k reversed): the whole height
  assert.deepEqual(boxes.coronal, [9.5, 39.5, -0.5, 35.5], 'coronal: i 10..39');
  // sagittal: columns −y (j), rows −z
  assert.deepEqual(boxes.sagittal, [-0.5, 39.5, -0.5, 35.5], 'sagittal: j 0..39');
  await shot(page, 'crop-slices');
  await after_(page, () => page.click('#region button:text("Reset crop")'));
  assert.ok(await page.evaluate(() => window.shearcast.slices.panes.every((p) => p.outline === null)), 'no outline without a region');
  assert.ok((await stillPNG(page)).equals(uncut));
});

test('a clip plane: towards the viewer, along an axis, moved by its slider, flipped, switched off, and a second one', async () => {
  const clip = async () => (await serverState(page)).params['region.clip'];
  // added: facing the viewer (the view from above: +z) through the centre
  await after_(page, () => page.click('#region button:text("Add plane")'));
  assert.equal(await clip(), '0,0,1,0', 'the plane faces the viewer (+z) through the centre');
  assert.equal(await optionText(page, 'region.clip'), '0,0,1,0', 'the Options panel shows the same planes');
  const half = await stillPNG(page);
  assert.ok(!half.equals(uncut), 'the upper half cut: the picture changed');
  // along x: the right half cut away
  const row = page.locator('#region fieldset.clip-plane').first();
  await after_(page, () => row.locator('select').selectOption('x'));
  assert.equal(await clip(), '1,0,0,0');
  const right = await litPixels(page), rightPNG = await stillPNG(page);
  const dist = row.locator('input[type="range"]');
  // its slider runs over the volume's extent along x (voxel edges: ±20 mm)
  assert.deepEqual(await dist.evaluate((e) => [Number(e.min), Number(e.max)]), [-20, 20]);
  // End: the plane past the volume keeps all of it: the uncut picture
  await after_(page, async () => { await dist.focus(); await dist.press('End'); });
  assert.equal(await clip(), '1,0,0,20');
  assert.ok((await stillPNG(page)).equals(uncut), 'a plane past the volume cuts nothing, byte for byte');
  // Home: nothing kept, a black picture
  await after_(page, () => dist.press('Home'));
  assert.equal(await clip(), '1,0,0,-20');
  assert.equal(await litPixels(page), 0, 'a plane before the volume keeps nothing');
  // back to the centre with the keyboard (PageUp: a tenth of the range),
  // one small step each way, then flip
  await after_(page, async () => {
    for (let n = 0; n < 5; n++) await dist.press('PageUp');
    await dist.press('ArrowRight');
  });
  assert.ok(Math.abs(Number((await clip()).split(',')[3]) - 0.1) < 1e-6, 'an arrow key moves the plane by 0.1 mm (1/400 of the range)');
  await after_(page, () => dist.press('ArrowLeft'));
  const c = await clip();
  assert.match(c, /^1,0,0,-?\d/, c);
  assert.ok(Math.abs(Number(c.split(',')[3])) < 1e-6, `the plane back at the centre: ${c}`);
  assert.equal(await litPixels(page), right, 'the same half as before');
  await after_(page, () => row.locator('input[type="checkbox"]').nth(1).check());
  assert.match(await clip(), /^-1,0,0,-?0$/, 'flipped: the other side kept');
  const left = await litPixels(page), leftPNG = await stillPNG(page);
  assert.ok(left > 0 && !leftPNG.equals(rightPNG), 'the other half shows');
  // a second plane (facing the viewer: the upper half): both in
  // region.clip, ';' between them
  await after_(page, () => page.click('#region button:text("Add plane")'));
  const two = await clip();
  assert.equal(two, '-1,0,0,0;0,0,1,0');
  assert.ok(!(await stillPNG(page)).equals(leftPNG), 'two planes cut more');
  await shot(page, 'clip');
  // off: the plane stays in the panel, not in the session
  await after_(page, () => page.locator('#region fieldset.clip-plane').nth(1).locator('legend input[type="checkbox"]').uncheck());
  assert.equal((await clip()).split(';').length, 1);
  // remove all: the uncut picture
  await after_(page, () => page.click('#region button:text("Remove all")'));
  assert.equal(await clip(), '');
  assert.ok((await stillPNG(page)).equals(uncut), 'no planes: the uncut picture, byte for byte');
});

test('a plane facing the viewer follows the camera', async () => {
  const clip = async () => (await serverState(page)).params['region.clip'];
  await after_(page, () => page.click('#region button:text("Add plane")'));
  assert.equal(await clip(), '0,0,1,0');
  // the viewer at the patient's left (az 90): the plane's normal is −x
  await after_(page, () => page.evaluate(() => window.shearcast.setView([90, 0, 0])));
  const c = (await clip()).split(',').map(Number);
  assert.ok(Math.abs(c[0] + 1) < 1e-9 && Math.abs(c[1]) < 1e-9 && Math.abs(c[2]) < 1e-9 && Math.abs(c[3]) < 1e-9, `normal −x: ${c}`);
  // the same state as a typed plane: one truth, the text
  assert.equal(await optionText(page, 'region.clip'), await clip());
  await after_(page, async () => {
    await page.click('#region button:text("Remove all")');
    await page.evaluate(() => window.shearcast.setView([0, 0, 0]));
  });
  assert.ok((await stillPNG(page)).equals(uncut));
});

// Moves the pointer over patient point q of a slice pane.
async function hover(p, plane, q) {
  const at = await p.evaluate(([plane, q]) => {
    const s = window.shearcast.slices, pane = s.pane(plane);
    const c = s.toImage(pane, q), L = s.layout(pane);
    const r = pane.canvas.getBoundingClientRect(), k = r.width / pane.canvas.width;
    return { x: r.left + (L.ox + (c[0] + 0.5) * L.s) * k, y: r.top + (L.oy + (c[1] + 0.5) * L.s) * k };
  }, [plane, q]);
  await p.mouse.move(at.x, at.y);
}

// The colour drawn in a slice pane at patient point q, once its reply says
// it is coloured by `classify` and nothing is on its way.
async function paneColour(p, plane, q, classify) {
  await p.waitForFunction(([pl, c]) => {
    const pane = window.shearcast.slices.pane(pl);
    return pane.header?.classify === c && !pane.inflight && !pane.dirty;
  }, [plane, classify], { timeout: 30000 });
  return p.evaluate(([pl, q]) => {
    const s = window.shearcast.slices, pane = s.pane(pl);
    const c = s.toImage(pane, q), L = s.layout(pane);
    const d = pane.ctx.getImageData(Math.floor(L.ox + (c[0] + 0.5) * L.s), Math.floor(L.oy + (c[1] + 0.5) * L.s), 1, 1).data;
    return [d[0], d[1], d[2]];
  }, [plane, q]);
}
const tableRGB = (l) => [(l * 53) % 256, (l * 97) % 256, (l * 151) % 256];

const probeText = (p, plane) => p.$eval(`.slice-view[data-plane="${plane}"] .slice-probe`, (e) => e.value);

test('the label under the pointer: its name and value from the volume\'s table, the voxel the slice shows', async () => {
  const table = await page.evaluate(() => window.shearcast.model.labels);
  assert.equal(table.length, 9, 'the table beside atlas.nii: 0 and the eight octants');
  // the axial slice through the centre (z = 0: halfway between two voxels,
  // shown as the one above, z = 0.5), at x = 8.5, y = 10.5 mm: right,
  // anterior, superior, label 8; stored LPS it is file voxel (11, 13, 18)
  await hover(page, 'axial', [8.5, 10.5, 0]);
  await page.waitForFunction(() => /label/.test(document.querySelector('.slice-view[data-plane="axial"] .slice-probe').value), null, { timeout: 10000 });
  assert.equal(await probeText(page, 'axial'), 'right_anterior_superior · label 8 (11, 13, 18)');
  // the opposite corner of the plane: left, posterior, still superior
  await hover(page, 'axial', [-8.5, -10.5, 0]);
  await page.waitForFunction(() => /label 5/.test(document.querySelector('.slice-view[data-plane="axial"] .slice-probe').value), null, { timeout: 10000 });
  assert.equal(await probeText(page, 'axial'), 'left_posterior_superior · label 5 (28, 34, 18)');
  // the coronal slice below the centre: inferior
  const zc = -6.5;
  await hover(page, 'coronal', [-3.5, 0, zc]);
  await page.waitForFunction(() => /label/.test(document.querySelector('.slice-view[data-plane="coronal"] .slice-probe').value), null, { timeout: 10000 });
  // the coronal slice's y is its position (the centre: 0, shown as y = 0.5, anterior)
  assert.equal(await probeText(page, 'coronal'), `left_anterior_inferior · label ${octant(-1, 1, -1)} (${NX - 1 - (19.5 - 3.5)}, ${NY - 1 - 24}, ${17.5 + zc})`);
  // outside the ellipsoid: the background's own name
  await hover(page, 'axial', [19.5, 23.5, 0]);
  await page.waitForFunction(() => /Clear Label/.test(document.querySelector('.slice-view[data-plane="axial"] .slice-probe').value), null, { timeout: 10000 });
  await shot(page, 'hover');
  // the pointer gone: the readout goes
  await page.mouse.move(5, 5);
  await page.waitForFunction(() => document.querySelector('.slice-view[data-plane="axial"] .slice-probe').value === '', null, { timeout: 10000 });
  // the keyboard: a step through the axial slices names the voxel at the crosshair
  const ax = page.locator('.slice-view[data-plane="axial"] canvas');
  await ax.focus();
  await ax.press('ArrowDown');
  await page.waitForFunction(() => /label/.test(document.querySelector('.slice-view[data-plane="axial"] .slice-probe').value), null, { timeout: 10000 });
  assert.match(await probeText(page, 'axial'), /_inferior · label [1-4] /, 'one step down from the centre is inferior');
});

test('per-label visibility: the switches edit labels.hide, the picture follows', async () => {
  assert.ok(await page.$eval('#labels-panel', (e) => !e.hidden), 'a volume with a table shows the label panel');
  const names = await page.$$eval('#labels-list li', (ls) => ls.map((l) => l.textContent.trim()));
  assert.deepEqual(names, ['0 Clear Label', ...[1, 2, 3, 4, 5, 6, 7, 8].map((l) => `${l} ${nameOf(l)}`)]);
  // the classifier is not labels yet: the button says how to get there
  assert.ok(await page.$eval('#labels-use', (e) => !e.hidden));
  await after_(page, async () => {
    await page.click('#labels-use');
    await page.selectOption('select[data-stage="integrate"]', 'ea');
  });
  let st = await serverState(page);
  assert.equal(st.handlers.classify, 'labels');
  assert.ok(await page.$eval('#labels-use', (e) => e.hidden));
  // 0 is hidden by default: its switch is off, the others on
  assert.deepEqual(await page.$$eval('#labels-list input', (b) => b.map((x) => x.checked)), [false, true, true, true, true, true, true, true, true]);
  const all = await stillPNG(page);
  // the slices take the label colours too: label 8 where the pointer named
  // it, the axial slice back through the centre (the test before stepped down)
  await page.locator('.slice-view[data-plane="axial"] canvas').press('ArrowUp');
  await page.waitForFunction(() => window.shearcast.slices.pane('axial').header.position === 0, null, { timeout: 30000 });
  assert.deepEqual(await paneColour(page, 'axial', [8.5, 10.5, 0], 'labels'), tableRGB(8), 'the axial slice shows label 8 in its table colour');
  // hide the four superior octants (from above, all that is seen)
  await after_(page, async () => { for (const l of [5, 6, 7, 8]) await page.locator(`#labels-list input[data-value="${l}"]`).uncheck(); });
  await page.waitForFunction(() => window.shearcast.slices.labelLook?.includes('0,5-8'));
  assert.deepEqual(await paneColour(page, 'axial', [8.5, 10.5, 0], 'labels'), [0, 0, 0], 'a hidden label is black in the slices too');
  st = await serverState(page);
  assert.equal(st.params['labels.hide'], '0,5-8');
  assert.equal(await optionText(page, 'labels.hide'), '0,5-8', 'the Options panel shows the same text');
  assert.ok(!(await stillPNG(page)).equals(all), 'the picture changed');
  // the Options panel's text moves the switches
  await after_(page, async () => {
    const f = page.locator('.param[data-param="labels.hide"] input');
    await f.fill('0,2,7-8');
    await f.press('Enter');
  });
  assert.deepEqual(await page.$$eval('#labels-list input', (b) => b.map((x) => x.checked)), [false, true, false, true, true, true, true, false, false]);
  // show all again: the picture of before, byte for byte (0 is in the table too)
  await after_(page, async () => {
    await page.click('#labels-show-all');
    await page.locator('#labels-list input[data-value="0"]').uncheck();
  });
  assert.equal((await serverState(page)).params['labels.hide'], '0');
  assert.ok((await stillPNG(page)).equals(all), 'all labels shown: the picture of before');
  // the filter narrows the list
  await page.fill('#labels-filter', 'anterior_superior');
  assert.deepEqual(await page.$$eval('#labels-list li:not([hidden])', (ls) => ls.map((l) => l.dataset.value)), ['7', '8']);
  await page.fill('#labels-filter', '');
  await shot(page, 'labels');
});

test('the new controls are labelled and keyboard reachable; axe-core finds no serious or critical violations', async () => {
  // a clip plane present, so its controls are checked too
  await after_(page, () => page.click('#region button:text("Add plane")'));
  const unlabelled = await page.$$eval('#region input, #region select, #region button, #labels-panel input, #labels-panel button:not([hidden])', (es) => es
    .filter((e) => !(e.labels?.length || e.getAttribute('aria-label') || e.textContent.trim()))
    .map((e) => e.outerHTML.slice(0, 80)));
  assert.deepEqual(unlabelled, []);
  const unreachable = await page.$$eval('#region input, #region select, #region button', (es) => es
    .filter((e) => e.tabIndex < 0).map((e) => e.outerHTML.slice(0, 80)));
  assert.deepEqual(unreachable, []);
  // Tab from the last crop slider (Reset crop is disabled without a crop)
  // reaches the plane's controls
  await page.focus('#region input[data-crop="5"]');
  await page.keyboard.press('Tab');
  assert.equal(await page.evaluate(() => document.activeElement.closest('fieldset.clip-plane') !== null), true, 'Tab goes on to the first plane');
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
});

test('another volume: the crop and planes of the old one are dropped', async () => {
  // the plane of the test before is on
  assert.notEqual((await serverState(page)).params['region.clip'], '');
  await after_(page, async () => {
    await page.selectOption('#volume-select', 'demo:shepp-logan');
    await page.click('#volume-open');
    await page.waitForFunction(() => window.shearcast.model.volume?.name === 'demo:shepp-logan' && window.shearcast.model.space === 'voxel', null, { timeout: 30000 });
  });
  const st = await serverState(page);
  assert.equal(st.params['region.clip'], '');
  assert.equal(st.params['region.crop'], '');
  assert.equal(await page.$$eval('#region fieldset.clip-plane', (f) => f.length), 0);
  assert.ok(await page.$eval('#labels-panel', (e) => e.hidden), 'no table: no label panel');
});

test('no script errors in the page', () => {
  const real = pageErrors.filter((e) => !/WebSocket|ERR_CONNECTION_REFUSED|Failed to load resource/.test(e));
  assert.deepEqual(real, []);
});
