// End-to-end tests of the browser client (web/) in a real browser against a
// real `shearcast serve` on loopback: Debian's chromium driven headless by
// playwright-core (no browser download).
//
//   node tests/browser/client.test.mjs [path/to/shearcast]
//
// Exit 77 (skipped) when chromium, node_modules or the brain (mricron-data)
// is missing, except under CI=true, where a missing dependency fails.
// Screenshots go to SC_BROWSER_ARTIFACTS (default: the shearcast binary's
// folder + /browser-artifacts), never into the source tree.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn, execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { createRequire } from 'node:module';
import { settled, serverState, stillPNG, decodePNG } from './page.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../..');
const bin = path.resolve(process.argv[2] || process.env.SHEARCAST || path.join(root, 'build/shearcast'));
const chromiumPath = process.env.CHROMIUM || '/usr/bin/chromium';
const brain = process.env.SC_BRAIN || '/usr/share/mricron/templates/ch2.nii.gz';
const artifacts = process.env.SC_BROWSER_ARTIFACTS || path.join(path.dirname(bin), 'browser-artifacts');
const CI = process.env.CI === 'true';

function skip(why) {
  if (CI) {
    console.error(`browser tests: ${why} (CI=true: a missing dependency fails)`);
    process.exit(1);
  }
  console.log(`browser tests: skipped: ${why}`);
  process.exit(77);
}

let chromium;
try {
  ({ chromium } = createRequire(import.meta.url)('playwright-core'));
} catch {
  skip('playwright-core is not installed (run scripts/setup, or npm ci in tests/browser)');
}
if (!fs.existsSync(chromiumPath)) skip(`no chromium at ${chromiumPath} (apt-get install chromium)`);
if (!fs.existsSync(brain)) skip(`no ${brain} (apt-get install mricron-data)`);
if (!fs.existsSync(bin)) {
  console.error(`browser tests: no shearcast binary at ${bin}`);
  process.exit(1);
}
fs.mkdirSync(artifacts, { recursive: true });

// ---- the server -----------------------------------------------------------
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'sc-browser-'));
const dataDir = path.join(tmp, 'data');
fs.mkdirSync(dataDir);
// A copy, not a link: the server refuses links that leave the data folder.
fs.copyFileSync(brain, path.join(dataDir, 'ch2.nii.gz'));

let server, serverLog = '', serverExit = null, url, origin, token;

function startServer(args = ['--port', '0']) {
  url = undefined;
  serverExit = null;
  return new Promise((resolve, reject) => {
    server = spawn(bin, ['serve', ...args, '--data', dataDir], { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '';
    const timer = setTimeout(() => reject(new Error(`shearcast serve printed no URL in 20 s:\n${serverLog}`)), 20000);
    server.stdout.on('data', (d) => {
      serverLog += d;
      out += d;
      const nl = out.indexOf('\n');
      if (nl >= 0 && !url) {
        url = out.slice(0, nl).trim();
        clearTimeout(timer);
        resolve(url);
      }
    });
    server.stderr.on('data', (d) => { serverLog += d; });
    server.on('exit', (code, sig) => {
      serverExit = { code, sig };
      if (!url) { clearTimeout(timer); reject(new Error(`shearcast serve exited (${code ?? sig}) before printing its URL:\n${serverLog}`)); }
    });
  });
}

function stopServer() {
  return new Promise((resolve) => {
    if (!server || serverExit) { resolve(serverExit); return; }
    const t = setTimeout(() => server.kill('SIGKILL'), 10000);
    server.once('exit', (code, sig) => { clearTimeout(t); resolve({ code, sig }); });
    server.kill('SIGTERM');
  });
}

// ---- the browser ----------------------------------------------------------
let browser, context, page;
const pageErrors = [];

async function newPage(ctx) {
  const p = await ctx.newPage();
  p.on('pageerror', (e) => pageErrors.push(e.message));
  p.on('console', (m) => { if (m.type() === 'error') pageErrors.push(`console: ${m.text()}`); });
  return p;
}

async function shot(p, name) {
  await p.screenshot({ path: path.join(artifacts, `${name}.png`) });
}

// The state the client knows it asked for has arrived as a still frame and
// is on the canvas: nothing left to send (window.shearcast.quiet), a frame
// since `since`, and the one shown is a still that includes the last `set`
// (a frame after an upload has the upload's id, larger; one that answers
// no message has the id null).  The viewer draws a frame synchronously when
// it sets lastHeader, so the canvas holds its pixels by then.

async function frameCount(p) { return p.evaluate(() => window.shearcast.frames); }

// The viewer canvas as RGBA bytes (its backing store, device pixels).
async function canvasPixels(p) {
  const r = await p.evaluate(() => {
    const c = document.getElementById('viewer-canvas');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let s = '';
    for (let i = 0; i < d.length; i += 0x8000) s += String.fromCharCode(...d.subarray(i, i + 0x8000));
    return { w: c.width, h: c.height, b64: btoa(s) };
  });
  return { w: r.w, h: r.h, data: Buffer.from(r.b64, 'base64') };
}


// Per-pixel RGB difference of two images of the same size.
function diff(a, b) {
  assert.equal(a.w, b.w, 'image widths');
  assert.equal(a.h, b.h, 'image heights');
  let max = 0, sum = 0, differing = 0;
  for (let i = 0; i < a.data.length; i += 4) {
    let px = 0;
    for (let c = 0; c < 3; c++) {
      const d = Math.abs(a.data[i + c] - b.data[i + c]);
      sum += d;
      if (d > px) px = d;
    }
    if (px > max) max = px;
    if (px > 0) differing++;
  }
  const n = a.w * a.h;
  return { max, mean: sum / (3 * n), differing, fraction: differing / n };
}

function litFraction(img) {
  let lit = 0;
  for (let i = 0; i < img.data.length; i += 4) if (img.data[i] + img.data[i + 1] + img.data[i + 2] > 30) lit++;
  return lit / (img.w * img.h);
}

// `shearcast render` arguments for a session state (docs/protocol.md's
// `state`): the handlers by their options, every parameter of an active
// handler that differs from its default by --set, the colour map by --tf.
function renderArgs(state, handlers, out) {
  const args = ['render', path.join(dataDir, state.volume), '-o', out,
    '--size', `${state.size[0]}x${state.size[1]}`, '--view', state.view.join(','),
    '--mode', state.handlers.integrate, '--resample', state.handlers.resample,
    '--warp', state.handlers.warp, '--shade', state.handlers.shade];
  if (state.zoom) args.push('--zoom', String(state.zoom));
  // 17 significant digits in the state, so String() gives the same double.
  if (state.pan && (state.pan[0] || state.pan[1])) args.push('--pan', state.pan.map(String).join(','));
  if (state.engine) args.push('--engine', state.engine);
  const active = new Set(Object.entries(state.handlers).map(([s, h]) => `${s}.${h}`));
  for (const stage of handlers.stages) {
    for (const h of stage.handlers) {
      if (!active.has(`${stage.name}.${h.name}`)) continue;
      for (const p of h.params) {
        const key = `${h.name}.${p.name}`;
        const v = state.params[key] ?? state.params[`${stage.name}.${key}`];
        if (v === null || v === undefined || v === p.default) continue;
        if (key === 'lut.colormap') {
          let spec = v;
          if (/^\s*[[{]/.test(v)) { spec = path.join(tmp, 'colormap.json'); fs.writeFileSync(spec, v); }
          args.push('--tf', spec);
          continue;
        }
        args.push('--set', `${key}=${v}`);
      }
    }
  }
  if (state.handlers.classify === 'lut' && !args.includes('--tf')) args.push('--tf', state.params['lut.colormap'] ?? 'grey');
  return args;
}

before(async () => {
  await startServer();
  const u = new URL(url);
  origin = u.origin;
  token = u.searchParams.get('token');
  browser = await chromium.launch({
    executablePath: chromiumPath,
    args: ['--headless', '--no-sandbox', '--disable-background-networking', '--disable-component-update',
      '--no-first-run', '--disable-default-apps', '--disable-sync', '--metrics-recording-only',
      '--disable-gpu', '--force-color-profile=srgb'],
  });
  context = await browser.newContext({ viewport: { width: 1280, height: 800 }, deviceScaleFactor: 1, acceptDownloads: true });
  page = await newPage(context);
});

after(async () => {
  await browser?.close();
  const exit = await stopServer();
  if (process.env.SC_BROWSER_LOG || (exit && (exit.code || exit.sig))) console.log(`server exit ${JSON.stringify(exit)}; its output:\n${serverLog}`);
  fs.rmSync(tmp, { recursive: true, force: true });
  // A clean exit on SIGTERM (under ASan: no sanitizer report either).
  if (exit) assert.deepEqual(exit, { code: 0, sig: null }, 'shearcast serve exits 0 on SIGTERM');
});

test('trackball angles: R = Rz(roll)·Rx(el)·Ry(az) decomposes back to the same rotation', async () => {
  const r = await import(path.join(root, 'web/js/rotation.js'));
  let worst = 0;
  for (let i = 0; i < 2000; i++) {
    const v = [(i * 37.3) % 360 - 180, (i * 11.7) % 180 - 90, (i * 23.9) % 360 - 180];
    const R = r.fromView(v), back = r.fromView(r.toView(R));
    for (let k = 0; k < 9; k++) worst = Math.max(worst, Math.abs(R[k] - back[k]));
  }
  assert.ok(worst < 1e-7, `round trip error ${worst}`);
  assert.deepEqual(r.toView(r.fromView([30, 90, 20])), [50, 90, 0], 'at el = 90° az and roll turn about one axis: roll 0, az + roll');
  // The six axis views face the viewer with the named object axis.
  const facing = { '+x': [1, 0, 0], '-x': [-1, 0, 0], '+y': [0, 1, 0], '-y': [0, -1, 0], '+z': [0, 0, 1], '-z': [0, 0, -1] };
  for (const [k, v] of Object.entries(r.AXIS_VIEWS)) {
    const R = r.fromView(v);
    assert.deepEqual(R.slice(6).map((x) => Math.round(x) || 0), facing[k], k);
  }
  // Dragging right turns the front of the object to the right (+e.x).
  const T = r.trackball(0, 0, 0.2, 0);
  assert.ok(T[2] > 0.19 && Math.abs(T[5]) < 1e-12, 'drag right');
  const U = r.trackball(0, 0, 0, 0.2);
  assert.ok(U[5] > 0.19, 'drag up turns the front up');
  // sc_fit_zoom for ch2 at 628×688.
  assert.ok(Math.abs(r.fitZoom([181, 217, 181], [1, 1, 1], 628, 688) - 628 / Math.sqrt(180 ** 2 + 216 ** 2 + 180 ** 2)) < 1e-12);
});

test('the page opens with the token and says hello', async () => {
  assert.match(url, /^http:\/\/127\.0\.0\.1:\d+\/\?token=./, 'the first line is the URL with its token');
  const resp = await page.goto(url);
  assert.equal(resp.status(), 200);
  await page.waitForFunction(() => window.shearcast?.hello, null, { timeout: 30000 });
  assert.match(await page.textContent('#conn-status'), /connected/);
  const names = await page.$$eval('#volume-select option', (o) => o.map((x) => x.value));
  assert.ok(names.includes('ch2.nii.gz'), `the volume list has ch2.nii.gz: ${names}`);
});

test('the options panel lists every handler and parameter that hello reports', async () => {
  const hello = await page.evaluate(() => window.shearcast.hello.handlers);
  const cli = JSON.parse(execFileSync(bin, ['handlers', '--json']).toString());
  assert.deepEqual(hello.stages.map((s) => s.name), cli.stages.map((s) => s.name), 'hello.handlers is `shearcast handlers --json`');
  const counts = new Map();
  for (const s of hello.stages) for (const h of s.handlers) counts.set(h.name, (counts.get(h.name) || 0) + 1);
  let nparams = 0;
  for (const stage of hello.stages) {
    const opts = await page.$$eval(`select[data-stage="${stage.name}"] option`, (o) => o.map((x) => x.value));
    assert.deepEqual(opts, stage.handlers.map((h) => h.name), `the ${stage.name} dropdown`);
    for (const h of stage.handlers) {
      for (const p of h.params) {
        const key = counts.get(h.name) > 1 ? `${stage.name}.${h.name}.${p.name}` : `${h.name}.${p.name}`;
        const row = await page.$(`.param[data-param="${key}"]`);
        assert.ok(row, `a control for ${key}`);
        const info = await row.evaluate((r) => ({
          label: r.querySelector('label')?.textContent,
          title: r.title,
          kinds: [...r.querySelectorAll('input, select')].map((i) => (i.tagName === 'SELECT' ? 'select' : i.type)),
          labelled: [...r.querySelectorAll('input, select')].every((i) => i.labels?.length || i.getAttribute('aria-label')),
        }));
        assert.equal(info.label, p.label, `${key} is labelled`);
        assert.ok(info.title.includes(p.help), `${key} has its help as a tooltip`);
        assert.ok(info.labelled, `every input of ${key} has a label`);
        const want = { bool: 'checkbox', enum: 'select', int: 'number', float: 'number', string: 'text' }[p.type];
        // A colour map is a menu of the presets (editor.test.mjs tests it).
        const ok = info.kinds.includes(want) || (p.type === 'string' && info.kinds.includes('color')) || (key === 'lut.colormap' && info.kinds.includes('select'));
        if (want) assert.ok(ok, `${key} (${p.type}) has a ${want} control: ${info.kinds}`);
        if (p.auto) assert.ok(info.kinds.filter((k) => k === 'checkbox').length >= 1, `${key} has an auto checkbox`);
        nparams++;
      }
    }
    // The stage's default handler's parameters are the ones shown.
    const shown = await page.$$eval(`.handler-params[data-stage="${stage.name}"]:not([hidden])`, (b) => b.map((x) => x.dataset.handler));
    assert.deepEqual(shown, [stage.default]);
  }
  assert.ok(nparams > 10, `hello reports ${nparams} parameters`);
});

let brainFrame;
test('loads the real brain', async () => {
  const since = await frameCount(page);
  await page.selectOption('#volume-select', 'ch2.nii.gz');
  await page.click('#volume-open');
  await page.waitForFunction(() => window.shearcast.volumeOpen, null, { timeout: 20000 });
  await settled(page, { since });
  const info = await page.textContent('#volume-info');
  assert.match(info, /181 × 217 × 181/);
  assert.match(info, /uint8/);
  const img = await canvasPixels(page);
  const size = await page.evaluate(() => window.shearcast.model.size);
  assert.deepEqual([img.w, img.h], size, 'the canvas is the size the client asked for');
  const header = await page.evaluate(() => window.shearcast.lastHeader);
  assert.deepEqual([header.width, header.height], size, 'the frame is the canvas size');
  assert.ok(litFraction(img) > 0.05, `the brain is visible (${litFraction(img)})`);
  const hist = await page.evaluate(() => document.getElementById('tf-canvas').width);
  assert.ok(hist > 0);
  brainFrame = img;
  // It opens in the lit preset its data suits (MR: mr-brain), named in the menu.
  const look = await page.evaluate(() => ({ preset: window.shearcast.model.preset, menu: document.getElementById('look-preset').value, h: window.shearcast.model.handlers }));
  assert.equal(look.preset, 'mr-brain', 'ch2 opens in the MR preset');
  assert.equal(look.menu, 'mr-brain', 'the preset menu shows it');
  assert.equal(look.h.integrate, 'ea');
  assert.equal(look.h.shade, 'phong');
  assert.equal(await page.inputValue('select[data-stage="integrate"]'), 'ea', 'the options panel shows ea');
  await shot(page, 'brain-open');
});

test('the preset menu at the top of the viewer sets mode, lighting, colour map and window in one step', async () => {
  const labels = await page.$$eval('#look-preset option', (o) => o.map((x) => x.textContent));
  for (const l of ['MR brain', 'CT bone', 'CT soft tissue', 'MIP angio', 'X-ray']) assert.ok(labels.includes(l), `the menu offers ${l}: ${labels}`);
  const lit = await canvasPixels(page);
  let since = await frameCount(page);
  await page.selectOption('#look-preset', 'mip-angio');
  await settled(page, { since });
  await page.waitForFunction(() => window.shearcast.model.params['lut.colormap'] === 'mr-angio', null, { timeout: 30000 });
  const st = await serverState(page);
  assert.equal(st.preset, 'mip-angio');
  assert.equal(st.handlers.integrate, 'mip');
  assert.equal(st.handlers.shade, 'none');
  assert.equal(st.params['lut.colormap'], 'mr-angio');
  assert.ok(st.params['lut.lo'] > 0 && st.params['lut.hi'] > st.params['lut.lo'], `a window from the data: ${st.params['lut.lo']}..${st.params['lut.hi']}`);
  assert.equal(await page.inputValue('select[data-stage="integrate"]'), 'mip', 'the options panel follows');
  assert.equal(await page.inputValue('#tf-preset'), 'mr-angio', 'the transfer-function panel follows');
  const angio = await canvasPixels(page);
  const d = diff(lit, angio);
  assert.ok(d.fraction > 0.05, `the picture changed (${JSON.stringify(d)})`);
  await shot(page, 'preset-mip-angio');
  // and back to the look the brain opened in, for the tests that follow
  since = await frameCount(page);
  await page.selectOption('#look-preset', 'mr-brain');
  await settled(page, { since });
  await page.waitForFunction(() => window.shearcast.model.handlers.integrate === 'ea', null, { timeout: 30000 });
  const back = await canvasPixels(page);
  assert.ok(diff(lit, back).max <= 2, 'mr-brain again gives the opening picture');
});

async function setMode(p, mode) {
  const since = await frameCount(p);
  await p.selectOption('select[data-stage="integrate"]', mode);
  await settled(p, { since });
  const h = await p.evaluate(() => window.shearcast.lastHeader);
  assert.equal(h.handlers?.integrate ?? mode, mode);
  return canvasPixels(p);
}

test('switching mip → xray → ea changes the image', async () => {
  const mip = await setMode(page, 'mip');
  const xray = await setMode(page, 'xray');
  await shot(page, 'brain-xray');
  const ea = await setMode(page, 'ea');
  await shot(page, 'brain-ea');
  for (const [a, b, what] of [[mip, xray, 'mip → xray'], [xray, ea, 'xray → ea']]) {
    const d = diff(a, b);
    assert.ok(d.fraction > 0.05 && d.mean > 1, `${what} changes the image (${JSON.stringify(d)})`);
  }
});

test('a crop typed into the region options changes the picture, and clearing it restores it', async () => {
  const field = '.param[data-param="region.crop"] input[type="text"]';
  assert.ok(await page.$(field), 'the Options panel has a region.crop text field (from hello.handlers.region)');
  const before = await canvasPixels(page);
  let since = await frameCount(page);
  await page.fill(field, '0,90,0,216,0,180');   // ch2 is 181x217x181: keep the i <= 90 half
  await page.press(field, 'Enter');
  await settled(page, { since });
  const cut = await canvasPixels(page);
  await shot(page, 'brain-crop');
  const d = diff(before, cut);
  assert.ok(d.fraction > 0.05 && d.mean > 1, `the crop changes the image (${JSON.stringify(d)})`);
  since = await frameCount(page);
  await page.fill(field, '');
  await page.press(field, 'Enter');
  await settled(page, { since });
  const back = diff(before, await canvasPixels(page));
  assert.ok(back.fraction < 0.01, `no crop is the picture before (${JSON.stringify(back)})`);
});

test('editing the transfer function changes the image', async () => {
  const before = await canvasPixels(page);
  const since = await frameCount(page);
  // Add an opacity point high in the middle of the curve, then drag it.
  const box = await page.locator('#tf-canvas').boundingBox();
  await page.mouse.move(box.x + box.width * 0.45, box.y + box.height * 0.25);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width * 0.40, box.y + box.height * 0.2, { steps: 4 });
  await page.mouse.up();
  await settled(page, { since });
  const after = await canvasPixels(page);
  const d = diff(before, after);
  assert.ok(d.fraction > 0.05, `the image changed (${JSON.stringify(d)})`);
  const st = await serverState(page);
  assert.equal(st.handlers.classify, 'lut', 'the edited TF uses the lut classifier');
  const cm = JSON.parse(st.params['lut.colormap']);
  assert.ok(Array.isArray(cm) && cm[0].RGBPoints && cm[0].Points.length >= 12, 'lut.colormap is ParaView preset JSON with the new point');
  // A colour stop: click on the colour bar, then pick a preset, too.
  const since2 = await frameCount(page);
  page.once('dialog', (d) => d.accept()); // "replace your edited transfer function?"
  await page.selectOption('#tf-preset', 'hot');
  await settled(page, { since: since2 });
  const hot = await canvasPixels(page);
  let red = 0;
  for (let i = 0; i < hot.data.length; i += 4) if (hot.data[i] > hot.data[i + 2] + 40) red++;
  assert.ok(red > 0.01 * hot.w * hot.h, `the hot preset colours the image (${red} red pixels)`);
  // The editor shows the server's points for it (hello.presets, ParaView
  // objects: the page carries no copy of them).
  const { mine, theirs } = await page.evaluate(() => ({
    mine: window.shearcast.tf.tf,
    theirs: window.shearcast.hello.presets.find((p) => p.Name === 'hot'),
  }));
  assert.equal(mine.name, 'hot');
  assert.deepEqual(mine.colors.flat(), theirs.RGBPoints, 'the editor\'s colour stops are hello.presets\' hot');
  assert.deepEqual(mine.opacity.flat(), theirs.Points.filter((_, i) => i % 4 < 2), 'and its opacity points');
  assert.equal((await serverState(page)).params['lut.colormap'], 'hot', 'a preset is sent by name');
  await shot(page, 'brain-ea-hot');
});

test('ParaView preset import and export; colour stops and keyboard editing', async () => {
  // Import: a file in data units (ParaView's), normalized to the window.
  const preset = [{ Name: 'test-ramp', ColorSpace: 'RGB',
    RGBPoints: [-1, 0, 0, 1, 0, 0, 1, 0, 1, 1, 0, 0],
    Points: [-1, 0, 0.5, 0, 0, 0.1, 0.5, 0, 1, 0.9, 0.5, 0] }];
  const file = path.join(tmp, 'test-ramp.json');
  fs.writeFileSync(file, JSON.stringify(preset));
  let since = await frameCount(page);
  const before = await canvasPixels(page);
  await page.setInputFiles('#tf-file', file);
  await settled(page, { since });
  let st = await serverState(page);
  const sent = JSON.parse(st.params['lut.colormap'])[0];
  assert.deepEqual(sent.RGBPoints, [0, 0, 0, 1, 0.5, 0, 1, 0, 1, 1, 0, 0], 'colour points normalized to t in [0, 1]');
  assert.deepEqual(sent.Points.filter((_, i) => i % 4 < 2), [0, 0, 0.5, 0.1, 1, 0.9], 'opacity points too');
  assert.ok(diff(before, await canvasPixels(page)).fraction > 0.05, 'the imported map changes the image');
  // A colour stop: a click on the bar adds one, Delete removes it again.
  const bar = await page.locator('#tf-colorbar').boundingBox();
  since = await frameCount(page);
  await page.mouse.click(bar.x + bar.width * 0.25, bar.y + bar.height / 2);
  await settled(page, { since });
  st = await serverState(page);
  assert.equal(JSON.parse(st.params['lut.colormap'])[0].RGBPoints.length, 16, 'a fourth colour stop');
  since = await frameCount(page);
  await page.keyboard.press('Delete');
  await settled(page, { since });
  st = await serverState(page);
  assert.equal(JSON.parse(st.params['lut.colormap'])[0].RGBPoints.length, 12, 'Delete removed it');
  // Keyboard: select the opacity curve's second point and raise it.
  await page.focus('#tf-canvas');
  await page.keyboard.press(']');
  await page.keyboard.press(']');
  since = await frameCount(page);
  await page.keyboard.press('Shift+ArrowUp');
  await settled(page, { since });
  st = await serverState(page);
  assert.ok(Math.abs(JSON.parse(st.params['lut.colormap'])[0].Points[5] - 0.2) < 1e-9, 'the point rose by 0.1');
  // Export: ParaView's form, x in data units over the window.
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#tf-export')]);
  const out = path.join(artifacts, 'exported-colormap.json');
  await dl.saveAs(out);
  const exported = JSON.parse(fs.readFileSync(out, 'utf8'));
  const [lo, hi] = [st.params['lut.lo'] ?? 0, st.params['lut.hi'] ?? 254];
  assert.equal(exported[0].RGBPoints[0], lo);
  assert.equal(exported[0].RGBPoints.at(-4), hi);
  assert.equal(exported[0].Points.length, 12);
});

test('window/level by dragging the window band changes the image', async () => {
  const before = await canvasPixels(page);
  const since = await frameCount(page);
  const box = await page.locator('#tf-canvas').boundingBox();
  // Shift-drag: right moves the level up.
  await page.keyboard.down('Shift');
  await page.mouse.move(box.x + box.width * 0.5, box.y + box.height * 0.6);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width * 0.6, box.y + box.height * 0.6, { steps: 5 });
  await page.mouse.up();
  await page.keyboard.up('Shift');
  await settled(page, { since });
  const st = await serverState(page);
  assert.ok(Number.isFinite(st.params['lut.lo']) && st.params['lut.lo'] > 0, `the window moved: lut.lo = ${st.params['lut.lo']}`);
  const d = diff(before, await canvasPixels(page));
  assert.ok(d.fraction > 0.02, `the image changed (${JSON.stringify(d)})`);
  // Auto: `window: null`, every classifier's lo and hi back to the data range.
  const sent = [];
  await page.exposeFunction('scSent', (m) => sent.push(JSON.parse(m)));
  await page.evaluate(() => {
    const ws = window.shearcast.conn.ws, send = ws.send.bind(ws);
    ws.send = (m) => { if (typeof m === 'string') window.scSent(m); return send(m); };
  });
  const since2 = await frameCount(page);
  await page.click('#win-auto');
  await settled(page, { since: since2 });
  const auto = await serverState(page);
  const keys = Object.keys(auto.params).filter((k) => /\.(lo|hi)$/.test(k));
  assert.ok(keys.length >= 6, `classifier windows: ${keys}`);
  for (const k of keys) assert.equal(auto.params[k], null, `${k} is auto`);
  const set = sent.find((m) => m.type === 'set');
  assert.ok(set && 'window' in set && set.window === null && !set.params, `Auto sends window: null: ${JSON.stringify(set)}`);
  assert.ok(diff(await canvasPixels(page), before).fraction < d.fraction, 'the image is back towards the auto window');
});

test('dragging rotates (interactive frames while dragging, a still after)', async () => {
  const before = await canvasPixels(page);
  const inter0 = await page.evaluate(() => window.shearcast.interactive);
  const since = await frameCount(page);
  const box = await page.locator('#viewer-canvas').boundingBox();
  const cx = box.x + box.width / 2, cy = box.y + box.height / 2;
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  await page.mouse.move(cx + 144, cy - 72, { steps: 12 });
  // Still holding the button: the fast frames come while dragging.
  await page.waitForFunction((n) => window.shearcast.interactive > n, inter0, { timeout: 30000, polling: 20 });
  await page.mouse.up();
  await settled(page, { since });
  const view = await page.evaluate(() => window.shearcast.model.view);
  assert.ok(Math.abs(view[0]) > 10 && Math.abs(view[1]) > 3, `the view turned: ${view}`);
  const st = await serverState(page);
  assert.deepEqual(st.view, view, 'the server has the view the client sent (numbers echo exactly)');
  const d = diff(before, await canvasPixels(page));
  assert.ok(d.fraction > 0.05, `the image changed (${JSON.stringify(d)})`);
  await shot(page, 'brain-rotated');
});

test('the still of a drag comes when the hand stops, not after the server\'s quiet time', async () => {
  // still_ms 20 s: without the page's render request at the mouse up the
  // still would come 20 s after the last change.
  await page.evaluate(() => window.shearcast.queueSet({ still_ms: 20000 }));
  await page.waitForFunction(() => window.shearcast.quiet, null, { timeout: 30000 });
  const inter0 = await page.evaluate(() => window.shearcast.interactive);
  const since = await frameCount(page);
  const box = await page.locator('#viewer-canvas').boundingBox();
  const cx = box.x + box.width / 2, cy = box.y + box.height / 2;
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  await page.mouse.move(cx - 100, cy + 40, { steps: 10 });
  await page.waitForFunction((n) => window.shearcast.interactive > n, inter0, { timeout: 30000, polling: 20 });
  await page.mouse.up();
  const t0 = Date.now();
  await settled(page, { since, timeout: 15000 });
  const ms = Date.now() - t0;
  assert.ok(ms < 15000, `the still came ${ms} ms after the mouse up`);
  const st = await serverState(page);
  assert.deepEqual(st.view, await page.evaluate(() => window.shearcast.model.view), 'the still is of the final view');
  await page.evaluate(() => window.shearcast.queueSet({ still_ms: 250 }));
  await page.waitForFunction(() => window.shearcast.quiet, null, { timeout: 30000 });
});

test('under a frame budget a drag shows a coarser preview, then "full quality" with the still', async () => {
  // A 1 ms budget for this session (docs/protocol.md, "Level of detail"):
  // every interactive frame is over it, so the drag goes to level 1 and 2.
  await page.evaluate(() => {
    const out = document.getElementById('frame-lod');
    window.__lodSeen = [];
    window.__lodObserver = new MutationObserver(() => window.__lodSeen.push(out.textContent));
    window.__lodObserver.observe(out, { childList: true, characterData: true, subtree: true });
    window.shearcast.conn.send({ type: 'set', frame_budget_ms: 1 });
  });
  const since = await frameCount(page);
  const box = await page.locator('#viewer-canvas').boundingBox();
  const cx = box.x + box.width / 2, cy = box.y + box.height / 2;
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  let coarse = null;
  for (let i = 1; i <= 200 && !coarse; i++) {
    await page.mouse.move(cx + 3 * (i % 40), cy + 2 * (i % 25));
    await new Promise((r) => setTimeout(r, 40));
    coarse = await page.evaluate(() => {
      const h = window.shearcast.lastHeader;
      return h && h.quality === 'interactive' && h.lod > 0
        ? { lod: h.lod, w: h.width, h: h.height, text: document.getElementById('frame-lod').textContent } : null;
    });
  }
  assert.ok(coarse, 'an interactive frame of level 1 or 2 while dragging under a 1 ms budget');
  assert.equal(coarse.text, coarse.lod === 1 ? 'preview ½' : 'preview ¼', 'the badge names the level in text');
  await page.mouse.up();
  await settled(page, { since });
  const end = await page.evaluate(() => ({ h: window.shearcast.lastHeader, text: document.getElementById('frame-lod').textContent,
    title: document.getElementById('frame-lod').title, seen: window.__lodSeen }));
  assert.equal(end.h.lod, 0, 'the still frame is level 0');
  assert.deepEqual([end.h.width, end.h.height], [coarse.w, coarse.h], 'the still has the preview\'s size');
  assert.equal(end.text, 'full quality', `the badge after the still (seen: ${end.seen})`);
  assert.match(end.title, /full-quality still/, 'the badge explains itself');
  assert.ok(end.seen.some((t) => t.startsWith('preview')), `the badge showed a preview: ${end.seen}`);
  await shot(page, 'lod-full-after-drag');
  // Back to the server's default budget for the tests that follow.
  const id = await page.evaluate(() => { window.__lodObserver.disconnect(); return window.shearcast.conn.send({ type: 'set', frame_budget_ms: 50 }); });
  await page.waitForFunction((id) => { const h = window.shearcast.lastHeader; return h?.quality === 'still' && h.id >= id; }, id, { timeout: 30000, polling: 50 });
});

// The last still frame is byte for byte the PNG `shearcast render` writes
// for the session's state (docs/protocol.md), and the canvas shows exactly
// its pixels (tolerance: 2 levels for a colour-managed canvas; 0 expected).
async function assertStillIsRender(p, name) {
  const st = await serverState(p);
  const hello = await p.evaluate(() => window.shearcast.hello.handlers);
  const out = path.join(tmp, `${name}.png`);
  const args = renderArgs(st, hello, out);
  execFileSync(bin, args, { stdio: ['ignore', 'ignore', 'pipe'] });
  const ref = fs.readFileSync(out);
  const still = await stillPNG(p);
  assert.ok(Buffer.compare(still, ref) === 0, `the still frame's PNG is the file \`shearcast ${args.join(' ')}\` writes (${still.length} vs ${ref.length} bytes)`);
  const canvas = await canvasPixels(p);
  const d = diff(canvas, await decodePNG(p, ref));
  assert.ok(d.max <= 2, `canvas vs reference: ${JSON.stringify(d)}`);
  fs.copyFileSync(out, path.join(artifacts, `${name}.png`));
  return st;
}

test('the canvas shows the pixels of `shearcast render` for the same state', async () => {
  await assertStillIsRender(page, 'reference-render');
});

test('save PNG downloads the full-quality frame', async () => {
  const [dl] = await Promise.all([page.waitForEvent('download', { timeout: 30000 }), page.click('#save-png')]);
  const file = path.join(artifacts, 'saved.png');
  await dl.saveAs(file);
  const bytes = fs.readFileSync(file);
  assert.deepEqual([...bytes.subarray(0, 8)], [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a], 'a PNG');
  const png = await decodePNG(page, bytes);
  const canvas = await canvasPixels(page);
  assert.ok(diff(png, canvas).max <= 2, 'the saved PNG is what the canvas shows');
  assert.match(dl.suggestedFilename(), /\.png$/);
});

// The mean RGB difference of b against a moved by (dx, dy) pixels, over
// the part of the image that both cover.
function shiftedMean(a, b, dx, dy) {
  let sum = 0, n = 0;
  for (let y = Math.max(0, dy); y < Math.min(a.h, a.h + dy); y++) {
    for (let x = Math.max(0, dx); x < Math.min(a.w, a.w + dx); x++) {
      const i = 4 * (y * a.w + x), j = 4 * ((y - dy) * a.w + (x - dx));
      for (let c = 0; c < 3; c++) sum += Math.abs(b.data[i + c] - a.data[j + c]);
      n += 3;
    }
  }
  return sum / n;
}

test('shift-drag pans (the server\'s pan, the image moves with the pointer); double-click resets it', async () => {
  const before = await canvasPixels(page);
  const st0 = await serverState(page);
  assert.deepEqual(st0.pan, [0, 0], 'no pan yet');
  const inter0 = await page.evaluate(() => window.shearcast.interactive);
  let since = await frameCount(page);
  const box = await page.locator('#viewer-canvas').boundingBox();
  const cx = Math.round(box.x + box.width / 2), cy = Math.round(box.y + box.height / 2);
  const [dx, dy] = [60, 40]; // CSS pixels = device pixels here
  await page.mouse.move(cx, cy);
  await page.keyboard.down('Shift');
  await page.mouse.down();
  await page.mouse.move(cx + dx, cy + dy, { steps: 8 });
  await page.waitForFunction((n) => {
    const s = window.shearcast, h = s.lastHeader;
    return s.interactive > n && (h.pan[0] !== 0 || h.pan[1] !== 0);
  }, inter0, { timeout: 30000, polling: 20 });
  await page.mouse.up();
  await page.keyboard.up('Shift');
  await settled(page, { since });
  const st = await serverState(page);
  const header = await page.evaluate(() => window.shearcast.lastHeader);
  assert.deepEqual(st.view, st0.view, 'shift-drag does not rotate');
  assert.deepEqual(st.pan, await page.evaluate(() => window.shearcast.model.pan), 'the server has the client\'s pan (exactly)');
  assert.deepEqual(header.pan, st.pan, 'the still frame\'s header has the pan');
  // The picture follows the pointer: the centre looks (dx, dy) pixels back.
  const fz = header.fit_zoom;
  assert.ok(Math.abs(st.pan[0] + dx / fz) < 1e-9 && Math.abs(st.pan[1] - dy / fz) < 1e-9, `pan ${st.pan} is (-${dx}, ${dy}) / the zoom ${fz}`);
  const after = await canvasPixels(page);
  const d = diff(before, after);
  assert.ok(d.fraction > 0.05, `the image changed (${JSON.stringify(d)})`);
  const moved = shiftedMean(before, after, dx, dy);
  assert.ok(moved < 0.5 && moved < d.mean / 10, `the image moved by (${dx}, ${dy}) pixels: mean difference ${moved} against ${d.mean} unmoved`);
  await shot(page, 'brain-panned');
  await assertStillIsRender(page, 'reference-render-panned');
  // Double-click: the contract's camera again.
  since = await frameCount(page);
  await page.dblclick('#viewer-canvas');
  await settled(page, { since });
  const reset = await serverState(page);
  assert.deepEqual(reset.pan, [0, 0], 'reset brings the pan back to 0, 0');
  assert.deepEqual(reset.view, [0, 0, 0]);
  assert.deepEqual((await page.evaluate(() => window.shearcast.lastHeader)).pan, [0, 0]);
});

test('view buttons, keyboard and double-click reset', async () => {
  // ch2 has an orientation (RAS): the first button is the named view
  // right, with hello's angles for it (anatomy.test.mjs tests them all).
  let since = await frameCount(page);
  await page.click('button[data-view-key="1"]');
  await settled(page, { since });
  const right = await page.evaluate(() => window.shearcast.hello.views.find((v) => v.name === 'right').view);
  assert.deepEqual(await page.evaluate(() => window.shearcast.model.view), right);
  await page.focus('#viewer-canvas');
  since = await frameCount(page);
  await page.keyboard.press('5');
  await settled(page, { since });
  assert.deepEqual(await page.evaluate(() => window.shearcast.model.view), [0, 0, 0], 'key 5: superior');
  since = await frameCount(page);
  await page.keyboard.press('ArrowRight');
  await settled(page, { since });
  assert.deepEqual(await page.evaluate(() => window.shearcast.model.view.map((v) => Math.round(v))), [5, 0, 0]);
  await page.keyboard.press('?');
  assert.ok(await page.evaluate(() => document.getElementById('help').open), '? opens the help');
  await page.keyboard.press('Escape');
  assert.ok(!(await page.evaluate(() => document.getElementById('help').open)), 'Esc closes it');
  // The wheel zooms: the zoom sent is the fit zoom times the factor.
  since = await frameCount(page);
  const vb = await page.locator('#viewer-canvas').boundingBox();
  await page.mouse.move(vb.x + vb.width / 2, vb.y + vb.height / 2);
  await page.mouse.wheel(0, -300);
  await page.waitForFunction(() => window.shearcast.model.zoomFactor !== 1, null, { timeout: 30000 });
  await settled(page, { since });
  const zs = await serverState(page);
  const last = await page.evaluate(() => window.shearcast.lastHeader);
  assert.ok(zs.zoom > 0 && Math.abs(zs.zoom / last.fit_zoom - Math.exp(0.45)) < 0.01, `zoom ${zs.zoom} is the fit zoom ${last.fit_zoom} × e^0.45`);
  since = await frameCount(page);
  await page.dblclick('#viewer-canvas');
  await settled(page, { since });
  const st = await serverState(page);
  assert.deepEqual(st.view, [0, 0, 0]);
  assert.ok(st.zoom === null || st.zoom === 0, 'reset fits the zoom');
});

test('a server error shows as a message in the page', async () => {
  const earlier = await page.evaluate(() => window.shearcast.errors.filter((e) => e.code !== 'no_volume'));
  assert.deepEqual(earlier, [], 'no server errors before this test');
  const errors0 = await page.evaluate(() => window.shearcast.errors.length);
  // Out of range for the server (ea.termination >= 0.99): typed into the
  // generated number field.
  await page.selectOption('select[data-stage="integrate"]', 'ea');
  // An advanced parameter: folded until asked for.
  await page.click('.handler-params[data-handler="ea"] details.advanced > summary');
  const input = page.locator('.param[data-param="ea.termination"] input[type="number"]');
  await input.fill('0.5');
  await input.press('Enter');
  await page.waitForFunction((n) => window.shearcast.errors.length > n, errors0, { timeout: 30000 });
  const err = await page.evaluate(() => window.shearcast.errors.at(-1));
  assert.equal(err.code, 'bad_param');
  const toast = page.locator('.toast', { hasText: err.message });
  await toast.last().waitFor({ timeout: 5000 });
  assert.match(err.message, /termination/, `the message names the parameter: ${err.message}`);
  // The control is put back to the server's value.
  await page.waitForFunction(() => Number(document.querySelector('.param[data-param="ea.termination"] input[type="number"]').value) >= 0.99, null, { timeout: 30000 });
  await shot(page, 'error-toast');
});

test('a colour map that does not exist: one error, one message, nothing changed', async () => {
  await page.selectOption('select[data-stage="classify"]', 'lut');
  await page.waitForFunction(() => window.shearcast.quiet, null, { timeout: 30000 });
  const before = await serverState(page);
  const errors0 = await page.evaluate(() => window.shearcast.errors.length);
  // The Options panel offers only the server's colour maps (a menu), so
  // the name a client could still send goes the way the page's controls
  // send a parameter.
  await page.evaluate(() => window.shearcast.queueSet({ params: { 'lut.colormap': 'no-such-map' } }));
  await page.waitForFunction((n) => window.shearcast.errors.length > n, errors0, { timeout: 30000 });
  await page.waitForTimeout(1500); // a second error would have come by now
  const errs = await page.evaluate((n) => window.shearcast.errors.slice(n), errors0);
  assert.equal(errs.length, 1, `one error for one refused set: ${JSON.stringify(errs)}`);
  assert.equal(errs[0].code, 'bad_param');
  assert.match(errs[0].message, /no-such-map/);
  assert.equal(await page.locator('.toast', { hasText: 'no-such-map' }).count(), 1, 'one message in the page');
  const after = await serverState(page);
  for (const k of ['handlers', 'params', 'view', 'size', 'engine']) assert.deepEqual(after[k], before[k], `${k} unchanged by the refused set`);
  // The menu shows the map it showed before: its name, or "custom" for a
  // map edited in the transfer-function panel.
  await page.waitForFunction((cm) => {
    const sel = document.querySelector('.param[data-param="lut.colormap"] select');
    const names = [...sel.options].map((o) => o.value).filter(Boolean);
    return sel.value === (names.includes(cm) ? cm : '');
  }, before.params['lut.colormap'], { timeout: 30000 });
  await page.evaluate(() => document.querySelectorAll('.toast').forEach((t) => t.remove()));
});

test('light and dark themes; 1280×800 and phone width', async () => {
  const bg = () => page.evaluate(() => getComputedStyle(document.body).backgroundColor);
  await page.emulateMedia({ colorScheme: 'light' });
  const light = await bg();
  await page.emulateMedia({ colorScheme: 'dark' });
  const dark = await bg();
  assert.notEqual(light, dark, 'prefers-color-scheme switches the theme');
  await shot(page, 'desktop-dark');
  await page.click('#theme-toggle'); // auto -> light (the system is dark)
  assert.equal(await bg(), light, 'the toggle overrides the system');
  await page.click('#theme-toggle');
  await page.emulateMedia({ colorScheme: 'light' });
  // No horizontal overflow at 1280×800, nor on a phone.
  for (const [w, h] of [[1280, 800], [390, 844]]) {
    await page.setViewportSize({ width: w, height: h });
    // The viewer has measured its new panel (the canvas is the panel's
    // size) and the frames follow it.
    await page.waitForFunction((w) => {
      const s = window.shearcast, h = s.lastHeader, c = document.getElementById('viewer-canvas');
      const r = document.getElementById('viewer').getBoundingClientRect();
      return window.innerWidth === w && c.width === Math.max(1, Math.round(r.width)) && c.height === Math.max(1, Math.round(r.height)) &&
        s.quiet && h.quality === 'still' && h.width === c.width && h.height === c.height;
    }, w, { timeout: 60000, polling: 50 });
    const m = await page.evaluate(() => ({ sw: document.documentElement.scrollWidth, iw: window.innerWidth, cw: document.getElementById('viewer-canvas').getBoundingClientRect().width }));
    assert.ok(m.sw <= m.iw + 1, `no horizontal scrolling at ${w}×${h}: ${JSON.stringify(m)}`);
    assert.ok(m.cw > w * 0.4, `the image is wide enough at ${w}×${h}`);
    await shot(page, `layout-${w}x${h}`);
  }
  await page.setViewportSize({ width: 1280, height: 800 });
});

test('on a device pixel ratio of 2 the frames have the canvas device pixels', async () => {
  const ctx = await browser.newContext({ viewport: { width: 900, height: 700 }, deviceScaleFactor: 2 });
  const p = await newPage(ctx);
  await p.goto(url);
  await p.waitForFunction(() => window.shearcast?.hello, null, { timeout: 30000 });
  await p.selectOption('#volume-select', 'ch2.nii.gz');
  await p.click('#volume-open');
  await settled(p);
  const m = await p.evaluate(() => {
    const c = document.getElementById('viewer-canvas'), r = c.getBoundingClientRect(), h = window.shearcast.lastHeader;
    return { css: [r.width, r.height], px: [c.width, c.height], frame: [h.width, h.height] };
  });
  assert.deepEqual(m.px, m.css.map((v) => Math.round(v * 2)), `canvas = CSS size × 2: ${JSON.stringify(m)}`);
  assert.deepEqual(m.frame, m.px, 'the frame is the canvas size');
  await ctx.close();
});

test('uploads a NIfTI file with progress, and a raw file with its dimensions', async () => {
  // A NIfTI file through the file chooser (what a drop does too).
  const progress = [];
  await page.exposeFunction('scProgress', (v, m) => progress.push([v, m]));
  await page.evaluate(() => {
    const p = document.getElementById('upload-progress');
    new MutationObserver(() => window.scProgress(p.value, p.max)).observe(p, { attributes: true, childList: true });
  });
  const since = await frameCount(page);
  await page.setInputFiles('#file-input', brain);
  await page.waitForFunction(() => /ch2/.test(document.getElementById('volume-info').textContent) && window.shearcast.volumeOpen, null, { timeout: 30000 });
  await settled(page, { since });
  const size = fs.statSync(brain).size;
  assert.ok(progress.some(([v, m]) => m === size && v === size), `the progress bar reached ${size}: ${JSON.stringify(progress.slice(-3))}`);
  // A raw file: the form asks for the dimensions.
  const [nx, ny, nz] = [40, 30, 20];
  const raw = Buffer.alloc(nx * ny * nz * 2);
  let vmax = 0;
  for (let k = 0; k < nz; k++) for (let j = 0; j < ny; j++) for (let i = 0; i < nx; i++) {
    const r = Math.hypot(i - nx / 2, j - ny / 2, (k - nz / 2) * 1.5);
    const v = r < 9 ? 1000 + 40 * i : 0;
    vmax = Math.max(vmax, v);
    raw.writeUInt16BE(v, 2 * (i + nx * (j + ny * k)));
  }
  const rawPath = path.join(tmp, 'sphere.raw');
  fs.writeFileSync(rawPath, raw);
  await page.setInputFiles('#file-input', rawPath);
  await page.locator('#raw-form').waitFor({ state: 'visible' });
  await page.fill('#raw-nx', String(nx));
  await page.fill('#raw-ny', String(ny));
  await page.fill('#raw-nz', String(nz));
  await page.selectOption('#raw-type', 'uint16');
  await page.selectOption('#raw-endian', 'be');
  assert.match(await page.textContent('#raw-check'), /matches/);
  const since2 = await frameCount(page);
  await page.click('#raw-form button[type="submit"]');
  await page.waitForFunction(() => /40 × 30 × 20/.test(document.getElementById('volume-info').textContent), null, { timeout: 30000 });
  await settled(page, { since: since2 });
  const info = await page.textContent('#volume-info');
  assert.match(info, /uint16/);
  assert.ok(info.includes(`0 … ${vmax}`), `the value range is the sphere's, read big-endian: ${info}`);
  assert.ok(litFraction(await canvasPixels(page)) > 0.01, 'the sphere is visible');
  await shot(page, 'uploaded-raw');
});

test('a wrong token is refused with an error', async () => {
  const ctx = await browser.newContext();
  const p = await newPage(ctx);
  const resp = await p.goto(`${origin}/?token=not-the-token`);
  assert.equal(resp.status(), 403, 'the page is refused');
  assert.match(await p.textContent('body'), /token/, 'with a readable reason');
  await shot(p, 'wrong-token-page');
  // A page that is open when its token stops working (a restarted server,
  // a stale cookie) says so in its banner.
  await p.goto(url);
  await p.waitForFunction(() => window.shearcast?.hello, null, { timeout: 30000 });
  await ctx.clearCookies();
  await p.evaluate(() => {
    history.replaceState(null, '', '/?token=not-the-token');
    const c = window.shearcast.conn;
    c.url = c.url.replace(/token=[^&]*/, 'token=not-the-token');
    c.ws.close();
  });
  await p.waitForFunction(() => /token/.test(document.getElementById('banner-text').textContent) && !document.getElementById('banner').hidden, null, { timeout: 30000 });
  assert.match(await p.textContent('#conn-status'), /refused/);
  await shot(p, 'wrong-token-banner');
  await ctx.close();
});

test('a lost connection says so, and the page reconnects with its state', async () => {
  let since = await frameCount(page);
  await page.selectOption('#volume-select', 'ch2.nii.gz');
  await page.click('#volume-open');
  await settled(page, { since });
  since = await frameCount(page);
  await page.evaluate(() => window.shearcast.setView([30, 20, 10]));
  await settled(page, { since });
  const before = await serverState(page);
  const exit = await stopServer();
  await page.waitForFunction(() => !document.getElementById('banner').hidden, null, { timeout: 30000 });
  assert.match(await page.textContent('#banner-text'), /connection|reach/i);
  assert.match(await page.textContent('#conn-status'), /disconnected/);
  await shot(page, 'connection-lost');
  assert.deepEqual(exit, { code: 0, sig: null }, 'shearcast serve exits 0 on SIGTERM');
  // The same server again (same port and token): the page reconnects by
  // itself and restores its volume, camera and handlers in the new session.
  since = await frameCount(page);
  await startServer(['--port', new URL(origin).port, '--token', token]);
  await page.waitForFunction(() => document.getElementById('banner').hidden && window.shearcast.volumeOpen, null, { timeout: 60000 });
  await settled(page, { since });
  const after = await serverState(page);
  for (const k of ['volume', 'view', 'size', 'handlers']) assert.deepEqual(after[k], before[k], `${k} restored`);
  assert.equal(after.params['lut.colormap'], before.params['lut.colormap'], 'the transfer function restored');
  assert.deepEqual([after.params['lut.lo'], after.params['lut.hi']], [before.params['lut.lo'], before.params['lut.hi']], 'the window restored');
});

test('no script errors in the page, no unexpected server errors', async () => {
  // Refused connections are expected console errors in the token and
  // lost-connection tests; anything else is a bug.
  const real = pageErrors.filter((e) => !/WebSocket|403|Forbidden|ERR_CONNECTION_REFUSED|Failed to load resource/.test(e));
  assert.deepEqual(real, []);
});
