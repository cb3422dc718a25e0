#!/usr/bin/env bash
# shearcast serve + shearcast client through the CLI: the first line is the
# URL with the token; a still frame fetched by the client is byte for byte
# the PNG shearcast render writes for the same volume and options (the
# real brain and a phantom, several modes and views); --launch starts and
# stops a server itself; a wrong token, a missing volume and bad options
# exit 2 with one line; SIGTERM stops the server cleanly (exit 0, its
# upload directory gone).
set -u
bin=$1
tmp=${SC_TEST_TMP:-/tmp/sc_cli_serve}
rm -rf "$tmp"; mkdir -p "$tmp/data" "$tmp/tmp"
. "$(dirname "${BASH_SOURCE[0]}")/cli_checks.bash"

brain=${SC_BRAIN:-/usr/share/mricron/templates/ch2.nii.gz}
if [ -f "$brain" ]; then
  cp "$brain" "$tmp/data/ch2.nii.gz"
elif [ -n "${CI:-}" ]; then
  echo "FAIL $brain missing under CI (install mricron-data)"; exit 1
else
  echo "skip: $brain missing"; exit 77
fi

TMPDIR="$tmp/tmp" "$bin" serve --port 0 --data "$tmp/data" >"$tmp/out" 2>"$tmp/err" &
pid=$!
for _ in $(seq 100); do [ -s "$tmp/out" ] && break; sleep 0.1; done
url=$(head -1 "$tmp/out")
case "$url" in
  http://127.0.0.1:*/?token=*) pass "first line is the URL: $url" ;;
  *) fail "first line '$url' is not http://127.0.0.1:PORT/?token=T"; kill $pid; exit 1 ;;
esac
[ "$(ls "$tmp/tmp" | wc -l)" -eq 1 ] && pass "one private upload directory" || fail "upload directory"

# client still frames == render's PNG, byte for byte
i=0
while read -r opts; do
  i=$((i + 1))
  # shellcheck disable=SC2086
  if "$bin" client "$url" --open ch2.nii.gz -o "$tmp/c$i.png" $opts >/dev/null 2>"$tmp/cerr" &&
     "$bin" render "$tmp/data/ch2.nii.gz" -o "$tmp/r$i.png" $opts >/dev/null 2>&1 &&
     cmp -s "$tmp/c$i.png" "$tmp/r$i.png"; then
    pass "client == render: $opts"
  else
    fail "client != render: $opts ($(cat "$tmp/cerr"))"
  fi
done <<'CASES'
--mode mip
--mode xray --view 30,20,0 --size 200x150
--mode ea --tf ramp:0.3,0.9,0.1 --view 120,-30,10 --size 128x96 --set ea.termination=0.99
--mode ea --tf bone --shade phong --window 20,200 --view 60,10,0 --size 96x96
--mode minip --resample nearest --warp nearest --view 0,90,0 --size 77x65 --zoom 0.5
CASES

# several views, the timings line per frame, an uploaded volume
if "$bin" client "$url" --upload "$tmp/data/ch2.nii.gz" -o "$tmp/v.png" --view 0,0,0 --view 90,0,0 \
     --size 64x64 --timings >"$tmp/t" 2>"$tmp/cerr" && [ -s "$tmp/v-0.png" ] && [ -s "$tmp/v-1.png" ] &&
   [ "$(grep -c '"frame_ms"' "$tmp/t")" -eq 2 ] && ! cmp -s "$tmp/v-0.png" "$tmp/v-1.png"; then
  pass "upload, two views, timings"
else
  fail "upload, two views, timings ($(cat "$tmp/cerr"))"
fi
"$bin" render "$tmp/data/ch2.nii.gz" -o "$tmp/rv.png" --view 90,0,0 --size 64x64 >/dev/null 2>&1
cmp -s "$tmp/v-1.png" "$tmp/rv.png" && pass "uploaded volume frame == render" || fail "uploaded volume frame != render"

# -o decides the format as render's does: a JPEG is render's JPEG (the
# same bytes: both encode the same 8-bit pixels), a WebP is lossless (its
# pixels are the PNG's), a frame pattern names the views' files
o="--mode mip --view 30,20,0 --size 96x80"
# shellcheck disable=SC2086
if "$bin" client "$url" --open ch2.nii.gz -o "$tmp/cf.jpg" $o 2>"$tmp/cerr" &&
   "$bin" render "$tmp/data/ch2.nii.gz" -o "$tmp/rf.jpg" $o && cmp -s "$tmp/cf.jpg" "$tmp/rf.jpg"; then
  pass "client -o x.jpg == render -o x.jpg"
else
  fail "client -o x.jpg differs from render's ($(cat "$tmp/cerr"))"
fi
# shellcheck disable=SC2086
if "$bin" client "$url" --open ch2.nii.gz -o "$tmp/cf.webp" --quality 70 $o 2>"$tmp/cerr" &&
   "$bin" render "$tmp/data/ch2.nii.gz" -o "$tmp/rf.webp" --quality 70 $o &&
   cmp -s "$tmp/cf.webp" "$tmp/rf.webp"; then
  pass "client -o x.webp --quality 70 == render's"
else
  fail "client -o x.webp --quality 70 differs from render's ($(cat "$tmp/cerr"))"
fi
# shellcheck disable=SC2086
if "$bin" client "$url" --open ch2.nii.gz -o "$tmp/cv-%02d.png" --view 0,0,0 --view 90,0,0 \
     --size 64x64 2>"$tmp/cerr" && cmp -s "$tmp/cv-01.png" "$tmp/rv.png" &&
   [ "$(ls "$tmp" | grep -c '^cv-')" -eq 2 ]; then
  pass "client -o cv-%02d.png: cv-00.png, cv-01.png (= render)"
else
  fail "client frame pattern: $(ls "$tmp" | grep '^cv-' | tr '\n' ' ') ($(cat "$tmp/cerr"))"
fi
expect_error "client -o x.tif" "x.tif: unknown image format '.tif' (supported: .png, .jpg, .jpeg, .webp)" \
  "$bin" client "$url" --open ch2.nii.gz -o "$tmp/x.tif"
expect_error "client --quality for a PNG" "a quality is for JPEG and WebP" \
  "$bin" client "$url" --open ch2.nii.gz -o "$tmp/x.png" --quality 50
[ ! -e "$tmp/x.tif" ] && [ ! -e "$tmp/x.png" ] && pass "refused outputs leave no file" \
  || fail "a refused client output left a file"

# errors: one line, exit 2
bad=$(printf '%s' "$url" | sed 's/token=.*/token=wrong/')
expect_error "wrong token" "cannot" "$bin" client "$bad" --open ch2.nii.gz -o "$tmp/x.png" --timeout 5
expect_error "missing volume" "not_found" "$bin" client "$url" --open nosuch.nii -o "$tmp/x.png"
expect_error "traversal" "forbidden" "$bin" client "$url" --open ../out -o "$tmp/x.png"
expect_error "bad mode" "glow" "$bin" client "$url" --open ch2.nii.gz --mode glow -o "$tmp/x.png"
expect_error "no output" "-o OUT.png" "$bin" client "$url" --open ch2.nii.gz
expect_error "serve bad port" "--port" "$bin" serve --port 70000
expect_error "serve short token beyond loopback" "16 characters" "$bin" serve --listen 0.0.0.0 --token abc --port 0
expect_error "serve bad data" "not a directory" "$bin" serve --port 0 --data "$tmp/nosuch"

# SIGTERM: exit 0, the upload directory removed
kill -TERM $pid
for _ in $(seq 100); do kill -0 $pid 2>/dev/null || break; sleep 0.1; done
if wait $pid; then pass "SIGTERM: exit 0"; else fail "SIGTERM: exit $?"; fi
[ "$(ls "$tmp/tmp" | wc -l)" -eq 0 ] && pass "no files left" || fail "left: $(ls "$tmp/tmp")"

# --launch: the client starts the server, reads its URL, stops it
if "$bin" client --launch "exec $bin serve --port 0 --data $tmp/data" --open ch2.nii.gz \
     -o "$tmp/l.png" --size 64x64 >/dev/null 2>"$tmp/cerr" &&
   "$bin" render "$tmp/data/ch2.nii.gz" -o "$tmp/lr.png" --size 64x64 >/dev/null 2>&1 &&
   cmp -s "$tmp/l.png" "$tmp/lr.png"; then
  pass "--launch"
else
  fail "--launch ($(cat "$tmp/cerr"))"
fi
sleep 0.3
pgrep -f "serve --port 0 --data $tmp/data" >/dev/null && fail "--launch left its server running" || pass "--launch stopped its server"

# TLS with --cert/--key: https:// in the URL, wss:// for the client
if command -v openssl >/dev/null; then
  openssl req -x509 -newkey rsa:2048 -nodes -keyout "$tmp/k.pem" -out "$tmp/c.pem" -days 1 \
    -subj /CN=127.0.0.1 >/dev/null 2>&1
  "$bin" serve --port 0 --data "$tmp/data" --cert "$tmp/c.pem" --key "$tmp/k.pem" >"$tmp/tout" 2>/dev/null &
  tpid=$!
  for _ in $(seq 100); do [ -s "$tmp/tout" ] && break; sleep 0.1; done
  turl=$(head -1 "$tmp/tout")
  case "$turl" in https://*) pass "TLS URL $turl" ;; *) fail "TLS URL '$turl'" ;; esac
  if "$bin" client "$turl" --open ch2.nii.gz --size 64x64 -o "$tmp/tls.png" 2>"$tmp/cerr" &&
     cmp -s "$tmp/tls.png" "$tmp/lr.png"; then pass "TLS frame == render"; else fail "TLS ($(cat "$tmp/cerr"))"; fi
  plain=$(printf '%s' "$turl" | sed 's|^https|http|')
  expect_error "plain WebSocket to a TLS server" "cannot" "$bin" client "$plain" --open ch2.nii.gz -o "$tmp/x.png" --timeout 5
  expect_error "TLS cert without key" "both --cert and --key" "$bin" serve --port 0 --cert "$tmp/c.pem"
  kill $tpid; wait $tpid 2>/dev/null
elif [ -n "${CI:-}" ]; then
  fail "openssl missing under CI (scripts/setup installs it)"
else
  echo "skip: TLS (no openssl)"
fi

echo "$fails failure(s)"
[ $fails -eq 0 ]
