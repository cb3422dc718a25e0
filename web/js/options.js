// The options panel, generated from hello.handlers and nothing else: per
// stage a dropdown of its handlers, per parameter a control chosen by its
// descriptor's type (docs/protocol.md, `shearcast handlers --json`).  A new
// handler or parameter on the server appears here without a client change.

import { el, fmt } from './ui.js';
import { fromPreset, fromParaView, hex, colorAt } from './colormaps.js';

let uid = 0;
const nextId = (p) => `${p}-${++uid}`;

// A slider only makes sense over a range a person can cover.
const SANE = 1e9;

export class OptionsPanel {
  // callbacks: onHandler(stage, handler), onParam(key, value, final),
  // onEngine(name)
  constructor(root, callbacks) {
    this.root = root;
    this.cb = callbacks;
    this.controls = new Map();   // param key -> {set(value)}
    this.stageSelects = new Map();
    this.handlerBoxes = new Map(); // "stage.handler" -> element
    this.dataRange = null;
  }

  // The key the protocol addresses a parameter by: HANDLER.PARAM, or
  // STAGE.HANDLER.PARAM where a handler name appears in two stages.
  static keys(desc) {
    const count = new Map();
    for (const s of desc.stages) for (const h of s.handlers) count.set(h.name, (count.get(h.name) || 0) + 1);
    return (stage, handler, param) => (count.get(handler) > 1 ? `${stage}.${handler}.${param}` : `${handler}.${param}`);
  }

  build(desc, { engines = [], engine, presets = [] } = {}) {
    this.desc = desc;
    this.presets = presets;
    this.key = OptionsPanel.keys(desc);
    this.controls.clear();
    this.stageSelects.clear();
    this.handlerBoxes.clear();
    const parts = [];

    if (engines.length) {
      const id = nextId('engine');
      const sel = el('select', { id, onchange: () => this.cb.onEngine?.(sel.value) },
        engines.map((e) => el('option', { value: e }, e)));
      sel.value = engine || engines[0];
      this.engineSelect = sel;
      parts.push(el('div', { class: 'stage-select engine' }, el('label', { for: id }, 'engine'), sel));
    }

    for (const stage of desc.stages) {
      const id = nextId(`stage-${stage.name}`);
      const select = el('select', {
        id,
        dataset: { stage: stage.name },
        title: stage.handlers.map((h) => `${h.name}: ${h.help}`).join('\n'),
      }, stage.handlers.map((h) => el('option', { value: h.name, title: h.help }, h.name)));
      select.value = stage.default;
      select.addEventListener('change', () => {
        this.showHandler(stage.name, select.value);
        this.cb.onHandler?.(stage.name, select.value);
      });
      this.stageSelects.set(stage.name, select);
      const boxes = stage.handlers.map((h) => this.handlerParams(stage, h));
      const fs = el('fieldset', { class: 'stage', dataset: { stage: stage.name } },
        el('legend', {}, stage.name),
        el('div', { class: 'stage-select' }, el('label', { for: id, class: 'sr' }, 'handler'), select),
        boxes);
      parts.push(fs);
      this.showHandler(stage.name, stage.default);
    }
    // The pipeline's own parameters (crop and clip): a handler of no stage,
    // its parameters built like every handler's (keys region.PARAM).
    if (desc.region) {
      const stage = { name: desc.region.name };
      parts.push(el('fieldset', { class: 'stage', dataset: { stage: stage.name } },
        el('legend', {}, stage.name), this.handlerParams(stage, desc.region)));
    }
    this.root.replaceChildren(...parts);
  }

  handlerParams(stage, h) {
    const basic = h.params.filter((p) => !p.advanced).map((p) => this.param(stage, h, p));
    const adv = h.params.filter((p) => p.advanced).map((p) => this.param(stage, h, p));
    const box = el('div', {
      class: 'handler-params',
      dataset: { stage: stage.name, handler: h.name },
      role: 'group',
      'aria-label': `${stage.name} ${h.name} parameters`,
    },
    el('p', { class: 'hint' }, h.help),
    basic,
    adv.length ? el('details', { class: 'advanced' }, el('summary', {}, 'advanced'), adv) : null);
    this.handlerBoxes.set(`${stage.name}.${h.name}`, box);
    return box;
  }

  showHandler(stage, handler) {
    for (const [k, box] of this.handlerBoxes) {
      const [s, hname] = k.split('.');
      if (s === stage) box.hidden = hname !== handler;
    }
  }

  // One parameter's control, by type.
  param(stage, h, p) {
    const key = this.key(stage.name, h.name, p.name);
    const id = nextId(`p-${h.name}-${p.name}`);
    // The label is for people; the protocol's name (what --set and `set`
    // take) is in the tooltip.
    const title = `${key}: ${p.help}` + (p.runtime === false ? ' (re-initializes the handler)' : '');
    const text = p.label || p.name;
    const label = el('label', { for: id, title }, text);
    const ctl = el('div', { class: 'ctl' });
    const row = el('div', { class: 'param', dataset: { param: key, stage: stage.name, handler: h.name, type: p.type }, title }, label, ctl);
    const send = (v, final = true) => this.cb.onParam?.(key, v, final);
    let set;

    if (p.type === 'bool') {
      const cb = el('input', { type: 'checkbox', id, title });
      cb.addEventListener('change', () => send(cb.checked));
      ctl.append(cb);
      set = (v) => { cb.checked = !!v; };
    } else if (p.type === 'enum') {
      const sel = el('select', { id, title }, (p.choices || p.items || []).map((it) => el('option', { value: it.name, title: it.help || '' }, it.name)));
      sel.addEventListener('change', () => send(sel.value));
      ctl.append(sel);
      set = (v) => { if (v !== null && v !== undefined) sel.value = String(v); };
    } else if (p.type === 'int' || p.type === 'float') {
      const isInt = p.type === 'int';
      const num = el('input', { type: 'number', id, title, step: isInt ? '1' : 'any' });
      if (Number.isFinite(p.min)) num.min = p.min;
      if (Number.isFinite(p.max)) num.max = p.max;
      const range = el('input', { type: 'range', title, 'aria-label': `${text} slider` });
      const sliderRange = () => {
        let lo = p.min, hi = p.max;
        if (!(Math.abs(lo) < SANE && Math.abs(hi) < SANE) && this.dataRange) {
          lo = Math.max(lo ?? -Infinity, this.dataRange[0]);
          hi = Math.min(hi ?? Infinity, this.dataRange[1]);
        }
        return Number.isFinite(lo) && Number.isFinite(hi) && hi > lo && Math.abs(lo) < SANE && Math.abs(hi) < SANE ? [lo, hi] : null;
      };
      const configure = () => {
        const r = sliderRange();
        range.hidden = !r;
        if (r) {
          range.min = r[0]; range.max = r[1];
          range.step = isInt ? '1' : String((r[1] - r[0]) / 1000);
        }
      };
      configure();
      let auto = null;
      const parse = (s) => {
        const v = Number(s);
        if (!Number.isFinite(v)) return null;
        return isInt ? Math.round(v) : v;
      };
      range.addEventListener('input', () => { num.value = fmt(Number(range.value), 6); send(parse(range.value), false); });
      range.addEventListener('change', () => send(parse(range.value), true));
      num.addEventListener('change', () => {
        const v = parse(num.value);
        if (v === null) return;
        if (!range.hidden) range.value = v;
        send(v, true);
      });
      ctl.append(range, num);
      if (p.auto) {
        const aid = nextId('auto');
        auto = el('input', { type: 'checkbox', id: aid, title: `${text}: auto (derived from the data)` });
        auto.addEventListener('change', () => {
          num.disabled = range.disabled = auto.checked;
          if (auto.checked) send(null);
          else {
            const v = parse(num.value) ?? parse(range.value) ?? (p.min > -SANE ? p.min : 0);
            num.value = fmt(v, 6);
            send(v);
          }
        });
        ctl.append(el('label', { class: 'check', for: aid }, auto, 'auto'));
      }
      set = (v) => {
        configure();
        const isAuto = v === null || v === undefined;
        if (auto) auto.checked = isAuto;
        num.disabled = range.disabled = !!(auto && isAuto);
        if (!isAuto) { num.value = fmt(v, 6); range.value = v; }
        else if (this.dataRange && /lo|min/.test(p.name)) { num.value = fmt(this.dataRange[0], 6); range.value = this.dataRange[0]; }
        else if (this.dataRange && /hi|max/.test(p.name)) { num.value = fmt(this.dataRange[1], 6); range.value = this.dataRange[1]; }
      };
      row.reconfigure = configure;
    } else if (p.name === 'colormap' && this.presets.length) {
      set = this.colormapControl(id, title, ctl, send);
    } else {
      // string (and any type this client has not seen): a text field, a
      // colour picker where the value is a #rrggbb colour.
      const colour = typeof p.default === 'string' && /^#[0-9a-f]{6}$/i.test(p.default);
      const input = el('input', { type: colour ? 'color' : 'text', id, title, spellcheck: 'false' });
      // `change` alone: Enter in a text field fires it too (a keydown
      // handler as well sent every value twice, and a refused value gave
      // two errors).
      input.addEventListener('change', () => send(input.value));
      ctl.append(input);
      set = (v) => {
        const s = v === null || v === undefined ? '' : String(v);
        // A long JSON colour map is shown by its name, not its text.
        if (!colour && s.length > 200 && /^\s*[[{]/.test(s)) {
          input.value = '(edited in the transfer-function panel)';
          input.title = `${title}\n${s.slice(0, 200)}…`;
        } else {
          input.value = s;
        }
      };
    }
    set(p.default);
    this.controls.set(key, { set, row });
    return row;
  }

  // A colour map as a person sees one: the preset's name with a swatch of
  // its colours; a map edited in the transfer-function panel (JSON text)
  // is "custom", its swatch its own colours.
  colormapControl(id, title, ctl, send) {
    const names = this.presets.map((x) => (typeof x === 'string' ? x : x?.Name ?? x?.name)).filter(Boolean);
    const custom = el('option', { value: '' }, 'custom (transfer-function panel)');
    const sel = el('select', { id, title }, custom, names.map((n) => el('option', { value: n }, n)));
    const swatch = el('span', { class: 'swatch-bar', 'aria-hidden': 'true' });
    sel.addEventListener('change', () => { if (sel.value) send(sel.value); });
    ctl.append(swatch, sel);
    return (v) => {
      const s = v === null || v === undefined ? '' : String(v);
      let tf = null;
      if (names.includes(s)) { sel.value = s; tf = fromPreset(s, this.presets); } else {
        sel.value = '';
        try { tf = fromParaView(JSON.parse(s)).tf; } catch { tf = null; }
      }
      custom.hidden = sel.value !== '';
      swatch.style.background = tf ? gradient(tf) : '';
      swatch.title = tf ? `colours of ${sel.value || tf.name || 'the custom map'}` : '';
    };
  }

  // Applies a `state` message (or its handlers / params parts).
  // A forced update (after an error) also resets the focused control.
  update(state, { force = false } = {}) {
    if (!this.desc) return;
    if (state.engine && this.engineSelect) this.engineSelect.value = state.engine;
    if (state.handlers) {
      for (const [stage, handler] of Object.entries(state.handlers)) {
        const sel = this.stageSelects.get(stage);
        if (sel && (force || document.activeElement !== sel)) { sel.value = handler; this.showHandler(stage, handler); }
      }
    }
    if (state.params) {
      for (const [key, v] of Object.entries(state.params)) {
        const c = this.controls.get(key) || this.controls.get(this.shortKey(key));
        if (c && (force || !c.row.contains(document.activeElement))) c.set(v);
      }
    }
  }

  shortKey(key) {
    const parts = key.split('.');
    return parts.length === 3 ? `${parts[1]}.${parts[2]}` : key;
  }

  setDataRange(r) {
    this.dataRange = r;
    for (const { row } of this.controls.values()) row.reconfigure?.();
  }
}

// CSS gradient of a transfer function's colours.
function gradient(tf) {
  const stops = [];
  for (let i = 0; i <= 16; i++) stops.push(`${hex(colorAt(tf, i / 16))} ${(100 * i / 16).toFixed(2)}%`);
  return `linear-gradient(to right, ${stops.join(', ')})`;
}
