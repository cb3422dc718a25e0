#!/usr/bin/env bash
# The MPI bricks engine (sort-last) against the threads engine (every rank
# runs its fast path over its brick: pre-integrated ea, empty-space
# skipping from the brick's own bricks, early termination): mpirun
# --oversubscribe with 1, 2, 3, 4, 6 and 8 ranks (brick grids 1x1x1 ...
# 2x2x2), an odd image (97x83), an odd phantom (marschner-lobb:37: rank 0
# reads and sends the bricks) and an odd big-endian raw file the test writes
# (29x23x17 uint16 after a 7-byte header: every rank reads its own brick by
# offset), the three principal axes and an oblique view (0,0,0; 89,0,0;
# 20,70,0; 30,20,40), modes mip, xray, ea and minip.
# Tolerance: mip and minip must be byte-identical (cmp: max and min are
# exact in any order); xray and ea must have 0 pixels differing by more
# than 0.5% (ImageMagick compare -metric AE -fuzz 0.5%, about one 8-bit
# level): the partial sums and the `over` of partial images round in a
# different order than the serial engine's one running sum.  Then the
# failure path: a truncated raw file makes rank 0 print one line naming a
# rank and the cause, and the job exits 2, within a time limit.
# Skips (77) when mpirun or ImageMagick's compare is missing or shearcast
# was built without MPI, unless $CI is set (then that is a failure).
#   tests/cli_mpi_bricks.sh path/to/shearcast
set -u
SC=${1:?usage: cli_mpi_bricks.sh path/to/shearcast}
# a fresh folder per run: two runs of the same build (two sessions running
# ctest at once) must not share b.png and the references
mkdir -p "${SC_TEST_TMP:-/tmp}"
TMP=$(mktemp -d "${SC_TEST_TMP:-/tmp}/run.XXXXXX") || exit 1
trap 'rm -rf "$TMP"' EXIT
cd "$TMP" || exit 1

ENGINE=mpi-bricks
. "$(dirname "${BASH_SOURCE[0]}")/mpi_setup.bash"
command -v compare >/dev/null 2>&1 || skip "ImageMagick compare missing (apt-get install imagemagick)"
SIZE=(--size 97x83)

# one comparison: NAME RANKS VIEW MODE -- input arguments
check() {
  local name=$1 n=$2 view=$3 mode=$4; shift 5
  local ref="ref-${name%% *}-$view-$mode.png"
  if [ ! -e "$ref" ]; then
    "$SC" render "$@" "${SIZE[@]}" --view "$view" --mode "$mode" -o "$ref" --engine threads \
      2>err.txt || { bad "$name: threads: $(cat err.txt)"; rm -f "$ref"; return; }
  fi
  if ! $MPIRUN -n "$n" "$SC" render "$@" "${SIZE[@]}" --view "$view" --mode "$mode" \
       -o b.png --engine mpi-bricks >out.txt 2>err.txt; then
    bad "$name $view $mode -n $n: $(head -3 err.txt)"; return
  fi
  case $mode in
    mip|minip)
      cmp -s "$ref" b.png || { bad "$name $view $mode -n $n: not byte-identical to threads"; return; } ;;
    *)
      local ae
      ae=$(compare -metric AE -fuzz 0.5% "$ref" b.png null: 2>&1)
      [ "$ae" = 0 ] || { bad "$name $view $mode -n $n: $ae pixels differ by more than 0.5%"; return; } ;;
  esac
  pass=$((pass + 1))
}

ML=(demo:marschner-lobb:37)
VIEWS=(0,0,0 89,0,0 20,70,0 30,20,40)
ALL="mip xray ea minip"
# what runs where (about 70 mpiruns, under a minute on 2 cores): every
# mode and view on the 3-D grid (8 ranks: 2x2x2); on the odd grids (3, 6)
# mip and ea on every view, xray and minip on two; on 1, 2 and 4 ranks
# every mode on the oblique view and mip, ea on the y axis.
modes_for() {
  local n=$1 view=$2
  case $n in
    8) echo $ALL ;;
    3|6) case $view in 89,0,0|30,20,40) echo $ALL ;; *) echo mip ea ;; esac ;;
    *) case $view in 30,20,40) echo $ALL ;; 20,70,0) [ $n != 1 ] && echo mip ea ;; esac ;;
  esac
}
for n in 1 2 3 4 6 8; do
  for view in "${VIEWS[@]}"; do
    for mode in $(modes_for $n $view); do
      check "ml37" $n $view $mode -- "${ML[@]}"
    done
  done
done
# lit ea (the lit kernel on every rank's brick, with its own gradients)
for n in 3 8; do
  for view in 89,0,0 30,20,40; do
    check "ml37-lit" $n $view ea -- "${ML[@]}" --shade phong
  done
done
# the raw file, read per brick by offset: ea everywhere on 3 and 6 ranks,
# every mode on 8 on the two sheared views
for n in 3 6 8; do
  for view in "${VIEWS[@]}"; do
    modes=ea
    [ $n = 8 ] && case $view in 20,70,0|30,20,40) modes=$ALL ;; *) modes="mip ea" ;; esac
    for mode in $modes; do
      check "raw" $n $view $mode -- v.raw "${RAW[@]}"
    done
  done
done
# uncompressed NIfTI, read per brick by offset after rank 0 parses the header
for n in 1 2 3 4; do
  for view in 0,0,0 89,0,0 20,70,0; do
    check "nii" $n $view ea -- v.nii
  done
  check "nii-vol1" $n 30,20,40 mip -- v.nii --volume 1
  # patient space through the general factorization (v_obl.nii, mpi_setup.bash)
  for view in anterior superior 30,20,10; do
    check "nii-oblique" $n $view ea -- v_obl.nii
  done
  check "nii-oblique" $n left mip -- v_obl.nii
done
# Hybrid ranks x threads: a rank's rows in bands over --threads threads
# (the threads engine's row loop), each pixel's samples in the same order:
# byte-identical to the same ranks with one thread (cmp), and within the
# tolerance above of threads.
hybrid() {
  local n=$1 t=$2 view=$3 mode=$4; shift 4
  rm -f b.png
  check "hybrid-$2" $n $view $mode "$@" --threads $t
  [ -e b.png ] || return
  $MPIRUN -n $n "$SC" render "${@:2}" "${SIZE[@]}" --view $view --mode $mode -o h1.png \
    --engine mpi-bricks >out.txt 2>err.txt || { bad "hybrid -n $n: one thread: $(head -3 err.txt)"; return; }
  cmp -s h1.png b.png || bad "hybrid -n $n --threads $t $view $mode $*: differs from one thread per rank"
}
for n in 2 3; do
  for view in 0,0,0 89,0,0 20,70,0; do
    hybrid $n 2 $view mip -- "${ML[@]}"
    hybrid $n 2 $view ea -- "${ML[@]}"
  done
  hybrid $n 2 30,20,40 ea -- v.raw "${RAW[@]}" --set ea.termination=0.99
done
hybrid 2 3 30,20,40 xray -- "${ML[@]}" --generic
# Binary swap against direct-send (--mpi-composite forces either; the
# default picks by bytes): the bricks in depth order, the extra ranks of 3
# folded into their neighbours first.  mip and minip byte-identical; ea and
# xray within the tolerance above (in practice byte-identical too).
swap_vs_direct() {
  local n=$1 view=$2 mode=$3; shift 3
  local args=("$@" "${SIZE[@]}" --view "$view" --mode "$mode" --engine mpi-bricks)
  if ! $MPIRUN -n "$n" "$SC" render "${args[@]}" -o d.png --mpi-composite direct >out.txt 2>err.txt ||
     ! $MPIRUN -n "$n" "$SC" render "${args[@]}" -o s.png --mpi-composite swap >out.txt 2>err.txt; then
    bad "swap $view $mode -n $n: $(head -3 err.txt)"; return
  fi
  case $mode in
    mip|minip) cmp -s d.png s.png || { bad "swap $view $mode -n $n: not byte-identical to direct-send"; return; } ;;
    *) local ae
       ae=$(compare -metric AE -fuzz 0.5% d.png s.png null: 2>&1)
       [ "$ae" = 0 ] || { bad "swap $view $mode -n $n: $ae pixels differ from direct-send by more than 0.5%"; return; } ;;
  esac
  pass=$((pass + 1))
}
for n in 2 3 4; do
  swap_vs_direct $n 30,20,40 mip "${ML[@]}"
  swap_vs_direct $n 30,20,40 ea "${ML[@]}"
done
for mode in $ALL; do swap_vs_direct 8 20,70,0 $mode "${ML[@]}"; done
swap_vs_direct 3 89,0,0 ea v.raw "${RAW[@]}" --set ea.termination=0.99
nii_memory_check
gz_limit_check
echo "ok: $pass images match the threads engine's"

# Failure: a truncated raw file.  On 8 ranks (2x2x2 bricks) the file ends
# inside the far half of k: only the ranks of those bricks (4..7) fail to
# read; rank 0 prints one line naming the first of them, every rank exits 2.
head -c 15000 v.raw > t.raw
expect_job_error "truncated raw" 2 "^shearcast: rank 4: t.raw: file ended at byte 15000.*this rank's brick.*truncated" \
  t.png $MPIRUN -n 8 "$SC" render t.raw "${RAW[@]}" "${SIZE[@]}" --engine mpi-bricks -o t.png

[ $fail = 0 ] && echo "cli_mpi_bricks: all passed"
exit $fail
