# Sourced by tests/cli_mpi*.sh (after cd into their scratch folder, with
# $SC the shearcast binary and $ENGINE the MPI engine under test): skips
# without MPI (fails under CI), sets up mpirun for root on 2 cores, and
# writes the odd raw volume both tests render.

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
MPIRUN="timeout 60 mpirun --oversubscribe"
if ! out=$($MPIRUN -n 1 "$SC" render demo:marschner-lobb:9 -o probe.png --engine "$ENGINE" 2>&1); then
  case "$out" in
    *"not built"*) skip "shearcast built without MPI" ;;
    *) echo "FAIL: mpirun -n 1 $ENGINE: $out"; exit 1 ;;
  esac
fi

fail=0 pass=0
bad() { echo "FAIL: $*"; fail=1; }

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
