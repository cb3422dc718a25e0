// The reader panel: the server's volumes (hello.volumes, `list`), opening
// one, uploading a local file (drag-drop or chooser) with progress, the
// raw-dimensions form, and the header of the open volume.

import { $, el, fmt, bytes, toast } from './ui.js';

const READABLE = /\.(nii|nii\.gz|nrrd|den)$/i;
const DETACHED = /\.nhdr$/i;
// Raw voxels: these extensions, or none; anything else (a .png, a .dcm, a
// .zip) is not a volume this server reads.
const RAW = /(\.(raw|bin|dat|vol)|^[^.]+)$/i;
export const SUPPORTED = 'NIfTI (.nii, .nii.gz), NRRD (.nrrd), .den, and raw voxels (.raw, .bin, .dat, .vol or no extension, with their dimensions)';
const TYPE_SIZE = { uint8: 1, int8: 1, uint16: 2, int16: 2, int32: 4, float32: 4, float64: 8 };

export class ReaderPanel {
  // conn: the Connection; callbacks: onOpen(name, raw)
  constructor(conn, callbacks) {
    this.conn = conn;
    this.cb = callbacks;
    this.limits = {};
    this.upload = null;
    this.select = $('#volume-select');
    $('#volume-open').addEventListener('click', () => this.openSelected());
    this.select.addEventListener('keydown', (e) => { if (e.key === 'Enter') this.openSelected(); });
    $('#volume-refresh').addEventListener('click', () => this.conn.send({ type: 'list' }));

    const zone = $('#dropzone'), input = $('#file-input');
    zone.addEventListener('click', () => input.click());
    zone.addEventListener('keydown', (e) => { if (e.key === 'Enter' || e.key === ' ') { e.preventDefault(); input.click(); } });
    input.addEventListener('change', () => { if (input.files[0]) this.pick(input.files[0]); input.value = ''; });
    for (const target of [zone, $('#viewer')]) this.dropTarget(target);

    $('#raw-form').addEventListener('submit', (e) => { e.preventDefault(); this.submitRaw(); });
    $('#raw-cancel').addEventListener('click', () => { $('#raw-form').hidden = true; this.pending = null; });
    for (const id of ['#raw-nx', '#raw-ny', '#raw-nz', '#raw-type']) $(id).addEventListener('input', () => this.checkRaw());
    $('#upload-cancel').addEventListener('click', () => this.cancel());
  }

  dropTarget(t) {
    t.addEventListener('dragover', (e) => {
      if (![...(e.dataTransfer?.types || [])].includes('Files')) return;
      e.preventDefault();
      t.classList.add('dragover');
    });
    t.addEventListener('dragleave', () => t.classList.remove('dragover'));
    t.addEventListener('drop', (e) => {
      e.preventDefault();
      t.classList.remove('dragover');
      const f = e.dataTransfer?.files?.[0];
      if (f) this.pick(f);
    });
  }

  setVolumes(volumes = [], demos = [], current) {
    const prev = this.select.value;
    const opts = [];
    if (volumes.length) {
      opts.push(el('optgroup', { label: 'data directory' },
        volumes.map((v) => el('option', { value: v.name }, `${v.name}${Number.isFinite(v.bytes) ? ` (${bytes(v.bytes)})` : ''}`))));
    }
    if (demos.length) opts.push(el('optgroup', { label: 'built-in phantoms' }, demos.map((d) => el('option', { value: d }, d))));
    if (!opts.length) opts.push(el('option', { value: '' }, '(no volumes)'));
    this.select.replaceChildren(...opts);
    const want = current || prev;
    if (want && [...this.select.options].some((o) => o.value === want)) this.select.value = want;
    this.markOpen();
  }

  // The list shows the volume that is open: its entry, or (an upload, not
  // in the list) an entry of its own that cannot be opened again by name.
  markOpen() {
    this.select.querySelector('optgroup.open-now')?.remove();
    const name = this.openName;
    if (!name) return;
    if (!this.uploaded && [...this.select.options].some((o) => o.value === name)) {
      this.select.value = name;
      return;
    }
    // Its own value: a file of the same name in the data directory is
    // another volume.
    const opt = el('option', { value: `uploaded:${name}`, disabled: true }, `${name} (uploaded)`);
    this.select.prepend(el('optgroup', { label: 'open now', class: 'open-now' }, opt));
    opt.selected = true;
  }

  openSelected() {
    const name = this.select.value;
    if (!name) return;
    if (/\.raw$/i.test(name) || !(READABLE.test(name) || DETACHED.test(name) || name.startsWith('demo'))) {
      // A raw file in the data directory needs its dimensions.
      this.pending = { kind: 'open', name };
      this.showRaw(name, null);
      return;
    }
    this.cb.onOpen?.(name);
  }

  pick(file) {
    if (DETACHED.test(file.name)) {
      toast(`${file.name}: a detached NRRD header needs its data file; upload a .nrrd with the data attached, or put both in the server's data directory`);
      return;
    }
    if (file.size === 0) {
      toast(`${file.name} is empty (0 bytes): there is nothing to upload`);
      return;
    }
    if (!READABLE.test(file.name) && !RAW.test(file.name)) {
      toast(`${file.name}: not a volume format shearcast reads. Supported: ${SUPPORTED}.`);
      return;
    }
    const max = this.limits.max_upload;
    if (Number.isFinite(max) && file.size > max) {
      toast(`${file.name}: ${bytes(file.size)} is over the server's upload limit of ${bytes(max)}`);
      return;
    }
    if (READABLE.test(file.name)) { this.start(file); return; }
    this.pending = { kind: 'upload', file };
    this.showRaw(file.name, file.size);
  }

  showRaw(name, size) {
    $('#raw-name').textContent = name;
    $('#raw-form').hidden = false;
    this.rawSize = size;
    this.checkRaw();
    $('#raw-nx').focus();
  }

  rawSpec() {
    const n = ['#raw-nx', '#raw-ny', '#raw-nz'].map((id) => Math.round(Number($(id).value)));
    if (!n.every((v) => Number.isFinite(v) && v >= 1)) return null;
    return { dims: n, spec: `${n.join('x')}:${$('#raw-type').value}:${$('#raw-endian').value}`, bytes: n[0] * n[1] * n[2] * TYPE_SIZE[$('#raw-type').value] };
  }

  checkRaw() {
    const r = this.rawSpec();
    const out = $('#raw-check');
    if (!r) { out.textContent = 'Enter the three dimensions.'; return; }
    if (this.rawSize === null || this.rawSize === undefined) { out.textContent = `${r.spec}: ${bytes(r.bytes)} of voxels`; return; }
    const diff = this.rawSize - r.bytes;
    out.textContent = diff === 0 ? `${r.spec}: matches the file's ${bytes(this.rawSize)}`
      : diff > 0 ? `${r.spec}: the file has ${diff} bytes more than the voxels (ignored at the end?)`
        : `${r.spec}: the file is ${-diff} bytes short of ${bytes(r.bytes)}`;
  }

  submitRaw() {
    const r = this.rawSpec();
    if (!r || !this.pending) return;
    $('#raw-form').hidden = true;
    const p = this.pending;
    this.pending = null;
    if (p.kind === 'open') this.cb.onOpen?.(p.name, r.spec);
    else this.start(p.file, r.spec);
  }

  // ---- upload: upload -> upload_ready -> binary chunks -> progress ... -> volume

  start(file, raw) {
    if (this.upload) { toast('an upload is already running; cancel it first'); return; }
    const msg = { type: 'upload', name: file.name, bytes: file.size };
    if (raw) msg.raw = raw;
    const id = this.conn.send(msg);
    if (id === null) { toast('not connected: the upload waits for the server'); return; }
    this.upload = { file, id, sent: 0, received: 0, chunk: 0, cancelled: false };
    $('#upload').hidden = false;
    $('#upload-label').textContent = `Uploading ${file.name} (${bytes(file.size)})`;
    this.progress(0, file.size);
  }

  async ready(msg) {
    const u = this.upload;
    if (!u) return;
    u.chunk = Math.max(1, Math.min(msg.chunk || this.limits.chunk || 1 << 20, this.limits.chunk || Infinity));
    // Send in order, keeping at most a few chunks in the socket's buffer.
    for (let off = 0; off < u.file.size; off += u.chunk) {
      if (u.cancelled || this.upload !== u) return;
      while (this.conn.bufferedAmount > 4 * u.chunk) {
        await new Promise((r) => setTimeout(r, 10));
        if (u.cancelled || this.upload !== u) return;
      }
      const buf = await u.file.slice(off, off + u.chunk).arrayBuffer();
      if (!this.conn.sendBinary(buf)) { this.fail('the connection dropped during the upload'); return; }
      u.sent = off + buf.byteLength;
    }
  }

  progress(received, total) {
    const p = $('#upload-progress');
    p.max = total || 1;
    p.value = received;
    p.textContent = `${Math.round(100 * received / (total || 1))} %`;
    if (this.upload) $('#upload-label').textContent = `Uploading ${this.upload.file.name}: ${bytes(received)} of ${bytes(total)}`;
  }

  onProgress(msg) { this.progress(msg.received, msg.bytes); }

  finished() {
    if (!this.upload) return;
    const name = this.upload.file.name;
    this.upload = null;
    $('#upload-label').textContent = `Uploaded ${name}; reading…`;
    setTimeout(() => { if (!this.upload) $('#upload').hidden = true; }, 1500);
  }

  fail(message) {
    if (this.upload) toast(`upload of ${this.upload.file.name}: ${message}`);
    this.upload = null;
    $('#upload').hidden = true;
  }

  cancel() {
    if (!this.upload) { $('#upload').hidden = true; return; }
    this.upload.cancelled = true;
    this.conn.send({ type: 'cancel' });
    this.upload = null;
    $('#upload').hidden = true;
    toast('upload cancelled', { kind: 'info' });
  }

  // No volume open (a new session).
  clearOpen() {
    this.openName = null;
    this.uploaded = false;
    this.markOpen();
  }

  // The header of the open volume (`volume.info`, shearcast info --json);
  // uploaded: it came from this page, not the data directory.
  showInfo(msg, { uploaded = false } = {}) {
    this.openName = msg.name;
    this.uploaded = uploaded;
    const dl = $('#volume-info');
    const i = msg.info || {};
    const rows = [];
    const add = (k, v) => { if (v !== undefined && v !== null && v !== '') rows.push(el('dt', {}, k), el('dd', {}, v)); };
    add('name', msg.name);
    add('format', i.format);
    add('dims', Array.isArray(i.dims) ? i.dims.join(' × ') : undefined);
    add('type', i.type);
    add('spacing', Array.isArray(i.spacing) ? i.spacing.map((s) => fmt(s, 4)).join(' × ') : undefined);
    if (i.range) add('range', `${fmt(i.range.min)} … ${fmt(i.range.max)}`);
    if (i.scaling && (i.scaling.slope !== 1 || i.scaling.inter !== 0)) add('scaling', `× ${fmt(i.scaling.slope)} + ${fmt(i.scaling.inter)}`);
    add('memory', Number.isFinite(i.mib) ? `${fmt(i.mib, 4)} MiB` : Number.isFinite(i.bytes) ? bytes(i.bytes) : undefined);
    add('orientation', i.orientation);
    for (const [k, v] of Object.entries(i)) {
      if (['file', 'format', 'dims', 'type', 'spacing', 'range', 'scaling', 'bytes', 'mib', 'orientation'].includes(k)) continue;
      if (v === null || typeof v !== 'object') add(k, String(v));
    }
    dl.replaceChildren(...rows);
    this.markOpen();
  }
}
