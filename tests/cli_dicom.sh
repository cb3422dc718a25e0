#!/usr/bin/env bash
# DICOM series (GDCM): tests/dicom_series.py writes one anatomy as axial
# LPS series (shuffled names and InstanceNumbers, reversed, rescaled,
# uint8, uint16, int8), a sagittal acquisition of it, compressed copies (gdcmconv: RLE,
# JPEG-LS, JPEG lossless), two series in one folder and hostile folders;
# each series must give the slices of its NIfTI twin byte for byte.
# Usage: cli_dicom.sh PATH/TO/shearcast.  Exit 0 pass, 1 fail, 77 skip
# (python3-pydicom, python3-numpy or libgdcm-tools missing outside CI).
set -u
SC=${1:?usage: cli_dicom.sh SHEARCAST}
T=${SC_TEST_TMP:-/tmp/sc_cli_dicom}
PY=/usr/bin/python3
HERE=$(cd "$(dirname "$0")" && pwd)
rm -rf "$T" && mkdir -p "$T" || { echo "FAIL: cannot create $T"; exit 1; }
fails=0
pass() { echo "ok   $1"; }
fail() { echo "FAIL $1"; fails=$((fails + 1)); }

if ! "$PY" -c 'import pydicom, numpy' 2>/dev/null || ! command -v gdcmconv >/dev/null; then
    echo "missing python3-pydicom, python3-numpy or gdcmconv (libgdcm-tools)"
    [ -n "${CI:-}" ] && exit 1
    exit 77
fi
D=$T/series
"$PY" -W ignore "$HERE/dicom_series.py" "$D" || { echo "FAIL: dicom_series.py"; exit 1; }

# info: the geometry from the DICOM tags, LPS turned to RAS
"$SC" info "$D/axial" >"$T/out" 2>"$T/err" || fail "info axial: $(cat "$T/err")"
for line in "format:      dicom" "dims:        6 x 5 x 7" "type:        int16" \
            "spacing:     0.75 x 1.25 x 1.5" "range:       -300 345" "orientation: LPS" \
            "to patient: [-0.75 0 0 2.5]" "            [0 -1.25 0 -3.75]" \
            "            [0 0 1.5 -6]" "patient from: dicom"; do
    grep -qxF -- "$line" "$T/out" && pass "info axial: '$line'" ||
        fail "info axial: no '$line' in $(tr '\n' '|' <"$T/out")"
done
"$SC" info "$D/rescale" | grep -qxF "scaling:     slope 2, inter -1000" &&
    pass "info rescale: slope 2, inter -1000" || fail "info rescale: scaling"
"$SC" info "$D/unsigned8" | grep -qxF "type:        uint8" && pass "info uint8" ||
    fail "info unsigned8: type"
"$SC" info "$D/unsigned16" | grep -qxF "type:        uint16" && pass "info uint16" ||
    fail "info unsigned16: type"
"$SC" info "$D/unsigned16" | grep -qxF "range:       39700 40345" && pass "info uint16: range" ||
    fail "info unsigned16: range $("$SC" info "$D/unsigned16" | grep range)"
"$SC" info "$D/signed8" | grep -qxF "type:        int8" && pass "info int8" ||
    fail "info signed8: type"
"$SC" info "$D/signed8" | grep -qxF "range:       -100 45" && pass "info int8: range" ||
    fail "info signed8: range $("$SC" info "$D/signed8" | grep range)"
"$SC" info "$D/sagittal" | grep -qxF "orientation: PIR" && pass "info sagittal: PIR" ||
    fail "info sagittal: orientation"
# one file stands for its series
"$SC" info "$D/axial/im003.dcm" | grep -qxF "dims:        6 x 5 x 7" &&
    pass "info of one file: the whole series" || fail "info axial/im003.dcm: dims"

# slices: a series against its NIfTI twin (and the sagittal acquisition
# against the axial one), every plane, byte for byte
same() {   # LABEL A B [slice options]
    local label=$1 a=$2 b=$3
    shift 3
    if "$SC" slice "$a" -o "$T/a.png" "$@" 2>"$T/err" &&
       "$SC" slice "$b" -o "$T/b.png" "$@" 2>>"$T/err" && cmp -s "$T/a.png" "$T/b.png"; then
        pass "$label"
    else
        fail "$label ($(head -c 300 "$T/err"))"
    fi
}
for c in rle jpegls jpeg; do
    mkdir -p "$D/c-$c"
    for f in "$D"/axial/*.dcm; do gdcmconv --$c "$f" "$D/c-$c/$(basename "$f")"; done
done
for pl in axial coronal sagittal; do
    W="--plane $pl --window -300,345"
    same "$pl: shuffled axial = NIfTI twin" "$D/axial" "$D/axial.nii" $W
    same "$pl: reversed order = NIfTI twin" "$D/reversed" "$D/axial.nii" $W
    same "$pl: rescale slope = NIfTI twin" "$D/rescale" "$D/rescale.nii" $W
    same "$pl: uint8 = NIfTI twin" "$D/unsigned8" "$D/unsigned8.nii" $W
    same "$pl: uint16 = NIfTI twin" "$D/unsigned16" "$D/unsigned16.nii" --plane $pl
    same "$pl: int8 = NIfTI twin" "$D/signed8" "$D/signed8.nii" --plane $pl
    same "$pl: sagittal acquisition = axial" "$D/sagittal" "$D/unit" $W
    for c in rle jpegls jpeg; do
        same "$pl: $c = uncompressed" "$D/c-$c" "$D/axial" $W
    done
done
gdcminfo "$D/c-jpeg/im000.dcm" 2>/dev/null | grep -q "1.2.840.10008.1.2.4.70" &&
    pass "c-jpeg is JPEG lossless (1.2.840.10008.1.2.4.70)" || fail "c-jpeg transfer syntax"
"$SC" render "$D/axial" -o "$T/r.png" --size 32x32 2>"$T/err" && pass "render a series" ||
    fail "render axial: $(cat "$T/err")"

# two series in one folder: the error lists them; --series picks one
expect() {   # LABEL STATUS TEXT ARGS...
    local label=$1 want=$2 text=$3
    shift 3
    "$SC" "$@" >"$T/out" 2>"$T/err"
    local st=$?
    if [ $st -eq "$want" ] && { [ -z "$text" ] || grep -qF -- "$text" "$T/err" "$T/out"; }; then pass "$label"
    else fail "$label: status $st, expected $want with '$text': $(head -c 400 "$T/err")"; fi
}
A=1.2.826.0.1.3680043.13.1 B=1.2.826.0.1.3680043.13.2
expect "two series: listed" 2 "several series in the folder: $A (first, 7 files); $B (second, 3 files); pick one with --series UID" info "$D/two"
expect "--series picks the second" 0 "dims:        6 x 5 x 3" info "$D/two" --series $B
expect "--series for render" 0 "" render "$D/two" --series $A -o "$T/two.png" --size 16x16
expect "--series unknown" 2 "no series 1.2.3 here; the series are: $A" info "$D/two" --series 1.2.3
expect "a file picks its series" 0 "dims:        6 x 5 x 3" info "$D/two/b-im001.dcm"

# hostile folders: a clear message each, exit 2, nothing printed by GDCM
expect "truncated file" 2 "im003.dcm: GDCM cannot read the image (truncated" info "$D/bad-truncated"
expect "absurd dims" 2 "pixel data of 60 bytes, expected 7200000000 for 60000x60000" info "$D/bad-dims"
expect "no ImagePositionPatient" 2 "im001.dcm: no ImagePositionPatient (0020,0032)" info "$D/bad-noipp"
expect "a missing slice" 2 "but the other slices are 1.5 mm apart (inconsistent spacing" info "$D/bad-gap"
expect "mixed sizes" 2 "4x4 pixels, but" info "$D/bad-mixed"
expect "no DICOM" 2 "bad-empty: no DICOM files in the folder" info "$D/bad-empty"
for b in truncated dims noipp gap mixed empty; do
    "$SC" info "$D/bad-$b" 2>"$T/err" >/dev/null
    [ "$(wc -l <"$T/err")" -eq 1 ] && pass "bad-$b: one line on stderr" ||
        fail "bad-$b: stderr has $(wc -l <"$T/err") lines: $(head -c 300 "$T/err")"
done

# the server: a DICOM folder of its data directory opens by name
if "$SC" client --launch "exec $SC serve --port 0 --data $D" --open axial -o "$T/s.png" \
       --size 32x32 >/dev/null 2>"$T/err" &&
   "$SC" render "$D/axial" -o "$T/sr.png" --size 32x32 2>/dev/null && cmp -s "$T/s.png" "$T/sr.png"; then
    pass "serve: open the folder axial"
else
    fail "serve: open axial ($(head -c 300 "$T/err"))"
fi

echo "$fails failure(s)"
[ $fails -eq 0 ]
