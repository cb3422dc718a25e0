#!/usr/bin/env bash
# shearcast info: text and JSON output on the ch2 template and on raw files
# generated here.  Usage: cli_info.sh PATH/TO/shearcast
# Exit 0 pass, 1 fail, 77 skip (ch2 missing outside CI: the raw checks
# still run first).
set -u
SC=${1:?usage: cli_info.sh SHEARCAST}
T=${SC_TEST_TMP:-/tmp/sc_cli_info}
mkdir -p "$T" || { echo "FAIL: cannot create $T"; exit 1; }
CH2=/usr/share/mricron/templates/ch2.nii.gz
fails=0
skipped=0

pass() { echo "ok   $1"; }
fail() { echo "FAIL $1"; fails=$((fails + 1)); }

# run NAME EXPECTED_STATUS ARGS... : runs "$SC" ARGS, keeps $T/out, $T/err
run() {
    local name=$1 want=$2
    shift 2
    "$SC" "$@" >"$T/out" 2>"$T/err"
    local st=$?
    if [ "$st" -ne "$want" ]; then
        fail "$name: exit status $st, expected $want ($(head -c 300 "$T/err"))"
        return 1
    fi
    return 0
}

# has NAME LINE : the last output contains LINE exactly
has() {
    if grep -qxF -- "$2" "$T/out"; then pass "$1: '$2'"
    else fail "$1: no line '$2' in: $(tr '\n' '|' <"$T/out")"; fi
}

# le16 / be16 VALUE: two bytes of a signed 16-bit integer
le16() { local v=$(( $1 & 0xffff )); printf "\\x$(printf %02x $((v & 255)))\\x$(printf %02x $((v >> 8)))"; }
be16() { local v=$(( $1 & 0xffff )); printf "\\x$(printf %02x $((v >> 8)))\\x$(printf %02x $((v & 255)))"; }

# --- a generated raw file: 4x3x2 int16, values 100*i - 1000 (-1000..1300)
: >"$T/vol_le.raw"
: >"$T/vol_be.raw"
printf 'HEADER16BYTES...' >"$T/vol_off.raw"
for i in $(seq 0 23); do
    le16 $((100 * i - 1000)) >>"$T/vol_le.raw"
    be16 $((100 * i - 1000)) >>"$T/vol_be.raw"
    le16 $((100 * i - 1000)) >>"$T/vol_off.raw"
done

if run "raw le" 0 info "$T/vol_le.raw" --raw 4x3x2:int16; then
    has "raw le" "file:        $T/vol_le.raw"
    has "raw le" "format:      raw"
    has "raw le" "dims:        4 x 3 x 2"
    has "raw le" "type:        int16"
    has "raw le" "spacing:     1 x 1 x 1"
    has "raw le" "range:       -1000 1300"
    has "raw le" "scaling:     slope 1, inter 0"
    has "raw le" "memory:      48 bytes (0.00 MiB)"
    has "raw le" "orientation: unknown"
fi
if run "raw be" 0 info --raw=4x3x2:i16:be "$T/vol_be.raw"; then
    has "raw be" "range:       -1000 1300"
fi
if run "raw offset" 0 info "$T/vol_off.raw" --raw 4x3x2:int16:le --raw-offset 16; then
    has "raw offset" "range:       -1000 1300"
fi
if run "raw as uint16" 0 info "$T/vol_le.raw" --raw 4x3x2:uint16; then
    # -100 as uint16 is 65436, the largest
    has "raw as uint16" "range:       0 65436"
fi

# JSON: one object with the same fields
if run "raw json" 0 info --json "$T/vol_le.raw" --raw 4x3x2:int16; then
    if command -v python3 >/dev/null 2>&1; then
        if python3 - "$T/out" "$T/vol_le.raw" <<'EOF'
import json, sys
o = json.load(open(sys.argv[1]))
assert o["file"] == sys.argv[2], o["file"]
assert o["format"] == "raw"
assert o["dims"] == [4, 3, 2], o["dims"]
assert o["type"] == "int16"
assert o["spacing"] == [1, 1, 1]
assert o["range"] == {"min": -1000, "max": 1300}, o["range"]
assert o["scaling"] == {"slope": 1, "inter": 0}
assert o["bytes"] == 48 and abs(o["mib"] - 48 / 1048576) < 1e-12
assert o["orientation"] == ""
EOF
        then pass "raw json: fields"; else fail "raw json: fields: $(cat "$T/out")"; fi
    else
        grep -q '"dims"' "$T/out" && grep -q '"int16"' "$T/out" &&
            pass "raw json: fields (grep)" || fail "raw json: $(cat "$T/out")"
    fi
fi

# demo phantoms
if run "demo" 0 info demo:shepp-logan:16; then
    has "demo" "format:      demo"
    has "demo" "dims:        16 x 16 x 16"
fi

# help and usage errors
if run "--help" 0 info --help; then
    grep -q 'usage: shearcast info' "$T/out" && grep -q -- '--max-memory' "$T/out" &&
        pass "--help: usage with load options" || fail "--help: $(head -3 "$T/out")"
fi
run "no file" 2 info && pass "no file: exit 2"
run "unknown option" 2 info --frobnicate "$T/vol_le.raw" &&
    grep -q -- '--frobnicate' "$T/err" && pass "unknown option: exit 2, named"
run "two files" 2 info "$T/vol_le.raw" "$T/vol_be.raw" --raw 4x3x2:int16 &&
    pass "two files: exit 2"

# --- the ch2 template
if [ -r "$CH2" ]; then
    if run "ch2" 0 info "$CH2"; then
        has "ch2" "file:        $CH2"
        has "ch2" "format:      nifti1"
        has "ch2" "dims:        181 x 217 x 181"
        has "ch2" "type:        uint8"
        has "ch2" "spacing:     1 x 1 x 1"
        has "ch2" "range:       0 254"
        has "ch2" "scaling:     slope 1, inter 0"
        has "ch2" "memory:      7109137 bytes (6.78 MiB)"
        has "ch2" "orientation: RAS"
    fi
    if run "ch2 json" 0 info "$CH2" --json; then
        if command -v python3 >/dev/null 2>&1; then
            python3 -c '
import json, sys
o = json.load(open(sys.argv[1]))
assert o["dims"] == [181, 217, 181] and o["type"] == "uint8"
assert o["format"] == "nifti1" and o["orientation"] == "RAS"
assert o["range"]["min"] == 0 and o["range"]["max"] == 254
assert o["bytes"] == 7109137
' "$T/out" && pass "ch2 json: fields" || fail "ch2 json: $(head -c 400 "$T/out")"
        else
            grep -q '181' "$T/out" && pass "ch2 json (grep)" || fail "ch2 json"
        fi
    fi
    if run "ch2 --max-memory" 2 info "$CH2" --max-memory 1M; then
        grep -q 'memory limit' "$T/err" && pass "ch2 --max-memory 1M refused" ||
            fail "ch2 --max-memory: $(cat "$T/err")"
    fi
    run "ch2 --max-memory 7M" 0 info "$CH2" --max-memory 7M &&
        pass "ch2 --max-memory 7M loads"
else
    echo "skip ch2 checks: $CH2 missing (package mricron-data)"
    skipped=1
fi

if [ "$fails" -ne 0 ]; then
    echo "$fails check(s) failed"
    exit 1
fi
if [ "$skipped" -ne 0 ]; then
    if [ -n "${CI:-}" ]; then echo "FAIL: data missing and CI is set"; exit 1; fi
    exit 77
fi
echo "all info checks passed"
exit 0
