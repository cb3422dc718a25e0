#!/usr/bin/env bash
# Smoke test of the benchmark anchors (bench/anchors/): each runs, prints its
# one JSON line, and draws shearcast's picture (same volume, view, size and
# transfer function) within a PSNR far above what a flip or a wrong camera
# scores (14-22 dB).  Skips (77) when the VolPack anchor is not built; the
# VTK part is skipped when python3-vtk9 or xvfb-run is missing, the PSNR
# checks when ImageMagick's compare is.
#   tests/cli_anchors.sh path/to/shearcast
set -u
SC=${1:?usage: cli_anchors.sh path/to/shearcast}
SRC=${SC_SOURCE_DIR:-$(cd "$(dirname "$0")/.." && pwd)}
VP="$(dirname "$SC")/bench/volpack_anchor"
VTK="$SRC/bench/anchors/vtk_anchor.py"
DEN=/usr/share/doc/libvolpack1-dev/examples/brainsmall.den
TMP=${SC_TEST_TMP:-$(mktemp -d)}
mkdir -p "$TMP"

if [ ! -x "$VP" ]; then echo "skip: $VP not built (libvolpack1-dev)"; exit 77; fi
if [ ! -r "$DEN" ]; then echo "skip: $DEN missing (libvolpack1-dev)"; exit 77; fi

fail=0
bad() { echo "FAIL: $*"; fail=1; }
have_compare=0
command -v compare >/dev/null 2>&1 && have_compare=1
psnr_at_least() {  # A.png B.png MIN_DB what
  [ $have_compare = 1 ] || return 0
  local p
  p=$(compare -metric PSNR "$1" "$2" null: 2>&1 >/dev/null)
  if awk -v p="$p" -v m="$3" 'BEGIN { exit !(p == "inf" || p + 0 >= m) }'; then
    echo "ok: $4: PSNR $p dB against shearcast"
  else
    bad "$4: PSNR $p dB against shearcast, want >= $3"
  fi
}

VIEW=30,20,0
TF="--mode ea --window 0,255 --tf ramp:0.156863,0.784314,1"

# VolPack: JSON line, the saved volume, the picture.
out=$("$VP" "$DEN" --view $VIEW --size 128x128 --frames 2 \
      --out "$TMP/vp.png" --save-volume "$TMP/vol.raw") || bad "volpack_anchor exit $?"
echo "$out" | grep -q '"renderer":"volpack".*"classify_ms":.*"frame_ms":{"median":' \
  || bad "volpack_anchor JSON: $out"
[ "$(stat -c %s "$TMP/vol.raw" 2>/dev/null)" = $((128 * 128 * 84)) ] \
  || bad "--save-volume size"
"$SC" render "$TMP/vol.raw" --raw 128x128x84:uint8 $TF --view $VIEW --size 128x128 \
  -o "$TMP/sc.png" || bad "shearcast render exit $?"
[ -s "$TMP/vp.png" ] || bad "volpack_anchor wrote no image"
psnr_at_least "$TMP/vp.png" "$TMP/sc.png" 35 "volpack ea $VIEW"

# VolPack shaded (--shade: vpVolumeNormals + vpShadeTable): its JSON line
# says so and times the shade table; its colours are VolPack's own (the
# header of volpack_anchor.c), so the check is the footprint: the pixels it
# covers are those of the unlit picture (a wrong MODEL/PROJECT split moves
# them).
out=$("$VP" "$DEN" --view $VIEW --size 128x128 --frames 2 --shade \
      --out "$TMP/vps.png") || bad "volpack_anchor --shade exit $?"
echo "$out" | grep -q '"shade":true.*"frame_ms":{"median":[0-9.]*,.*"normals_ms":[0-9.]*,"shade_table_ms":[0-9.]*}' \
  || bad "volpack_anchor --shade JSON: $out"
[ -s "$TMP/vps.png" ] || bad "volpack_anchor --shade wrote no image"
if [ $have_compare = 1 ] && command -v convert >/dev/null 2>&1 && [ -s "$TMP/vps.png" ]; then
  convert "$TMP/vps.png" -threshold 0 "$TMP/vps_mask.png"
  convert "$TMP/vp.png" -threshold 0 "$TMP/vp_mask.png"
  ae=$(compare -metric AE "$TMP/vps_mask.png" "$TMP/vp_mask.png" null: 2>&1 >/dev/null)
  if awk -v a="$ae" 'BEGIN { exit !(a + 0 <= 164) }'; then
    echo "ok: volpack --shade covers the unlit picture's pixels ($ae of 16384 differ)"
  else
    bad "volpack --shade footprint: $ae of 16384 pixels differ from the unlit one, want <= 164"
  fi
fi

# VolPack has no MIP: a clear refusal, status 3.
"$VP" "$DEN" --mode mip --out "$TMP/vpmip.png" 2>"$TMP/err"; rc=$?
[ $rc = 3 ] && grep -q "maximum-intensity" "$TMP/err" || bad "volpack mip: exit $rc, $(cat "$TMP/err")"
# Bad arguments: exit 2.
"$VP" "$DEN" --size 0x5 --out "$TMP/x.png" 2>/dev/null; rc=$?
[ $rc = 2 ] || bad "volpack --size 0x5: exit $rc, want 2"

# VTK (optional).
if /usr/bin/python3 -c 'import vtk' >/dev/null 2>&1 && command -v xvfb-run >/dev/null 2>&1; then
  for mode in ea mip; do
    if [ $mode = ea ]; then opts=$TF; else opts="--mode mip --window 0,255"; fi
    out=$(/usr/bin/python3 "$VTK" "$TMP/vol.raw" --dims 128x128x84 --view $VIEW \
          --size 128x128 --frames 2 --mode $mode --out "$TMP/vtk_$mode.png" 2>"$TMP/vtkerr") \
      || bad "vtk_anchor $mode exit $?: $(tail -3 "$TMP/vtkerr")"
    echo "$out" | grep -q '"renderer":"vtk".*"frame_ms":{"median":' || bad "vtk_anchor JSON: $out"
    "$SC" render "$TMP/vol.raw" --raw 128x128x84:uint8 $opts --view $VIEW --size 128x128 \
      -o "$TMP/sc_$mode.png" || bad "shearcast render $mode"
    psnr_at_least "$TMP/vtk_$mode.png" "$TMP/sc_$mode.png" 35 "vtk $mode $VIEW"
  done
else
  echo "note: python3-vtk9 or xvfb-run missing; VTK anchor not tested (scripts/setup-bench)"
fi

[ $fail = 0 ] && echo "cli_anchors: all passed"
exit $fail
