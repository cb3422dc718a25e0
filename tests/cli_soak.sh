#!/usr/bin/env bash
# A bounded soak of shearcast serve on loopback (soak_client, built from tests/soak/*.c,
# does the work, see soak/main.c): 32 clients x 200 frames with random sets,
# opens, uploads, refused messages, disconnects mid-upload and mid-frame,
# and readers that never read; then the server's RSS, descriptors and
# threads are back, every session slot is free, the probe's latency stayed
# within its bound, the upload directory is empty, and SIGTERM stops the
# server cleanly (exit 0; under the ASan build no AddressSanitizer,
# LeakSanitizer or UBSan report).
#
# Knobs (environment): SC_SOAK_SEED (printed; replays each client's
# actions), SC_SOAK_CLIENTS, SC_SOAK_FRAMES, SC_SOAK_READERS,
# SC_SOAK_WORKERS (the server's --workers, default 2), SC_SOAK_LAT_FACTOR,
# SC_SOAK_LAT_SLACK_MS, SC_SOAK_RSS_TOL_MIB, SC_SOAK_SETTLE_MS,
# SC_SOAK_REPLY_MS, SC_SOAK_DEADLINE_S, SC_SOAK_VERBOSE=1 (every message
# sent), SC_SOAK_MALLOC=default (see below).  Under the ASan build some
# defaults differ (see below).
set -u
bin=$1
tmp=${SC_TEST_TMP:-/tmp/sc_cli_soak}
rm -rf "$tmp"; mkdir -p "$tmp/tmp"
. "$(dirname "${BASH_SOURCE[0]}")/cli_checks.bash"

drv=${SC_SOAK_CLIENT:-$(dirname "$bin")/tests/soak_client}
[ -x "$drv" ] || { echo "FAIL $drv missing (built with the tests)"; exit 1; }

# The ASan build (the binary links libasan): the same soak (about 2.5
# times slower; SC_SOAK_FRAMES=120 for a lighter one) with longer reply
# timeouts and a latency factor of 100 instead of 60 (ASan slows the
# soak's big raycast and PNG frames more than the probe's small MIP one:
# measured p95 ratios 45-51 under ASan, 24-41 in Release); RSS is
# reported, not checked (ASan's quarantine keeps freed memory); leaks are
# LeakSanitizer's, at the server's exit.
asan=${SC_SOAK_ASAN:-0}
if ldd "$bin" 2>/dev/null | grep -q libasan; then asan=1; fi
if [ "$asan" = 1 ]; then
  export SC_SOAK_ASAN=1
  export SC_SOAK_LAT_FACTOR=${SC_SOAK_LAT_FACTOR:-100}
  export SC_SOAK_REPLY_MS=${SC_SOAK_REPLY_MS:-60000}
  export SC_SOAK_DEADLINE_S=${SC_SOAK_DEADLINE_S:-480}
fi
clients=${SC_SOAK_CLIENTS:-32}
readers=${SC_SOAK_READERS:-4}
# each client has at most its session and one raw connection at a time,
# and a session lives on until its frame in progress is done
max_sessions=$((2 * clients + readers + 8))
export SC_SOAK_MAX_SESSIONS=$max_sessions

# glibc's malloc raises its mmap threshold (up to 32 MiB) each time a large
# block is freed and keeps freed memory in every thread's arena.  The server
# calls malloc_trim as each session ends, which brings RSS from its peak
# (about 100 MiB here) to about 30 MiB, but fragmentation in the workers'
# arenas stays.  A fixed 128 KiB threshold (glibc's initial one) gives
# blocks above it back at free, so RSS measures what the server holds: a
# leak, not fragmentation.  SC_SOAK_MALLOC=default: glibc's dynamic
# thresholds, and RSS reported only.
tunables=${GLIBC_TUNABLES:-}
if [ "${SC_SOAK_MALLOC:-fixed}" = default ]; then
  export SC_SOAK_RSS_CHECK=0
else
  tunables=${GLIBC_TUNABLES:+$GLIBC_TUNABLES:}glibc.malloc.mmap_threshold=131072
fi

GLIBC_TUNABLES=$tunables TMPDIR="$tmp/tmp" "$bin" serve --port 0 --max-sessions $max_sessions \
  --workers "${SC_SOAK_WORKERS:-2}" >"$tmp/out" 2>"$tmp/err" &
pid=$!
trap 'kill -KILL $pid 2>/dev/null' EXIT
for _ in $(seq 100); do [ -s "$tmp/out" ] && break; sleep 0.1; done
url=$(head -1 "$tmp/out")
case "$url" in
  http://127.0.0.1:*/?token=*) ;;
  *) echo "FAIL no URL from shearcast serve: '$url' $(cat "$tmp/err")"; exit 1 ;;
esac
updir=$(ls -d "$tmp"/tmp/shearcast-* 2>/dev/null | head -1)
[ -d "$updir" ] || { echo "FAIL no upload directory under $tmp/tmp"; exit 1; }

"$drv" "$url" $pid
rc=$?
[ $rc -eq 0 ] && pass "soak_client" || fail "soak_client: exit $rc"

left=$(ls -A "$updir" 2>/dev/null | wc -l)
[ "$left" -eq 0 ] && pass "upload directory empty" || fail "upload directory: $(ls -A "$updir" | head -5)"

# SIGTERM: exit 0 (LeakSanitizer's report, if any, makes it non-zero)
kill -TERM $pid
for _ in $(seq 600); do kill -0 $pid 2>/dev/null || break; sleep 0.1; done
if kill -0 $pid 2>/dev/null; then
  fail "SIGTERM: still running after 60 s"
  kill -KILL $pid
fi
wait $pid
src=$?
[ $src -eq 0 ] && pass "SIGTERM: exit 0" || fail "SIGTERM: exit $src"
if grep -qE "ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:|SUMMARY: .*Sanitizer" "$tmp/err"; then
  fail "sanitizer report from the server:"
  head -80 "$tmp/err"
else
  pass "no sanitizer report from the server"
fi
[ -d "$updir" ] && fail "upload directory left after SIGTERM" || pass "upload directory removed"
trap - EXIT

echo "$fails failure(s)"
[ $fails -eq 0 ]
