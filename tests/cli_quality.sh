#!/usr/bin/env bash
# Image quality at the defaults against the converged picture: shearcast's
# own ray caster at 1/16 voxel (--engine raycast --ray-step 0.0625), for
# sharp transfer functions (a near-isosurface ramp 0.3 -> 0.45 and the
# mr-default colour map) on the real brains ch2 and ch2bet (mricron-data),
# at the lateral and an oblique view, unlit and lit (and lit with gradient
# opacity), 128x128.  The threads
# engine at its defaults (ea.sampling=preintegrated) is checked against
# floors set just under what it measured here, and against one sample per
# slice (ea.sampling=slice, the paper's and VolPack's way): on the sharp
# ramp, unlit, pre-integration must gain at least 5 dB (lit ea samples
# once per slice either way).  Every figure is printed.  Skips (77) without the brains or ImageMagick's compare.
#   tests/cli_quality.sh path/to/shearcast
set -u
SC=${1:?usage: cli_quality.sh path/to/shearcast}
TMP=${SC_TEST_TMP:-$(mktemp -d)}
DIR=/usr/share/mricron/templates
mkdir -p "$TMP"
cd "$TMP" || exit 1
for f in ch2 ch2bet; do
  [ -r "$DIR/$f.nii.gz" ] || { echo "skip: $DIR/$f.nii.gz missing (mricron-data)"; exit 77; }
done
command -v compare >/dev/null 2>&1 || { echo "skip: ImageMagick compare missing"; exit 77; }

fail=0
bad() { echo "FAIL: $*"; fail=1; }
psnr() { compare -metric PSNR "$1" "$2" null: 2>&1 >/dev/null; }
# the fraction (%) of pixels off by more than 16 of 255 levels
over16() {
  local ae
  ae=$(compare -metric AE -fuzz 6.3% "$1" "$2" null: 2>&1 >/dev/null)
  awk -v a="$ae" 'BEGIN { printf "%.2f", 100 * a / (128 * 128) }'
}
ge() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a == "inf" || a + 0 >= b) }'; }

# case: FILE VIEW TF SHADE MIN_DB [OPTION...] (default sampling)
check() {
  local f=$1 view=$2 tf=$3 shade=$4 min=$5 name="$1 $2 $3 $4${6:+ ${*:6}}"
  local args=("$DIR/$f.nii.gz" --size 128x128 --view "$view" --mode ea --tf "$tf" --shade "$shade" "${@:6}")
  "$SC" render "${args[@]}" --engine raycast --ray-step 0.0625 -o ref.png 2>err.txt ||
    { bad "$name: raycast: $(cat err.txt)"; return; }
  "$SC" render "${args[@]}" -o pre.png 2>err.txt || { bad "$name: $(cat err.txt)"; return; }
  "$SC" render "${args[@]}" --set ea.sampling=slice -o slice.png 2>err.txt ||
    { bad "$name: slice: $(cat err.txt)"; return; }
  local p s
  p=$(psnr pre.png ref.png)
  s=$(psnr slice.png ref.png)
  echo "$name: default $p dB ($(over16 pre.png ref.png) % > 16 levels), one sample per slice $s dB ($(over16 slice.png ref.png) %)"
  ge "$p" "$min" || bad "$name: $p dB against the ray caster at 1/16 voxel, want >= $min"
  if [ "$tf" = ramp:0.3,0.45,1 ] && [ "$shade" = none ]; then
    ge "$p" "$(awk -v s="$s" 'BEGIN { print s + 5 }')" ||
      bad "$name: pre-integration $p dB does not gain 5 dB on one sample per slice ($s dB)"
  fi
}

for view in 90,0,0 45,30,0; do
  check ch2bet $view ramp:0.3,0.45,1 none 36
  check ch2 $view ramp:0.3,0.45,1 none 40
  check ch2bet $view mr-default none 30
  check ch2 $view mr-default none 46
  check ch2bet $view mr-default phong 28
  check ch2 $view ramp:0.3,0.45,1 phong 32
  # gradient opacity: a translucent head whose boundaries stand out
  check ch2 $view ramp:0.15,0.9,0.2 phong 42 --set phong.gradient_hi=0.1
done
[ $fail = 0 ] && echo "quality: all cases at or above their floors"
exit $fail
