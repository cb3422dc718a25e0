#!/usr/bin/env bash
# shearcast render --preset: a preset gives byte for byte the image of the
# explicit options it stands for (the ones shearcast info prints for the
# volume: a CT in HU, ch2 with the MR window from its percentiles); any
# explicit option, before or after --preset, changes it; an unknown name is
# refused with the list; render --help lists the presets.
set -u
bin=$1
tmp=${SC_TEST_TMP:-/tmp/sc_cli_preset}
mkdir -p "$tmp"
. "$(dirname "${BASH_SOURCE[0]}")/cli_checks.bash"
ch2=/usr/share/mricron/templates/ch2.nii.gz

# same NAME FILE_A FILE_B: byte for byte
same() { if cmp -s "$2" "$3"; then pass "$1"; else fail "$1"; fi; }

# a CT-like volume: int16 HU from air to bone along x, a bone ball inside
python3 - "$tmp/ct.raw" <<'PY'
import struct, sys
n = 40
with open(sys.argv[1], "wb") as f:
    for k in range(n):
        for j in range(n):
            for i in range(n):
                r2 = (i - 20) ** 2 + (j - 20) ** 2 + (k - 20) ** 2
                v = 1400 if r2 < 64 else (40 if r2 < 250 else -1000)
                f.write(struct.pack("<h", v))
PY
ct=("$tmp/ct.raw" --raw 40x40x40:int16)
common=(--size 96x80 --view 30,20,0)

line=$("$bin" info "${ct[@]}" | grep '^preset:')
case "$line" in
  "preset:      ct-bone (--mode ea --shade phong --classify lut --tf ct-bone --window -1000,2000 --set lut.max_opacity=0.5)")
    pass "info: the CT opens in ct-bone: $line" ;;
  *) fail "info on the CT: '$line'" ;;
esac
"$bin" render "${ct[@]}" "${common[@]}" --preset ct-bone -o "$tmp/p.png" &&
  "$bin" render "${ct[@]}" "${common[@]}" --mode ea --shade phong --classify lut --tf ct-bone \
    --window -1000,2000 --set lut.max_opacity=0.5 -o "$tmp/e.png" &&
  same "--preset ct-bone == its explicit options" "$tmp/p.png" "$tmp/e.png"
"$bin" render "${ct[@]}" "${common[@]}" -o "$tmp/d.png"
cmp -s "$tmp/p.png" "$tmp/d.png" && fail "--preset ct-bone looks like the default" ||
  pass "--preset ct-bone differs from the default render"

# explicit options win wherever they stand
"$bin" render "${ct[@]}" "${common[@]}" --mode mip --preset ct-bone --window 0,1500 -o "$tmp/o1.png" &&
  "$bin" render "${ct[@]}" "${common[@]}" --preset ct-bone --mode mip --window 0,1500 -o "$tmp/o2.png" &&
  "$bin" render "${ct[@]}" "${common[@]}" --mode mip --shade phong --classify lut --tf ct-bone \
    --window 0,1500 --set lut.max_opacity=0.5 -o "$tmp/o3.png" &&
  same "--mode/--window before or after --preset win" "$tmp/o1.png" "$tmp/o3.png" &&
  same "the order of --preset and --mode does not matter" "$tmp/o1.png" "$tmp/o2.png"
"$bin" render "${ct[@]}" "${common[@]}" --preset ct-bone --set lut.max_opacity=0.2 -o "$tmp/s1.png" &&
  "$bin" render "${ct[@]}" "${common[@]}" --mode ea --shade phong --classify lut --tf ct-bone \
    --window -1000,2000 --set lut.max_opacity=0.2 -o "$tmp/s2.png" &&
  same "--set over a preset's own parameter wins" "$tmp/s1.png" "$tmp/s2.png"

# MR: ch2, the window from its percentiles
if [ -r "$ch2" ]; then
  line=$("$bin" info "$ch2" | grep '^preset:')
  case "$line" in
    "preset:      mr-brain (--mode ea --shade phong --classify lut --tf mr-default --window "*)
      pass "info: ch2 opens in mr-brain" ;;
    *) fail "info on ch2: '$line'" ;;
  esac
  opts=${line#*(}; opts=${opts%)}
  # shellcheck disable=SC2086
  "$bin" render "$ch2" "${common[@]}" --preset mr-brain -o "$tmp/mp.png" &&
    "$bin" render "$ch2" "${common[@]}" $opts -o "$tmp/me.png" &&
    same "ch2: --preset mr-brain == $opts" "$tmp/mp.png" "$tmp/me.png"
elif [ -n "${CI:-}" ]; then
  fail "$ch2 missing under CI"
else
  echo "skip: $ch2 missing"
fi

expect_error "unknown preset" "--preset: unknown preset 'ct-lung' (valid: mr-brain, ct-bone, ct-soft, mip-angio, xray)" \
  "$bin" render "${ct[@]}" --preset ct-lung -o "$tmp/x.png"
# (OpenMPI's own allocations live until exit: leak checking off for this
# one, as tests/mpi_setup.bash does for the ranks)
if "$bin" render "${ct[@]}" --engine mpi-bricks --size 8x8 -o "$tmp/m.png" 2>&1 | grep -q "not built"; then
  echo "skip: shearcast built without MPI"
else
  ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0" expect_error \
    "percentile window under an MPI engine" "give --window LO,HI" \
    "$bin" render "${ct[@]}" --preset mr-brain --engine mpi-bricks -o "$tmp/x.png"
fi
help=$("$bin" render --help)
for p in mr-brain ct-bone ct-soft mip-angio xray; do
  case "$help" in *"  $p "*) pass "render --help lists $p" ;; *) fail "render --help lacks $p" ;; esac
done

[ "$fails" -eq 0 ] && echo "all preset checks passed" || echo "cli_preset: $fails failed"
[ "$fails" -eq 0 ]
