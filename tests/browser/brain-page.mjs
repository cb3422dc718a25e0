// What the browser tools that show the real brain share (screenshot.mjs,
// measure-drag.mjs): a data folder holding a copy of the brain, a
// `shearcast serve` on loopback over it, Debian's chromium, and the page
// opened on the brain in ea + Phong + the mr-default preset through the
// page's own controls.

import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';

const { chromium } = createRequire(import.meta.url)('playwright-core');

// A temporary data folder with a copy of brain: { data, name }.
export function brainFolder(brain, prefix) {
  const data = fs.mkdtempSync(path.join(os.tmpdir(), prefix));
  const name = path.basename(brain);
  fs.copyFileSync(brain, path.join(data, name));
  return { data, name };
}

// `shearcast serve --port 0 --data DATA ...args`: { server, url }, url a
// promise of the first line it prints.
export function serve(bin, data, args = []) {
  const server = spawn(bin, ['serve', '--port', '0', '--data', data, ...args],
    { stdio: ['ignore', 'pipe', 'inherit'] });
  const url = new Promise((resolve, reject) => {
    let buf = '';
    server.stdout.on('data', (d) => { buf += d; if (buf.includes('\n')) resolve(buf.split('\n')[0].trim()); });
    server.on('exit', (c) => reject(new Error(`shearcast serve exited ${c}`)));
  });
  return { server, url };
}

// Debian's chromium (CHROMIUM overrides), headless, never a download.
export function launch(extraArgs = []) {
  return chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-background-networking', '--disable-component-update',
      '--no-first-run', '--force-color-profile=srgb', ...extraArgs],
  });
}

// Opens url, then the volume name, in ea + Phong + mr-default over the
// data range at full opacity: the look the screenshot and the drag
// measurements were made with (the page opens in the mr-brain preset,
// whose window and opacity differ), set through the page's controls.
export async function openLitBrain(page, url, name) {
  await page.goto(url);
  await page.waitForFunction(() => window.shearcast?.hello);
  await page.selectOption('#volume-select', name);
  await page.click('#volume-open');
  await page.waitForFunction(() => window.shearcast.volumeOpen && window.shearcast.model.preset);
  await page.selectOption('select[data-stage="integrate"]', 'ea');
  await page.selectOption('select[data-stage="shade"]', 'phong');
  await page.selectOption('#tf-preset', 'mr-default');
  await page.click('#win-auto');
  const opacity = page.locator('.param[data-param="lut.max_opacity"] input[type="number"]');
  await opacity.fill('1');
  await opacity.press('Enter');
}
