// Dragging in the real page, measured (issue 12's browser target; reports,
// never asserts): Debian's chromium, headless, 1280×800, drives the browser
// client against its own `shearcast serve`, opens the real brain ch2.nii.gz,
// sets ea + Phong + the mr-default preset through the page's controls, then
// drags the view round in circles for a few seconds, twice (the first drag
// pays for the coarse copies and their caches), and reports per drag:
//   - fps: interactive frames received per second while the button is down;
//   - levels: how many of them were rendered at each level of detail;
//   - links: how many at each link level (docs/protocol.md, "Flow
//     control"; 0 on loopback: the session's size and JPEG quality);
//   - frame_ms: their median server time (render; encode apart);
//   - release_to_still_ms: mouse up to the still frame's arrival, and
//     release_to_shown_ms to the first animation frame that shows it.
//
//   node tests/browser/measure-drag.mjs [build/shearcast] [BUDGET_MS ...]
//
// One server per budget (`serve --frame-budget B`; default: 50 then 0, the
// budget off), one JSON line per drag on stdout.  DRAG_SECONDS (default 4) is
// the length of a drag, SC_BRAIN the volume, CHROMIUM the browser.

import os from 'node:os';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { brainFolder, serve as serveData, launch, openLitBrain } from './brain-page.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../..');
const args = process.argv.slice(2);
const bin = path.resolve(args[0] && !/^\d+$/.test(args[0]) ? args.shift() : path.join(root, 'build/shearcast'));
const budgets = args.length ? args.map(Number) : [50, 0];
const seconds = Number(process.env.DRAG_SECONDS || 4);
const brain = process.env.SC_BRAIN || '/usr/share/mricron/templates/ch2.nii.gz';

const { data, name } = brainFolder(brain, 'sc-drag-');
const serve = (budget) => serveData(bin, data, ['--frame-budget', String(budget)]);

const median = (a) => { const s = [...a].sort((x, y) => x - y); return s.length ? s[s.length >> 1] : null; };
const round = (x, d = 1) => (x === null || x === undefined ? null : Number(x.toFixed(d)));

async function drag(page, budget, n) {
  const box = await page.locator('#viewer-canvas').boundingBox();
  const cx = box.x + box.width / 2, cy = box.y + box.height / 2, r = Math.min(box.width, box.height) / 6;
  await page.evaluate(() => { window.__log = []; });
  await page.mouse.move(cx + r, cy);
  await page.mouse.down();
  const t0 = await page.evaluate(() => performance.now());
  const end = Date.now() + seconds * 1000;
  for (let i = 0; Date.now() < end; i++) {
    const a = i * 0.08;   // a circle about every 1.3 s at 60 moves a second
    await page.mouse.move(cx + r * Math.cos(a), cy + r * Math.sin(a));
    await new Promise((res) => setTimeout(res, 16));
  }
  const tUp = await page.evaluate(() => performance.now());
  await page.mouse.up();
  await page.waitForFunction(() => {
    const s = window.shearcast, h = s.lastHeader;
    return s.quiet && h && h.quality === 'still' && h.id >= s.lastSetId && window.__stillShown;
  }, null, { timeout: 60000, polling: 20 });
  const log = await page.evaluate(() => ({ frames: window.__log, shown: window.__stillShown }));
  const during = log.frames.filter((f) => f.q === 'interactive' && f.t >= t0 && f.t <= tUp);
  const still = log.frames.find((f) => f.q === 'still' && f.t > tUp);
  const levels = {}, links = {};
  for (const f of during) levels[f.lod] = (levels[f.lod] || 0) + 1;
  for (const f of during) links[f.link] = (links[f.link] || 0) + 1;
  return {
    budget_ms: budget, drag: n, seconds: round((tUp - t0) / 1000, 2), size: during[0] ? during[0].size : null,
    interactive_frames: during.length, fps: round(during.length / ((tUp - t0) / 1000)),
    levels, links, frame_ms: round(median(during.map((f) => f.ms))), encode_ms: round(median(during.map((f) => f.enc))),
    release_to_still_ms: still ? round(still.t - tUp, 0) : null,
    release_to_shown_ms: log.shown ? round(log.shown - tUp, 0) : null,
    still_frame_ms: still ? round(still.ms) : null,
  };
}

const browser = await launch(['--disable-gpu']);
try {
  for (const budget of budgets) {
    const { server, url } = serve(budget);
    try {
      const page = await (await browser.newContext({ viewport: { width: 1280, height: 800 }, deviceScaleFactor: 1 })).newPage();
      await openLitBrain(page, await url, name);
      // Every frame's arrival (before decoding) and the first animation
      // frame after a still has been shown.
      await page.evaluate(() => {
        const s = window.shearcast;
        window.__log = [];
        s.conn.on('frame', ({ header: h }) => {
          window.__log.push({ t: performance.now(), q: h.quality, lod: h.lod ?? 0, link: h.link ?? 0, ms: h.timings?.frame_ms,
            enc: h.timings?.encode_ms, size: [h.width, h.height] });
          if (h.quality === 'still') window.__stillShown = null;
        });
        const watch = () => {
          const h = s.lastHeader;
          if (h && h.quality === 'still' && window.__stillShown === null) window.__stillShown = performance.now();
          requestAnimationFrame(watch);
        };
        window.__stillShown = null;
        requestAnimationFrame(watch);
      });
      await page.waitForFunction(() => {
        const s = window.shearcast, h = s.lastHeader;
        return s.quiet && h && h.quality === 'still' && h.id >= s.lastSetId && h.handlers?.shade === 'phong';
      }, null, { timeout: 60000 });
      for (let n = 1; n <= 2; n++) {
        await page.evaluate(() => { window.__stillShown = undefined; });
        console.log(JSON.stringify({ case: `${name} ea+phong+mr-default, 1280x800 page`, cores: os.cpus().length, load: round(os.loadavg()[0], 2), ...(await drag(page, budget, n)) }));
      }
      await page.context().close();
    } finally {
      server.kill('SIGTERM');
    }
  }
} finally {
  await browser.close();
  fs.rmSync(data, { recursive: true, force: true });
}
