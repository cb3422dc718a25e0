// Dragging in the real page over a slow link (issue 15): Debian's chromium,
// headless, a 1280×800 page, its own `shearcast serve`, and between them
// tests/support/slowlink.py, a loopback proxy whose server→client direction
// carries 180 kB/s with 280 ms of one-way delay and small socket buffers.
// The page opens the brain ch2.nii.gz in ea + Phong + mr-default through
// its own controls, then the mouse drags the view round in circles for
// DRAG_SECONDS (4) and lets go.  Reported, one JSON line:
//   - fps: interactive frames that arrived while the button was down, a second;
//   - last_change_to_still_ms: from the page sending its last `set` (the
//     one of the mouse up) to the arrival of the still frame of that state;
//   - stale_after_last_change: frames of an older state that arrived after it;
//   - the frames' sizes, link levels and bytes.
//
//   node tests/browser/slowlink.mjs [build/shearcast] [--assert]
//
// With --assert (the CTest test browser_slowlink) it exits 1 unless the
// still came within 4 s, at most 3 stale frames arrived and the page got at
// least 3 frames a second: generous bounds for a noisy machine around the
// targets (2 s, 3, 6 fps; docs/performance.md has the figures).  Exit 77
// (skipped) without chromium, playwright-core, python3 or the brain, except
// under CI=true.  SLOWLINK_RATE, SLOWLINK_DELAY_MS and SLOWLINK_BUF change
// the link.

import { spawn, execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { createRequire } from 'node:module';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../..');
const args = process.argv.slice(2);
const check = args.includes('--assert');
const binArg = args.find((a) => a !== '--assert');
const bin = path.resolve(binArg || path.join(root, 'build/shearcast'));
const seconds = Number(process.env.DRAG_SECONDS || 4);
const brain = process.env.SC_BRAIN || '/usr/share/mricron/templates/ch2.nii.gz';
const chromiumPath = process.env.CHROMIUM || '/usr/bin/chromium';
const link = {
  rate: Number(process.env.SLOWLINK_RATE || 180000),
  delay_ms: Number(process.env.SLOWLINK_DELAY_MS || 280),
  buf: Number(process.env.SLOWLINK_BUF || 16384),
};

function skip(why) {
  if (process.env.CI === 'true') {
    console.error(`slowlink: ${why} (CI=true: a missing dependency fails)`);
    process.exit(1);
  }
  console.log(`slowlink: skipped: ${why}`);
  process.exit(77);
}
try { createRequire(import.meta.url).resolve('playwright-core'); } catch {
  skip('playwright-core is not installed (npm ci in tests/browser)');
}
if (!fs.existsSync(chromiumPath)) skip(`no chromium at ${chromiumPath}`);
if (!fs.existsSync(brain)) skip(`no ${brain} (apt-get install mricron-data)`);
try { execFileSync('python3', ['-c', '']); } catch { skip('no python3'); }

const { brainFolder, serve, launch, openLitBrain } = await import('./brain-page.mjs');
const round = (x, d = 1) => (x === null || x === undefined ? null : Number(x.toFixed(d)));

// The proxy in front of port: { proxy, port } (a promise of the port it prints).
function slowlink(port) {
  const proxy = spawn('python3', [path.join(root, 'tests/support/slowlink.py'), '--to', String(port),
    '--rate', String(link.rate), '--delay-ms', String(link.delay_ms), '--buf', String(link.buf)],
  { stdio: ['ignore', 'pipe', 'inherit'] });
  const got = new Promise((resolve, reject) => {
    let buf = '';
    proxy.stdout.on('data', (d) => { buf += d; if (buf.includes('\n')) resolve(Number(buf.split('\n')[0])); });
    proxy.on('exit', (c) => reject(new Error(`slowlink.py exited ${c}`)));
  });
  return { proxy, port: got };
}

async function drag(page) {
  const box = await page.locator('#viewer-canvas').boundingBox();
  const cx = box.x + box.width / 2, cy = box.y + box.height / 2, r = Math.min(box.width, box.height) / 6;
  await page.evaluate(() => { window.__frames = []; window.__sets = []; });
  await page.mouse.move(cx + r, cy);
  await page.mouse.down();
  const t0 = await page.evaluate(() => performance.now());
  const end = Date.now() + seconds * 1000;
  for (let i = 0; Date.now() < end; i++) {
    const a = i * 0.08;
    await page.mouse.move(cx + r * Math.cos(a), cy + r * Math.sin(a));
    await new Promise((res) => setTimeout(res, 16));
  }
  const tUp = await page.evaluate(() => performance.now());
  await page.mouse.up();
  await page.waitForFunction(() => {
    const s = window.shearcast, h = s.lastHeader;
    return s.quiet && h && h.quality === 'still' && h.id >= s.lastSetId;
  }, null, { timeout: 60000, polling: 20 });
  const { frames, sets } = await page.evaluate(() => ({ frames: window.__frames, sets: window.__sets }));
  const last = sets[sets.length - 1];
  const during = frames.filter((f) => f.q === 'interactive' && f.t >= t0 && f.t <= tUp);
  const after = frames.filter((f) => f.t > last.t);
  const still = after.find((f) => f.q === 'still' && f.id >= last.id);
  const stale = after.filter((f) => f.id < last.id);
  const levels = {};
  for (const f of during) levels[`${f.size[0]}x${f.size[1]} q${f.jq}`] = (levels[`${f.size[0]}x${f.size[1]} q${f.jq}`] || 0) + 1;
  return {
    seconds: round((tUp - t0) / 1000, 2),
    fps: round(during.length / ((tUp - t0) / 1000)),
    interactive_frames: during.length,
    interactive_kB: round(during.reduce((a, f) => a + f.bytes, 0) / 1000, 0),
    frames: levels,
    sets: sets.length,
    last_change_to_still_ms: still ? round(still.t - last.t, 0) : null,
    stale_after_last_change: stale.length,
    stale_kB: round(stale.reduce((a, f) => a + f.bytes, 0) / 1000, 0),
    stale: stale.map((f) => `${f.q} ${f.size[0]}x${f.size[1]} ${round(f.bytes / 1000, 0)} kB`),
    still_kB: still ? round(still.bytes / 1000, 0) : null,
    still_render_ms: still ? round(still.ms, 0) : null,
  };
}

const { data, name } = brainFolder(brain, 'sc-slowlink-');
const { server, url } = serve(bin, data);
let proxy = null, browser = null, result = null;
try {
  const direct = new URL(await url);
  const sl = slowlink(Number(direct.port));
  proxy = sl.proxy;
  const viaLink = new URL(direct);
  viaLink.port = String(await sl.port);
  browser = await launch(['--disable-gpu']);
  const page = await (await browser.newContext({ viewport: { width: 1280, height: 800 }, deviceScaleFactor: 1 })).newPage();
  page.setDefaultTimeout(60000);
  await openLitBrain(page, viaLink.href, name);
  // Every frame's arrival (before decoding) and every set sent.
  await page.evaluate(() => {
    const s = window.shearcast;
    window.__frames = [];
    window.__sets = [];
    s.conn.on('frame', ({ header: h, image }) => {
      window.__frames.push({ t: performance.now(), q: h.quality, id: h.id, seq: h.seq, size: [h.width, h.height],
        jq: h.jpeg_quality ?? null, bytes: image.length, ms: h.timings?.frame_ms });
    });
    const send = s.conn.send.bind(s.conn);
    s.conn.send = (msg) => {
      const id = send(msg);
      if (msg.type === 'set' && id !== null) window.__sets.push({ t: performance.now(), id });
      return id;
    };
  });
  await page.waitForFunction(() => {
    const s = window.shearcast, h = s.lastHeader;
    return s.quiet && h && h.quality === 'still' && h.id >= s.lastSetId && h.handlers?.shade === 'phong';
  }, null, { timeout: 60000 });
  const acks = await page.evaluate(() => window.shearcast.acks ?? null);
  result = {
    case: `${name} ea+phong+mr-default, 1280x800 page, via slowlink ${link.rate / 1000} kB/s, ${link.delay_ms} ms, buffers ${link.buf}`,
    cores: os.cpus().length, load: round(os.loadavg()[0], 2), acks_before_drag: acks, ...(await drag(page)),
  };
  console.log(JSON.stringify(result));
} finally {
  await browser?.close();
  proxy?.kill('SIGTERM');
  server.kill('SIGTERM');
  fs.rmSync(data, { recursive: true, force: true });
}

if (check) {
  const fails = [];
  if (result.last_change_to_still_ms === null || result.last_change_to_still_ms > 4000)
    fails.push(`the still came ${result.last_change_to_still_ms} ms after the last change (bound 4000, target 2000)`);
  if (result.stale_after_last_change > 3)
    fails.push(`${result.stale_after_last_change} stale frames arrived after the last change (bound 3)`);
  if (result.fps < 3)
    fails.push(`${result.fps} frames a second while dragging (bound 3, target 6)`);
  for (const f of fails) console.error(`slowlink: FAIL: ${f}`);
  process.exit(fails.length ? 1 : 0);
}
