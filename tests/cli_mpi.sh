#!/usr/bin/env bash
# The MPI columns engine against the threads engine, byte for byte (cmp
# of the PNGs: every rank runs the threads engine's fast path over its
# copy, with pre-integrated ea, empty-space skipping from its own bricks
# and early termination; mip, xray and the handlers path also equal the
# serial engine): mpirun --oversubscribe with 1, 2, 3, 4, 6 and 9 ranks, an odd
# image (97x83), an odd phantom (marschner-lobb:37: rank 0 reads and
# scatters) and an odd big-endian raw file the test writes (29x23x17
# uint16 after a 7-byte header: every rank reads its own columns by
# offset), the three principal axes (views 0,0,0; 89,0,0; 20,70,0), modes
# mip, xray, ea and ea with termination 0.99.  Tolerance: none — the
# fused ea kernel runs the same float operations on a rank's copy as on
# the whole volume, so the fused ea images are compared with cmp too, and
# the handler path (--generic) is compared as well.  Then the failure
# path: a truncated raw file makes rank 0 print one line naming the rank
# and the cause, and the job exits 2, within a time limit.
# Skips (77) when mpirun is missing or shearcast was built without MPI,
# unless $CI is set (then that is a failure).
#   tests/cli_mpi.sh path/to/shearcast
set -u
SC=${1:?usage: cli_mpi.sh path/to/shearcast}
TMP=${SC_TEST_TMP:-$(mktemp -d)}
mkdir -p "$TMP"
cd "$TMP" || exit 1

ENGINE=mpi-columns
. "$(dirname "${BASH_SOURCE[0]}")/mpi_setup.bash"

# one comparison: NAME RANKS -- render arguments
check() {
  local name=$1 n=$2; shift 3
  "$SC" render "$@" -o "ref.png" --engine threads 2>err.txt || { bad "$name: threads: $(cat err.txt)"; return; }
  if ! $MPIRUN -n "$n" "$SC" render "$@" -o "mpi.png" --engine mpi-columns >out.txt 2>err.txt; then
    bad "$name -n $n: $(head -3 err.txt)"; return
  fi
  if cmp -s ref.png mpi.png; then pass=$((pass + 1)); else bad "$name -n $n: image differs from threads"; fi
}

# lit ea runs the lit kernel on every rank's copy (its own gradients,
# src/engine/gradient.h): the threads engine's image, bit for bit
check_lit() {
  local name=$1 n=$2; shift 3
  "$SC" render "$@" -o "ref.png" 2>err.txt || { bad "$name: threads: $(cat err.txt)"; return; }
  if ! $MPIRUN -n "$n" "$SC" render "$@" -o "mpi.png" --engine mpi-columns >out.txt 2>err.txt; then
    bad "$name -n $n: $(head -3 err.txt)"; return
  fi
  if cmp -s ref.png mpi.png; then pass=$((pass + 1)); else bad "$name -n $n: lit image differs from threads"; fi
}

SIZE=(--size 97x83)
for n in 2 3; do
  for view in 0,0,0 89,0,0 20,70,0; do
    check_lit "ml37 $view ea phong" $n -- demo:marschner-lobb:37 "${SIZE[@]}" --view $view \
      --mode ea --shade phong
    check_lit "ml37 $view ea phong gradient opacity" $n -- demo:marschner-lobb:37 "${SIZE[@]}" \
      --view $view --mode ea --shade phong --set phong.gradient_lo=0.01 --set phong.gradient_hi=0.2
  done
done
for n in 1 2 3 4 6 9; do
  for view in 0,0,0 89,0,0 20,70,0; do
    check "ml37 $view mip" $n -- demo:marschner-lobb:37 "${SIZE[@]}" --view $view --mode mip
    check "ml37 $view xray" $n -- demo:marschner-lobb:37 "${SIZE[@]}" --view $view --mode xray
    check "ml37 $view ea" $n -- demo:marschner-lobb:37 "${SIZE[@]}" --view $view --mode ea
    check "ml37 $view ea term .99 generic" $n -- demo:marschner-lobb:37 "${SIZE[@]}" --view $view \
      --mode ea --set ea.termination=0.99 --generic
  done
done
for n in 2 3 6 9; do
  for view in 0,0,0 89,0,0 20,70,0; do
    check "raw $view mip" $n -- v.raw "${RAW[@]}" "${SIZE[@]}" --view $view --mode mip
    check "raw $view ea term .99" $n -- v.raw "${RAW[@]}" "${SIZE[@]}" --view $view --mode ea \
      --set ea.termination=0.99
  done
done
# Uncompressed NIfTI (mpi_setup.bash): rank 0 parses the header, every rank
# reads its own columns by offset, swapping and scaling as the serial reader.
for n in 1 2 3 4; do
  for view in 0,0,0 89,0,0 20,70,0; do
    check "nii $view ea" $n -- v.nii "${SIZE[@]}" --view $view --mode ea
  done
  check "nii volume 1 20,70,0 mip" $n -- v.nii --volume 1 "${SIZE[@]}" --view 20,70,0 --mode mip
done
# patient space (v_obl.nii: axes swapped, flipped, turned 30 degrees):
# named views and an angle view through the general factorization, the
# handlers for lit (the lit kernel refuses a sheared gradient metric)
for n in 1 2 3 4; do
  for view in anterior left superior 30,20,10; do
    check "nii oblique $view ea" $n -- v_obl.nii "${SIZE[@]}" --view $view --mode ea
  done
  check "nii oblique 30,20,10 mip" $n -- v_obl.nii "${SIZE[@]}" --view 30,20,10 --mode mip
  check_lit "nii oblique 30,20,10 ea phong" $n -- v_obl.nii "${SIZE[@]}" --view 30,20,10 \
    --mode ea --shade phong
done
nii_memory_check
gz_limit_check
# Hybrid ranks x threads: each rank's tile in bands of rows over --threads
# threads (thread 0 exchanges between pool barriers); the same bits.
for n in 2 3; do
  for view in 0,0,0 89,0,0 20,70,0; do
    check "hybrid ml37 $view mip threads 2" $n -- demo:marschner-lobb:37 "${SIZE[@]}" --view $view \
      --mode mip --threads 2
    check "hybrid ml37 $view ea threads 2" $n -- demo:marschner-lobb:37 "${SIZE[@]}" --view $view \
      --mode ea --threads 2
  done
  check "hybrid raw 20,70,0 ea term .99 threads 2" $n -- v.raw "${RAW[@]}" "${SIZE[@]}" \
    --view 20,70,0 --mode ea --set ea.termination=0.99 --threads 2
done
check "hybrid ml37 20,70,0 xray generic threads 3" 2 -- demo:marschner-lobb:37 "${SIZE[@]}" \
  --view 20,70,0 --mode xray --generic --threads 3
echo "ok: $pass images equal the threads engine's"

# Several views in one job (tests/mpi_views.c, built next to shearcast):
# every change of principal axis re-tiles the ranks' columns, by default
# with the MPI_Alltoallv transposition (--refetch: by reading or scattering
# them again); every frame must equal the threads engine's image, and the frames'
# report must say which way they were re-tiled (--sessions: rank 0 renders
# with two pipelines in turn, as serve does with two sessions).
MV=${SC_MPI_VIEWS:-$(dirname "$SC")/tests/mpi_views}
SEQ=(0,0,0 89,0,0 20,70,0 30,20,0 0,0,0 20,70,0 89,0,0)
#    axes z    x      y      z      z(kept) y      x
views_check() {   # NAME RANKS MODE [mpi_views options] -- INPUT [load options]
  local name=$1 n=$2 mode=$3 opts=() in=() i want; shift 3
  while [ "$1" != -- ]; do opts+=("$1"); shift; done; shift
  in=("$@")
  for i in "${!SEQ[@]}"; do
    [ -e "vref-$name-$mode-$i.png" ] || "$SC" render "${in[@]}" "${SIZE[@]}" --view "${SEQ[$i]}" \
      --mode $mode -o "vref-$name-$mode-$i.png" --engine threads 2>err.txt ||
      { bad "views $name: threads: $(cat err.txt)"; return; }
  done
  # INPUT first for mpi_views: its load options go before it
  local load=("${in[@]:1}")
  if ! $MPIRUN -n $n "$MV" "${opts[@]}" "${load[@]}" --mode $mode --size 97x83 "${in[0]}" vout \
       "${SEQ[@]}" >vlog.txt 2>err.txt; then
    bad "views $name -n $n ${opts[*]}: $(head -3 err.txt)"; return
  fi
  for i in "${!SEQ[@]}"; do
    cmp -s "vref-$name-$mode-$i.png" "vout-$i.png" ||
      { bad "views $name -n $n ${opts[*]}: frame $i (${SEQ[$i]}) differs from threads"; return; }
  done
  # frame 0 fetches, 4 keeps its columns, the others re-tile
  case " ${opts[*]} " in
    *" --sessions "*) pass=$((pass + 1)); return ;;   # rank 0's caches alternate
    *" --refetch "*) want="0 0 0 0 0 0 0" ;;
    *) want="0 1 1 1 0 1 1" ;;
  esac
  local got
  got=$(echo $(awk '{print $8}' vlog.txt))
  [ "$got" = "$want" ] || { bad "views $name -n $n ${opts[*]}: transposed flags $got, expected $want"; return; }
  pass=$((pass + 1))
}
if [ -x "$MV" ]; then
  for n in 1 2 4 9; do views_check ml37 $n ea -- demo:marschner-lobb:37; done
  for n in 3 4; do views_check raw $n mip -- v.raw "${RAW[@]}"; done
  views_check raw 4 mip --refetch -- v.raw "${RAW[@]}"
  views_check nii 4 ea -- v.nii
  views_check nii 6 ea --refetch -- v.nii
  views_check ml37 3 ea --threads 2 -- demo:marschner-lobb:37
  # rank 0 with two pipelines (two serve sessions), the others with one:
  # the ranks' cached columns differ, and the images must not
  views_check ml37 4 ea --sessions -- demo:marschner-lobb:37
  views_check raw 3 mip --sessions -- v.raw "${RAW[@]}"
else
  bad "views: $MV not built"
fi

# Failure: a truncated raw file.  With the principal axis x (view 89,0,0)
# the ranks split the file's k range, so only the ranks past the end fail;
# rank 0 prints one line naming the first of them, everyone exits 2.
head -c 15000 v.raw > t.raw
expect_job_error "truncated raw" 2 '^shearcast: rank [1-9]: t.raw: file ended at byte 15000.*truncated' t.png \
  $MPIRUN -n 4 "$SC" render t.raw "${RAW[@]}" "${SIZE[@]}" --view 89,0,0 --engine mpi-columns -o t.png
# A rank that cannot allocate: rank 1 under a 400 MB address-space limit
# (ulimit -v, the rank's own) cannot hold a 6000x6000 image; rank 0 names
# it and the cause, exit 1 (out of memory), no image, no hang.  (This hung
# before sc_render agreed on the output image's allocation.)  Skipped
# under ASan, whose shadow memory needs far more address space.
if ldd "$SC" 2>/dev/null | grep -q libasan; then
  echo "skip: allocation failure under ASan"
else
  expect_job_error "rank out of memory" 1 '^shearcast: rank 1: out of memory for a 6000x6000 image' oom.png \
    $MPIRUN -n 3 sh -c '[ "$OMPI_COMM_WORLD_RANK" = 1 ] && ulimit -v 400000; exec "$@"' sh \
    "$SC" render demo:marschner-lobb:37 --size 6000x6000 --engine mpi-columns -o oom.png
fi
# A rank that dies mid-frame (SIGKILL from the test): OpenMPI's mpirun
# ends the job and names the rank and the signal; it must do so within
# 10 s of the kill, not hang.
rm -f pid.*
$MPIRUN -n 3 sh -c 'echo $$ > pid.$OMPI_COMM_WORLD_RANK; exec "$@"' sh "$SC" render \
  demo:marschner-lobb:96 --size 1500x1500 --view 20,70,0 --repeat 500 --engine mpi-columns \
  -o killed.png >out.txt 2>err.txt &
job=$!
for _ in $(seq 100); do [ -s pid.2 ] && break; sleep 0.1; done
sleep 2
kill -9 "$(cat pid.2)" 2>/dev/null
t0=$(date +%s)
wait $job
rc=$?
dt=$(( $(date +%s) - t0 ))
if [ $rc -eq 0 ] || [ $rc -eq 124 ] || [ $dt -gt 10 ]; then
  bad "rank killed: exit $rc after ${dt}s"
elif ! grep -q 'rank 2 .*signal 9' err.txt; then
  bad "rank killed: no message naming rank 2 and the signal: $(head -5 err.txt)"
else
  echo "ok: rank killed: exit $rc after ${dt}s: $(grep 'rank 2' err.txt)"
fi

# a missing file: rank 0's message, once
expect_job_error "missing file" 2 '^shearcast: rank 0: missing.nii: cannot open' m.png \
  $MPIRUN -n 3 "$SC" render missing.nii "${SIZE[@]}" --engine mpi-columns -o m.png
# only rank 0 prints: --timings gives one table
$MPIRUN -n 3 "$SC" render demo:marschner-lobb:37 "${SIZE[@]}" --engine mpi-columns --timings \
  -o timed.png >out.txt 2>err.txt || bad "timings run failed: $(head -3 err.txt)"
[ "$(grep -c '^frame ' out.txt)" -eq 1 ] || bad "--timings printed $(grep -c '^frame ' out.txt) tables"

# bench --mpi in test mode: runs on 2 ranks and writes valid JSON with
# every rank's memory and samples, and the threads engine side by side
# (the ratio of the medians of alternating frames)
if $MPIRUN -n 2 "$SC" bench --mpi --tiny --engines mpi-columns --out bm >out.txt 2>err.txt; then
  python3 - bm/bench-mpi-2.json <<'EOF' || bad "bench --mpi: bad JSON: $(head -3 err.txt)"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["ranks"] == 2, d["ranks"]
cases = [c for c in d["cases"] if "ms" in c]
assert len(cases) == 6, len(cases)
assert {c["mode"] for c in cases} == {"mip", "ea", "ea-lit"}, [c["mode"] for c in cases]
for c in cases:
    assert len(c["per_rank"]) == 2 and all(r["peak_rss_kib"] > 0 for r in c["per_rank"])
    assert c["max_tile_bytes"] > 0 and c["comm_bytes"] > 0
    assert all(r["samples"] > 0 for r in c["per_rank"]), c["per_rank"]
    sb = c["side_by_side"]
    assert sb["threads_engine"] == "threads" and sb["threads"] == 2, sb
    assert sb["mpi_ms"]["median"] > 0 and sb["threads_ms"]["median"] > 0, sb
    r = sb["mpi_ms"]["median"] / sb["threads_ms"]["median"]   # printed rounded
    assert abs(sb["ratio"] - r) <= 1e-3 * r, sb
assert {c.get("how") for c in d["cases"] if c.get("what") == "retile"} == {"transpose", "refetch"}
EOF
  grep -q '^mpi-columns  diagonal' out.txt || bad "bench --mpi: no table: $(head -5 out.txt)"
else
  bad "bench --mpi --tiny: $(head -3 err.txt)"
fi

[ $fail = 0 ] && echo "cli_mpi: all passed"
exit $fail
