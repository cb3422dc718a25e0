// Takes the README's screenshot of the browser client with the real brain:
//   node tests/browser/screenshot.mjs [path/to/shearcast] [out.png]
// (default out: docs/images/client.png).  Starts its own `shearcast serve`
// on loopback, like client.test.mjs.

import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { brainFolder, serve, launch, openLitBrain } from './brain-page.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../..');
const bin = path.resolve(process.argv[2] || path.join(root, 'build/shearcast'));
const out = path.resolve(process.argv[3] || path.join(root, 'docs/images/client.png'));
const brain = process.env.SC_BRAIN || '/usr/share/mricron/templates/ch2bet.nii.gz';

const { data, name } = brainFolder(brain, 'sc-shot-');
const { server, url: urlp } = serve(bin, data);
const url = await urlp;

const browser = await launch();
try {
  const page = await (await browser.newContext({ viewport: { width: 1280, height: 800 }, deviceScaleFactor: 0.72, colorScheme: 'dark' })).newPage();
  await openLitBrain(page, url, name);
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
