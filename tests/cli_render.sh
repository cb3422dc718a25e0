#!/usr/bin/env bash
# shearcast render / handlers / demo through the CLI: images are written with
# the asked size, every option is honoured or refused with exit status 2 and
# a one-line message naming the option, the handler, the parameter, the range.
set -u
bin=$1
tmp=${SC_TEST_TMP:-/tmp/sc_cli_render}
mkdir -p "$tmp"
src=${SC_SOURCE_DIR:-$(dirname "$0")/..}
. "$(dirname "${BASH_SOURCE[0]}")/cli_checks.bash"

# png_size FILE -> "W H" from the IHDR chunk
png_size() { od -An -tu1 -j16 -N8 "$1" | awk '{print $1*16777216+$2*65536+$3*256+$4, $5*16777216+$6*65536+$7*256+$8}'; }

for mode in mip xray ea minip average; do
  out="$tmp/demo_$mode.png"
  if "$bin" render demo:shepp-logan:40 -o "$out" --size 97x61 --mode "$mode" --view 30,20,10 >/dev/null 2>&1 \
     && [ "$(png_size "$out")" = "97 61" ]; then pass "render $mode 97x61"; else fail "render $mode"; fi
done
if "$bin" render demo:marschner-lobb:24 -o "$tmp/raycast.png" --engine raycast --size 40x40 --mode ea \
     --tf ramp:0.2,0.8,0.5 --shade phong >/dev/null 2>&1 && [ "$(png_size "$tmp/raycast.png")" = "40 40" ]; then
  pass "raycast engine"; else fail "raycast engine"; fi
if "$bin" render demo:shepp-logan:32 -o "$tmp/lut.png" --mode ea --tf hot --resample nearest --warp nearest \
     --set lut.max_opacity=0.5 --window 10,200 --size 32x32 >/dev/null 2>&1; then pass "lut preset, nearest"; else fail "lut preset"; fi

# --timings prints the table with every stage and the overhead; json is one object
t=$("$bin" render demo:shepp-logan:32 -o "$tmp/t.png" --size 64x64 --timings --repeat 3 2>&1)
for w in resample/bilinear classify/window integrate/mip warp/bilinear "framework overhead" "median of 3"; do
  case "$t" in *"$w"*) pass "timings has '$w'" ;; *) fail "timings lacks '$w': $t" ;; esac
done
j=$("$bin" render demo:shepp-logan:32 -o "$tmp/t.png" --size 64x64 --timings json --repeat 2 2>&1)
if printf '%s' "$j" | python3 -c 'import json,sys; d=json.load(sys.stdin); assert d["frames"]==2 and d["frame_ms"]["min"]<=d["frame_ms"]["median"]<=d["frame_ms"]["max"] and "integrate.mip" in d["handlers"]'; then
  pass "timings json"; else fail "timings json: $j"; fi

# handlers: JSON parses and lists every stage; the markdown is docs/handlers.md
if "$bin" handlers --json | python3 -c 'import json,sys; d=json.load(sys.stdin); s=[x["name"] for x in d["stages"]]; assert s==["resample","classify","shade","integrate","warp"], s'; then
  pass "handlers --json"; else fail "handlers --json"; fi
if diff -u "$src/docs/handlers.md" <("$bin" handlers --markdown) >/dev/null; then pass "docs/handlers.md is current"
else fail "docs/handlers.md differs from 'shearcast handlers --markdown' (regenerate it)"; fi
"$bin" render --help | grep -q "raycast" && pass "render --help lists engines" || fail "render --help lacks engines"

# bad options: exit 2, one line, naming what is wrong
d=demo:shepp-logan:16
expect_error "no output" "-o OUT.png" "$bin" render $d
expect_error "no input" "no input" "$bin" render -o "$tmp/x.png"
expect_error "bad size" "--size '0x5'" "$bin" render $d -o "$tmp/x.png" --size 0x5
expect_error "bad size text" "--size 'big'" "$bin" render $d -o "$tmp/x.png" --size big
expect_error "bad zoom" "--zoom '-1'" "$bin" render $d -o "$tmp/x.png" --zoom -1
expect_error "bad view" "--view" "$bin" render $d -o "$tmp/x.png" --view 1,2,3,4
expect_error "nan view" "--view" "$bin" render $d -o "$tmp/x.png" --view nan
expect_error "bad mode" "valid: mip, xray, ea, minip, average" "$bin" render $d -o "$tmp/x.png" --mode foo
expect_error "bad resample" "valid: bilinear, nearest" "$bin" render $d -o "$tmp/x.png" --resample cubic
expect_error "bad engine" "valid: serial, raycast" "$bin" render $d -o "$tmp/x.png" --engine gpu
expect_error "bad window" "--window" "$bin" render $d -o "$tmp/x.png" --window 1
expect_error "bad pan" "--pan" "$bin" render $d -o "$tmp/x.png" --pan 1
expect_error "huge pan" "pan" "$bin" render $d -o "$tmp/x.png" --pan 1e300,0
expect_error "bad tf ramp" "ramp:T0,T1,AMAX" "$bin" render $d -o "$tmp/x.png" --tf ramp:1,2
expect_error "bad tf preset" "lut.colormap" "$bin" render $d -o "$tmp/x.png" --mode ea --tf nosuchmap
expect_error "bad gain" "xray.gain: -1 is out of range [0, 1e+06]" "$bin" render $d -o "$tmp/x.png" --gain -1
expect_error "set range" "ea.termination: 0.5 is out of range [0.99, 1]" "$bin" render $d -o "$tmp/x.png" --set ea.termination=0.5
expect_error "set type" "is not a finite number" "$bin" render $d -o "$tmp/x.png" --set xray.gain=abc
expect_error "set bool" "is not a bool" "$bin" render $d -o "$tmp/x.png" --set phong.two_sided=maybe
expect_error "set unknown handler" "unknown handler 'foo' (valid: resample.bilinear" "$bin" render $d -o "$tmp/x.png" --set foo.x=1
expect_error "set unknown param" "ea has no parameter 'max_opacity' (valid: termination, sampling)" "$bin" render $d -o "$tmp/x.png" --set ea.max_opacity=0.9
expect_error "set no params" "has no parameters" "$bin" render $d -o "$tmp/x.png" --set mip.gain=1
expect_error "set no '='" "expected HANDLER.PARAM=VALUE" "$bin" render $d -o "$tmp/x.png" --set ea.termination
expect_error "set bad stage" "unknown stage 'paint'" "$bin" render $d -o "$tmp/x.png" --set paint.ea.termination=1
expect_error "unknown option" "unknown option '--frobnicate'" "$bin" render $d -o "$tmp/x.png" --frobnicate 1
expect_error "unwritable output" "$tmp/no/such/dir/x.png" "$bin" render $d -o "$tmp/no/such/dir/x.png"
expect_error "unknown command" "unknown command 'paint'" "$bin" paint
expect_error "bad repeat" "--repeat: 0 is out of range [1, 100000]" "$bin" render $d -o "$tmp/x.png" --repeat 0

# the demo writes one PNG per mode
if "$bin" demo demo:shepp-logan:24 --out "$tmp/demo" >/dev/null 2>&1 && [ "$(ls "$tmp/demo"/*.png | wc -l)" -ge 5 ]; then
  pass "demo writes the mode images"; else fail "demo"; fi

if [ $fails -ne 0 ]; then echo "cli_render: $fails failed"; exit 1; fi
echo "cli_render: all passed"
