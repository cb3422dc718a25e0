// Small DOM helpers shared by the panels: elements, messages, the theme.

export const $ = (sel, root = document) => root.querySelector(sel);

// el('div', {class: 'x', title: 't', onclick: fn}, child, 'text', ...)
export function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k.startsWith('on') && typeof v === 'function') e.addEventListener(k.slice(2), v);
    else if (k === 'class') e.className = v;
    else if (k === 'dataset') Object.assign(e.dataset, v);
    else if (k in e && typeof v !== 'string') e[k] = v;
    else e.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children.flat()) {
    if (c === null || c === undefined || c === false) continue;
    e.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return e;
}

// A number shown with at most `digits` significant digits, no exponent for
// everyday sizes.
export function fmt(x, digits = 4) {
  if (x === null || x === undefined) return 'auto';
  if (typeof x !== 'number') return String(x);
  if (!Number.isFinite(x)) return String(x);
  if (x !== 0 && (Math.abs(x) >= 1e7 || Math.abs(x) < 1e-4)) return x.toExponential(digits - 1);
  return String(Number(x.toPrecision(digits)));
}

// Round values from a to b for an axis, about `count` of them (steps of
// 1, 2 or 5 times a power of ten).
export function niceTicks(a, b, count = 5) {
  if (!(b > a) || !Number.isFinite(a) || !Number.isFinite(b)) return [];
  const raw = (b - a) / Math.max(1, count);
  const p = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * p).find((s) => s >= raw) || 10 * p;
  const ticks = [];
  for (let v = Math.ceil(a / step) * step; v <= b + step * 1e-9; v += step) ticks.push(Number(v.toPrecision(12)));
  return ticks;
}

export function bytes(n) {
  if (!Number.isFinite(n)) return '?';
  const u = ['B', 'KiB', 'MiB', 'GiB', 'TiB'];
  let i = 0;
  while (n >= 1024 && i < u.length - 1) { n /= 1024; i++; }
  return `${i ? n.toFixed(n < 10 ? 2 : 1) : n} ${u[i]}`;
}

const toastBox = () => document.getElementById('toasts');

// A message in the corner; errors stay until closed or replaced by eight
// newer ones, notes fade after a few seconds.
export function toast(text, { kind = 'error', timeout } = {}) {
  const box = toastBox();
  const close = el('button', { type: 'button', 'aria-label': 'Dismiss', title: 'Dismiss' }, '×');
  const t = el('div', { class: `toast ${kind}`, role: kind === 'error' ? 'alert' : 'status' },
    el('p', {}, text), close);
  close.addEventListener('click', () => t.remove());
  box.append(t);
  while (box.children.length > 8) box.firstElementChild.remove();
  const ms = timeout ?? (kind === 'error' ? 12000 : 4000);
  if (ms > 0) setTimeout(() => t.remove(), ms);
  return t;
}

export function banner(text, { retry } = {}) {
  const b = document.getElementById('banner');
  if (!text) { b.hidden = true; return; }
  document.getElementById('banner-text').textContent = text;
  const btn = document.getElementById('banner-retry');
  btn.hidden = !retry;
  btn.onclick = retry || null;
  b.hidden = false;
}

// Theme: 'auto' follows prefers-color-scheme; 'light' and 'dark' override
// it through html[data-theme] and are remembered.
const THEMES = ['auto', 'light', 'dark'];
export function initTheme(button) {
  let theme = 'auto';
  try { theme = localStorage.getItem('shearcast.theme') || 'auto'; } catch { /* private mode */ }
  const apply = () => {
    if (theme === 'auto') delete document.documentElement.dataset.theme;
    else document.documentElement.dataset.theme = theme;
    button.textContent = `Theme: ${theme}`;
    button.title = theme === 'auto' ? 'Theme: follows the system (click for light, dark)' : `Theme: ${theme} (click to change)`;
    try { localStorage.setItem('shearcast.theme', theme); } catch { /* private mode */ }
  };
  const cycle = () => {
    // From auto, go to the opposite of what the system shows.
    if (theme === 'auto') {
      const dark = window.matchMedia('(prefers-color-scheme: dark)').matches;
      theme = dark ? 'light' : 'dark';
    } else {
      theme = THEMES[(THEMES.indexOf(theme) + 1) % THEMES.length];
    }
    apply();
  };
  button.addEventListener('click', cycle);
  apply();
  return { cycle, get: () => theme };
}

export function cssVar(name) {
  return getComputedStyle(document.documentElement).getPropertyValue(name).trim();
}

// Resizes a canvas's backing store to its CSS box times devicePixelRatio;
// returns the 2-D context scaled so that drawing is in CSS pixels.
export function fitCanvas(canvas) {
  const dpr = window.devicePixelRatio || 1;
  const r = canvas.getBoundingClientRect();
  const w = Math.max(1, Math.round(r.width * dpr)), h = Math.max(1, Math.round(r.height * dpr));
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  const ctx = canvas.getContext('2d');
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  return { ctx, width: r.width, height: r.height };
}

export function isTextField(target) {
  if (!target || !(target instanceof Element)) return false;
  if (target.isContentEditable) return true;
  const tag = target.tagName;
  if (tag === 'TEXTAREA' || tag === 'SELECT') return true;
  if (tag !== 'INPUT') return false;
  return !['checkbox', 'radio', 'button', 'range', 'color', 'file', 'submit'].includes(target.type);
}

export function download(blob, name) {
  const a = el('a', { href: URL.createObjectURL(blob), download: name });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}
