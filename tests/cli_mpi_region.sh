#!/usr/bin/env bash
# Crop and clip under both MPI engines at 1-4 ranks (mpirun
# --oversubscribe), on the odd raw volume of mpi_setup.bash (29x23x17
# uint16, every rank reads its own part by offset):
# - --crop is within 22 dB PSNR (ImageMagick compare; measured 23.3 at
#   the worst) of the serial image of the same volume zeroed
#   outside the crop (a file written here), and equals the serial
#   engine's own cut byte for byte (nearest resampling);
# - --crop and --clip together (bilinear) equal the serial engine's image
#   of the same region: cmp for mpi-columns (mip, xray, ea) and mpi-bricks
#   (mip; its xray and ea composite partial images in another order, see
#   cli_mpi_bricks.sh);
# - a crop past the volume: exit 2, one line naming the index and the dims.
# Skips (77) without MPI, unless $CI is set.
#   tests/cli_mpi_region.sh path/to/shearcast
set -u
SC=${1:?usage: cli_mpi_region.sh path/to/shearcast}
TMP=${SC_TEST_TMP:-$(mktemp -d)}/mpi_region
mkdir -p "$TMP"
cd "$TMP" || exit 1
ENGINE=mpi-columns
. "$(dirname "${BASH_SOURCE[0]}")/mpi_setup.bash"

CROP=4,22,3,18,2,13
python3 - "$CROP" <<'PY' || { echo "FAIL: cannot write the zeroed volume"; exit 1; }
import struct, sys
c = [int(x) for x in sys.argv[1].split(",")]
nx, ny, nz = 29, 23, 17
d = bytearray(open("v.raw", "rb").read())
for k in range(nz):
    for j in range(ny):
        for i in range(nx):
            if not (c[0] <= i <= c[1] and c[2] <= j <= c[3] and c[4] <= k <= c[5]):
                o = 7 + 2 * (i + nx * (j + ny * k))
                d[o:o + 2] = b"\0\0"
open("vz.raw", "wb").write(d)
PY
COMMON=(--raw 29x23x17:uint16:be --raw-offset 7 --size 97x83 --window 0,4000)

command -v compare >/dev/null 2>&1 || skip "ImageMagick compare missing (apt-get install imagemagick)"
# psnr_at_least NAME A.png B.png: PSNR >= 22 dB (measured 23.3 at the worst: this
# small volume is 3 pixels a voxel, so the boundary band is a large part)
psnr_at_least() {
  local p; p=$(compare -metric PSNR "$2" "$3" null: 2>&1 >/dev/null)
  if awk -v p="$p" 'BEGIN { exit !(p == "inf" || p + 0 >= 22) }'; then pass=$((pass + 1))
  else bad "$1: PSNR $p dB, expected >= 22"; fi
}
# same NAME A.png B.png: byte for byte
same() { if cmp -s "$2" "$3"; then pass=$((pass + 1)); else bad "$1: images differ"; fi; }
# run NAME OUT RANKS ENGINE ARGS...: one render (RANKS 0: no mpirun)
run() {
  local name=$1 out=$2 n=$3 e=$4; shift 4
  if [ "$n" = 0 ]; then "$SC" render "$@" -o "$out" --engine "$e" 2>err.txt
  else $MPIRUN -n "$n" "$SC" render "$@" -o "$out" --engine "$e" >out.txt 2>err.txt; fi ||
    { bad "$name: $(head -3 err.txt)"; return 1; }
}

for view in 0,0,0 89,0,0 30,20,40; do
  for mode in mip xray ea; do
    run "zeroed $view $mode" zref.png 0 serial vz.raw "${COMMON[@]}" --view $view --mode $mode \
      || continue
    run "crop $view $mode" nref.png 0 serial v.raw "${COMMON[@]}" --view $view --mode $mode \
      --resample nearest --crop $CROP || continue
    run "clip $view $mode" cref.png 0 serial v.raw "${COMMON[@]}" --view $view --mode $mode \
      --crop $CROP --clip 0.5,1,0,22 --clip 0,-0.3,1,-3 || continue
    for n in 1 2 3 4; do
      for e in mpi-columns mpi-bricks; do
        [ $e = mpi-bricks ] && [ $mode != mip ] && continue
        run "$e -n $n crop $view $mode" mpi.png $n $e v.raw "${COMMON[@]}" --view $view \
          --mode $mode --crop $CROP && psnr_at_least "$e -n $n crop $view $mode vs serial zeroed" zref.png mpi.png
        run "$e -n $n crop nearest $view $mode" mpi.png $n $e v.raw "${COMMON[@]}" --view $view \
          --mode $mode --resample nearest --crop $CROP &&
          same "$e -n $n crop nearest $view $mode vs serial" nref.png mpi.png
        run "$e -n $n clip $view $mode" mpi.png $n $e v.raw "${COMMON[@]}" --view $view \
          --mode $mode --crop $CROP --clip 0.5,1,0,22 --clip 0,-0.3,1,-3 &&
          same "$e -n $n crop+clip $view $mode vs serial" cref.png mpi.png
      done
    done
  done
done
# the crop changes the picture (so the comparisons above can fail)
run "uncut" u.png 0 serial v.raw "${COMMON[@]}" --resample nearest --mode mip &&
  run "cut" c.png 0 serial v.raw "${COMMON[@]}" --resample nearest --mode mip --crop $CROP &&
  { cmp -s u.png c.png && bad "the crop changed nothing"; }
for e in mpi-columns mpi-bricks; do
  expect_job_error "$e crop past the volume" 2 "region.crop: J1 = 23 is past the last index j = 22 (dims 29x23x17)" \
    x.png $MPIRUN -n 2 "$SC" render v.raw "${COMMON[@]}" --engine $e --crop 0,28,0,23,0,16 -o x.png
done
echo "cli_mpi_region: $pass comparisons"
[ $fail = 0 ] || exit 1
