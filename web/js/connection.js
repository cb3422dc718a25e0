// The WebSocket to `shearcast serve` (docs/protocol.md): JSON text messages,
// binary frames (SCF1), the token, and reconnecting with back-off.

const MAGIC = [0x53, 0x43, 0x46, 0x31]; // "SCF1"

// Splits a binary frame into its JSON header and the image bytes.
export function parseFrame(buffer) {
  const bytes = new Uint8Array(buffer);
  if (bytes.length < 8 || MAGIC.some((m, i) => bytes[i] !== m))
    throw new Error('a binary message that is not an SCF1 frame');
  const hlen = new DataView(buffer).getUint32(4, true);
  if (8 + hlen > bytes.length) throw new Error('a frame whose header runs past its end');
  const header = JSON.parse(new TextDecoder().decode(bytes.subarray(8, 8 + hlen)));
  const image = bytes.subarray(8 + hlen);
  return { header, image };
}

export function tokenFromLocation(loc = window.location) {
  return new URLSearchParams(loc.search).get('token');
}

export function socketUrl(loc = window.location, token = tokenFromLocation(loc)) {
  const scheme = loc.protocol === 'https:' ? 'wss:' : 'ws:';
  const q = token ? `?token=${encodeURIComponent(token)}` : '';
  return `${scheme}//${loc.host}/ws${q}`;
}

// Events (via on(name, fn)): 'open', 'message' (a parsed JSON object),
// 'frame' ({header, image}), 'close' ({refused, reason, willRetry, delay}).
export class Connection {
  constructor({ url, protocols = ['shearcast.v1'], minDelay = 500, maxDelay = 8000 } = {}) {
    this.url = url;
    this.protocols = protocols;
    this.minDelay = minDelay;
    this.maxDelay = maxDelay;
    this.delay = minDelay;
    this.ws = null;
    this.handlers = new Map();
    this.everOpened = false; // this socket, not the page
    this.stopped = false;
    this.timer = null;
    this.nextId = 1;
  }

  on(name, fn) {
    if (!this.handlers.has(name)) this.handlers.set(name, []);
    this.handlers.get(name).push(fn);
  }

  emit(name, arg) {
    for (const fn of this.handlers.get(name) || []) {
      try { fn(arg); } catch (e) { console.error(e); }
    }
  }

  get connected() { return this.ws?.readyState === WebSocket.OPEN; }

  connect() {
    clearTimeout(this.timer);
    this.timer = null;
    this.stopped = false;
    if (this.ws) {
      this.ws.onclose = this.ws.onmessage = this.ws.onopen = this.ws.onerror = null;
      try { this.ws.close(); } catch { /* already closed */ }
    }
    let ws;
    try {
      ws = new WebSocket(this.url, this.protocols);
    } catch (e) {
      this.scheduleRetry({ refused: false, reason: String(e.message || e) });
      return;
    }
    ws.binaryType = 'arraybuffer';
    this.ws = ws;
    this.everOpened = false;
    ws.onopen = () => {
      this.everOpened = true;
      this.delay = this.minDelay;
      this.emit('open');
    };
    ws.onmessage = (ev) => {
      if (typeof ev.data === 'string') {
        let msg;
        try { msg = JSON.parse(ev.data); } catch {
          this.emit('message', { type: 'error', code: 'bad_json', message: 'the server sent text that is not JSON' });
          return;
        }
        this.emit('message', msg);
      } else {
        try { this.emit('frame', parseFrame(ev.data)); } catch (e) {
          this.emit('message', { type: 'error', code: 'bad_frame', message: e.message });
        }
      }
    };
    ws.onclose = (ev) => {
      if (this.ws !== ws) return;
      this.ws = null;
      this.onClosed(ev);
    };
  }

  // A socket that never opened was refused (403: wrong token) or found no
  // server; the HTTP status tells them apart, so ask for the page again.
  async onClosed(ev) {
    let refused = false;
    let reason = ev.reason || (ev.code === 1001 ? 'the server is shutting down' : '');
    if (!this.everOpened) {
      try {
        const r = await fetch(window.location.href, { method: 'HEAD', cache: 'no-store', credentials: 'same-origin' });
        if (r.status === 401 || r.status === 403) {
          refused = true;
          reason = 'the server refused the token (403 Forbidden): open the URL that `shearcast serve` printed, with its ?token=';
        } else if (!reason) {
          reason = 'the server did not accept the WebSocket';
        }
      } catch {
        if (!reason) reason = 'the server cannot be reached';
      }
    } else if (!reason) {
      reason = `the connection closed (code ${ev.code})`;
    }
    this.scheduleRetry({ refused, reason, code: ev.code });
  }

  scheduleRetry(info) {
    if (this.stopped) return;
    const delay = info.refused ? Math.max(this.delay, 4000) : this.delay;
    this.delay = Math.min(this.maxDelay, this.delay * 2);
    this.emit('close', { ...info, willRetry: true, delay });
    this.timer = setTimeout(() => this.connect(), delay);
  }

  stop() {
    this.stopped = true;
    clearTimeout(this.timer);
    if (this.ws) this.ws.close(1000, 'client closed');
  }

  // Sends a message and returns its id (none for cancel and ack).
  send(msg) {
    if (!this.connected) return null;
    if (msg.id === undefined && msg.type !== 'cancel' && msg.type !== 'ack') msg = { ...msg, id: this.nextId++ };
    this.ws.send(JSON.stringify(msg));
    return msg.id;
  }

  sendBinary(data) {
    if (!this.connected) return false;
    this.ws.send(data);
    return true;
  }

  get bufferedAmount() { return this.ws ? this.ws.bufferedAmount : 0; }
}
