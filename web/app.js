// web: the browser client (app.js, the panels in js/), served by serve.
//
// shearcast browser client: the paper's integrated environment (reader,
// colour-map editor, options built from the handler list, image display)
// as one page over the WebSocket protocol of docs/protocol.md.

import { Connection, socketUrl } from './js/connection.js';
import { Viewer } from './js/viewer.js';
import { AXIS_VIEWS, fitZoom } from './js/rotation.js';
import { TFEditor } from './js/tfeditor.js';
import { fromPreset, fromParaView } from './js/colormaps.js';
import { OptionsPanel } from './js/options.js';
import { TimingsPanel } from './js/timings.js';
import { ReaderPanel } from './js/reader.js';
import { viewEdges, showEdges } from './js/anatomy.js';
import { SliceViews } from './js/slices.js';
import { RegionPanel, parseCrop, parseClip } from './js/region.js';
import { LabelsPanel } from './js/labels.js';
import { $, el, fmt, toast, banner, initTheme, isTextField, download } from './js/ui.js';

// ---- the session as this client wants it ---------------------------------
// Survives reconnects: a new session gets it re-sent.
const model = {
  volume: null,          // {name, raw} of the data directory or a phantom
  info: null,            // volume.info
  view: [0, 0, 0],
  zoomFactor: 1,         // relative to the fit zoom; 1 sends null (fit)
  pan: [0, 0],           // eye-space centre, object units (if the server has pan)
  size: [0, 0],
  handlers: {},          // stage -> handler (the session's, from state + edits)
  params: {},            // HANDLER.PARAM -> value (the session's)
  dirty: new Set(),      // keys of handlers/params the user changed
  engine: null,
  window: null,          // [lo, hi] last sent with `window`
  preset: null,          // the rendering preset applied last (state.preset)
  space: null,           // the open volume's space: 'patient' or 'voxel' (volume.space)
  labels: null,          // the open volume's label table (volume.labels) or null
};
let hello = null;
let volumeOpen = false;
let uploadName = null;

const conn = new Connection({ url: socketUrl() });
const debug = {
  conn, model, frames: 0, stills: 0, interactive: 0, acks: 0, lastHeader: null, lastStill: null, lastStillHeader: null,
  errors: [], messages: 0, hello: null,
  get lastSetId() { return lastSetId; },
  get volumeOpen() { return volumeOpen; },
};
window.shearcast = debug;
// For scripts and tests: set the view as the trackball would.
debug.setView = (view) => viewer.setView(view, true);
// For tests: a `set` as the page's own controls send it (queued, merged, once).
debug.queueSet = (part) => queueSet(part, true);
// True when nothing this client wants is still unsent: no queued `set`, no
// drag, no wheel zoom waiting for its final value.
Object.defineProperty(debug, 'quiet', { get: () => !pending && !flushScheduled && !viewer.dragging && !viewer.wheeling });

// ---- sending `set`, coalesced per animation frame ------------------------
let pending = null;
let flushScheduled = false;
let lastSetId = 0;
const sentAt = new Map();

function merge(into, part) {
  for (const [k, v] of Object.entries(part)) {
    if ((k === 'handlers' || k === 'params') && v && typeof v === 'object') into[k] = { ...(into[k] || {}), ...v };
    else into[k] = v;
  }
  return into;
}

function queueSet(part, final = false) {
  pending = merge(pending || {}, part);
  if (final) { flush(); return; }
  if (!flushScheduled) {
    flushScheduled = true;
    requestAnimationFrame(() => { flushScheduled = false; flush(); });
  }
}

function flush() {
  if (!pending || !conn.connected || !hello) return;
  const msg = { type: 'set', ...pending };
  pending = null;
  const id = conn.send(msg);
  if (id !== null) {
    lastSetId = id;
    sentAt.set(id, performance.now());
    if (sentAt.size > 200) sentAt.delete(sentAt.keys().next().value);
    if (volumeOpen) $('#viewer-busy').hidden = false;
  }
}

function zoomValue() {
  if (model.zoomFactor === 1 || !model.info?.dims) return null;
  const [w, h] = model.size;
  return fitZoom(model.info.dims, model.info.spacing, w, h) * model.zoomFactor;
}

function readout() {
  const [a, e, r] = model.view;
  const z = model.zoomFactor === 1 ? 'fit' : `×${fmt(model.zoomFactor, 3)}`;
  const [px, py] = model.pan;
  const pan = px || py ? ` · pan ${px.toFixed(1)}, ${py.toFixed(1)}` : '';
  const text = `view ${a.toFixed(1)}, ${e.toFixed(1)}, ${r.toFixed(1)} · zoom ${z}${pan}`;
  const out = $('#view-readout');
  out.value = text;
  out.title = `${text} (view az, el, roll in degrees; zoom; pan in object units)`; // the whole text where it is cut short
  showLetters();
}

// ---- patient orientation ---------------------------------------------------
// The six view buttons and keys 1…6: for a volume in patient space the named
// views (hello.views: the library's table, sc_view_parse) right, left,
// anterior, posterior, superior, inferior — the sides +x, −x, +y, −y, +z,
// −z of RAS; for one in voxel space the views from the voxel axes.
const KEY_AXES = ['+x', '-x', '+y', '-y', '+z', '-z'];
const KEY_NAMES = ['right', 'left', 'anterior', 'posterior', 'superior', 'inferior'];
const NAMED_HELP = {
  right: 'the viewer at the patient\'s right, superior up',
  left: 'the viewer at the patient\'s left, superior up',
  anterior: 'the viewer in front of the patient (the face), superior up',
  posterior: 'the viewer behind the patient, superior up',
  superior: 'the viewer above the head, anterior up',
  inferior: 'the viewer below the feet, anterior up',
};

function namedViews() {
  return model.space === 'patient' && Array.isArray(hello?.views) ? hello.views : null;
}

function updateViewButtons() {
  const named = namedViews();
  $('#view-buttons').setAttribute('aria-label', named ? 'Named views' : 'Axis views');
  document.querySelectorAll('[data-view-key]').forEach((b) => {
    const i = Number(b.dataset.viewKey) - 1;
    const v = named?.find((x) => x.name === KEY_NAMES[i]);
    if (v) {
      const word = v.name;
      // The letter shows; the whole word is the button's name.
      b.replaceChildren(word[0].toUpperCase(), el('span', { class: 'sr' }, `${word.slice(1)} view`));
      b.title = `${word[0].toUpperCase()}${word.slice(1)}: ${NAMED_HELP[word] || ''} (view ${v.view.join(', ')}; key ${i + 1})`;
      b.dataset.view = word;
    } else {
      const a = KEY_AXES[i];
      b.replaceChildren(a.replace('-', '−'));
      b.title = `Look from ${a.replace('-', '−')}${a === '+z' ? ', the default view' : ''} (key ${i + 1})`;
      b.dataset.view = a;
    }
  });
}

function keyView(i) {
  const named = namedViews();
  const v = named?.find((x) => x.name === KEY_NAMES[i]);
  if (v) viewer.setView(v.view, true);
  else axisView(KEY_AXES[i]);
}

// Letters on the 3-D view's edges, from the camera: RAS letters in patient
// space, voxel axes (+i, −j, …) for a volume without orientation, and a
// note that says which.
function showLetters() {
  const box = $('#viewer');
  const note = $('#orient-note');
  if (!volumeOpen || !model.space) { showEdges(box, null); note.hidden = true; return; }
  showEdges(box, viewEdges(model.view, model.space), 'the 3-D view');
  note.hidden = model.space === 'patient';
  note.textContent = model.space === 'patient' ? '' : 'voxel axes: the file has no patient orientation';
}

// ---- panels ----------------------------------------------------------------
const viewer = new Viewer($('#viewer'), $('#viewer-canvas'), {
  onResize(w, h) {
    model.size = [w, h];
    const part = { size: [w, h] };
    if (model.zoomFactor !== 1) part.zoom = zoomValue();
    queueSet(part);
  },
  onView(view, final) {
    model.view = view.slice();
    readout();
    region.viewChanged(false);   // planes facing the viewer: in the same set
    queueSet({ view: model.view }, final);
  },
  onZoom(f, final) {
    model.zoomFactor = f;
    readout();
    queueSet({ zoom: zoomValue() }, final);
  },
  onPan(dx, dy, final) {
    if (!hasPan()) return;
    const zoom = zoomValue() || (model.info ? fitZoom(model.info.dims, model.info.spacing, ...model.size) : 1);
    // The picture follows the pointer: the centre looks dx/zoom further left.
    model.pan = [model.pan[0] - dx / zoom, model.pan[1] + dy / zoom];
    readout();
    queueSet({ pan: model.pan.slice() }, final);
  },
  onReset() { resetView(); },
  // The hand has stopped: ask for the still of the final view now rather
  // than after the server's still_ms quiet time (its answer replaces the
  // still that time would bring; docs/protocol.md, "render").
  onGestureEnd() {
    if (volumeOpen && conn.connected && hello) conn.send({ type: 'render', quality: 'still' });
  },
});

function hasPan() { return !!hello && hello.state && 'pan' in hello.state; }

function resetView() {
  model.view = [0, 0, 0];
  region.viewChanged(false);
  model.zoomFactor = 1;
  viewer.view = [0, 0, 0];
  viewer.zoom = 1;
  const part = { view: [0, 0, 0], zoom: null };
  if (hasPan()) { model.pan = [0, 0]; part.pan = [0, 0]; }
  readout();
  queueSet(part, true);
}

function axisView(key) {
  viewer.setView(AXIS_VIEWS[key], true);
}

const tf = new TFEditor({
  panel: $('#tf-panel'), canvas: $('#tf-canvas'), colorbar: $('#tf-colorbar'), log: $('#hist-log'),
  readout: $('#tf-readout'), warning: $('#tf-warning'), message: $('#tf-message'),
  points: $('#tf-points tbody'), addPoint: $('#tf-add-point'), undo: $('#tf-undo'), redo: $('#tf-redo'),
  stop: $('#tf-stop'), stopValue: $('#tf-stop-value'), ptColor: $('#tf-pt-color'), ptDelete: $('#tf-pt-delete'),
  winLo: $('#win-lo'), winHi: $('#win-hi'), winAuto: $('#win-auto'),
}, {
  onChange(t, final) {
    setTFName(t.name);
    // A built-in preset as it came goes by name; anything else as JSON.
    sendColormap(isPreset(t) ? t.name : tf.serverJSON(), final);
  },
  // The window has one home, model.params (every classifier's lo/hi, as
  // the `window` shorthand sets them); the editor and the Options panel
  // both show it from there.
  onWindow(w, final) {
    model.window = w ? w.slice() : null;
    // `window` ([lo, hi], or null: the data range) sets every classifier's
    // lo/hi; an earlier lo/hi still queued would override it.
    const shown = {};
    for (const k of classifierWindowKeys()) {
      model.params[k] = shown[k] = w ? (k.endsWith('.lo') ? w[0] : w[1]) : null;
      model.dirty.add(k);
      if (pending?.params) delete pending.params[k];
    }
    if (pending?.params && !Object.keys(pending.params).length) delete pending.params;
    options.update({ params: shown }, { force: true });
    queueSet({ window: w ? w.slice() : null }, final);
  },
});

function isPreset(t) {
  const presets = hello?.presets || [];
  if (!presets.some((p) => (p?.Name ?? p?.name ?? p) === t.name)) return false;
  const p = fromPreset(t.name, presets);
  return !p.unknown && JSON.stringify([p.colors, p.opacity]) === JSON.stringify([t.colors, t.opacity]);
}

// A colour-map preset chosen (the editor's menu, the Options panel): an
// undoable edit that asks before it replaces a hand-edited curve.
function choosePreset(name) {
  if (tf.edited && !window.confirm(`Replace your edited transfer function with the colour map "${name}"?\n(Undo, Ctrl+Z, brings your edits back.)`)) {
    setTFName(tf.tf.name);
    options.update({ params: { 'lut.colormap': model.params['lut.colormap'] } }, { force: true });
    return;
  }
  tf.replaceTF(fromPreset(name, hello?.presets || []));
}

debug.tf = tf; // for tests: the editor's transfer function
debug.upload = (file) => reader.start(file); // for tests: past the page's own checks
Object.defineProperty(debug, 'uploading', { get: () => !!reader.upload });

function sendColormap(value, final) {
  const part = { params: { 'lut.colormap': value } };
  model.params['lut.colormap'] = value;
  model.dirty.add('lut.colormap');
  options.update({ params: { 'lut.colormap': value } }, { force: true });
  if (model.handlers.classify !== 'lut' && stageHas('classify', 'lut')) {
    model.handlers.classify = 'lut';
    model.dirty.add('handler:classify');
    part.handlers = { classify: 'lut' };
    options.update({ handlers: { classify: 'lut' } });
  }
  queueSet(part, final);
}

function stageHas(stage, handler) {
  const s = hello?.handlers?.stages?.find((x) => x.name === stage);
  return !!s?.handlers.some((h) => h.name === handler);
}

// Every classifier's lo/hi parameter (the `window` shorthand sets them all).
function classifierWindowKeys() {
  const s = hello?.handlers?.stages?.find((x) => x.name === 'classify');
  if (!s) return [];
  const key = OptionsPanel.keys(hello.handlers);
  const keys = [];
  for (const h of s.handlers) {
    const names = h.params.map((p) => p.name);
    if (names.includes('lo') && names.includes('hi')) keys.push(key('classify', h.name, 'lo'), key('classify', h.name, 'hi'));
  }
  return keys;
}

function activeWindow() {
  const h = model.handlers.classify;
  const lo = model.params[`${h}.lo`], hi = model.params[`${h}.hi`];
  if (Number.isFinite(lo) && Number.isFinite(hi)) return [lo, hi];
  const r = model.info?.range;
  if (r && (Number.isFinite(lo) || Number.isFinite(hi))) return [Number.isFinite(lo) ? lo : r.min, Number.isFinite(hi) ? hi : r.max];
  return null;
}

function setTFName(name) {
  $('#tf-name').textContent = name ? `(${name})` : '';
  const sel = $('#tf-preset');
  if ([...sel.options].some((o) => o.value === name)) sel.value = name;
  else sel.value = '';
}

$('#tf-preset').addEventListener('change', () => {
  const name = $('#tf-preset').value;
  if (name) choosePreset(name);
});
$('#tf-import').addEventListener('click', () => $('#tf-file').click());
$('#tf-file').addEventListener('change', async () => {
  const f = $('#tf-file').files[0];
  $('#tf-file').value = '';
  if (!f) return;
  try {
    const { tf: t, names } = tf.importJSON(await f.text());
    toast(`imported ${t.name} from ${f.name}${names.length > 1 ? ` (the first of ${names.length} entries)` : ''}`, { kind: 'info' });
  } catch (e) {
    toast(`${f.name}: ${e.message}`);
  }
});
$('#tf-export').addEventListener('click', () => {
  const name = (tf.tf.name || 'shearcast').replace(/[^\w.-]+/g, '_');
  download(new Blob([tf.exportJSON()], { type: 'application/json' }), `${name}.json`);
});

const options = new OptionsPanel($('#options'), {
  onHandler(stage, handler) {
    model.handlers[stage] = handler;
    model.dirty.add(`handler:${stage}`);
    queueSet({ handlers: { [stage]: handler } }, true);
    if (stage === 'classify') { syncTFFromModel(); showRegionAndLabels(); }
    if (stage === 'integrate') modeNote();
  },
  onParam(key, value, final) {
    const h = model.handlers.classify;
    if (key === 'lut.colormap' && typeof value === 'string' && isPreset(fromPreset(value, hello?.presets || []))) {
      choosePreset(value);
      return;
    }
    model.params[key] = value;
    model.dirty.add(key);
    if (key === `${h}.lo` || key === `${h}.hi` || key === `classify.${h}.lo` || key === `classify.${h}.hi`) {
      // The active classifier's window is the editor's: one edit, undoable.
      if (final) tf.userWindow(activeWindow());
      return;
    }
    queueSet({ params: { [key]: value } }, final);
    if (/^(classify\.)?\w+\.colormap$/.test(key)) syncTFFromModel();
    showRegionAndLabels();
  },
  onEngine(name) {
    model.engine = name;
    model.dirty.add('engine');
    queueSet({ engine: name }, true);
  },
});

const slices = new SliceViews($('#slices'), {
  send: (msg) => conn.send(msg),
  volumeOpen: () => volumeOpen,
  // the region as the session has it (model.params), for the outline
  region: () => ({ g: region.g, crop: parseCrop(model.params['region.crop']), planes: parseClip(model.params['region.clip']) }),
  label: (v) => labels.lookup(v),
});
debug.slices = slices;

// A parameter edited by a panel of its own (crop and clip, the label
// switches): one home, model.params, which the Options panel shows too.
function sendParam(key, value, final) {
  model.params[key] = value;
  model.dirty.add(key);
  options.update({ params: { [key]: value } }, { force: true });
  queueSet({ params: { [key]: value } }, final);
  showRegionAndLabels();
}

const region = new RegionPanel($('#region'), {
  send: sendParam,
  view: () => model.view,
});
debug.region = region;

const labels = new LabelsPanel($('#labels-panel'), {
  list: $('#labels-list'), filter: $('#labels-filter'), showAll: $('#labels-show-all'),
  hideAll: $('#labels-hide-all'), note: $('#labels-note'), use: $('#labels-use'),
}, {
  send: sendParam,
  useLabels: () => {
    options.update({ handlers: { classify: 'labels' } });
    options.cb.onHandler('classify', 'labels');
    showRegionAndLabels();
  },
});
debug.labels = labels;

// The crop, clip and label panels from model.params (after a state, an
// edit in the Options panel).
function showRegionAndLabels() {
  region.update(model.params);
  if (hello?.handlers) labels.key = OptionsPanel.keys(hello.handlers)('classify', 'labels', 'hide');
  labels.update(model.params, model.handlers.classify);
  // the slices in the label colours while the 3-D view has them
  const lk = hello?.handlers ? OptionsPanel.keys(hello.handlers) : null;
  slices.setLabelLook(model.handlers.classify === 'labels' && lk
    ? JSON.stringify(['table', 'hide', 'opacity', 'opacities'].map((n) => model.params[lk('classify', 'labels', n)]))
    : null);
  slices.redrawAll();
}

function setSlicesShown(on) {
  $('#layout-slices').setAttribute('aria-pressed', String(on));
  slices.show(on);
}
$('#layout-slices').addEventListener('click', () => setSlicesShown(!slices.visible));

const timings = new TimingsPanel($('#timings-chart'), $('#timings-table tbody'));
const reader = new ReaderPanel(conn, {
  onOpen(name, raw) { openVolume(name, raw); },
});

// Shows the active classifier's window and colour map in the editor.
function syncTFFromModel() {
  tf.setWindow(activeWindow());
  const cm = model.params['lut.colormap'];
  if (typeof cm !== 'string' || !cm || cm === lastColormap) return;
  lastColormap = cm;
  if (!/^\s*[[{]/.test(cm)) {
    if (cm !== tf.tf.name) tf.setTF(fromPreset(cm, hello?.presets || []));
    setTFName(cm);
  } else if (cm !== tf.serverJSON()) {
    // A colour map as JSON that this editor did not make (another tab's
    // state after a reconnect, the options panel's text field).
    try { const { tf: t } = fromParaView(JSON.parse(cm)); tf.setTF(t); setTFName(t.name); } catch { /* the server said it is fine */ }
  }
}
let lastColormap = null;

// preset: the open's `preset` member (absent: the server picks the one
// the data suits).
function openVolume(name, raw, preset) {
  // another volume: the crop's indices and the planes were the old one's
  if (volumeOpen && model.volume?.name !== name) resetRegion();
  model.volume = { name, raw };
  const msg = { type: 'open', name };
  if (raw) msg.raw = raw;
  if (preset) msg.preset = preset;
  // Camera and handlers are kept across `open`: send the size first.
  flushAll();
  conn.send(msg);
  $('#viewer-busy').hidden = false;
}

function flushAll() {
  if (model.size[0] > 0) queueSet({ size: model.size });
  flush();
}

// ---- connection events ---------------------------------------------------
const status = $('#conn-status');
conn.on('open', () => {
  status.textContent = 'connected';
  status.className = 'conn ok';
  banner(null);
});

// The controls work only with a server: until its hello they are inert
// (no focus, no clicks) and look it; the banner says why.
function setLive(live) {
  const main = $('#main');
  main.inert = !live;
  main.setAttribute('aria-disabled', String(!live));
}

conn.on('close', (info) => {
  hello = null;
  volumeOpen = false;
  status.textContent = info.refused ? 'refused' : 'disconnected';
  status.className = 'conn bad';
  const secs = Math.round(info.delay / 100) / 10;
  const text = info.refused
    ? `Not connected: ${info.reason}.`
    : `Lost the connection to the server (${info.reason}). Reconnecting in ${secs} s…`;
  banner(text, { retry: () => conn.connect() });
  setLive(false);
  $('#viewer-busy').hidden = true;
  if (reader.upload) reader.fail('the connection was lost');
});

conn.on('message', (msg) => {
  debug.messages++;
  switch (msg.type) {
    case 'hello': onHello(msg); break;
    case 'volume': onVolume(msg); break;
    case 'histogram': tf.setHistogram(msg); break;
    case 'state': onState(msg); break;
    case 'volumes': reader.setVolumes(msg.volumes, hello?.demos || [], model.volume?.name); break;
    case 'upload_ready': reader.ready(msg); break;
    case 'progress': reader.onProgress(msg); break;
    case 'error': onError(msg); break;
    case 'probe': slices.onProbe(msg); break;
    case 'pong': break;
    default: break; // newer servers may say more
  }
});

function onHello(msg) {
  hello = msg;
  setLive(true);
  shownSeq = -1; // a new session counts its frames from the start
  ackedSeq = 0;
  debug.hello = msg;
  if (msg.protocol !== 1) toast(`the server speaks protocol ${msg.protocol}; this page was written for 1`, { kind: 'info' });
  status.textContent = `connected · ${msg.server || 'shearcast'}`;
  status.title = `session ${msg.session ?? '?'}`;
  viewer.setMaxSize(msg.limits?.max_image || 4096);
  viewer.panEnabled = hasPan();
  $('#help-pan').textContent = hasPan() ? 'pan' : 'pan (not offered by this server: rotates instead)';
  reader.limits = msg.limits || {};
  reader.clearOpen(); // a new session: nothing open until its `volume`
  slices.build(msg.planes || []);
  reader.setVolumes(msg.volumes || [], msg.demos || [], model.volume?.name);

  // Rendering presets (hello.render_presets): the menu at the top of the viewer.
  const looks = msg.render_presets || [];
  $('#look-preset').replaceChildren(el('option', { value: '' }, looks.length ? '(custom)' : '(none offered)'),
    ...looks.map((p) => el('option', { value: p.name, title: p.help || '' }, p.label || p.name)));
  showPreset(model.preset);

  // Presets: ParaView preset objects (the editor's only source of their
  // points); a bare name (an older server) is still selectable.
  const names = (msg.presets || []).map((p) => (typeof p === 'string' ? p : p?.Name ?? p?.name)).filter(Boolean);
  $('#tf-preset').replaceChildren(el('option', { value: '' }, '(custom)'), ...names.map((n) => el('option', { value: n }, n)));
  // The editor may show a preset from before this hello (its stand-in grey
  // ramp at start-up): take the server's points for it.
  if (names.includes(tf.tf.name)) tf.setTF(fromPreset(tf.tf.name, msg.presets));

  const st = msg.state || {};
  options.build(msg.handlers || { stages: [] }, { engines: msg.engines || [], engine: st.engine || msg.engine, presets: msg.presets || [] });

  // The new session's own state, then this client's edits on top.
  const mine = { handlers: {}, params: {} };
  for (const k of model.dirty) {
    if (k.startsWith('handler:')) mine.handlers[k.slice(8)] = model.handlers[k.slice(8)];
    else if (k === 'engine') mine.engine = model.engine;
    else if (k in model.params) mine.params[k] = model.params[k];
  }
  model.handlers = { ...(st.handlers || {}), ...mine.handlers };
  model.params = { ...(st.params || {}), ...mine.params };
  model.engine = mine.engine || st.engine || msg.engine;
  options.update({ handlers: model.handlers, params: model.params, engine: model.engine });
  syncTFFromModel();
  modeNote();
  showRegionAndLabels();

  const part = { size: model.size, view: model.view, interactive: true };
  if (model.zoomFactor !== 1) part.zoom = zoomValue();
  if (hasPan()) part.pan = model.pan;
  // This client's edits go after the open below: the open applies a preset.
  const edits = {};
  if (Object.keys(mine.handlers).length) edits.handlers = mine.handlers;
  if (Object.keys(mine.params).length) edits.params = mine.params;
  if (mine.engine) edits.engine = mine.engine;
  if (model.size[0] > 0) queueSet(part);

  if (model.volume) {
    // The same look as before the reconnect: its preset, then the edits.
    reopening = true;
    openVolume(model.volume.name, model.volume.raw, model.preset || 'auto');
    if (Object.keys(edits).length) queueSet(edits);
  } else if (st.volume) {
    if (Object.keys(edits).length) queueSet(edits);
    // A session that starts with a volume (serve --open) is sent its
    // volume and histogram after hello; ask only if they do not come.
    flush();
    const session = msg;
    setTimeout(() => { if (hello === session && !volumeOpen && !model.volume) openVolume(st.volume); }, 2000);
  } else if (uploadName) {
    toast(`the uploaded volume ${uploadName} was lost with the connection: upload it again`, { kind: 'info' });
    model.volume = null;
    uploadName = null;
  } else {
    if (Object.keys(edits).length) queueSet(edits);
    flush();
  }
}
let reopening = false;

// The rendering preset menu shows the one applied last.
function showPreset(name) {
  const sel = $('#look-preset');
  sel.value = name && [...sel.options].some((o) => o.value === name) ? name : '';
}

$('#look-preset').addEventListener('change', () => {
  const name = $('#look-preset').value;
  if (!name) return;
  // A preset replaces mode, lighting, colour map and window: the edits
  // before it are no longer this client's to restore.
  model.preset = name;
  model.dirty.clear();
  if (pending) { delete pending.handlers; delete pending.params; delete pending.window; delete pending.mode; delete pending.tf; }
  queueSet({ preset: name }, true);
});

// The opacity curve matters to emission–absorption only.
function modeNote() {
  const m = model.handlers.integrate;
  $('#tf-mode-note').textContent = m && m !== 'ea' ? `${m}: only the colours apply (the opacity curve is for ea)` : '';
}

function onVolume(msg) {
  volumeOpen = true;
  model.info = msg.info || null;
  model.space = msg.space || (model.info?.to_patient ? 'patient' : 'voxel');
  model.labels = Array.isArray(msg.labels) ? msg.labels : null;
  updateViewButtons();
  slices.reset(model.info?.range);
  region.setVolume(model.info, model.space);
  labels.setTable(model.labels);
  readout();
  const uploaded = !!reader.upload;
  if (uploaded) {
    uploadName = msg.name;
    reader.finished();
    model.volume = null; // an upload cannot be re-opened by name
  } else if (!model.volume || model.volume.name !== msg.name) {
    model.volume = { name: msg.name };
  }
  if (model.volume) uploadName = null;
  reader.showInfo(msg, { uploaded });
  $('#viewer-empty').hidden = true;
  $('#volume-title').textContent = `${msg.name}${model.info?.dims ? ` · ${model.info.dims.join('×')} ${model.info.type || ''}` : ''}`;
  document.title = `${msg.name} · shearcast`;
  const r = model.info?.range;
  if (r) {
    tf.setRange(r.min, r.max);
    options.setDataRange([r.min, r.max]);
  }
  syncTFFromModel();
  // Undo does not reach back into another volume's edits.
  tf.resetHistory();
  options.update({ params: model.params });
  if (model.zoomFactor !== 1) queueSet({ zoom: zoomValue() });
  // The session's state with this volume: the open applied a preset
  // (docs/protocol.md, `open`) that replaces this client's edits; after a
  // reconnect the re-open's edits follow it and the model already has them.
  if (msg.state && !reopening) {
    model.dirty.clear();
    onState(msg.state);
  }
  reopening = false;
  showRegionAndLabels();
  // an upload keeps the crop of the volume before it (the server keeps
  // the region across volumes): its indices are not this volume's
  if (uploaded) resetRegion();
}

// No crop and no clip planes (for a new volume: the old one's indices and
// planes do not fit it).
function resetRegion() {
  for (const k of ['region.crop', 'region.clip']) if (model.params[k]) sendParam(k, '', true);
}

function onState(msg) {
  if (msg.handlers) model.handlers = { ...msg.handlers };
  if (msg.params) model.params = { ...msg.params };
  if (msg.engine) model.engine = msg.engine;
  if ('preset' in msg) { model.preset = msg.preset; showPreset(msg.preset); }
  // The camera from the server, unless a drag is changing it right now.
  if (!viewer.dragging) {
    if (Array.isArray(msg.pan)) model.pan = msg.pan.slice();
    if (Array.isArray(msg.view)) { model.view = msg.view.slice(); viewer.view = model.view.slice(); }
    readout();
  }
  const force = resyncIds.delete(msg.id);
  options.update(msg, { force });
  syncTFFromModel();
  modeNote();
  showRegionAndLabels();
}

const resyncIds = new Set();
const RESYNC = new Set(['bad_param', 'bad_field', 'too_large', 'forbidden']);
function onError(msg) {
  debug.errors.push(msg);
  if (slices.onError(msg)) return; // said under its slice view
  if (msg.code === 'no_volume' && !volumeOpen) return; // a set before the first open
  // An error about the upload (by its id, or its kind) ends it: the next
  // file can go.
  if (reader.upload && (msg.code === 'upload' || msg.id === reader.upload.id || msg.code === 'bad_volume' || msg.code === 'too_large')) {
    reader.fail(msg.message || msg.code);
    return;
  }
  if (msg.code === 'busy') {
    banner(`The server is busy (at its session limit): ${msg.message || ''}`, { retry: () => conn.connect() });
    return;
  }
  if (msg.code === 'not_found' || msg.code === 'bad_volume') {
    reopening = false;
    if (!volumeOpen) $('#viewer-busy').hidden = true;
    model.volume = volumeOpen ? model.volume : null;
  }
  toast(msg.message ? `${msg.message}` : `error: ${msg.code}`);
  // The server kept its last good state; bring the controls back to it.
  if (RESYNC.has(msg.code)) resyncIds.add(conn.send({ type: 'get' }));
  if (msg.code === 'render') $('#viewer-busy').hidden = true;
}

// ---- frames ----------------------------------------------------------------
let shownSeq = -1;
let ackedSeq = 0;
let saveWaiter = null;

// Flow control (docs/protocol.md): each frame is acknowledged once it is
// decoded (or failed to decode), so the server keeps only a few frames on
// their way and renders the latest state when one arrives.  Acks are
// cumulative: one for a newer frame covers an older one decoded later.
function ackFrame(seq) {
  if (!hello?.flow?.ack || !Number.isFinite(seq) || seq <= ackedSeq) return;
  ackedSeq = seq;
  if (conn.send({ type: 'ack', seq }) !== null) debug.acks++;
}

conn.on('frame', async ({ header, image }) => {
  if (header.type === 'slice') { slices.onSlice(header, image); return; } // a reply, not a frame: no ack
  debug.frames++;
  const type = header.format === 'jpeg' ? 'image/jpeg' : 'image/png';
  const seq = Number.isFinite(header.seq) ? header.seq : shownSeq + 1;
  if (header.quality === 'still' || type === 'image/png') {
    debug.lastStill = image.slice();
    debug.lastStillHeader = header;
  }
  if (saveWaiter && header.id === saveWaiter.id && header.quality === 'still') {
    saveWaiter.resolve({ header, image: image.slice() });
    saveWaiter = null;
  }
  let bitmap;
  try {
    bitmap = await createImageBitmap(new Blob([image], { type }), { colorSpaceConversion: 'none', premultiplyAlpha: 'none' });
  } catch (e) {
    ackFrame(header.seq);
    toast(`a frame could not be decoded (${type}, ${image.length} bytes)`);
    return;
  }
  ackFrame(header.seq);
  if (seq < shownSeq) { bitmap.close(); return; }
  shownSeq = seq;
  // A frame the server made smaller for the link (header.scale < 1) fills
  // the canvas it was asked for.
  const [sw, sh] = Array.isArray(header.size) ? header.size : [];
  viewer.show(bitmap, header.scale < 1 && sw === viewer.size[0] && sh === viewer.size[1]);
  debug.lastHeader = header;
  if (header.quality === 'still') debug.stills++;
  else debug.interactive++;
  timings.add(header);
  const upToDate = !Number.isFinite(header.id) || header.id >= lastSetId;
  if (upToDate && header.quality === 'still') $('#viewer-busy').hidden = true;
  const t0 = sentAt.get(header.id);
  const ms = header.timings?.frame_ms;
  $('#frame-time').value = `${Number.isFinite(ms) ? `${ms.toFixed(1)} ms render` : '–'}${t0 ? ` · ${(performance.now() - t0).toFixed(0)} ms round trip` : ''}`;
  const fq = $('#frame-quality');
  fq.value = `${header.quality || ''} ${header.width}×${header.height} ${header.format || ''}`;
  // made smaller or coarser for a slow link (docs/protocol.md, "Flow
  // control"): said in the tooltip, so that the status line keeps its length
  fq.title = header.link > 0
    ? `rendered at ${header.scale} of the size asked for (${header.size?.join('×')}), JPEG quality ${header.jpeg_quality}, to keep the frame rate on this link`
    : 'the last frame: quality, size in pixels, format';
  showLevel(header);
});

// Which picture this is (docs/protocol.md, "Level of detail"): the still at
// full quality, or a preview while dragging, at full resolution (lod 0,
// nearest sampling) or from the volume at ½ or ¼ of its resolution. Text,
// not only a colour; set only when it changes, so a screen reader hears
// "preview ½" once when dragging gets coarse and "full quality" at the end.
const LEVELS = [['preview', 'interactive frame: nearest sampling at full resolution'],
  ['preview ½', 'interactive frame rendered from the volume at half its resolution per axis (about 1/8 of the samples) to stay within the frame budget'],
  ['preview ¼', 'interactive frame rendered from the volume at a quarter of its resolution per axis (about 1/64 of the samples) to stay within the frame budget']];
function showLevel(header) {
  const out = $('#frame-lod');
  const still = header.quality === 'still';
  const lod = Number.isInteger(header.lod) ? header.lod : 0;
  const [text, title] = still ? ['full quality', 'the full-quality still frame, rendered with your handlers once the view stopped moving']
    : LEVELS[Math.min(lod, LEVELS.length - 1)];
  const level = still ? 'full' : String(lod);
  if (out.dataset.level === level) return;
  out.dataset.level = level;
  out.value = text;
  out.title = title;
}

setInterval(() => { $('#fps').value = `${viewer.fps()} fps`; }, 500);

async function savePNG() {
  if (!volumeOpen) { toast('open a volume first', { kind: 'info' }); return; }
  const id = conn.send({ type: 'render', quality: 'still' });
  if (id === null) { toast('not connected'); return; }
  const got = await new Promise((resolve) => {
    saveWaiter = { id, resolve };
    setTimeout(() => { if (saveWaiter?.id === id) { saveWaiter = null; resolve(null); } }, 30000);
  });
  if (!got) { toast('the server sent no still frame for the save'); return; }
  const base = (model.volume?.name || 'shearcast').replace(/\.(nii\.gz|nii|nrrd|den|raw)$/i, '').replace(/[^\w.-]+/g, '_');
  const v = model.view.map((x) => Math.round(x)).join('_');
  download(new Blob([got.image], { type: 'image/png' }), `${base}-${got.header.handlers?.integrate || 'frame'}-${v}.png`);
}

// ---- controls and keyboard -------------------------------------------------
document.querySelectorAll('[data-view-key]').forEach((b) => b.addEventListener('click', () => keyView(Number(b.dataset.viewKey) - 1)));
updateViewButtons();
$('#reset-view').addEventListener('click', resetView);
$('#save-png').addEventListener('click', savePNG);
const theme = initTheme($('#theme-toggle'));
const help = $('#help');
$('#help-button').addEventListener('click', () => help.showModal());

function nextMode() {
  const s = hello?.handlers?.stages?.find((x) => x.name === 'integrate');
  if (!s) return;
  const names = s.handlers.map((h) => h.name);
  const next = names[(names.indexOf(model.handlers.integrate) + 1) % names.length];
  options.update({ handlers: { integrate: next } });
  options.cb.onHandler('integrate', next);
  toast(`mode: ${next}`, { kind: 'info', timeout: 1500 });
}

// Undo and redo of the transfer function (and its window): Ctrl+Z,
// Ctrl+Shift+Z, Ctrl+Y (Cmd on a Mac), except in a text field outside the
// editor, which keeps its own.
document.addEventListener('keydown', (e) => {
  if (!(e.ctrlKey || e.metaKey) || e.altKey || help.open) return;
  const k = e.key.toLowerCase();
  const undo = k === 'z' && !e.shiftKey, redo = (k === 'z' && e.shiftKey) || k === 'y';
  if (!undo && !redo) return;
  if (isTextField(e.target) && !e.target.closest('#tf-panel')) return;
  e.preventDefault();
  if (undo) tf.undo(); else tf.redo();
});

document.addEventListener('keydown', (e) => {
  if (e.ctrlKey || e.metaKey || e.altKey) return;
  if (help.open) return; // the dialog handles Esc itself
  const t = e.target;
  if (isTextField(t)) return;
  const onView = t === document.body || t === viewer.canvas || t.closest?.('.toolbar');
  const step = e.shiftKey ? 15 : 5;
  const keys = {
    ArrowLeft: () => onView && viewer.rotateEye(1, -step),
    ArrowRight: () => onView && viewer.rotateEye(1, step),
    ArrowUp: () => onView && viewer.rotateEye(0, -step),
    ArrowDown: () => onView && viewer.rotateEye(0, step),
    ',': () => viewer.rotateEye(2, step),
    '.': () => viewer.rotateEye(2, -step),
    '+': () => viewer.setZoom(viewer.zoom * 1.25),
    '=': () => viewer.setZoom(viewer.zoom * 1.25),
    '-': () => viewer.setZoom(viewer.zoom / 1.25),
    0: resetView,
    1: () => keyView(0), 2: () => keyView(1), 3: () => keyView(2),
    4: () => keyView(3), 5: () => keyView(4), 6: () => keyView(5),
    l: () => setSlicesShown(!slices.visible),
    m: nextMode,
    s: savePNG,
    t: () => theme.cycle(),
    '?': () => help.showModal(),
    h: () => help.showModal(),
  };
  const fn = keys[e.key];
  if (!fn) return;
  if (e.key.startsWith('Arrow') && !onView) return;
  e.preventDefault();
  fn();
});

readout();
conn.connect();
