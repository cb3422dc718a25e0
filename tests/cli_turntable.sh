#!/usr/bin/env bash
# render --turntable N (issue 14): N views about the patient's superior
# axis into an animated WebP or numbered PNGs.  Frame k, decoded by
# libwebp's own decoder (tests/webp_frames), is byte for byte the PNG of
# `render --view V` with the view --print-views gives for it, and so is
# frames/%03d.png's file k; the animation has N frames at 1000/fps ms,
# loops, starts at --view (anterior without one), and the views turn by
# 360/N degrees (tests/test_turntable.c checks the rotation itself).  No
# progress bar unless stderr is a terminal.  Bad patterns, N = 0, an
# absurd N, and outputs that cannot hold a turntable are refused.
set -u
bin=$1
tmp=${SC_TEST_TMP:-/tmp/sc_cli_turntable}
rm -rf "$tmp"; mkdir -p "$tmp/frames"
. "$(dirname "${BASH_SOURCE[0]}")/cli_checks.bash"
frames=${SC_WEBP_FRAMES:-$(dirname "$bin")/tests/webp_frames}
[ -x "$frames" ] || { fail "no webp_frames at $frames"; exit 1; }
in=demo:shepp-logan:64
common=(--size 96x80 --mode ea --tf ramp:0.1,0.6,0.2)
N=8

# an animation from an oblique view, at 10 frames a second
"$bin" render $in "${common[@]}" --view 30,20,10 --turntable $N --fps 10 -o "$tmp/spin.webp" \
  --print-views >"$tmp/views.txt" 2>"$tmp/err.txt" || fail "turntable to spin.webp"
[ -s "$tmp/err.txt" ] && fail "stderr not a terminal, yet: $(head -c 200 "$tmp/err.txt")" \
  || pass "no progress bar on a stderr that is no terminal"
[ "$(wc -l <"$tmp/views.txt")" -eq $N ] && pass "--print-views: $N lines" \
  || fail "--print-views: $(wc -l <"$tmp/views.txt") lines"
[ "$(head -1 "$tmp/views.txt")" = "0 30.000000,20.000000,10.000000" ] \
  && pass "frame 0 is --view: $(head -1 "$tmp/views.txt")" || fail "frame 0: $(head -1 "$tmp/views.txt")"
"$frames" "$tmp/spin.webp" "$tmp/dec-%d.png" >"$tmp/dec.txt" || fail "webp_frames spin.webp"
[ "$(head -1 "$tmp/dec.txt")" = "frames $N loop 0 96x80" ] && pass "spin.webp: $(head -1 "$tmp/dec.txt")" \
  || fail "spin.webp: '$(head -1 "$tmp/dec.txt")', expected 'frames $N loop 0 96x80'"
want=$(for k in $(seq 0 $((N - 1))); do echo "$k $((100 * (k + 1))) 1"; done)
[ "$(tail -n +2 "$tmp/dec.txt")" = "$want" ] && pass "frames end every 100 ms (--fps 10), opaque" \
  || fail "frame times: $(tail -n +2 "$tmp/dec.txt" | tr '\n' ' ')"
same=0
while read -r k v; do
  "$bin" render $in "${common[@]}" --view="$v" -o "$tmp/view-$k.png" || fail "render --view $v"
  if cmp -s "$tmp/dec-$k.png" "$tmp/view-$k.png"; then same=$((same + 1))
  else fail "frame $k differs from render --view $v"; fi
done <"$tmp/views.txt"
[ $same -eq $N ] && pass "every frame of spin.webp = render --view (byte for byte, $N frames)"
# 360/N degrees apart: the frame N/2 turn (180) of a view seen from above
# (0,0,0) is the view from above turned upside down: 0,0,180
"$bin" render $in "${common[@]}" --view 0,0,0 --turntable 4 -o "$tmp/top.webp" --print-views \
  >"$tmp/top.txt" || fail "turntable from above"
[ "$(sed -n 3p "$tmp/top.txt")" = "2 0.000000,0.000000,180.000000" ] \
  && pass "from above, frame 2 of 4 is 0,0,180" || fail "from above, frame 2: $(sed -n 3p "$tmp/top.txt")"

# numbered PNGs: exactly N files, each the same bytes as the animation's
# frame; without --view the turntable starts at anterior
"$bin" render $in "${common[@]}" --view 30,20,10 --turntable $N -o "$tmp/frames/%03d.png" \
  || fail "turntable to frames/%03d.png"
names=$(cd "$tmp/frames" && ls | tr '\n' ' ')
[ "$names" = "000.png 001.png 002.png 003.png 004.png 005.png 006.png 007.png " ] \
  && pass "frames/%03d.png: $names" || fail "frames/: $names"
same=0
for k in $(seq 0 $((N - 1))); do
  cmp -s "$tmp/frames/$(printf %03d $k).png" "$tmp/dec-$k.png" && same=$((same + 1)) \
    || fail "frames/$(printf %03d $k).png differs from spin.webp's frame $k"
done
[ $same -eq $N ] && pass "frames/%03d.png = the animation's frames"
"$bin" render $in "${common[@]}" --turntable 2 -o "$tmp/ant-%d.png" --print-views >"$tmp/ant.txt" &&
  "$bin" render $in "${common[@]}" --view anterior -o "$tmp/anterior.png" || fail "turntable without --view"
[ "$(head -1 "$tmp/ant.txt")" = "0 180.000000,90.000000,0.000000 $tmp/ant-0.png" ] &&
  cmp -s "$tmp/ant-0.png" "$tmp/anterior.png" && pass "without --view, frame 0 is --view anterior" \
  || fail "without --view: $(head -1 "$tmp/ant.txt")"

# a progress bar on a terminal (script(1) gives stderr one)
if command -v script >/dev/null; then
  out=$(script -qec "'$bin' render $in --size 32x32 --turntable 3 -o '$tmp/tty.webp'" /dev/null | tr '\r' '\n')
  case "$out" in
    *"turntable ["*"] 3/3"*) pass "a progress bar on a terminal: $(printf '%s' "$out" | tail -1)" ;;
    *) fail "no progress bar on a terminal: '$out'" ;;
  esac
fi

# under MPI every rank renders every frame together and rank 0 writes: the
# same frames as one process (mip: the engines agree bit for bit)
if command -v mpirun >/dev/null; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
  export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"   # OpenMPI's own, as mpi_setup.bash
  m=(--size 64x56 --mode mip --view 20,10,0 --turntable 4)
  if out=$(timeout 120 mpirun --oversubscribe -n 2 "$bin" render $in "${m[@]}" --engine mpi-columns \
             -o "$tmp/mpi.webp" 2>&1); then
    "$bin" render $in "${m[@]}" -o "$tmp/one.webp" && "$frames" "$tmp/mpi.webp" "$tmp/mpi-%d.png" >/dev/null &&
      "$frames" "$tmp/one.webp" "$tmp/one-%d.png" >/dev/null || fail "decoding the MPI turntable"
    n=0
    for k in 0 1 2 3; do cmp -s "$tmp/mpi-$k.png" "$tmp/one-$k.png" && n=$((n + 1)); done
    [ $n -eq 4 ] && pass "mpirun -n 2 --engine mpi-columns --turntable 4 = one process's frames" \
      || fail "MPI turntable: $n of 4 frames equal"
  else
    case "$out" in
      *"not built"*) echo "skip: shearcast built without MPI" ;;
      *) fail "MPI turntable: $out" ;;
    esac
  fi
elif [ -n "${CI:-}" ]; then
  fail "mpirun missing under CI"
fi

# refused, exit 2, before any frame (no file left)
rm -rf "$tmp/bad"; mkdir "$tmp/bad"
b=$tmp/bad
expect_error "N = 0" "--turntable: 0 is out of range [1, 3600]" \
  "$bin" render $in --turntable 0 -o "$b/x.webp"
expect_error "absurd N" "--turntable: 1000000 is out of range [1, 3600]" \
  "$bin" render $in --turntable 1000000 -o "$b/x.webp"
expect_error "N not a number" "--turntable" "$bin" render $in --turntable many -o "$b/x.webp"
expect_error "%03x" "$b/%03x.png: a frame pattern takes one %d or %0Nd (N 1..9; %% for a %), not '%03x'" \
  "$bin" render $in --turntable 4 -o "$b/%03x.png"
expect_error "two numbers" "$b/%d-%d.png: more than one frame number" \
  "$bin" render $in --turntable 4 -o "$b/%d-%d.png"
expect_error "%s" "not '%s'" "$bin" render $in --turntable 4 -o "$b/%s.png"
expect_error "no number" "$b/100%%.png: a frame pattern needs a %d or %0Nd" \
  "$bin" render $in --turntable 4 -o "$b/100%%.png"
expect_error "one PNG" "render: --turntable 4: -o $b/x.png is one PNG image; give an animation (-o OUT.webp) or a frame pattern (-o frames/%03d.png)" \
  "$bin" render $in --turntable 4 -o "$b/x.png"
expect_error "unknown extension" "$b/x.gif: unknown image format '.gif' (supported: .png, .jpg, .jpeg, .webp)" \
  "$bin" render $in --turntable 4 -o "$b/x.gif"
expect_error "pattern without turntable" "render: $b/%03d.png is a frame pattern: give --turntable N" \
  "$bin" render $in -o "$b/%03d.png"
expect_error "--fps alone" "render: --fps is for --turntable N" "$bin" render $in --fps 5 -o "$b/x.png"
expect_error "--fps for PNGs" "render: --fps is for an animation (-o OUT.webp)" \
  "$bin" render $in --turntable 4 --fps 5 -o "$b/%d.png"
expect_error "--fps 0" "--fps: 0 is out of range" "$bin" render $in --turntable 4 --fps 0 -o "$b/x.webp"
expect_error "--repeat" "render: --repeat is for one frame, not --turntable" \
  "$bin" render $in --turntable 4 --repeat 3 -o "$b/x.webp"
left=$(ls "$b")
[ -z "$left" ] && pass "no file left by a refused turntable" || fail "left behind: $left"
# a folder that is not there: the message names the file
err=$("$bin" render $in --size 32x32 --turntable 2 -o "$b/none/%d.png" 2>&1); rc=$?
[ $rc -eq 2 ] && case "$err" in *"$b/none/0.png: cannot open for writing"*) true ;; *) false ;; esac \
  && pass "a missing folder: $err" || fail "a missing folder: exit $rc, '$err'"

[ $fails -eq 0 ] || { echo "$fails failed"; exit 1; }
echo "all passed"
