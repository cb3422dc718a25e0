#!/usr/bin/env bash
# Strangers cannot lock users out (docs/protocol.md, "Limits"), on loopback:
# - flood: 300 idle connections and 300 that send a partial request and
#   then one byte a second, each reopened as soon as the server cuts it: a
#   client with the token gets `hello` within 1 s every time, for 8 s (more
#   than two header timeouts, so across the server cutting and the attacker
#   reconnecting); every attacker connection is cut after the header
#   timeout (3 s), none earlier;
# - past the file limit: a server with 256 file descriptors (room for 80
#   pending connections) gets the 600 at once: the oldest are cut at once,
#   and the client still gets `hello` within 1 s;
# - a request without the token is answered 403 and the connection closed;
# - a WebSocket frame the client did not mask: what the server does is
#   reported (libwebsockets 4.1 accepts it; see docs/protocol.md).
# Needs python3 (the standard library only) and 2048 file descriptors.
set -u
bin=$1
tmp=${SC_TEST_TMP:-/tmp/sc_cli_serve_limits}
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "${BASH_SOURCE[0]}")/cli_checks.bash"

py=$(command -v python3) || { echo "skip: python3 missing"; [ -n "${CI:-}" ] && exit 1; exit 77; }
hard=$(ulimit -Hn)
if [ "$hard" != unlimited ] && [ "$hard" -lt 2048 ]; then
  echo "skip: the hard limit on open files is $hard (2048 needed)"; [ -n "${CI:-}" ] && exit 1; exit 77
fi
[ "$hard" = unlimited ] && hard=65536
[ "$hard" -gt 65536 ] && hard=65536
ulimit -Sn "$hard"

cat >"$tmp/limits.py" <<'PY'
import base64, hashlib, json, os, resource, select, socket, sys, threading, time

HEADER_TIMEOUT = 3.0   # docs/protocol.md, Limits
BOUND = 1.0            # a client with the token gets hello within this
SLACK = 1.5            # timer and scheduling slack (the ASan build)
mode, url = sys.argv[1], sys.argv[2]
hostport, query = url.split("://", 1)[1].split("/", 1)
host, port = hostport.rsplit(":", 1)
port = int(port)
token = query.split("token=", 1)[1]
fails = 0
soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
resource.setrlimit(resource.RLIMIT_NOFILE, (hard, hard))


def check(ok, what):
    global fails
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    fails += not ok


def recv_exact(s, n, deadline):
    b = b""
    while len(b) < n:
        left = deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError("timed out")
        s.settimeout(left)
        c = s.recv(n - len(b))
        if not c:
            raise ConnectionError("closed by the server")
        b += c
    return b


def ws_connect(deadline, tok=None):
    s = socket.create_connection((host, port), timeout=max(0.01, deadline - time.monotonic()))
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall((f"GET /ws?token={tok or token} HTTP/1.1\r\nHost: {host}:{port}\r\n"
               "Upgrade: websocket\r\nConnection: Upgrade\r\n"
               f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
               "Sec-WebSocket-Protocol: shearcast.v1\r\n\r\n").encode())
    head = b""
    while b"\r\n\r\n" not in head:
        head += recv_exact(s, 1, deadline)
    if b" 101 " not in head.split(b"\r\n", 1)[0]:
        raise ConnectionError("upgrade refused: %r" % head.split(b"\r\n", 1)[0])
    accept = base64.b64encode(hashlib.sha1(
        (key + "258EAFA5-E914-47DA-95CA-C5AB0DC85B11").encode()).digest())
    if accept not in head:
        raise ConnectionError("bad Sec-WebSocket-Accept")
    return s


def read_frame(s, deadline):
    h = recv_exact(s, 2, deadline)
    n = h[1] & 0x7F
    if n == 126:
        n = int.from_bytes(recv_exact(s, 2, deadline), "big")
    elif n == 127:
        n = int.from_bytes(recv_exact(s, 8, deadline), "big")
    return h[0] & 0x0F, recv_exact(s, n, deadline)


def frame(op, payload, masked):
    n = len(payload)
    h = bytes([0x80 | op])
    m = 0x80 if masked else 0
    h += bytes([m | n]) if n < 126 else bytes([m | 126]) + n.to_bytes(2, "big")
    if not masked:
        return h + payload
    key = os.urandom(4)
    return h + key + bytes(b ^ key[i & 3] for i, b in enumerate(payload))


def probe():
    """Seconds from connect to the hello message; raises past BOUND."""
    t0 = time.monotonic()
    deadline = t0 + BOUND
    s = ws_connect(deadline)
    try:
        op, data = read_frame(s, deadline)
        if op != 1 or json.loads(data).get("type") != "hello":
            raise ConnectionError("first message is not hello: %r" % data[:60])
        return time.monotonic() - t0
    finally:
        s.close()


class Attacker(threading.Thread):
    """n_idle connections that send nothing and n_half that send a partial
    request and then a byte a second; with reopen, each connection the
    server cuts is opened again at once."""

    def __init__(self, n_idle, n_half, reopen):
        super().__init__(daemon=True)
        self.n = {"idle": n_idle, "half": n_half}
        self.reopen = reopen
        self.conns = {}   # fd -> [socket, kind, opened, sent]
        self.cut = {"idle": [], "half": []}   # lifetimes of those cut
        self.first_cut = None
        self.stop = False
        self.lock = threading.Lock()
        self.ready = threading.Event()

    def open(self, kind):
        s = socket.socket()
        s.setblocking(False)
        s.connect_ex((host, port))
        self.conns[s.fileno()] = [s, kind, time.monotonic(), False]

    def oldest(self):
        with self.lock:
            now = time.monotonic()
            return max((now - c[2] for c in self.conns.values()), default=0.0)

    def run(self):
        with self.lock:
            for kind, n in self.n.items():
                for _ in range(n):
                    self.open(kind)
        self.ready.set()
        last = time.monotonic()
        while not self.stop:
            p = select.poll()
            with self.lock:
                for fd, c in self.conns.items():
                    p.register(fd, select.POLLIN | (select.POLLOUT if c[1] == "half" and not c[3] else 0))
            events = p.poll(100)
            with self.lock:
                now = time.monotonic()
                for fd, ev in events:
                    c = self.conns.get(fd)
                    if not c:
                        continue
                    if ev & (select.POLLIN | select.POLLHUP | select.POLLERR):
                        try:
                            d = c[0].recv(4096)
                        except OSError:
                            d = b""
                        if not d:
                            self.cut[c[1]].append(now - c[2])
                            if self.first_cut is None:
                                self.first_cut = now
                            del self.conns[fd]
                            c[0].close()
                            if self.reopen:
                                self.open(c[1])
                            continue
                    if ev & select.POLLOUT and not c[3]:
                        try:
                            c[0].send(b"GET / HTTP/1.1\r\nHost: x\r\nX-Slow: ")
                            c[3] = True
                        except OSError:
                            pass
                if now - last >= 1.0:
                    last = now
                    for c in self.conns.values():
                        if c[3]:
                            try:
                                c[0].send(b"a")
                            except OSError:
                                pass
        with self.lock:
            for c in self.conns.values():
                c[0].close()


def probes(attacker, seconds, label):
    times, errors, after_cut = [], [], 0
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        t = time.monotonic()
        try:
            times.append(probe())
            if attacker.first_cut is not None and attacker.first_cut < t:
                after_cut += 1
        except Exception as e:
            errors.append(f"{repr(e)} after {time.monotonic() - t:.2f} s")
        time.sleep(0.5)
    times.sort()
    summary = (f"median {times[len(times) // 2] * 1000:.1f} ms, max {times[-1] * 1000:.1f} ms"
               if times else "none")
    check(not errors and times,
          f"{label}: {len(times)}/{len(times) + len(errors)} clients got hello within "
          f"{BOUND:.0f} s ({summary})" + ("; " + "; ".join(errors[:3]) if errors else ""))
    return after_cut


def lifetimes(attacker, kind):
    v = sorted(attacker.cut[kind])
    return (f"{len(v)} cut, after {v[0]:.2f} .. {v[-1]:.2f} s" if v else "none cut"), v


def flood():
    a = Attacker(300, 300, reopen=True)
    a.start()
    a.ready.wait()
    time.sleep(0.5)
    after_cut = probes(a, 8.0, "300 idle + 300 half-sent connections, reopened when cut")
    check(after_cut >= 4, f"{after_cut} of those clients came after the server had cut the "
          "first attacker connections")
    oldest = a.oldest()
    a.stop = True
    a.join()
    for kind in ("idle", "half"):
        text, v = lifetimes(a, kind)
        check(len(v) >= 300 and v[0] >= HEADER_TIMEOUT - 0.5 and v[-1] <= HEADER_TIMEOUT + SLACK,
              f"{kind} connections cut after the {HEADER_TIMEOUT:.0f} s header timeout: {text}")
    check(oldest <= HEADER_TIMEOUT + SLACK,
          f"no attacker connection open longer than that (oldest {oldest:.2f} s)")


def burst():
    a = Attacker(300, 300, reopen=False)
    a.start()
    a.ready.wait()
    time.sleep(0.3)
    probes(a, 4.0, "600 connections at a server with room for 80")
    a.stop = True
    a.join()
    cut = sorted(a.cut["idle"] + a.cut["half"])
    early = sum(1 for t in cut if t < HEADER_TIMEOUT - 0.5)
    check(early >= 450 and cut and cut[-1] <= HEADER_TIMEOUT + SLACK,
          f"{len(cut)} cut, {early} of them at once (the oldest first), the last after "
          f"{cut[-1] if cut else 0:.2f} s")


def forbidden():
    t0 = time.monotonic()
    s = socket.create_connection((host, port), timeout=2)
    s.sendall(b"GET / HTTP/1.1\r\nHost: x\r\n\r\n")
    got = b""
    try:
        while True:
            c = s.recv(4096)
            if not c:
                break
            got += c
    except OSError as e:
        got += f" ({e!r})".encode()
    s.close()
    status = got.split(b"\r\n")[0].decode(errors="replace")
    took = time.monotonic() - t0
    check(got.startswith(b"HTTP/1.1 403") and took < 1.5,
          f"no token: 403 and the connection closed ({status}, {took:.2f} s)")


def unmasked():
    deadline = time.monotonic() + 5
    s = ws_connect(deadline)
    op, data = read_frame(s, deadline)
    s.sendall(frame(1, b'{"type":"ping","id":"masked"}', True))
    op, data = read_frame(s, deadline)
    check(op == 1 and json.loads(data).get("id") == "masked", "a masked ping is answered")
    s.sendall(frame(1, b'{"type":"ping","id":"unmasked"}', False))
    try:
        op, data = read_frame(s, deadline)
        if op == 8:
            code = int.from_bytes(data[:2], "big") if len(data) >= 2 else None
            print(f"ok   unmasked frame: the server closes the connection (code {code})")
        else:
            print("note unmasked frame: processed like a masked one (libwebsockets 4.1 "
                  "does not enforce RFC 6455 5.1; docs/protocol.md, Limits): " +
                  data[:60].decode(errors="replace"))
    except Exception as e:
        print(f"ok   unmasked frame: the connection ends ({e!r})")
    s.close()


def never_reads():
    """A user who asks and never reads: its queue is bounded (4096
    messages, 4 MiB) and then the server cuts the connection."""
    deadline = time.monotonic() + 20
    s = ws_connect(deadline)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    read_frame(s, deadline)                      # hello
    req = frame(1, b'{"type":"histogram","bins":4096}', True)
    sent, cut = 0, False
    s.settimeout(0.5)
    try:
        while time.monotonic() < deadline and sent < 20000:
            s.sendall(req)   # the server answers each with ~9 KB, unread
            sent += 1
    except OSError:
        cut = True
    got = 0
    if not cut:
        # read what was queued: a connection still open keeps us waiting
        # (timeout, not cut); one that was cut ends (EOF or reset)
        try:
            s.settimeout(3)
            while True:
                c = s.recv(1 << 20)
                if not c:
                    cut = True
                    break
                got += len(c)
        except socket.timeout:
            pass
        except OSError:
            cut = True
    s.close()
    check(cut and got < (8 << 20), f"a client that never reads is cut (after {sent} "
          f"requests; {got / 1048576:.1f} MiB were still queued for it)")


if mode == "flood":
    forbidden()
    unmasked()
    never_reads()
    flood()
else:
    burst()
sys.exit(1 if fails else 0)
PY

# start NAME [ULIMIT]: a server; sets pid and url
start() {
  if [ -n "${2:-}" ]; then
    (ulimit -n "$2"; exec "$bin" serve --port 0 >"$tmp/$1.out" 2>"$tmp/$1.err") &
  else
    "$bin" serve --port 0 >"$tmp/$1.out" 2>"$tmp/$1.err" &
  fi
  pid=$!
  for _ in $(seq 100); do [ -s "$tmp/$1.out" ] && break; sleep 0.1; done
  url=$(head -1 "$tmp/$1.out")
}
stop() {
  kill -TERM "$pid"
  if wait "$pid"; then pass "$1: server stopped cleanly"; else fail "$1: server exit $? ($(tail -3 "$tmp/$1.err"))"; fi
}

start flood
case "$url" in
  http://127.0.0.1:*/?token=*)
    if "$py" "$tmp/limits.py" flood "$url"; then pass "flood"; else fail "flood"; fi ;;
  *) fail "flood: no URL from the server ($(cat "$tmp/flood.err"))" ;;
esac
stop flood

start burst 256
case "$url" in
  http://127.0.0.1:*/?token=*)
    if "$py" "$tmp/limits.py" burst "$url"; then pass "past the file limit"; else fail "past the file limit"; fi ;;
  *) fail "burst: no URL from the server ($(cat "$tmp/burst.err"))" ;;
esac
stop burst

echo "$fails failure(s)"
[ $fails -eq 0 ]
