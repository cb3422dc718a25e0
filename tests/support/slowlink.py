#!/usr/bin/env python3
"""A slow link on loopback, for the slow-link test (tests/browser/slowlink.mjs).

    python3 tests/support/slowlink.py --to PORT [--rate 180000] [--delay-ms 280]
                                      [--buf 16384] [--listen 0]

Listens on 127.0.0.1 (--listen 0: a free port, printed as the first line of
standard output) and forwards every connection to 127.0.0.1:PORT.  The
server-to-client direction is the slow one: it carries --rate bytes a second
(one chunk at a time; the proxy reads the next chunk from the server only
once the link has carried the last, so the server's socket backs up as
behind a real bottleneck), and each chunk reaches the client --delay-ms after
the link carried it.  The client-to-server direction is passed on at once.
Both of the proxy's sockets have small buffers (SO_SNDBUF and SO_RCVBUF of
--buf bytes; Linux doubles what it is given).  Standard library only; runs
until killed.
"""
import argparse
import collections
import socket
import sys
import threading
import time

CHUNK = 4096


def small_buffers(sock, size):
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, size)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, size)


def close_write(sock):
    try:
        sock.shutdown(socket.SHUT_WR)
    except OSError:
        pass


def uplink(src, dst):
    """Client to server: at once."""
    try:
        while True:
            data = src.recv(65536)
            if not data:
                break
            dst.sendall(data)
    except OSError:
        pass
    close_write(dst)


def downlink(src, dst, rate, delay):
    """Server to client: rate bytes/s, then delay seconds in flight."""
    line = collections.deque()
    cond = threading.Condition()

    def writer():
        try:
            while True:
                with cond:
                    while not line:
                        cond.wait()
                    due, data = line.popleft()
                wait = due - time.monotonic()
                if wait > 0:
                    time.sleep(wait)
                if data is None:
                    break
                dst.sendall(data)
        except OSError:
            pass
        close_write(dst)
        try:
            src.shutdown(socket.SHUT_RD)
        except OSError:
            pass

    threading.Thread(target=writer, daemon=True).start()
    busy_until = time.monotonic()
    try:
        while True:
            data = src.recv(CHUNK)
            if not data:
                break
            now = time.monotonic()
            busy_until = max(now, busy_until) + len(data) / rate
            with cond:
                line.append((busy_until + delay, data))
                cond.notify()
            # the link carries this chunk until busy_until: nothing more is
            # read meanwhile
            wait = busy_until - time.monotonic()
            if wait > 0:
                time.sleep(wait)
    except OSError:
        pass
    with cond:
        line.append((busy_until + delay, None))
        cond.notify()


def serve(conn, port, rate, delay, buf):
    up = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    small_buffers(up, buf)
    up.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    try:
        up.connect(("127.0.0.1", port))
    except OSError:
        conn.close()
        up.close()
        return
    conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    threading.Thread(target=uplink, args=(conn, up), daemon=True).start()
    threading.Thread(target=downlink, args=(up, conn, rate, delay), daemon=True).start()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--to", type=int, required=True, help="the server's port")
    ap.add_argument("--listen", type=int, default=0, help="port to listen on (0: any)")
    ap.add_argument("--rate", type=float, default=180000, help="bytes/s server to client")
    ap.add_argument("--delay-ms", type=float, default=280, help="one-way delay, server to client")
    ap.add_argument("--buf", type=int, default=16384, help="SO_SNDBUF and SO_RCVBUF of both sockets")
    a = ap.parse_args()
    if a.rate <= 0 or a.delay_ms < 0 or a.buf < 1:
        sys.exit("slowlink: --rate > 0, --delay-ms >= 0 and --buf >= 1, please")
    ls = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    ls.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    small_buffers(ls, a.buf)   # accepted sockets inherit them
    ls.bind(("127.0.0.1", a.listen))
    ls.listen(64)
    print(ls.getsockname()[1], flush=True)
    while True:
        conn, _ = ls.accept()
        serve(conn, a.to, a.rate, a.delay_ms / 1000.0, a.buf)


if __name__ == "__main__":
    try:
        main()
    except KeyboardInterrupt:
        pass
