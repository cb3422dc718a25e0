// The start the browser tests share: the shearcast binary (argv[2],
// $SHEARCAST or build/shearcast), the artifacts folder (screenshots, beside
// the binary unless $SC_BROWSER_ARTIFACTS), and the checks for what they
// need. A missing dependency skips (exit 77), or fails under CI=true; a
// missing binary always fails. Imports nothing that may be missing, so
// it runs before playwright-core is loaded.
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { createRequire } from 'node:module';

export const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');

export function skip(why) {
  if (process.env.CI === 'true') { console.error(`browser tests: ${why} (CI=true: a missing dependency fails)`); process.exit(1); }
  console.log(`browser tests: skipped: ${why}`);
  process.exit(77);
}

// files: [[path, what installs it], ...] that must exist. Returns the
// binary, the artifacts folder (made) and axe-core's script.
export function preflight({ files = [] } = {}) {
  const bin = path.resolve(process.argv[2] || process.env.SHEARCAST || path.join(root, 'build/shearcast'));
  const chromiumPath = process.env.CHROMIUM || '/usr/bin/chromium';
  const artifacts = process.env.SC_BROWSER_ARTIFACTS || path.join(path.dirname(bin), 'browser-artifacts');
  const require = createRequire(import.meta.url);
  let axePath;
  try { require.resolve('playwright-core'); axePath = require.resolve('axe-core/axe.min.js'); } catch {
    skip('playwright-core or axe-core is not installed (run scripts/setup, or npm ci in tests/browser)');
  }
  if (!fs.existsSync(chromiumPath)) skip(`no chromium at ${chromiumPath} (apt-get install chromium)`);
  for (const [f, install] of files) if (!fs.existsSync(f)) skip(`no ${f} (${install})`);
  if (!fs.existsSync(bin)) { console.error(`browser tests: no shearcast binary at ${bin}`); process.exit(1); }
  fs.mkdirSync(artifacts, { recursive: true });
  return { bin, artifacts, axePath };
}
