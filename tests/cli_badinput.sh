#!/usr/bin/env bash
# Every bad input through the CLI exits with status 2 and prints exactly one
# line on stderr naming the file (or the option): `shearcast info BAD` and,
# when the render subcommand exists, `shearcast render BAD -o x.png`.
# Usage: cli_badinput.sh PATH/TO/shearcast
set -u
SC=${1:?usage: cli_badinput.sh SHEARCAST}
T=${SC_TEST_TMP:-/tmp/sc_cli_badinput}
mkdir -p "$T" || { echo "FAIL: cannot create $T"; exit 1; }
CH2=/usr/share/mricron/templates/ch2.nii.gz
DEN=/usr/share/doc/libvolpack1-dev/examples/brainsmall.den
fails=0
count=0

render_ok=0
if "$SC" render --help >/dev/null 2>&1; then
    render_ok=1
else
    echo "note: 'shearcast render --help' fails: render checks skipped"
fi

# check NAME WORD ARGS... : info ARGS (and render ARGS -o x.png) must exit 2
# with one stderr line containing WORD.
check() {
    local name=$1 word=$2
    shift 2
    local sub
    for sub in info render; do
        [ "$sub" = render ] && [ "$render_ok" -eq 0 ] && continue
        rm -f "$T/x.png"
        if [ "$sub" = info ]; then
            "$SC" info "$@" >"$T/out" 2>"$T/err"
        else
            "$SC" render "$@" -o "$T/x.png" >"$T/out" 2>"$T/err"
        fi
        local st=$? lines
        lines=$(wc -l <"$T/err")
        count=$((count + 1))
        if [ "$st" -ne 2 ]; then
            echo "FAIL $sub $name: exit status $st, expected 2: $(head -c 300 "$T/err")"
            fails=$((fails + 1))
        elif [ "$lines" -ne 1 ]; then
            echo "FAIL $sub $name: $lines lines on stderr, expected 1:"
            sed 's/^/    | /' "$T/err" | head -5
            fails=$((fails + 1))
        elif ! grep -qF -- "$word" "$T/err"; then
            echo "FAIL $sub $name: stderr does not name '$word': $(cat "$T/err")"
            fails=$((fails + 1))
        elif [ "$sub" = render ] && [ -e "$T/x.png" ]; then
            echo "FAIL $sub $name: wrote $T/x.png anyway"
            fails=$((fails + 1))
        else
            echo "ok   $sub $name: $(cat "$T/err")"
        fi
    done
}

# --- files that need nothing but bash
: >"$T/empty.nii"
printf 'this is not a NIfTI file, just some text that goes on for a while %0400d\n' 0 >"$T/junk.nii"
printf 'not gzip at all' >"$T/junk.nii.gz"
mkdir -p "$T/dir.nii"
printf 'NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\nendian: little\nencoding: raw\n\n0123456789' >"$T/trunc.nrrd"
printf 'NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\nendian: little\nencoding: gzip\n\n\x1f\x8b\x08\x00' >"$T/truncgz.nrrd"
printf 'NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\nendian: little\nencoding: raw\ndata file: gone.raw\n' >"$T/nodata.nhdr"
printf '0123' >"$T/short.raw"
printf 'NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\nendian: little\nencoding: raw\ndata file: short.raw\n' >"$T/truncdet.nhdr"
printf 'NRRD0004\ntype: quux\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\na' >"$T/badtype.nrrd"
printf 'NRRD0004\ntype: uint32\ndimension: 3\nsizes: 1 1 1\nendian: little\nencoding: raw\n\nabcd' >"$T/uint.nrrd"
printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 0 1 1\nencoding: raw\n\na' >"$T/size0.nrrd"
printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 70000 1 1\nencoding: raw\n\na' >"$T/sizebig.nrrd"
printf 'NRRD0004\ntype: uint8\ndimension: 5\nsizes: 1 1 1 1 1\nencoding: raw\n\na' >"$T/dim5.nrrd"
printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 1 1 1\nspacings: 1 inf 1\nencoding: raw\n\na' >"$T/spinf.nrrd"
printf 'P5\n1 1\n255\na' >"$T/pgm.nrrd"
printf '\x01\x00' >"$T/short.den"
printf 'abcdefghijklmnopqrstuvwxyz0123456789abcdefghijklmnopqrstuvwxyz' >"$T/junk.den"
printf 'abcdefghijklmnopqrstuvwx' >"$T/vol.raw"

check "missing .nii" "$T/missing.nii" "$T/missing.nii"
check "missing .nii.gz" "$T/missing.nii.gz" "$T/missing.nii.gz"
check "missing .nrrd" "$T/missing.nrrd" "$T/missing.nrrd"
check "missing .den" "$T/missing.den" "$T/missing.den"
check "missing raw" "$T/missing.raw" "$T/missing.raw" --raw 4x3x2:uint8
check "directory" "$T/dir.nii" "$T/dir.nii"
check "unknown extension" "$T/vol.foo" "$T/vol.foo"
check "no extension" "$T/vol" "$T/vol"
check "mixed-case extension" "$T/vol.Nii" "$T/vol.Nii"
check "empty nii" "$T/empty.nii" "$T/empty.nii"
check "junk nii" "$T/junk.nii" "$T/junk.nii"
check "junk nii.gz" "$T/junk.nii.gz" "$T/junk.nii.gz"
check "truncated nrrd" "$T/trunc.nrrd" "$T/trunc.nrrd"
check "truncated gzip nrrd" "$T/truncgz.nrrd" "$T/truncgz.nrrd"
check "nhdr without data" "$T/nodata.nhdr" "$T/nodata.nhdr"
check "nhdr short data" "$T/truncdet.nhdr" "$T/truncdet.nhdr"
check "nrrd bad type" "$T/badtype.nrrd" "$T/badtype.nrrd"
check "nrrd uint32" "$T/uint.nrrd" "$T/uint.nrrd"
check "nrrd size 0" "$T/size0.nrrd" "$T/size0.nrrd"
check "nrrd size 70000" "$T/sizebig.nrrd" "$T/sizebig.nrrd"
check "nrrd 5-D" "$T/dim5.nrrd" "$T/dim5.nrrd"
check "nrrd inf spacing" "$T/spinf.nrrd" "$T/spinf.nrrd"
check "pgm as nrrd" "$T/pgm.nrrd" "$T/pgm.nrrd"
check "short den" "$T/short.den" "$T/short.den"
check "junk den" "$T/junk.den" "$T/junk.den"
check "raw too short" "$T/vol.raw" "$T/vol.raw" --raw 4x3x3:uint8
check "raw offset too far" "$T/vol.raw" "$T/vol.raw" --raw 4x3x2:uint8 --raw-offset 1
check "raw spec 10x10" "$T/vol.raw" "$T/vol.raw" --raw 10x10
check "raw spec 0x1x1" "$T/vol.raw" "$T/vol.raw" --raw 0x1x1:uint8
check "raw spec bad type" "$T/vol.raw" "$T/vol.raw" --raw 10x10x10:foo
check "raw spec bad endian" "$T/vol.raw" "$T/vol.raw" --raw 10x10x10:uint8:middle
check "raw over memory limit" "$T/vol.raw" "$T/vol.raw" --raw 4x3x2:uint8 --max-memory 10
check "demo over memory limit" "demo:shepp-logan:64" demo:shepp-logan:64 --max-memory 1K
check "demo unknown phantom" "demo:nosuch" demo:nosuch
check "--raw without value" "--raw" "$T/vol.raw" --raw
check "--max-memory bad" "--max-memory" "$T/vol.raw" --max-memory lots
check "--max-memory 0" "--max-memory" "$T/vol.raw" --max-memory 0
check "--volume -1" "--volume" "$T/vol.raw" --volume -1
check "--raw-offset bad" "--raw-offset" "$T/vol.raw" --raw 4x3x2:uint8 --raw-offset x

# --- files cut from the real data
if [ -r "$CH2" ]; then
    head -c 100000 "$CH2" >"$T/cut.nii.gz"
    check "truncated nii.gz" "$T/cut.nii.gz" "$T/cut.nii.gz"
    if command -v gzip >/dev/null 2>&1; then
        gzip -dc "$CH2" | head -c 100000 >"$T/cut.nii"
        check "truncated nii" "$T/cut.nii" "$T/cut.nii"
        gzip -dc "$CH2" | head -c 200 >"$T/hdr.nii"
        check "half a header" "$T/hdr.nii" "$T/hdr.nii"
    fi
    check "ch2 over memory limit" "$CH2" "$CH2" --max-memory 1M
    check "ch2 --volume 1" "$CH2" "$CH2" --volume 1
else
    echo "note: $CH2 missing: truncated NIfTI checks use generated files only"
fi
if [ -r "$DEN" ]; then
    head -c 100000 "$DEN" >"$T/cut.den"
    check "truncated den" "$T/cut.den" "$T/cut.den"
fi

echo "$count checks, $fails failed"
[ "$fails" -eq 0 ] || exit 1
exit 0
