#!/usr/bin/env bash
# The option tables through every subcommand (issue 11): --opt=value and
# --opt value alike, "--" ends the options, an unknown option is "unknown
# option" wherever it stands (last included), a value out of range names
# the option and the range, and every --option the docs mention is in the
# generated help of some subcommand.
set -u
bin=$1
src=${SC_SOURCE_DIR:-$(dirname "${BASH_SOURCE[0]}")/..}
tmp=${SC_TEST_TMP:-/tmp/sc_cli_options}
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "${BASH_SOURCE[0]}")/cli_checks.bash"
d=demo:shepp-logan:16

# png_size FILE: "WxH" from the PNG header
png_size() { python3 -c 'import struct,sys; b=open(sys.argv[1],"rb").read(24); print("%dx%d" % struct.unpack(">II", b[16:24]))' "$1"; }

# --- --opt=value, every subcommand
"$bin" render $d --output="$tmp/eq.png" --size=64x64 --view=30,20,0 --mode=ea --threads=2 >/dev/null 2>&1 &&
  [ "$(png_size "$tmp/eq.png")" = 64x64 ] && pass "render --size=64x64" || fail "render --size=64x64"
"$bin" render $d -o "$tmp/sp.png" --size 64x64 --view 30,20,0 --mode ea --threads 2 >/dev/null 2>&1 &&
  cmp -s "$tmp/eq.png" "$tmp/sp.png" && pass "render: --opt=value and --opt value give the same image" ||
  fail "render: --opt=value differs from --opt value"
"$bin" render $d -o "$tmp/t.png" --size=32x32 --timings=json --repeat=2 | grep -q '"frames": 2' &&
  pass "render --timings=json --repeat=2" || fail "render --timings=json"
"$bin" demo $d --out="$tmp/demo" --size=64x64 >/dev/null 2>&1 &&
  [ "$(png_size "$tmp/demo/mip.png")" = 64x64 ] && pass "demo --out=DIR --size=64x64" || fail "demo --size=64x64"
"$bin" info $d --volume=0 --max-memory=1G --json | grep -q '"dims"' && pass "info --volume=0 --max-memory=1G --json" ||
  fail "info --opt=value"
"$bin" handlers --json=true | python3 -c 'import json,sys; json.load(sys.stdin)' && pass "handlers --json=true" ||
  fail "handlers --json=true"

"$bin" serve --port=0 --open=$d --workers=1 --still-ms=50 >"$tmp/out" 2>"$tmp/err" &
pid=$!
for _ in $(seq 100); do [ -s "$tmp/out" ] && break; sleep 0.1; done
url=$(head -1 "$tmp/out")
case "$url" in
  http://127.0.0.1:*/?token=*) pass "serve --port=0 --open=$d" ;;
  *) fail "serve --port=0: no URL ($(cat "$tmp/err"))" ;;
esac
if [ -n "$url" ]; then
  "$bin" client "$url" --open=$d --size=64x64 --view=30,20,0 --mode=mip --output="$tmp/c.png" --timeout=20 >/dev/null 2>"$tmp/cerr" &&
    [ "$(png_size "$tmp/c.png")" = 64x64 ] && pass "client --size=64x64" || fail "client --size=64x64: $(cat "$tmp/cerr")"
  "$bin" render $d -o "$tmp/r.png" --size 64x64 --view 30,20,0 --mode mip >/dev/null 2>&1 &&
    cmp -s "$tmp/c.png" "$tmp/r.png" && pass "client's frame is render's PNG" || fail "client frame differs from render"
  expect_error "client --zoom 0" "--zoom '0': expected a number > 0" "$bin" client "$url" --open $d -o "$tmp/x.png" --zoom 0
  expect_error "client --latency 0" "--latency: 0 is out of range [1, 100000]" "$bin" client "$url" --open $d --latency 0
  expect_error "client unknown option last" "client: unknown option '--frob'" "$bin" client "$url" --open $d -o "$tmp/x.png" --frob
  expect_error "client missing value" "client: --size needs a value (WxH)" "$bin" client "$url" --open $d -o "$tmp/x.png" --size
fi
kill -TERM $pid 2>/dev/null; wait $pid 2>/dev/null

# --- "--" ends the options: what follows is an operand, even with a dash
"$bin" render -o "$tmp/dd.png" --size 64x64 -- $d >/dev/null 2>&1 && [ -s "$tmp/dd.png" ] &&
  pass "render -- IN" || fail "render -- IN"
"$bin" info -- $d >/dev/null 2>&1 && pass "info -- FILE" || fail "info -- FILE"
expect_error "render -- --size" "--size" "$bin" render -o "$tmp/x.png" -- --size
expect_error "render -- two inputs" "more than one input" "$bin" render -o "$tmp/x.png" $d -- $d
expect_error "handlers takes no operand" "handlers: unexpected argument 'x'" "$bin" handlers x

# --- unknown options, wherever they stand (the last one was "needs a value")
declare -A lead=([render]="$d -o $tmp/x.png" [info]="$d" [slice]="$d -o $tmp/x.png --plane axial"
                 [demo]="$d" [handlers]="--json"
                 [serve]="--port 0" [client]="http://127.0.0.1:1/ --open $d")
for sub in render info slice demo handlers serve client; do
  # shellcheck disable=SC2086
  expect_error "$sub: unknown option last" "$sub: unknown option '--frobnicate' (see shearcast $sub --help)" \
    "$bin" $sub ${lead[$sub]} --frobnicate
  # shellcheck disable=SC2086
  expect_error "$sub: unknown option first" "$sub: unknown option '--frobnicate'" "$bin" $sub --frobnicate ${lead[$sub]}
  expect_error "$sub: unknown --opt=value" "$sub: unknown option '--frobnicate'" "$bin" $sub --frobnicate=1
done
expect_error "render: unknown short option" "unknown option '-x'" "$bin" render $d -x

# --- missing values; an option is not taken as a value
expect_error "render --size last" "render: --size needs a value (WxH)" "$bin" render $d -o "$tmp/x.png" --size
expect_error "render --raw -o" "render: --raw needs a value" "$bin" render $d --raw -o "$tmp/x.png"
expect_error "serve --port last" "serve: --port needs a value (PORT)" "$bin" serve --port
expect_error "serve --port --data" "serve: --port needs a value" "$bin" serve --port --data "$tmp"

# --- ranges: the option and the range in the message, both spellings
expect_error "render --threads 2000" "--threads: 2000 is out of range [0, 1024]" "$bin" render $d -o "$tmp/x.png" --threads 2000
expect_error "render --threads=x" "--threads: 'x' is not an integer (range [0, 1024])" "$bin" render $d -o "$tmp/x.png" --threads=x
expect_error "render --size=0x5" "--size '0x5': expected WxH, each 1..16384" "$bin" render $d -o "$tmp/x.png" --size=0x5
expect_error "render --size 99999x5" "--size '99999x5': expected WxH, each 1..16384" "$bin" render $d -o "$tmp/x.png" --size 99999x5
expect_error "render --ray-step -1" "--ray-step: -1 is out of range [0, 1e+30]" "$bin" render $d -o "$tmp/x.png" --ray-step -1
expect_error "render --mpi-composite" "--mpi-composite: unknown value 'ring' (valid: auto, direct, swap)" \
  "$bin" render $d -o "$tmp/x.png" --mpi-composite ring
expect_error "render --timings=csv" "--timings: unknown value 'csv' (valid: table, json)" "$bin" render $d -o "$tmp/x.png" --timings=csv
expect_error "render --generic=maybe" "--generic: 'maybe' is not a bool" "$bin" render $d -o "$tmp/x.png" --generic=maybe
expect_error "render --engine=gpu" "--engine: unknown engine 'gpu'" "$bin" render $d -o "$tmp/x.png" --engine=gpu
expect_error "serve --port=70000" "--port: 70000 is out of range [0, 65535]" "$bin" serve --port=70000
expect_error "serve --workers 0" "--workers: 0 is out of range [1, 64]" "$bin" serve --workers 0
expect_error "serve --max-message lots" "--max-message: size 'lots'" "$bin" serve --max-message lots
expect_error "info --volume=-1" "--volume: -1 is out of range [0, 2147483647]" "$bin" info $d --volume=-1
expect_error "info --max-memory 0" "--max-memory '0': expected a size >= 1" "$bin" info $d --max-memory 0

# --- the help is the tables: each subcommand's help lists its options, in
# the generated layout (two spaces, the option, help from column 25)
for sub in render info slice demo handlers serve client; do
  "$bin" $sub --help >"$tmp/help-$sub.txt" 2>&1 && grep -q "^usage: shearcast $sub" "$tmp/help-$sub.txt" &&
    pass "$sub --help" || fail "$sub --help"
done
grep -qx '  --size WxH            image size (default 512x512)' "$tmp/help-render.txt" &&
  grep -qx '  -o, --output FILE     the image to write (required), in the format its' "$tmp/help-render.txt" &&
  grep -qx '  --port PORT           TCP port (default 8080; 0 picks a free one)' "$tmp/help-serve.txt" &&
  pass "help layout" || fail "help layout"
# every --option that the docs name is one some subcommand's help lists
missing=""
# (lines running cmake, pkg-config or cc name those programs' options)
for opt in $(grep -hvE '(cmake|pkg-config|cc) -' "$src/docs/protocol.md" "$src/README.md" |
             grep -o -- '--[a-z][a-z0-9-]*' | sort -u); do
  case "$opt" in --help|--version) continue ;; esac
  grep -q -- "$opt\b" "$tmp"/help-*.txt || missing="$missing $opt"
done
[ -z "$missing" ] && pass "docs/protocol.md and README.md name only options the help lists" ||
  fail "options in the docs that no --help lists:$missing"
# the engine options are the engine classes' parameter tables: each
# engine's every parameter is an option of render's help (ray_step as
# --ray-step) that names the engine
eng_missing=$("$bin" handlers --json | python3 -c '
import json, sys
help = open(sys.argv[1]).read().split("\n")
for e in json.load(sys.stdin)["engines"]:
    for p in e["params"]:
        opt = "--" + p["name"].replace("_", "-")
        lines = [i for i, l in enumerate(help) if l.strip().startswith(opt + " ") or l.strip() == opt]
        if not lines or not any(e["name"] in l for l in help[lines[0]:lines[0] + 3]):
            print(e["name"], opt)
' "$tmp/help-render.txt")
[ -z "$eng_missing" ] && pass "render --help lists every engine parameter with its engines" ||
  fail "engine parameters missing from render --help: $eng_missing"

if [ $fails -ne 0 ]; then echo "cli_options: $fails failed"; exit 1; fi
echo "cli_options: all passed"
