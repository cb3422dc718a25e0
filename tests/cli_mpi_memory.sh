#!/usr/bin/env bash
# Per-rank peak memory of both MPI engines against the formula of
# docs/distributed.md ("Memory per rank"): for a file read by offset, rank
# r's peak RSS is at most
#     P + C_r + B + 16·I·(1 + [r = 0]) + T
# where P is the process with a tiny volume (measured here: the same
# command on a 16^3 file), C_r the rank's voxel copy (its columns or brick
# plus the duplicated edges, about V/N; the engine reports it), B the
# read buffer SC_MPI_BUFFER_BYTES (1 MiB), I the intermediate image's
# pixels (16 bytes each in every rank's accumulator and rank 0's image; the
# test's views are axis-aligned, I = 256·256) and T a tolerance of 1 MiB
# for the allocator and MPI.  It must also be at least P + 0.9·C_r (the
# copy is really there), and C_r at most V/N·1.06 (the edges), V at N = 1.
# A 256^3 uint8 raw file (16 MiB) the test writes, 1, 2 and 4 ranks, the
# three principal axes (views 0,0,0 / 89,0,0 / 0,89,0), both engines; an
# uncompressed NIfTI and an attached raw NRRD file of the same voxels at 2
# ranks off the z axis; the gzip'd NIfTI at 2 ranks, where rank 0 holds
# the whole volume too (P + V + C_0 + B + ...; the others P + C_r + ...).
# Then --max-memory against what a rank really holds: on 2 ranks along x
# a rank's columns take 8519680 bytes plus a 33280-byte read buffer (130
# object rows a pread, scattered into the x-axis layout), so 8530000 is
# refused (one line from rank 0, exit 2) and 9M renders.  The peak is
# getrusage ru_maxrss of every rank, gathered by the engine and printed by
# render --timings json.  About 40-60 s on 2 cores, 50 MiB of files.
#   tests/cli_mpi_memory.sh path/to/shearcast
set -u
SC=${1:?usage: cli_mpi_memory.sh path/to/shearcast}
mkdir -p "${SC_TEST_TMP:-/tmp}"
TMP=$(mktemp -d "${SC_TEST_TMP:-/tmp}/run.XXXXXX") || exit 1
trap 'rm -rf "$TMP"' EXIT
cd "$TMP" || exit 1

ENGINE=mpi-columns
. "$(dirname "${BASH_SOURCE[0]}")/mpi_setup.bash"
# The tolerance T: 1 MiB; under the ASan build 8 MiB, and its quarantine
# off, since AddressSanitizer's allocator keeps redzones and freed blocks
# that the formula does not count (measured 0.2-3.5 MiB over with T = 1):
# the bounds are exact in the Release build, the lower one in both.
TOL=1
if ldd "$SC" 2>/dev/null | grep -q libasan; then
  TOL=8
  export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}quarantine_size_mb=0"
fi
# mpi_setup's odd big-endian uint16 voxels as an attached raw NRRD file
# (read by offset, byte-swapped), for the images below
python3 - <<'PY' || { echo "FAIL: cannot write odd.nrrd"; exit 1; }
d = open("v.raw", "rb").read()[7:]
open("odd.nrrd", "wb").write(b"NRRD0004\ntype: ushort\ndimension: 3\nsizes: 29 23 17\n"
                             b"endian: big\nencoding: raw\nspacings: 1.2 0.9 1.5\n\n" + d)
PY
rm -f v.raw v.nii v_obl.nii

# The volumes: 256^3 and 16^3 uint8 (raw, .nii, .nrrd with the voxels
# attached, .nii.gz), smooth values so that every mode has work.
python3 - <<'PY' || { echo "FAIL: cannot write the volumes"; exit 1; }
import gzip, struct
def vol(n):
    row = bytes((i * 7) & 255 for i in range(2 * n))
    return b"".join(row[(j + k) % n:(j + k) % n + n] for k in range(n) for j in range(n))
def nifti(n):
    h = bytearray(348)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, n, n, n, 1, 1, 1, 1)
    struct.pack_into("<hh", h, 70, 2, 8)                      # uint8
    struct.pack_into("<8f", h, 76, 1, 1, 1, 1, 1, 1, 1, 1)
    struct.pack_into("<fff", h, 108, 352.0, 1.0, 0.0)
    h[344:348] = b"n+1\0"
    return bytes(h) + bytes(4)
for n, name in ((256, "big"), (16, "tiny")):
    d = vol(n)
    open(name + ".raw", "wb").write(d)
    open(name + ".nii", "wb").write(nifti(n) + d)
    open(name + ".nrrd", "wb").write(("NRRD0004\ntype: uchar\ndimension: 3\nsizes: %d %d %d\n"
                                      "encoding: raw\n\n" % (n, n, n)).encode() + d)
    with gzip.open(name + ".nii.gz", "wb", compresslevel=1) as f:
        f.write(nifti(n) + d)
PY

# peaks FILE ENGINE N VIEW [ARGS...]: "rank tile_bytes peak_kib whole" per
# rank into peaks.txt (render --timings json); 1 on failure.
peaks() {
  local file=$1 engine=$2 n=$3 view=$4
  shift 4
  local raw=()
  case $file in *.raw) raw=(--raw "$(basename "$file" .raw | sed 's/big/256x256x256/;s/tiny/16x16x16/'):uint8") ;; esac
  $MPIRUN -n "$n" "$SC" render "$file" "${raw[@]}" --view "$view" --mode mip --size 64x64 \
    --engine "$engine" --timings json -o m.png "$@" >out.txt 2>err.txt || return 1
  python3 - out.txt > peaks.txt <<'PY' || return 1
import json, sys
line = [l for l in open(sys.argv[1]) if l.startswith("{")][-1]
for r in json.loads(line)["ranks"]:
    print(r["rank"], r["tile_bytes"], r["peak_rss_kib"], r["whole_volume_bytes"])
PY
}

V=$((256 * 256 * 256))
MIB=1048576
# check NAME BIG TINY ENGINE N VIEW: BIG's per-rank peaks against the
# formula, the process measured with TINY
check() {
  local name=$1 big=$2 tiny=$3 engine=$4 n=$5 view=$6
  if ! peaks "$tiny" "$engine" "$n" "$view"; then bad "$name: tiny: $(grep '^shearcast' err.txt)"; return; fi
  cp peaks.txt base.txt
  if ! peaks "$big" "$engine" "$n" "$view"; then bad "$name: $(grep '^shearcast' err.txt)"; return; fi
  local msg
  if msg=$(python3 - base.txt peaks.txt "$n" "$V" "$MIB" "$TOL" <<'PY'
import sys
base = {int(l.split()[0]): int(l.split()[2]) for l in open(sys.argv[1])}
n, V, MIB = int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
B, I, T = MIB, 256 * 256, int(sys.argv[6]) * MIB
rows, bad = [], []
tiles = 0
for l in open(sys.argv[2]):
    r, tile, peak, whole = (int(x) for x in l.split())
    tiles += tile
    got = (peak - base[r]) * 1024          # bytes above the process
    allowed = whole + tile + B + 16 * I * (2 if r == 0 else 1) + T
    rows.append("r%d %.1f MiB (copy %.2f%s, allowed %.1f)" % (
        r, got / MIB, tile / MIB, ", whole %.1f" % (whole / MIB) if whole else "", allowed / MIB))
    if got > allowed:
        bad.append("rank %d holds %.1f MiB above the process, more than %.1f" % (r, got / MIB, allowed / MIB))
    if got < whole + 0.9 * tile:
        bad.append("rank %d: %.1f MiB above the process, less than its copy %.1f" % (r, got / MIB, tile / MIB))
    if tile > (V if n == 1 else 1.06 * V / n):
        bad.append("rank %d: copy %d bytes, more than V/N with its edges" % (r, tile))
if tiles < V:
    bad.append("the copies cover %d of %d voxels" % (tiles, V))
print("; ".join(bad) if bad else ", ".join(rows))
sys.exit(1 if bad else 0)
PY
  ); then
    echo "ok: $name: $msg"; pass=$((pass + 1))
  else
    bad "$name: $msg"
  fi
}

for engine in mpi-columns mpi-bricks; do
  for n in 1 2 4; do
    for v in 0,0,0:z 89,0,0:x 0,89,0:y; do
      check "$engine -n $n ${v#*:} raw" big.raw tiny.raw "$engine" "$n" "${v%:*}"
    done
  done
  check "$engine -n 2 x nii" big.nii tiny.nii "$engine" 2 89,0,0
  check "$engine -n 2 y nrrd" big.nrrd tiny.nrrd "$engine" 2 0,89,0
  check "$engine -n 2 x nii.gz" big.nii.gz tiny.nii.gz "$engine" 2 89,0,0
done

# the NRRD file is read by offset: the same image as serial, every rank a
# part (no whole volume anywhere)
"$SC" render big.nrrd --view 0,89,0 --mode mip --size 64x64 --engine serial -o s.png 2>err.txt ||
  bad "nrrd serial: $(cat err.txt)"
if peaks big.nrrd mpi-bricks 4 0,89,0 && cmp -s s.png m.png; then
  if awk '$4 != 0 { exit 1 }' peaks.txt; then pass=$((pass + 1)); else bad "nrrd: a rank held the whole volume"; fi
else
  bad "nrrd -n 4: $(grep '^shearcast' err.txt) (or the image differs from serial)"
fi

# an odd big-endian uint16 NRRD file read by offset: byte-identical to
# serial on 3 ranks (mip), both engines, two axes
for view in 89,0,0 20,70,0; do
  "$SC" render odd.nrrd --view $view --mode mip --size 97x83 --engine serial -o s.png 2>err.txt ||
    { bad "odd nrrd serial: $(cat err.txt)"; continue; }
  for engine in mpi-columns mpi-bricks; do
    if ! $MPIRUN -n 3 "$SC" render odd.nrrd --view $view --mode mip --size 97x83 \
         --engine $engine -o m.png >out.txt 2>err.txt; then
      bad "odd nrrd $engine $view: $(grep '^shearcast' err.txt)"
    elif ! cmp -s s.png m.png; then
      bad "odd nrrd $engine $view: image differs from serial"
    else
      pass=$((pass + 1))
    fi
  done
done

# --max-memory bounds what a rank holds: its columns and the read buffer
expect_job_error "max-memory 8530000" 2 \
  "^shearcast: rank 0: big.raw: this rank's columns take 8519680 bytes and a read buffer of 33280: 8552960 bytes, more than --max-memory 8530000" \
  mm.png $MPIRUN -n 2 "$SC" render big.raw --raw 256x256x256:uint8 --view 89,0,0 --mode mip \
  --size 64x64 --engine mpi-columns --max-memory 8530000 -o mm.png
if $MPIRUN -n 2 "$SC" render big.raw --raw 256x256x256:uint8 --view 89,0,0 --mode mip \
     --size 64x64 --engine mpi-columns --max-memory 9M -o mm.png >out.txt 2>err.txt; then
  pass=$((pass + 1))
else
  bad "max-memory 9M: $(grep '^shearcast' err.txt)"
fi

echo "cli_mpi_memory: $pass passed"
[ $fail = 0 ] && echo "cli_mpi_memory: all passed"
exit $fail
