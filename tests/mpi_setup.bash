# Sourced by tests/cli_mpi*.sh (after cd into their scratch folder, with
# $SC the shearcast binary and $ENGINE the MPI engine under test): skips
# without MPI (fails under CI), sets up mpirun for root on 2 cores, and
# writes the odd raw volume both tests render.

# Images an earlier run of the same test left in its scratch folder would
# be taken for cached references: start without them.
rm -f -- ./*.png

skip() {
  if [ -n "${CI:-}" ]; then echo "FAIL (CI): $*"; exit 1; fi
  echo "skip: $*"; exit 77
}
command -v mpirun >/dev/null 2>&1 || skip "mpirun missing (apt-get install openmpi-bin libopenmpi-dev)"
# OpenMPI refuses root without these; 9 ranks on 2 cores need --oversubscribe.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# Under the ASan build: OpenMPI keeps allocations of its own (and of the
# plugins it unloads, which LeakSanitizer cannot even name) until exit, so
# leak checking is off for the ranks; AddressSanitizer's other checks and
# UBSan stay on.  Our code's leaks are checked by the tests that run the
# same engine code without MPI (test_engines' grid engine).
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
# $SC_MPIRUN: another launcher taking "-n N CMD..." (tests/cli_mpi_tcp.sh:
# ranks in network namespaces, over TCP)
MPIRUN="${SC_MPIRUN:-timeout 60 mpirun --oversubscribe}"
if ! out=$($MPIRUN -n 1 "$SC" render demo:marschner-lobb:9 -o probe.png --engine "$ENGINE" 2>&1); then
  case "$out" in
    *"not built"*) skip "shearcast built without MPI" ;;
    *) echo "FAIL: mpirun -n 1 $ENGINE: $out"; exit 1 ;;
  esac
fi

fail=0 pass=0
bad() { echo "FAIL: $*"; fail=1; }

# expect_job_error NAME RC REGEX IMAGE CMD...: CMD (an mpirun of a render
# writing IMAGE) must exit RC, not hang (124: the timeout), print exactly
# one "shearcast:" line on stderr matching REGEX, and write no IMAGE.
expect_job_error() {
  local name=$1 want=$2 re=$3 image=$4 rc lines
  shift 4
  rm -f "$image"
  "$@" >out.txt 2>err.txt
  rc=$?
  lines=$(grep -c '^shearcast:' err.txt)
  if [ $rc -eq 124 ]; then bad "$name: the job hung (timeout)"
  elif [ $rc -ne "$want" ]; then bad "$name: exit $rc, expected $want: $(grep '^shearcast:' err.txt)"
  elif [ "$lines" -ne 1 ]; then bad "$name: $lines shearcast lines, expected 1: $(cat err.txt)"
  elif ! grep -q "$re" err.txt; then bad "$name: message: $(grep '^shearcast:' err.txt)"
  else echo "ok: $name: $(grep '^shearcast:' err.txt)"
  fi
  [ -e "$image" ] && bad "$name: an image was written"
}

python3 - <<'PY' || { echo "FAIL: cannot write the raw volume"; exit 1; }
import math, struct
nx, ny, nz = 29, 23, 17
d = bytearray(b"SCHDR7!")
for k in range(nz):
    for j in range(ny):
        for i in range(nx):
            d += struct.pack(">H", int(2000 + 1500 * math.sin(i * 0.4) * math.cos(j * 0.3) + 40 * k))
open("v.raw", "wb").write(d)
PY
RAW=(--raw 29x23x17:uint16:be --raw-offset 7)

# An uncompressed NIfTI-1 file, read by offset after rank 0 parses the
# header: 4-D (two volumes; --volume 1 reads the second, at offset 352 +
# one volume), big-endian int16, scl_slope 0.5 and scl_inter 10,
# anisotropic spacing 1.2 x 0.9 x 1.5, odd dims 29x23x17.
python3 - <<'PY' || { echo "FAIL: cannot write the NIfTI volume"; exit 1; }
import math, struct
nx, ny, nz, nt = 29, 23, 17, 2
h = bytearray(348)
struct.pack_into(">i", h, 0, 348)
struct.pack_into(">8h", h, 40, 4, nx, ny, nz, nt, 1, 1, 1)
struct.pack_into(">hh", h, 70, 4, 16)                       # datatype int16, bitpix
struct.pack_into(">8f", h, 76, 1, 1.2, 0.9, 1.5, 1, 1, 1, 1)  # pixdim
struct.pack_into(">fff", h, 108, 352.0, 0.5, 10.0)          # vox_offset, slope, inter
h[344:348] = b"n+1\0"
d = bytearray(h) + bytes(4)
for t in range(nt):
    for k in range(nz):
        for j in range(ny):
            for i in range(nx):
                d += struct.pack(">h", int(-3000 + 1500 * math.sin(i * 0.4 + t) * math.cos(j * 0.3) + 90 * k))
open("v.nii", "wb").write(d)
# The same voxels stored obliquely (issue 13: patient space in every
# engine): an sform that swaps the first two axes, flips one and turns
# the grid 30 degrees about the superior axis, so the factorization takes
# the general path (axes neither diagonal nor positive).
c, s_ = math.cos(math.radians(30)), math.sin(math.radians(30))
P = [[0, -1, 0], [-1, 0, 0], [0, 0, 1]]
Rz = [[c, -s_, 0], [s_, c, 0], [0, 0, 1]]
sp = [1.2, 0.9, 1.5]
A = [[sum(Rz[r][m] * P[m][col] for m in range(3)) * sp[col] for col in range(3)] for r in range(3)]
o = bytearray(d)
struct.pack_into(">hh", o, 252, 0, 1)                       # qform_code 0, sform_code 1
for r in range(3):
    struct.pack_into(">4f", o, 280 + 16 * r, *A[r], [12.0, -7.5, 3.0][r])
open("v_obl.nii", "wb").write(o)
PY

# Per-rank memory with an uncompressed NIfTI file read by offset: the real
# brain (ch2, 181x217x181 uint8, 6.8 MiB) under --max-memory 4M, which the
# serial engine refuses for the whole volume; on 2 and 4 ranks every rank's
# part fits, so no rank held the whole volume (mip: byte-identical for both
# engines).  On 2 ranks --max-memory 2M is too small for either part: rank
# 0 (the lowest failing rank) says so, exit 2.
nii_memory_check() {
  local ch2=/usr/share/mricron/templates/ch2.nii.gz
  if [ ! -r "$ch2" ]; then
    if [ -n "${CI:-}" ]; then bad "nii memory: $ch2 missing (mricron-data)"; else echo "skip: nii memory: $ch2 missing"; fi
    return
  fi
  gzip -dc "$ch2" > ch2.nii || { bad "nii memory: cannot gunzip $ch2"; return; }
  local args=(ch2.nii --size 97x83 --view 20,70,0 --mode mip)
  "$SC" render "${args[@]}" -o ch2-ref.png --engine serial 2>err.txt || { bad "nii memory: serial: $(cat err.txt)"; return; }
  if "$SC" render "${args[@]}" --max-memory 4M -o ch2-s.png --engine serial 2>err.txt; then
    bad "nii memory: serial under --max-memory 4M loaded the whole volume"
  fi
  for n in 2 4; do
    if ! $MPIRUN -n $n "$SC" render "${args[@]}" --max-memory 4M -o ch2-m.png --engine "$ENGINE" >out.txt 2>err.txt; then
      bad "nii memory -n $n: --max-memory 4M: $(grep '^shearcast' err.txt)"
    elif ! cmp -s ch2-ref.png ch2-m.png; then
      bad "nii memory -n $n: image differs from serial"
    else
      pass=$((pass + 1))
    fi
  done
  $MPIRUN -n 2 "$SC" render "${args[@]}" --max-memory 2M -o ch2-m.png --engine "$ENGINE" >out.txt 2>err.txt
  local rc=$?
  if [ $rc -ne 2 ] || ! grep -q "^shearcast: rank 0: ch2.nii: this rank's .* bytes, more than --max-memory" err.txt; then
    bad "nii memory -n 2 --max-memory 2M: exit $rc: $(grep '^shearcast' err.txt)"
  else
    echo "ok: nii memory: $(grep '^shearcast' err.txt)"
  fi
}

# gzip'd input: rank 0 decompresses it once and sends the parts.  Refused,
# exit 2 and one line from rank 0, before decompressing when the volume
# alone exceeds --max-memory (4M < 6.8 MiB), and before sending when the
# volume plus rank 0's part and its send buffer do (8M < 13.7 MiB on 2
# ranks); 16M renders, byte-identical to serial (mip).
gz_limit_check() {
  local gz=/usr/share/mricron/templates/ch2.nii.gz
  [ -r "$gz" ] || { [ -n "${CI:-}" ] && bad "gz limit: $gz missing"; return; }
  local args=("$gz" --size 97x83 --view 20,70,0 --mode mip) lim want rc lines
  for lim in 4M 8M; do
    case $lim in
      4M) want="^shearcast: rank 0: $gz: gzip'd, so rank 0 would decompress and hold the whole volume: 7109137 bytes, more than --max-memory 4194304" ;;
      8M) want="^shearcast: rank 0: $gz: rank 0 holds the whole volume (7109137 bytes) to send the ranks their .*more than --max-memory 8388608" ;;
    esac
    rm -f gz.png
    $MPIRUN -n 2 "$SC" render "${args[@]}" --max-memory $lim -o gz.png --engine "$ENGINE" >out.txt 2>err.txt
    rc=$?
    lines=$(grep -c '^shearcast:' err.txt)
    if [ $rc -ne 2 ] || [ "$lines" -ne 1 ] || ! grep -q "$want" err.txt || [ -e gz.png ]; then
      bad "gz limit $lim: exit $rc, $lines lines: $(grep '^shearcast' err.txt)"
    else
      echo "ok: gz limit $lim: $(grep '^shearcast' err.txt)"
    fi
  done
  "$SC" render "${args[@]}" -o gz-ref.png --engine serial 2>err.txt || { bad "gz: serial: $(cat err.txt)"; return; }
  if ! $MPIRUN -n 2 "$SC" render "${args[@]}" --max-memory 16M -o gz.png --engine "$ENGINE" >out.txt 2>err.txt; then
    bad "gz limit 16M: $(grep '^shearcast' err.txt)"
  elif ! cmp -s gz-ref.png gz.png; then
    bad "gz limit 16M: image differs from serial"
  else
    pass=$((pass + 1))
  fi
}
