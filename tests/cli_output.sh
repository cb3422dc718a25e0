#!/usr/bin/env bash
# render -o decides the format by the extension (issue 14): .png (8-bit
# RGB, or 16-bit grey with --bit-depth 16), .jpg/.jpeg (--quality), .webp
# (lossless: the PNG's values, read back by libwebp; --quality: lossy), and
# every other name, or a combination that cannot be, is refused before any
# work with an exact one-line message and exit status 2, leaving no file.
set -u
bin=$1
tmp=${SC_TEST_TMP:-/tmp/sc_cli_output}
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "${BASH_SOURCE[0]}")/cli_checks.bash"
in=demo:shepp-logan:64

# expect_exact NAME MESSAGE CMD...: exit 2, stderr exactly MESSAGE
expect_exact() {
  local name=$1 want=$2; shift 2
  local err rc
  err=$("$@" 2>&1 >/dev/null); rc=$?
  if [ $rc -eq 2 ] && [ "$err" = "$want" ]; then pass "$name: $err"
  else fail "$name: exit $rc, '$err'
     expected '$want'"; fi
}
S="(supported: .png, .jpg, .jpeg, .webp)"
expect_exact ".tif" "shearcast: $tmp/x.tif: unknown image format '.tif' $S" \
  "$bin" render $in -o "$tmp/x.tif"
expect_exact ".PNG.gz" "shearcast: $tmp/x.PNG.gz: unknown image format '.gz' $S" \
  "$bin" render $in -o "$tmp/x.PNG.gz"
expect_exact "no extension" "shearcast: $tmp/x: no extension to tell the image format $S" \
  "$bin" render $in -o "$tmp/x"
expect_exact "16-bit JPEG" \
  "shearcast: render: --bit-depth 16: a JPEG is 8-bit (16 bits are PNG only: -o OUT.png)" \
  "$bin" render $in -o "$tmp/x.jpg" --bit-depth 16
expect_exact "--quality for a PNG" \
  "shearcast: render: --quality is for JPEG and WebP output (-o OUT.jpg, OUT.webp), and $tmp/x.png is a PNG" \
  "$bin" render $in -o "$tmp/x.png" --quality 50
expect_exact "16-bit WebP" \
  "shearcast: render: --bit-depth 16: a WebP is 8-bit (16 bits are PNG only: -o OUT.png)" \
  "$bin" render $in -o "$tmp/x.webp" --bit-depth 16
expect_exact "--bit-depth 12" "shearcast: render: --bit-depth 12: 8 or 16" \
  "$bin" render $in -o "$tmp/x.png" --bit-depth 12
expect_exact "--bit-depth 4" "shearcast: --bit-depth: 4 is out of range [8, 16]" \
  "$bin" render $in -o "$tmp/x.png" --bit-depth 4
expect_exact "--quality 0" "shearcast: --quality: 0 is out of range [1, 100]" \
  "$bin" render $in -o "$tmp/x.jpg" --quality 0
# refused before the volume is read: a missing volume is not what it says
expect_exact "format before input" "shearcast: $tmp/x.bmp: unknown image format '.bmp' $S" \
  "$bin" render "$tmp/missing.nii" -o "$tmp/x.bmp"
msg="shearcast: $tmp/c.png: a 16-bit PNG is grey, and pixel"
err=$("$bin" render $in -o "$tmp/c.png" --bit-depth 16 --mode ea --tf hot 2>&1); rc=$?
case "$rc:$err" in
  "2:$msg"*"16 bits are for the grey modes (mip, xray, minip, average without a colour map)")
    pass "a colour image at 16 bits: $err" ;;
  *) fail "a colour image at 16 bits: exit $rc, '$err'" ;;
esac
left=$(ls "$tmp")
[ -z "$left" ] && pass "no file left by a refused output" || fail "left behind: $left"

# .png is the PNG it always was; .jpg, .jpeg, .JPG are JPEGs (magic bytes,
# libjpeg's own reader through ImageMagick), close to the PNG, smaller at a
# lower quality.
"$bin" render $in -o "$tmp/a.png" && "$bin" render $in -o "$tmp/a.jpg" &&
  "$bin" render $in -o "$tmp/b.jpeg" --quality 40 && "$bin" render $in -o "$tmp/c.JPG" --quality 98 ||
  fail "render to .png/.jpg/.jpeg/.JPG"
for f in a.jpg b.jpeg c.JPG; do
  magic=$(od -An -tx1 -N3 "$tmp/$f" | tr -d ' ')
  [ "$magic" = ffd8ff ] && pass "$f starts with the JPEG marker" || fail "$f starts with $magic"
done
magic=$(od -An -tx1 -N8 "$tmp/a.png" | tr -d ' ')
[ "$magic" = 89504e470d0a1a0a ] && pass "a.png is a PNG" || fail "a.png starts with $magic"
s40=$(stat -c %s "$tmp/b.jpeg") s90=$(stat -c %s "$tmp/a.jpg") s98=$(stat -c %s "$tmp/c.JPG")
[ "$s40" -lt "$s90" ] && [ "$s90" -lt "$s98" ] && pass "JPEG bytes by quality: 40 $s40, 90 $s90, 98 $s98" \
  || fail "JPEG sizes by quality: 40 $s40, 90 $s90, 98 $s98"
# .webp: lossless by default (a VP8L bitstream whose pixels, decoded by
# libwebp, are the PNG's bytes), lossy VP8 with --quality
frames=${SC_WEBP_FRAMES:-$(dirname "$bin")/tests/webp_frames}
"$bin" render $in -o "$tmp/a.webp" && "$bin" render $in -o "$tmp/b.WEBP" --quality 60 ||
  fail "render to .webp/.WEBP"
for f in a.webp:VP8L b.WEBP:"VP8 "; do
  chunk=$(dd if="$tmp/${f%%:*}" bs=1 skip=12 count=4 2>/dev/null)
  head=$(dd if="$tmp/${f%%:*}" bs=1 count=4 2>/dev/null)
  [ "$head:$chunk" = "RIFF:${f#*:}" ] && pass "${f%%:*}: a RIFF WebP, '$chunk'" \
    || fail "${f%%:*}: '$head' '$chunk', expected RIFF ${f#*:}"
done
if [ -x "$frames" ]; then
  "$frames" "$tmp/a.webp" "$tmp/a.webp.%d.png" >/dev/null &&
    cmp -s "$tmp/a.webp.0.png" "$tmp/a.png" && pass "a.webp decodes to the PNG's pixels" \
    || fail "a.webp differs from a.png"
else
  fail "no webp_frames at $frames"
fi

if command -v compare >/dev/null; then
  psnr=$(compare -metric PSNR "$tmp/a.png" "$tmp/a.jpg" null: 2>&1)
  awk -v p="$psnr" 'BEGIN { exit !(p + 0 >= 35) }' && pass "quality 90 JPEG vs PNG: PSNR $psnr dB (>= 35)" \
    || fail "quality 90 JPEG vs PNG: PSNR '$psnr' < 35 dB"
  # 16 bits: a grey 16-bit PNG, within one 8-bit level of the 8-bit one
  # everywhere (ImageMagick's reduction to 8 bits rounds its own way;
  # tests/test_output.c checks the 16-bit values exactly).
  "$bin" render $in -o "$tmp/g16.png" --bit-depth 16 || fail "--bit-depth 16"
  kind=$(identify -format '%z %[channels]' "$tmp/g16.png")
  [ "$kind" = "16 gray" ] && pass "--bit-depth 16: $kind" || fail "--bit-depth 16 gave '$kind'"
  convert "$tmp/g16.png" -depth 8 -type TrueColor "$tmp/g16to8.png"
  over=$(compare -metric AE -fuzz 0.5% "$tmp/g16to8.png" "$tmp/a.png" null: 2>&1)
  [ "$over" = 0 ] && pass "16-bit within one level of the 8-bit PNG" || fail "16-bit vs 8-bit: $over pixels off"
elif [ -n "${CI:-}" ]; then
  fail "ImageMagick missing under CI"
fi

[ $fails -eq 0 ] || { echo "$fails failed"; exit 1; }
echo "all passed"
