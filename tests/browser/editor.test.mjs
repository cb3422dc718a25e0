// Browser tests of the page as a person uses it (issue 15): the
// transfer-function editor in data units (ticks, hover readout, the table,
// refused typing, undo and redo, the opaque warning, one window for the
// editor and the Options panel), the Options panel's labels, the smaller
// fixes (the volume list, disconnected controls, focus, contrast, the
// phone: touch pan, density, tap targets; empty and unsupported files) and
// an axe-core run in both themes.  Real chromium against a real
// `shearcast serve` on loopback, as client.test.mjs (run after it by the
// same CTest entry, browser_client).
//
//   node tests/browser/editor.test.mjs [path/to/shearcast]

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { preflight } from './preflight.mjs';
import { frames, settled, serverState } from './page.mjs';

const brain = process.env.SC_BRAIN || '/usr/share/mricron/templates/ch2.nii.gz';
const { bin, artifacts, axePath } = preflight({ files: [[brain, 'apt-get install mricron-data']] });
const { brainFolder, serve, launch } = await import('./brain-page.mjs');

let data, server, url, browser, context, page;
const pageErrors = [];

async function newPage(ctx) {
  const p = await ctx.newPage();
  p.on('pageerror', (e) => pageErrors.push(e.message));
  p.on('console', (m) => { if (m.type() === 'error') pageErrors.push(`console: ${m.text()}`); });
  return p;
}

async function shot(p, name) { await p.screenshot({ path: path.join(artifacts, `editor-${name}.png`) }); }

// As client.test.mjs: nothing left to send and the still frame of the last
// `set` shown.

// Types into a field as a person does: the text, then Enter (a change).
async function type(p, sel, text) {
  const f = p.locator(sel);
  await f.fill(text);
  await f.press('Enter');
}

async function openBrain(p, mode = 'ea') {
  const since = await frames(p);
  await p.selectOption('#volume-select', data.name);
  await p.click('#volume-open');
  await p.waitForFunction(() => window.shearcast.volumeOpen && window.shearcast.tf.hist, null, { timeout: 30000 });
  await p.selectOption('select[data-stage="integrate"]', mode);
  await p.selectOption('#tf-preset', 'mr-default');
  await settled(p, { since });
}

before(async () => {
  data = brainFolder(brain, 'sc-editor-');
  ({ server, url } = serve(bin, data.data));
  url = await url;
  browser = await launch(['--disable-gpu', '--disable-sync', '--disable-default-apps']);
  context = await browser.newContext({ viewport: { width: 1280, height: 860 }, deviceScaleFactor: 1 });
  page = await newPage(context);
  await page.goto(url);
  await page.waitForFunction(() => window.shearcast?.hello, null, { timeout: 30000 });
  await openBrain(page);
});

after(async () => {
  await browser?.close();
  if (server) {
    const exit = new Promise((r) => server.once('exit', (code, sig) => r({ code, sig })));
    server.kill('SIGTERM');
    assert.deepEqual(await exit, { code: 0, sig: null }, 'shearcast serve exits 0 on SIGTERM');
  }
  fs.rmSync(data.data, { recursive: true, force: true });
});

// ---- the transfer-function editor in data units ----------------------------

test('the editor\'s axis has data-value ticks and the pointer reads value, opacity and voxel count', async () => {
  const st = await page.evaluate(() => ({ ticks: window.shearcast.tf.ticks, range: window.shearcast.model.info.range, hist: window.shearcast.tf.hist }));
  assert.ok(st.ticks.length >= 3, `ticks: ${st.ticks}`);
  for (const v of st.ticks) assert.ok(v >= st.range.min && v <= st.range.max && v % 10 === 0, `tick ${v} is a round data value in ${st.range.min} … ${st.range.max}`);
  // Hover over the value 100 (the axis is the data range: PAD = 6 px each side).
  const box = await page.locator('#tf-canvas').boundingBox();
  const x = 6 + (100 - st.range.min) / (st.range.max - st.range.min) * (box.width - 12);
  await page.mouse.move(box.x + x, box.y + box.height / 2);
  const text = await page.locator('#tf-readout').textContent();
  const m = /value ([\d.]+) · opacity ([\d.]+) · ([\d,]+) voxels/.exec(text);
  assert.ok(m, `readout: ${text}`);
  const v = Number(m[1]);
  assert.ok(Math.abs(v - 100) < 1, `the readout's value ${v} is where the pointer is (100)`);
  const n = st.hist.counts.length;
  const bin = Math.min(n - 1, Math.floor((v - st.hist.min) / (st.hist.max - st.hist.min) * n));
  assert.equal(Number(m[3].replace(/,/g, '')), st.hist.counts[bin], 'the voxel count is the histogram bin\'s');
  // The opacity is the curve's at that value (piecewise linear in t).
  const { pts, t } = await page.evaluate((v) => ({ pts: window.shearcast.tf.tf.opacity, t: window.shearcast.tf.tOfValue(v) }), v);
  const k = pts.findIndex((q) => q[0] > t);
  const want = k <= 0 ? pts[k < 0 ? pts.length - 1 : 0][1] : pts[k - 1][1] + (t - pts[k - 1][0]) / (pts[k][0] - pts[k - 1][0]) * (pts[k][1] - pts[k - 1][1]);
  assert.equal(m[2], want.toFixed(2), `the readout's opacity is the curve's at ${v}`);
  await shot(page, 'readout');
});

test('window typed in data units is the Options panel\'s window too; a reversed window is refused', async () => {
  let since = await frames(page);
  await type(page, '#win-lo', '40');
  await type(page, '#win-hi', '110');
  await settled(page, { since });
  let st = await serverState(page);
  assert.deepEqual([st.params['lut.lo'], st.params['lut.hi']], [40, 110], 'the server has the typed window');
  // The Options panel shows the same window, not "auto".
  const opt = await page.evaluate(() => ['lut.lo', 'lut.hi'].map((k) => {
    const row = document.querySelector(`.param[data-param="${k}"]`);
    return { value: Number(row.querySelector('input[type="number"]').value), auto: row.querySelector('input[type="checkbox"]').checked };
  }));
  assert.deepEqual(opt, [{ value: 40, auto: false }, { value: 110, auto: false }], 'the Options panel shows 40 … 110');
  // The other way: the Options panel's lut.hi moves the editor's window.
  since = await frames(page);
  await type(page, '.param[data-param="lut.hi"] input[type="number"]', '120');
  await settled(page, { since });
  assert.deepEqual(await page.evaluate(() => window.shearcast.tf.effectiveWindow), [40, 120], 'the editor follows the Options panel');
  assert.equal(await page.inputValue('#win-hi'), '120');
  // Whole values, not cut off: the field is wide enough for its text.
  const fits = await page.evaluate(() => ['win-lo', 'win-hi'].every((id) => {
    const f = document.getElementById(id);
    f.value = '-1024.25';
    const c = document.createElement('canvas').getContext('2d');
    const cs = getComputedStyle(f);
    c.font = `${cs.fontSize} ${cs.fontFamily}`;
    const room = f.clientWidth - parseFloat(cs.paddingLeft) - parseFloat(cs.paddingRight) - 18; // the spin buttons
    return c.measureText(f.value).width <= room;
  }));
  assert.ok(fits, 'a window value like -1024.25 fits its field');
  // lo above hi: refused with a message, nothing sent.
  const before = await serverState(page);
  await type(page, '#win-lo', '130');
  const msg = await page.textContent('#tf-message');
  assert.match(msg, /from \(130\) must be below to \(120\)/);
  assert.equal(await page.getAttribute('#win-lo', 'aria-invalid'), 'true');
  st = await serverState(page);
  assert.deepEqual([st.params['lut.lo'], st.params['lut.hi']], [before.params['lut.lo'], before.params['lut.hi']], 'the window is unchanged');
});

// The opacity points the server has, as [value, opacity] over the window.
async function serverPoints(p) {
  const st = await serverState(p);
  const cm = JSON.parse(st.params['lut.colormap'])[0];
  const [lo, hi] = [st.params['lut.lo'], st.params['lut.hi']];
  const pts = [];
  for (let k = 0; k < cm.Points.length; k += 4) pts.push([Number((lo + cm.Points[k] * (hi - lo)).toFixed(6)), cm.Points[k + 1]]);
  return pts;
}

test('points are typed in data units; a mistyped point is refused with a message, not clamped', async () => {
  let since = await frames(page);
  await page.click('#tf-add-point');
  await settled(page, { since });
  const n = await page.locator('#tf-points tbody tr').count();
  assert.ok(n >= 3, `the table has a row per point (${n})`);
  // The new point's row: value 60, opacity 0.3, as in ParaView or Slicer.
  const row = await page.evaluate(() => window.shearcast.tf.sel.index);
  since = await frames(page);
  await type(page, `#tf-points tbody tr:nth-child(${row + 1}) .pt-value`, '60');
  // The point moved past others: the focus (and the selection) went with it.
  const moved = await page.evaluate(() => window.shearcast.tf.sel.index);
  assert.equal(await page.evaluate((i) => document.activeElement === document.querySelectorAll('#tf-points .pt-value')[i], moved), true, 'the focus follows the point');
  await type(page, `#tf-points tbody tr:nth-child(${moved + 1}) .pt-opacity`, '0.3');
  await settled(page, { since });
  const pts = await serverPoints(page);
  assert.ok(pts.some(([v, a]) => Math.abs(v - 60) < 1e-3 && a === 0.3), `the server has (60, 0.3): ${JSON.stringify(pts)}`);
  const sel = await page.evaluate(() => window.shearcast.tf.sel.index);
  const cell = (c) => `#tf-points tbody tr:nth-child(${sel + 1}) .${c}`;
  // Refused: an opacity above 1, a value outside the window, no number.
  for (const [field, text, why] of [['pt-opacity', '1.5', /opacity: 1\.5 is out of range/], ['pt-value', '300', /300 is outside the window 40 … 120/], ['pt-value', '', /is not a number/]]) {
    await type(page, cell(field), text);
    assert.match(await page.textContent('#tf-message'), why, `"${text}" is refused with a reason`);
    assert.equal(await page.getAttribute(cell(field), 'aria-invalid'), 'true');
    assert.deepEqual(await serverPoints(page), pts, `"${text}" changed nothing`);
  }
  // The point's fields show its real values again.
  assert.equal(await page.inputValue(cell('pt-value')), '60');
  assert.equal(await page.inputValue(cell('pt-opacity')), '0.3');
  // A valid edit clears the message.
  since = await frames(page);
  await type(page, cell('pt-opacity'), '0.35');
  await settled(page, { since });
  assert.equal(await page.textContent('#tf-message'), '');
  await shot(page, 'table');
});

test('Ctrl+Z undoes every edit, Ctrl+Shift+Z and Ctrl+Y redo; a preset asks before replacing edits and can be undone', async () => {
  const custom = (await serverState(page)).params['lut.colormap'];
  const ptsNow = await serverPoints(page);
  await page.focus('#tf-canvas');
  let since = await frames(page);
  await page.keyboard.press('Control+z');
  await settled(page, { since });
  let pts = await serverPoints(page);
  assert.ok(pts.some(([v, a]) => Math.abs(v - 60) < 1e-3 && a === 0.3), `undo: the opacity 0.3 again: ${JSON.stringify(pts)}`);
  since = await frames(page);
  await page.keyboard.press('Control+Shift+z');
  await settled(page, { since });
  assert.deepEqual(await serverPoints(page), ptsNow, 'redo: 0.35 again');
  // Undo reaches the window too (the Options panel's lut.hi = 120 edit).
  for (let i = 0; i < 4; i++) await page.keyboard.press('Control+z');
  await page.waitForFunction(() => window.shearcast.quiet);
  since = await frames(page);
  await page.keyboard.press('Control+z');
  await settled(page, { since });
  let st = await serverState(page);
  assert.equal(st.params['lut.hi'], 110, `five more undos: the window 40 … 110 (${st.params['lut.lo']} … ${st.params['lut.hi']})`);
  assert.equal(await page.inputValue('.param[data-param="lut.hi"] input[type="number"]'), '110', 'the Options panel follows undo');
  for (let i = 0; i < 5; i++) await page.keyboard.press('Control+y');
  await page.waitForFunction(() => window.shearcast.quiet && !window.shearcast.tf.canRedo);
  st = await serverState(page);
  assert.equal(st.params['lut.colormap'], custom, 'Ctrl+Y redid them all');
  assert.equal(st.params['lut.hi'], 120);
  // A preset over custom edits asks; "cancel" keeps the edits.
  let asked = null;
  page.once('dialog', (d) => { asked = d.message(); d.dismiss(); });
  await page.selectOption('#tf-preset', 'hot');
  await page.waitForFunction(() => window.shearcast.quiet);
  assert.match(asked || '', /Replace your edited transfer function with the colour map "hot"/);
  assert.equal((await serverState(page)).params['lut.colormap'], custom, 'cancel: the edits stay');
  assert.equal(await page.inputValue('#tf-preset'), '', 'the menu shows (custom) again');
  page.once('dialog', (d) => d.accept());
  since = await frames(page);
  await page.selectOption('#tf-preset', 'hot');
  await settled(page, { since });
  assert.equal((await serverState(page)).params['lut.colormap'], 'hot', 'accepted: the preset by name');
  since = await frames(page);
  await page.click('#tf-undo');
  await settled(page, { since });
  assert.equal((await serverState(page)).params['lut.colormap'], custom, 'undo brings the edits back');
});

test('a curve that makes most of the volume opaque shows a warning', async () => {
  assert.ok(await page.locator('#tf-warning').isHidden(), 'no warning for the edited curve');
  // Every point at opacity 1: the whole brain (above background) is opaque.
  const n = await page.locator('#tf-points tbody tr').count();
  let since = await frames(page);
  for (let i = 1; i <= n; i++) await type(page, `#tf-points tbody tr:nth-child(${i}) .pt-opacity`, '1');
  await settled(page, { since });
  const w = page.locator('#tf-warning');
  assert.ok(await w.isVisible(), 'the warning shows');
  const share = await page.evaluate(() => window.shearcast.tf.opaqueShare());
  assert.ok(share > 0.5, `share ${share}`);
  assert.match(await w.textContent(), new RegExp(`${Math.round(100 * share)} % of the volume .* opacity ≥ 0\\.9`));
  await shot(page, 'opaque-warning');
  since = await frames(page);
  for (let i = 1; i <= n; i++) await page.keyboard.press('Control+z');
  await settled(page, { since });
  assert.ok(await w.isHidden(), 'undone: the warning goes');
});

// ---- the Options panel -----------------------------------------------------

test('the Options panel shows labels, the protocol name in the tooltip, advanced folded, colour maps by name', async () => {
  const hello = await page.evaluate(() => window.shearcast.hello.handlers);
  const cli = JSON.parse(execFileSync(bin, ['handlers', '--json']).toString());
  let advanced = 0;
  for (const stage of hello.stages) {
    for (const h of stage.handlers) {
      const mine = cli.stages.find((s) => s.name === stage.name).handlers.find((x) => x.name === h.name);
      for (const p of h.params) {
        assert.equal(p.label, mine.params.find((x) => x.name === p.name).label, 'hello carries the tables\' labels');
        const key = `${h.name}.${p.name}`;
        const info = await page.$eval(`.param[data-param="${key}"]`, (r) => ({
          label: r.querySelector('label').textContent, title: r.querySelector('label').title, folded: !!r.closest('details.advanced'),
        }));
        assert.equal(info.label, p.label, `${key} shows its label`);
        assert.ok(info.title.startsWith(`${key}: `), `${key}: the protocol name in the tooltip (${info.title})`);
        assert.equal(info.folded, p.advanced, `${key} is ${p.advanced ? '' : 'not '}folded under "Advanced"`);
        if (p.advanced) advanced++;
      }
    }
  }
  assert.ok(advanced >= 3, `${advanced} advanced parameters`);
  // The colour map: a menu of names with a swatch, "custom" for an edited one.
  const cm = await page.$eval('.param[data-param="lut.colormap"]', (r) => ({
    select: r.querySelector('select')?.value, options: [...r.querySelectorAll('option')].map((o) => o.value),
    text: r.querySelector('input[type="text"]'), swatch: r.querySelector('.swatch-bar').style.background,
  }));
  assert.equal(cm.text, null, 'no raw JSON text field');
  assert.equal(cm.select, '', 'the edited map shows as custom');
  assert.ok(cm.options.includes('hot') && cm.options.includes('viridis'), `names: ${cm.options}`);
  assert.match(cm.swatch, /linear-gradient/);
  // Nothing of a visible control sticks out of its stage's box.
  const out = await page.$$eval('.options fieldset', (fs) => fs.flatMap((f) => {
    const r = f.getBoundingClientRect();
    return [...f.querySelectorAll('.ctl > *')].filter((e) => e.getBoundingClientRect().width > 0 && e.getBoundingClientRect().right > r.right + 0.5)
      .map((e) => e.closest('.param').dataset.param);
  }));
  assert.deepEqual(out, [], 'controls fit the Options panel');
  // Choosing a name there is the editor's preset change (asks, undoable).
  page.once('dialog', (d) => d.accept());
  const since = await frames(page);
  await page.selectOption('.param[data-param="lut.colormap"] select', 'viridis');
  await settled(page, { since });
  assert.equal((await serverState(page)).params['lut.colormap'], 'viridis');
  assert.equal(await page.inputValue('#tf-preset'), 'viridis', 'the editor shows it');
  await page.click('#options-panel details.advanced >> nth=0');
  await shot(page, 'options');
});

// ---- the smaller things ---------------------------------------------------

// `list`, and its `volumes` answer handled.
async function refreshList(p) {
  const n = await p.evaluate(() => window.shearcast.messages);
  await p.click('#volume-refresh');
  await p.waitForFunction((n) => window.shearcast.messages > n, n, { timeout: 10000 });
}

test('the volume list shows what is open: a phantom, an upload', async () => {
  const demo = await page.evaluate(() => window.shearcast.hello.demos[0]);
  let since = await frames(page);
  await page.selectOption('#volume-select', demo);
  await page.click('#volume-open');
  await page.waitForFunction((d) => window.shearcast.model.volume?.name === d && window.shearcast.volumeOpen, demo, { timeout: 30000 });
  await settled(page, { since });
  // A refreshed list (`volumes`) keeps showing it.
  await refreshList(page);
  const shown = () => page.$eval('#volume-select', (s) => s.selectedOptions[0]?.textContent);
  assert.equal(await page.inputValue('#volume-select'), demo, `the list shows ${demo}`);
  // An upload (not in the data directory): an entry of its own.
  const up = path.join(data.data, '..', 'my-upload.nii.gz');
  fs.copyFileSync(brain, up);
  since = await frames(page);
  await page.setInputFiles('#file-input', up);
  await page.waitForFunction(() => /my-upload/.test(document.getElementById('volume-info').textContent) && window.shearcast.volumeOpen, null, { timeout: 30000 });
  await settled(page, { since });
  assert.equal(await shown(), 'my-upload.nii.gz (uploaded)');
  await refreshList(page);
  assert.equal(await shown(), 'my-upload.nii.gz (uploaded)', 'after a refresh too');
  fs.rmSync(up);
});

test('an empty file is refused with a message and the next upload works; a .png names the supported formats', async () => {
  const empty = path.join(data.data, '..', 'empty.nii');
  fs.writeFileSync(empty, '');
  await page.setInputFiles('#file-input', empty);
  await page.locator('.toast', { hasText: 'empty.nii is empty (0 bytes)' }).waitFor({ timeout: 5000 });
  // A .png is no volume: refused, not taken for raw voxels.
  const png = path.join(data.data, '..', 'photo.png');
  fs.writeFileSync(png, Buffer.from('89504e470d0a1a0a0000000d49484452', 'hex'));
  await page.setInputFiles('#file-input', png);
  const t = page.locator('.toast', { hasText: 'photo.png: not a volume format' });
  await t.waitFor({ timeout: 5000 });
  assert.match(await t.textContent(), /NIfTI \(\.nii, \.nii\.gz\), NRRD \(\.nrrd\), \.den, and raw voxels/);
  assert.ok(await page.locator('#raw-form').isHidden(), 'no raw-dimensions form for a .png');
  // The server refusing an upload (its `bytes: 0`, sent past the page's
  // own check) ends it too: the next one can go.
  await page.evaluate(() => window.shearcast.upload(new File([], 'empty.nii')));
  await page.waitForFunction(() => window.shearcast.errors.some((e) => e.code === 'bad_field' && /upload/.test(e.message)), null, { timeout: 10000 });
  assert.equal(await page.evaluate(() => window.shearcast.uploading), false, 'the refused upload is over');
  const since = await frames(page);
  await page.setInputFiles('#file-input', brain);
  await page.waitForFunction(() => /ch2/.test(document.getElementById('volume-info').textContent) && window.shearcast.volumeOpen, null, { timeout: 30000 });
  await settled(page, { since });
  assert.ok(!(await page.locator('.toast', { hasText: 'already running' }).count()), 'no "an upload is already running"');
  // The edits above were of the volume open before: undo does not reach them.
  assert.ok(await page.isDisabled('#tf-undo'), 'a newly opened volume starts the undo history afresh');
  fs.rmSync(empty);
  fs.rmSync(png);
});

// WCAG contrast of two "rgb(r, g, b)" colours.
function contrast(fg, bg) {
  const lum = (c) => {
    const [r, g, b] = c.match(/[\d.]+/g).slice(0, 3).map((v) => Number(v) / 255).map((v) => (v <= 0.03928 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4));
    return 0.2126 * r + 0.7152 * g + 0.0722 * b;
  };
  const [a, b] = [lum(fg), lum(bg)].sort((x, y) => y - x);
  return (a + 0.05) / (b + 0.05);
}

test('the connection status reads at 4.5:1 or more in both themes', async () => {
  for (const scheme of ['light', 'dark']) {
    await page.emulateMedia({ colorScheme: scheme });
    const c = await page.$eval('#conn-status', (e) => ({ fg: getComputedStyle(e).color, bg: getComputedStyle(e).backgroundColor, cls: e.className }));
    const r = contrast(c.fg, c.bg);
    assert.ok(r >= 4.5, `${scheme} ${c.cls}: ${c.fg} on ${c.bg} is ${r.toFixed(2)}:1`);
  }
  await page.emulateMedia({ colorScheme: 'light' });
});

test('the focused image shows its focus ring (not clipped by the viewer)', async () => {
  await page.focus('#save-png');
  await page.keyboard.press('Tab');
  assert.equal(await page.evaluate(() => document.activeElement.id), 'viewer-canvas', 'Tab reaches the image');
  const box = await page.locator('#viewer').boundingBox();
  const png = await page.screenshot({ clip: { x: box.x, y: box.y, width: box.width, height: 8 } });
  // The top rows of the viewer: the ring's orange (--focus, #ff9800).
  const orange = await page.evaluate(async (b64) => {
    const bmp = await createImageBitmap(await (await fetch(`data:image/png;base64,${b64}`)).blob());
    const c = new OffscreenCanvas(bmp.width, bmp.height), x = c.getContext('2d');
    x.drawImage(bmp, 0, 0);
    const d = x.getImageData(0, 0, bmp.width, 2).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] > 200 && d[i + 1] > 120 && d[i + 1] < 190 && d[i + 2] < 60) n++;
    return n / (d.length / 4);
  }, png.toString('base64'));
  assert.ok(orange > 0.8, `the top edge of the focused image is the focus colour (${(100 * orange).toFixed(0)} %)`);
});

test('disconnected, the controls are disabled; they come back with the connection', async () => {
  await page.evaluate(() => {
    const c = window.shearcast.conn;
    window.__url = c.url;
    c.url = c.url.replace(/:\d+\//, ':1/'); // nothing listens on port 1
    c.ws.close();
  });
  await page.waitForFunction(() => document.getElementById('main').inert, null, { timeout: 10000 });
  assert.match(await page.textContent('#conn-status'), /disconnected/);
  const st = await page.evaluate(() => {
    const b = document.getElementById('volume-open');
    b.focus();
    return { focused: document.activeElement === b, opacity: Number(getComputedStyle(document.getElementById('main')).opacity) };
  });
  assert.ok(!st.focused && st.opacity < 0.8, `inert and dimmed: ${JSON.stringify(st)}`);
  await shot(page, 'disconnected');
  await page.evaluate(() => { const c = window.shearcast.conn; c.url = window.__url; c.connect(); });
  await page.waitForFunction(() => !document.getElementById('main').inert && window.shearcast.hello, null, { timeout: 30000 });
  // The open volume was an upload (lost with the session): open the brain.
  await openBrain(page);
});

test('on a phone: two-finger pan, frames at most 2× density, tap targets of 24 px or more', async () => {
  const ctx = await browser.newContext({ viewport: { width: 390, height: 844 }, deviceScaleFactor: 3, isMobile: true, hasTouch: true });
  const p = await newPage(ctx);
  await p.goto(url);
  await p.waitForFunction(() => window.shearcast?.hello, null, { timeout: 30000 });
  await openBrain(p);
  const m = await p.evaluate(() => {
    const c = document.getElementById('viewer-canvas'), r = c.getBoundingClientRect(), h = window.shearcast.lastHeader;
    return { css: [r.width, r.height], frame: [h.width, h.height] };
  });
  assert.ok(m.frame[0] <= Math.round(2 * m.css[0]) && m.frame[1] <= Math.round(2 * m.css[1]) && m.frame[0] > 1.5 * m.css[0], `the frame is 2× the CSS size, not 3×: ${JSON.stringify(m)}`);
  // Two fingers moving together pan (CDP touch events: playwright has no multi-touch).
  const cdp = await ctx.newCDPSession(p);
  const b = await p.locator('#viewer-canvas').boundingBox();
  const [cx, cy] = [b.x + b.width / 2, b.y + b.height / 2];
  const touch = (type, dx, dy) => cdp.send('Input.dispatchTouchEvent', { type,
    touchPoints: type === 'touchEnd' ? [] : [{ x: cx - 40 + dx, y: cy + dy, id: 1 }, { x: cx + 40 + dx, y: cy + dy, id: 2 }] });
  const since = await frames(p);
  await touch('touchStart', 0, 0);
  for (let i = 1; i <= 6; i++) await touch('touchMove', 8 * i, 5 * i);
  await touch('touchEnd', 48, 30);
  await settled(p, { since });
  const st = await serverState(p);
  assert.ok(st.pan[0] < 0 && st.pan[1] > 0, `the pan follows the fingers: ${st.pan}`);
  assert.deepEqual(st.view, [0, 0, 0], 'two fingers do not rotate');
  // Tap targets: every visible control at least 24 × 24 CSS pixels.
  const small = await p.evaluate(() => [...document.querySelectorAll('a[href], button, input:not([type="hidden"]), select, summary, [tabindex="0"]')]
    .map((e) => ({ e, r: e.getBoundingClientRect() }))
    .filter(({ e, r }) => r.width > 0 && r.height > 0 && r.right > 0 && getComputedStyle(e).visibility !== 'hidden')
    .filter(({ r }) => r.width < 24 || r.height < 24)
    .map(({ e, r }) => `${e.tagName.toLowerCase()}#${e.id || e.className || e.textContent.trim().slice(0, 12)} ${Math.round(r.width)}×${Math.round(r.height)}`));
  assert.deepEqual(small, [], 'no tap target under 24 px');
  await shot(p, 'phone');
  await ctx.close();
});

// ---- axe-core --------------------------------------------------------------

test('axe-core finds no serious or critical violations in either theme', async () => {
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

test('no script errors in the page', () => {
  const real = pageErrors.filter((e) => !/WebSocket|ERR_CONNECTION_REFUSED|Failed to load resource/.test(e));
  assert.deepEqual(real, []);
});
