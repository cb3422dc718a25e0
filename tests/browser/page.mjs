// What the browser tests ask of the page (window.shearcast, the test hook
// of web/app.js), in one place: the frame count, a settled still, the
// server's state, the last still's PNG bytes.

export const frames = (p) => p.evaluate(() => window.shearcast.frames);

// Waits until the page is quiet and its last frame is a still newer than
// frame `since` that answers the page's last set.
export async function settled(p, { since = 0, timeout = 60000 } = {}) {
  await p.waitForFunction((since) => {
    const s = window.shearcast, h = s.lastHeader;
    return s.quiet && h && h.quality === 'still' && s.frames > since && (h.id === null || h.id >= s.lastSetId);
  }, since, { timeout, polling: 50 });
}

// The server's state, asked for on the page's own connection.
export async function serverState(p) {
  return p.evaluate(() => new Promise((resolve, reject) => {
    const ws = window.shearcast.conn.ws, id = `test-get-${Math.random()}`;
    const onmsg = (ev) => {
      if (typeof ev.data !== 'string') return;
      const m = JSON.parse(ev.data);
      if (m.type === 'state' && m.id === id) { ws.removeEventListener('message', onmsg); resolve(m); }
    };
    ws.addEventListener('message', onmsg);
    ws.send(JSON.stringify({ type: 'get', id }));
    setTimeout(() => reject(new Error('no state reply')), 30000);
  }));
}

// The PNG bytes of the last still the page received.
export async function stillPNG(p) {
  return Buffer.from(await p.evaluate(() => {
    const u = window.shearcast.lastStill;
    let s = '';
    for (let i = 0; i < u.length; i += 0x8000) s += String.fromCharCode(...u.subarray(i, i + 0x8000));
    return btoa(s);
  }), 'base64');
}
