// Saved sessions (docs/protocol.md, "Saved sessions"): the server keeps
// the whole state (volume, camera, image size, handlers, every parameter)
// as NAME.scs.json in its data folder; Save session sends `save` with the
// name typed, Open session `load` with the one picked from the server's
// list (hello.sessions, `list`, `saved`). The reply to load is the usual
// volume, state and frame, which the page takes like any other.

import { $, el, bytes, toast } from './ui.js';

const NAME = /^[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}$/;

export class SessionsPanel {
  // conn: the Connection; canSave(): whether a volume of the data folder is open
  constructor(conn, { canSave }) {
    this.conn = conn;
    this.canSave = canSave;
    this.select = $('#session-select');
    this.name = $('#session-name');
    this.saveId = null;
    this.loadId = null;
    $('#session-save').addEventListener('click', () => this.save());
    this.name.addEventListener('keydown', (e) => { if (e.key === 'Enter') { e.preventDefault(); this.save(); } });
    $('#session-open').addEventListener('click', () => this.open());
    this.select.addEventListener('keydown', (e) => { if (e.key === 'Enter') this.open(); });
    this.name.addEventListener('input', () => this.check());
    this.setList([]);
  }

  setList(list = []) {
    const prev = this.select.value;
    this.list = list;
    this.select.replaceChildren(...(list.length
      ? list.map((s) => el('option', { value: s.name }, `${s.name}${Number.isFinite(s.bytes) ? ` (${bytes(s.bytes)})` : ''}`))
      : [el('option', { value: '' }, '(no saved sessions)')]));
    if (prev && list.some((s) => s.name === prev)) this.select.value = prev;
    $('#session-open').disabled = !list.length;
  }

  check() {
    const v = this.name.value.trim();
    const ok = !v || NAME.test(v);
    this.name.setCustomValidity(ok ? '' : 'letters, digits, . _ - (up to 64, not starting with a dot)');
    $('#session-hint').textContent = ok ? '' : 'A name is letters, digits, . _ and -, up to 64, not starting with a dot.';
    return ok && !!v;
  }

  save() {
    const name = this.name.value.trim();
    $('#sessions').open = true;
    if (!this.check()) {
      if (!name) toast('type a name for the session first');
      this.name.focus();
      return;
    }
    if (!this.canSave()) {
      toast('open a volume of the server first: a saved session names a volume of its data folder (not an upload)');
      return;
    }
    if (this.list.some((s) => s.name === name) &&
        !window.confirm(`Replace the saved session "${name}"?`)) return;
    this.saveId = this.conn.send({ type: 'save', name });
  }

  open() {
    const name = this.select.value;
    if (!name) return;
    this.loadId = this.conn.send({ type: 'load', name });
  }

  // A `saved` reply: the new list, the name shown as picked.
  onSaved(msg) {
    this.setList(msg.sessions || this.list);
    this.select.value = msg.name;
    toast(`saved the session ${msg.name}`, { kind: 'info' });
  }

  // A `state` answering load (it names the session).
  onLoaded(msg) {
    if (msg.session) toast(`opened the session ${msg.session}`, { kind: 'info' });
  }
}
