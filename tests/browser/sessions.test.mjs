// Browser test of saved sessions (issue 14, docs/protocol.md "Saved
// sessions"): in the page, Save session writes NAME.scs.json in the
// server's data folder (the library's document: format, version, the
// volume by its data-folder name) and the name shows in the Open session
// list; after the view and the mode changed, Open session brings back the
// server's state member for member, the page's controls, and the still
// frame byte for byte; `shearcast render --state` of the same file gives
// the same pixels; a bad name is refused in the page. Real chromium
// against a real `shearcast serve` on loopback.
//
//   node tests/browser/sessions.test.mjs [path/to/shearcast]

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { preflight } from './preflight.mjs';
import { frames, settled, serverState, stillPNG, decodePNG } from './page.mjs';

const brain = process.env.SC_BRAIN || '/usr/share/mricron/templates/ch2.nii.gz';
const { bin, artifacts } = preflight({ files: [[brain, 'apt-get install mricron-data']] });
const { brainFolder, serve, launch } = await import('./brain-page.mjs');

let data, server, url, browser, page;
const pageErrors = [];


before(async () => {
  data = brainFolder(brain, 'sc-sessions-');
  ({ server, url } = serve(bin, data.data));
  url = await url;
  browser = await launch(['--disable-gpu']);
  const context = await browser.newContext({ viewport: { width: 1280, height: 860 }, deviceScaleFactor: 1 });
  page = await context.newPage();
  page.on('pageerror', (e) => pageErrors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') pageErrors.push(`console: ${m.text()}`); });
  await page.goto(url);
  await page.waitForFunction(() => window.shearcast?.hello, null, { timeout: 30000 });
  const since = await frames(page);
  await page.selectOption('#volume-select', data.name);
  await page.click('#volume-open');
  await page.waitForFunction(() => window.shearcast.volumeOpen, null, { timeout: 30000 });
  await settled(page, { since });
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

test('Save session, change the view, Open session: the state and the image come back', async () => {
  // the Sessions part of the Reader panel is folded until opened
  assert.equal(await page.locator('#session-save').isVisible(), false, 'folded at first');
  await page.click('#sessions summary');
  assert.equal(await page.locator('#session-open').isDisabled(), true, 'nothing to open yet');
  // a view and a look of this client's own
  let since = await frames(page);
  await page.evaluate(() => window.shearcast.setView([35, 25, 0]));
  await page.selectOption('select[data-stage="integrate"]', 'ea');
  await page.selectOption('select[data-stage="shade"]', 'phong');
  await settled(page, { since });
  const saved = await serverState(page);
  const a = await stillPNG(page);
  await page.screenshot({ path: path.join(artifacts, 'sessions-saved.png') });

  await page.fill('#session-name', 'brain-35');
  await page.click('#session-save');
  await page.waitForFunction(() => [...document.querySelectorAll('#session-select option')].some((o) => o.value === 'brain-35'),
    null, { timeout: 30000 });
  const file = path.join(data.data, 'brain-35.scs.json');
  assert.ok(fs.existsSync(file), 'the session is a file in the data folder');
  const doc = JSON.parse(fs.readFileSync(file, 'utf8'));
  assert.equal(doc.format, 'shearcast-session');
  assert.equal(doc.version, 1);
  assert.equal(doc.volume.path, data.name, 'the volume by its name in the data folder');
  assert.deepEqual(doc.camera.view, saved.view);
  assert.equal(doc.handlers.integrate, 'ea');
  assert.equal(doc.handlers.shade, 'phong');

  // another view and mode
  since = await frames(page);
  await page.evaluate(() => window.shearcast.setView([140, -30, 10]));
  await page.selectOption('select[data-stage="integrate"]', 'mip');
  await settled(page, { since });
  const b = await stillPNG(page);
  assert.ok(!a.equals(b), 'the changed view is another picture');

  since = await frames(page);
  await page.selectOption('#session-select', 'brain-35');
  await page.click('#session-open');
  await page.waitForFunction((since) => {
    const s = window.shearcast, h = s.lastStillHeader;
    return s.stills > 0 && h && s.frames > since && h.view[0] === 35 && s.quiet;
  }, since, { timeout: 60000, polling: 50 });
  await settled(page, { since });
  const back = await serverState(page);
  for (const k of ['view', 'pan', 'zoom', 'size', 'engine', 'handlers', 'params', 'volume'])
    assert.deepEqual(back[k], saved[k], `the server's ${k} is the saved one`);
  assert.equal(await page.locator('select[data-stage="integrate"]').inputValue(), 'ea', 'the page shows the saved mode');
  assert.deepEqual(await page.evaluate(() => window.shearcast.model.view), saved.view, 'the page has the saved view');
  const c = await stillPNG(page);
  assert.ok(a.equals(c), 'the still after Open session is the saved one byte for byte');
  await page.screenshot({ path: path.join(artifacts, 'sessions-loaded.png') });

  // the command line renders the same file to the same pixels
  const out = path.join(fs.mkdtempSync(path.join(os.tmpdir(), 'sc-sessions-cli-')), 'cli.png');
  execFileSync(bin, ['render', '--state', file, '-o', out]);
  const cli = await decodePNG(page, fs.readFileSync(out)), web = await decodePNG(page, a);
  assert.equal(cli.w, web.w);
  assert.equal(cli.h, web.h);
  assert.ok(cli.data.equals(web.data), 'shearcast render --state gives the page\'s pixels');
  fs.rmSync(path.dirname(out), { recursive: true, force: true });
});

test('a bad session name is refused in the page, and nothing is written', async () => {
  const before = fs.readdirSync(data.data).sort();
  await page.fill('#session-name', '../up');
  await page.click('#session-save');
  await page.waitForFunction(() => document.querySelector('#session-hint').textContent.length > 0);
  assert.equal(await page.evaluate(() => document.querySelector('#session-name').validity.valid), false);
  assert.deepEqual(fs.readdirSync(data.data).sort(), before, 'no file was written');
  assert.deepEqual(pageErrors, [], 'no page errors');
});
