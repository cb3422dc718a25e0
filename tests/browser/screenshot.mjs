// Takes the README's screenshot of the browser client with the real brain:
//   node tests/browser/screenshot.mjs [path/to/shearcast] [out.png]
// (default out: docs/images/client.png).  Starts its own `shearcast serve`
// on loopback, like client.test.mjs.

import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { createRequire } from 'node:module';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../..');
const bin = path.resolve(process.argv[2] || path.join(root, 'build/shearcast'));
const out = path.resolve(process.argv[3] || path.join(root, 'docs/images/client.png'));
const brain = process.env.SC_BRAIN || '/usr/share/mricron/templates/ch2bet.nii.gz';
const { chromium } = createRequire(import.meta.url)('playwright-core');

const data = fs.mkdtempSync(path.join(os.tmpdir(), 'sc-shot-'));
const name = path.basename(brain);
fs.copyFileSync(brain, path.join(data, name));
const server = spawn(bin, ['serve', '--port', '0', '--data', data], { stdio: ['ignore', 'pipe', 'inherit'] });
const url = await new Promise((resolve, reject) => {
  let buf = '';
  server.stdout.on('data', (d) => { buf += d; if (buf.includes('\n')) resolve(buf.split('\n')[0].trim()); });
  server.on('exit', (c) => reject(new Error(`shearcast serve exited ${c}`)));
});

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-background-networking', '--disable-component-update', '--no-first-run', '--force-color-profile=srgb'],
});
try {
  const page = await (await browser.newContext({ viewport: { width: 1280, height: 800 }, deviceScaleFactor: 0.72, colorScheme: 'dark' })).newPage();
  await page.goto(url);
  await page.waitForFunction(() => window.shearcast?.hello);
  await page.selectOption('#volume-select', name);
  await page.click('#volume-open');
  await page.waitForFunction(() => window.shearcast.volumeOpen);
  await page.selectOption('select[data-stage="integrate"]', 'ea');
  await page.selectOption('select[data-stage="shade"]', 'phong');
  await page.selectOption('#tf-preset', 'mr-default');
  // The README's view 90,-30,90.
  await page.evaluate(() => window.shearcast.setView([90, -30, 90]));
  await page.waitForFunction(() => {
    const s = window.shearcast, h = s.lastHeader;
    return s.quiet && h && h.quality === 'still' && h.id >= s.lastSetId;
  }, null, { timeout: 30000 });
  await page.waitForTimeout(300);
  await page.screenshot({ path: out });
  console.log(`wrote ${out} (${fs.statSync(out).size} bytes)`);
} finally {
  await browser.close();
  server.kill('SIGTERM');
  fs.rmSync(data, { recursive: true, force: true });
}
