#!/usr/bin/env bash
# The threads engine's fast path on every rank of both MPI engines
# (src/engine/fast_rows.c, sc_fast_frame_view): empty-space skipping from
# the min/max of each rank's own copy, pre-integrated and lit ea, early
# termination, crop and clip.  A ball in an empty 64x56x48 uint8 volume
# (written here, read by offset), 1-4 ranks, views on two axes and an
# oblique one:
# - every rank that holds a part skips samples (its "skipped" in
#   render --timings json, > 0: each tile and brick has empty space), and
#   the image is the threads engine's: mpi-columns byte for byte (cmp);
#   mpi-bricks mip byte for byte, ea within the termination bound below
#   (3 levels at the default ea.termination 0.99);
# - the same lit and with --crop and --clip (skipping on, a total > 0);
# - mpi-bricks' early termination is local to a brick, and its bound: with
#   ea.termination T a brick's rays stop where the brick's own opacity
#   reaches T, and the bricks behind are skipped once the front's reaches T;
#   what is composited past the point where the threads engine's ray stopped
#   carries at most 1 − T of the light (docs/distributed.md), so the images
#   differ by at most 255·(1 − T) + 1 levels (3 at T = 0.99, the smallest
#   allowed); with T = 1 (off) by at most one level (the `over` of the
#   bricks' partial images rounds differently from one running sum).
# Skips (77) without MPI or ImageMagick, unless $CI is set.
#   tests/cli_mpi_fast.sh path/to/shearcast
set -u
SC=${1:?usage: cli_mpi_fast.sh path/to/shearcast}
mkdir -p "${SC_TEST_TMP:-/tmp}"
TMP=$(mktemp -d "${SC_TEST_TMP:-/tmp}/run.XXXXXX") || exit 1
trap 'rm -rf "$TMP"' EXIT
cd "$TMP" || exit 1
ENGINE=mpi-columns
. "$(dirname "${BASH_SOURCE[0]}")/mpi_setup.bash"
command -v compare >/dev/null 2>&1 || skip "ImageMagick compare missing (apt-get install imagemagick)"
command -v convert >/dev/null 2>&1 || skip "ImageMagick convert missing (apt-get install imagemagick)"

python3 - <<'PY' || { echo "FAIL: cannot write the ball volume"; exit 1; }
import math
n = (64, 56, 48)
d = bytearray(n[0] * n[1] * n[2])
for k in range(n[2]):
    for j in range(n[1]):
        for i in range(n[0]):
            r = math.sqrt((i - 34) ** 2 + (j - 27) ** 2 + (k - 22) ** 2)
            if r < 14:
                d[i + n[0] * (j + n[1] * k)] = int(60 + 190 * (1 - r / 14) * (0.6 + 0.4 * math.sin(i * 0.7)))
open("ball.raw", "wb").write(d)
PY
BALL=(ball.raw --raw 64x56x48:uint8 --size 97x83 --tf ramp:0.1,0.9,0.6)

# skips WHAT: every rank that took samples also skipped some (what: "each"),
# or the ranks together did ("total"), from render --timings json on stdin
skips() {
  python3 -c '
import json, sys
d = json.load(sys.stdin)
r = [x for x in d["ranks"] if x["worker"] and x["samples"] > 0]
ok = all(x["skipped"] > 0 for x in r) if sys.argv[1] == "each" else d["skipped"] > 0
ok = ok and d["skipped"] == sum(x["skipped"] for x in d["ranks"])
print(" ".join("rank %d: %d taken, %d skipped" % (x["rank"], x["samples"], x["skipped"]) for x in d["ranks"]))
sys.exit(0 if ok and r else 1)' "$1"
}
maxdiff() { convert "$1" "$2" -compose difference -composite -format '%[fx:round(maxima*255)]' info:; }

# check NAME ENGINE RANKS WHAT -- render arguments: the image against the
# threads engine's, and the skipped samples (WHAT as for skips)
check() {
  local name=$1 e=$2 n=$3 what=$4; shift 5
  "$SC" render "$@" -o ref.png --engine threads 2>err.txt || { bad "$name: threads: $(cat err.txt)"; return; }
  if ! $MPIRUN -n "$n" "$SC" render "$@" -o mpi.png --engine "$e" --timings json >out.txt 2>err.txt; then
    bad "$name $e -n $n: $(head -3 err.txt)"; return
  fi
  skips "$what" <out.txt >skips.txt || { bad "$name $e -n $n: no samples skipped: $(cat skips.txt)"; return; }
  if [ "$e" = mpi-columns ] || [ "$(sed -n 's/.*--mode \([a-z]*\).*/\1/p' <<<"$*")" = mip ]; then
    cmp -s ref.png mpi.png || { bad "$name $e -n $n: image differs from threads"; return; }
  else
    local d; d=$(maxdiff ref.png mpi.png)
    [ "$d" -le 3 ] || { bad "$name $e -n $n: $d levels from threads, more than 3"; return; }
  fi
  pass=$((pass + 1))
}

# (about 60 mpiruns: a minute on 2 idle cores)
for e in mpi-columns mpi-bricks; do
  for n in 1 2 3 4; do
    for view in 89,0,0 30,20,40; do
      check "ball $view mip" $e $n each -- "${BALL[@]}" --view $view --mode mip
      check "ball $view ea" $e $n each -- "${BALL[@]}" --view $view --mode ea
    done
    check "ball lit crop clip" $e $n total -- "${BALL[@]}" --view 30,20,40 --mode ea --shade phong \
      --crop 5,60,3,50,2,40 --clip 1,0,0,40
  done
  check "ball 0,0,0 mip" $e 2 each -- "${BALL[@]}" --view 0,0,0 --mode mip
  check "ball lit" $e 3 each -- "${BALL[@]}" --view 30,20,40 --mode ea --shade phong
  check "ball mip crop" $e 4 total -- "${BALL[@]}" --view 89,0,0 --mode mip --crop 5,60,3,50,2,40
done
# hybrid: two threads per rank go through the same row loop (bands)
check "ball ea threads 2" mpi-columns 2 each -- "${BALL[@]}" --view 30,20,40 --mode ea --threads 2
check "ball ea threads 2" mpi-bricks 3 each -- "${BALL[@]}" --view 30,20,40 --mode ea --threads 2

# mpi-bricks' termination bound, on the brain-like odd raw file and the ball
term_check() {
  local name=$1 n=$2 t=$3 limit=$4; shift 4
  "$SC" render "$@" --set ea.termination=$t -o ref.png --engine threads 2>err.txt ||
    { bad "$name: threads: $(cat err.txt)"; return; }
  $MPIRUN -n "$n" "$SC" render "$@" --set ea.termination=$t -o mpi.png --engine mpi-bricks \
    >out.txt 2>err.txt || { bad "$name -n $n: $(head -3 err.txt)"; return; }
  local d; d=$(maxdiff ref.png mpi.png)
  if [ "$d" -le "$limit" ]; then pass=$((pass + 1))
  else bad "$name -n $n termination $t: $d levels from threads, more than $limit"; fi
}
for n in 2 8; do
  term_check "ball ea" $n 0.99 3 "${BALL[@]}" --view 30,20,40 --mode ea --tf ramp:0.05,0.3,0.9
  term_check "raw ea" $n 0.99 3 v.raw "${RAW[@]}" --size 97x83 --view 30,20,40 --mode ea
  term_check "raw ea" $n 1 1 v.raw "${RAW[@]}" --size 97x83 --view 30,20,40 --mode ea
done
term_check "ball ea" 4 0.99 3 "${BALL[@]}" --view 89,0,0 --mode ea --tf ramp:0.05,0.3,0.9
term_check "ball ea" 4 1 1 "${BALL[@]}" --view 89,0,0 --mode ea --tf ramp:0.05,0.3,0.9
echo "ok: $pass checks of the fast path on every rank"
exit $fail
