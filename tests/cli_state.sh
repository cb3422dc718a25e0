#!/usr/bin/env bash
# shearcast render --save-state / --state (docs/sessions.md): the saved
# session renders the same image byte for byte (ea + Phong, mip, crop and
# clip, a label map with its table beside it, a ParaView colour map file, a
# NIfTI with an orientation and a named view, raw, 16-bit output), also
# after the document moved away from the files it named; options given
# with --state win, wherever they stand; damaged, future and foreign
# documents, unknown handlers and parameters, a missing volume exit 2 with
# a message naming the file and the field; the write is atomic.
set -u
bin=$(realpath "$1")
tmp=${SC_TEST_TMP:-/tmp/sc_cli_state}
rm -rf "$tmp"; mkdir -p "$tmp"
. "$(dirname "${BASH_SOURCE[0]}")/cli_checks.bash"
src=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
tpl=/usr/share/mricron/templates
same() { if cmp -s "$2" "$3"; then pass "$1"; else fail "$1"; fi; }

# roundtrip NAME ARGS...: render with --save-state, render the state, cmp
roundtrip() {
  local name=$1; shift
  rm -f "$tmp/$name".*
  if ! "$bin" render "$@" -o "$tmp/$name.a.png" --save-state "$tmp/$name.json" 2>"$tmp/err"; then
    fail "$name: render --save-state: $(cat "$tmp/err")"; return
  fi
  if ! "$bin" render --state "$tmp/$name.json" -o "$tmp/$name.b.png" 2>"$tmp/err"; then
    fail "$name: render --state: $(cat "$tmp/err")"; return
  fi
  same "$name: the state renders the same image byte for byte" "$tmp/$name.a.png" "$tmp/$name.b.png"
}

python3 - "$tmp/ball.raw" <<'PY'
import struct, sys
n = 32
with open(sys.argv[1], "wb") as f:
    for k in range(n):
        for j in range(n):
            for i in range(n):
                r2 = (i - 14) ** 2 + (j - 17) ** 2 + (k - 15) ** 2
                f.write(struct.pack("<H", 3000 if r2 < 40 else (900 + 20 * i if r2 < 150 else 0)))
PY
small=(--size 72x64)

roundtrip ea_phong demo "${small[@]}" --mode ea --shade phong --view 30,20,5 \
  --set phong.shininess=7.5 --set phong.light_az=33 --window 0.1,0.9 --set ea.termination=1
roundtrip mip demo:marschner-lobb:24 "${small[@]}" --mode mip --view -40,75,10 --zoom 1.7 \
  --pan 0.5,-1.25 --resample nearest
roundtrip crop_clip demo "${small[@]}" --mode ea --tf ramp:0.1,0.6,0.8 --view 20,10,0 \
  --crop 2,50,0,40,5,60 --clip 1,0.2,0,3 --clip 0,0,-1,10
roundtrip raw16 "$tmp/ball.raw" --raw 32x32x32:uint16 --mode xray --gain 0.004 --bit-depth 16 \
  "${small[@]}" --view 10,-30,0 --engine serial
roundtrip tf_file demo "${small[@]}" --mode ea --tf "$src/data/cmap_two.json" --set lut.entry=Warm \
  --view 15,15,0
roundtrip raycast demo "${small[@]}" --mode ea --engine raycast --ray-step 0.7 --view 5,5,5
if "$bin" render demo "${small[@]}" --mode ea --quality 55 -o "$tmp/q.jpg" --save-state "$tmp/q.json" &&
   "$bin" render --state "$tmp/q.json" -o "$tmp/q2.jpg" && grep -q '"quality": 55' "$tmp/q.json"; then
  same "jpeg: --quality is kept" "$tmp/q.jpg" "$tmp/q2.jpg"
else
  fail "jpeg: --quality round trip"
fi
grep -q '"colormap": "\[\|"classify.lut.colormap": "\[' "$tmp/tf_file.json" &&
  pass "tf_file: the colour map file's text is in the document" ||
  fail "tf_file: the colour map is not inline: $(grep colormap "$tmp/tf_file.json")"

if [ -r "$tpl/ch2.nii.gz" ]; then
  roundtrip nifti_named "$tpl/ch2.nii.gz" "${small[@]}" --preset mr-brain --view anterior
  roundtrip nifti_voxel "$tpl/ch2.nii.gz" "${small[@]}" --mode mip --view left --space voxel
  grep -q '"space": "voxel"' "$tmp/nifti_voxel.json" && pass "--space voxel is saved" ||
    fail "--space voxel is not in the document"
  # the named view is saved as its angles
  python3 - "$tmp/nifti_named.json" <<'PY' && pass "a named view is saved as angles" || fail "named view angles"
import json, sys
d = json.load(open(sys.argv[1]))
v = d["camera"]["view"]
sys.exit(0 if len(v) == 3 and all(isinstance(x, float) for x in v) and v != [0.0, 0.0, 0.0] else 1)
PY
else
  echo "skip: $tpl/ch2.nii.gz missing (apt-get install mricron-data)"
fi
if [ -r "$tpl/aal.nii.gz" ] && [ -r "$tpl/aal.nii.txt" ]; then
  if [ -r "$tpl/aal.nii.lut" ]; then
    # the binary .lut beside it (colours; names from the .txt): inline as text too
    cp "$tpl/aal.nii.gz" "$tpl/aal.nii.txt" "$tpl/aal.nii.lut" "$tmp/"
    roundtrip labels_lut "$tmp/aal.nii.gz" "${small[@]}" --mode ea --tf labels --view 200,20,0
    mkdir -p "$tmp/lut"
    mv "$tmp/aal.nii.lut" "$tmp/aal.nii.txt" "$tmp/lut/"
    "$bin" render --state "$tmp/labels_lut.json" -o "$tmp/labels_lut.c.png" &&
      same "labels_lut: the table files gone, the document renders the same" \
        "$tmp/labels_lut.a.png" "$tmp/labels_lut.c.png"
    mv "$tmp/lut/aal.nii.txt" "$tmp/"
  else
    cp "$tpl/aal.nii.gz" "$tpl/aal.nii.txt" "$tmp/"
  fi
  roundtrip labels "$tmp/aal.nii.gz" "${small[@]}" --mode ea --tf labels --view 200,20,0 \
    --set labels.hide=0,2001-2002
  grep -q '"path": "aal.nii.gz"' "$tmp/labels.json" &&
    pass "a volume beside the document is named relative to it" ||
    fail "labels: volume path $(grep '"path"' "$tmp/labels.json")"
  # the document stands alone: its table inline, the volume moved with it
  mkdir -p "$tmp/moved"
  mv "$tmp/aal.nii.txt" "$tmp/aal.nii.lut" "$tmp/moved/" 2>/dev/null
  mv "$tmp/aal.nii.gz" "$tmp/labels.json" "$tmp/moved/"
  "$bin" render --state "$tmp/moved/labels.json" -o "$tmp/labels.c.png" &&
    same "labels: the moved document renders the same (the table inline)" \
      "$tmp/labels.a.png" "$tmp/labels.c.png"
  mv "$tmp/moved/labels.json" "$tmp/labels.json"
  expect_error "missing volume names the path" "volume.path: '$tmp/aal.nii.gz'" \
    "$bin" render --state "$tmp/labels.json" -o "$tmp/x.png"
else
  echo "skip: $tpl/aal.nii.gz missing"
fi

# a volume elsewhere is named by its absolute path
mkdir -p "$tmp/sub"
"$bin" render "$tmp/ball.raw" --raw 32x32x32:uint16 "${small[@]}" -o "$tmp/sub/b.png" \
  --save-state "$tmp/sub/abs.json"
grep -q "\"path\": \"$tmp/ball.raw\"" "$tmp/sub/abs.json" &&
  pass "a volume outside the document's folder is absolute" ||
  fail "absolute path: $(grep '"path"' "$tmp/sub/abs.json")"
(cd "$tmp/sub" && "$bin" render --state abs.json -o b2.png) &&
  same "from another working folder" "$tmp/sub/b.png" "$tmp/sub/b2.png"

# ---- precedence: the document first, the options given win -------------
s=$tmp/ea_phong.json
"$bin" render --state "$s" --view 100,0,0 --size 50x40 -o "$tmp/o1.png" &&
  "$bin" render --view 100,0,0 --state "$s" --size 50x40 -o "$tmp/o1b.png" &&
  "$bin" render demo --size 50x40 --mode ea --shade phong --view 100,0,0 --set phong.shininess=7.5 \
    --set phong.light_az=33 --window 0.1,0.9 --set ea.termination=1 -o "$tmp/o2.png" &&
  same "--view/--size override the state" "$tmp/o1.png" "$tmp/o2.png" &&
  same "before or after --state" "$tmp/o1.png" "$tmp/o1b.png"
"$bin" render --state "$s" --mode mip -o "$tmp/o3.png" &&
  "$bin" render demo "${small[@]}" --mode mip --shade phong --view 30,20,5 --set phong.shininess=7.5 \
    --set phong.light_az=33 --window 0.1,0.9 --set ea.termination=1 -o "$tmp/o4.png" &&
  same "--mode overrides the state's handler" "$tmp/o3.png" "$tmp/o4.png"
"$bin" render --state "$s" --set phong.shininess=40 -o "$tmp/o5.png" &&
  "$bin" render demo "${small[@]}" --mode ea --shade phong --view 30,20,5 --set phong.shininess=40 \
    --set phong.light_az=33 --window 0.1,0.9 --set ea.termination=1 -o "$tmp/o6.png" &&
  same "--set overrides the state's parameter" "$tmp/o5.png" "$tmp/o6.png"
"$bin" render --state "$s" demo:shepp-logan:32 -o "$tmp/o7.png" &&
  "$bin" render demo:shepp-logan:32 "${small[@]}" --mode ea --shade phong --view 30,20,5 \
    --set phong.shininess=7.5 --set phong.light_az=33 --window 0.1,0.9 --set ea.termination=1 \
    -o "$tmp/o8.png" &&
  same "IN overrides the state's volume" "$tmp/o7.png" "$tmp/o8.png"
"$bin" render --state "$s" --preset xray -o "$tmp/o9.png" &&
  "$bin" render demo "${small[@]}" --shade phong --view 30,20,5 --set phong.shininess=7.5 \
    --set phong.light_az=33 --set ea.termination=1 --preset xray -o "$tmp/o10.png" &&
  same "--preset over the state" "$tmp/o9.png" "$tmp/o10.png"

# a hand-written document: only what differs from the defaults
cat >"$tmp/min.json" <<EOF
{"format": "shearcast-session", "version": 1, "volume": {"path": "demo"},
 "camera": {"view": [25, 10]}, "image": {"size": [72, 64]},
 "handlers": {"integrate": "ea"}, "params": {"integrate.ea.termination": 1}}
EOF
"$bin" render --state "$tmp/min.json" -o "$tmp/m1.png" &&
  "$bin" render demo --size 72x64 --view 25,10 --mode ea --set ea.termination=1 -o "$tmp/m2.png" &&
  same "a minimal document: the rest at the render command's defaults" "$tmp/m1.png" "$tmp/m2.png"

# ---- bad documents: exit 2, the file and the field ---------------------
head -c 700 "$s" >"$tmp/trunc.json"
expect_error "truncated document" "$tmp/trunc.json: not a session document: line" \
  "$bin" render --state "$tmp/trunc.json" -o "$tmp/x.png"
: >"$tmp/empty.json"
expect_error "empty document" "$tmp/empty.json: not a session document" \
  "$bin" render --state "$tmp/empty.json" -o "$tmp/x.png"
sed 's/"version": 1/"version": 2/' "$s" >"$tmp/v2.json"
expect_error "future version" "$tmp/v2.json: version 2: a later shearcast wrote it" \
  "$bin" render --state "$tmp/v2.json" -o "$tmp/x.png"
sed 's/"format": "shearcast-session"/"format": "paraview-state"/' "$s" >"$tmp/fmt.json"
expect_error "wrong format" "$tmp/fmt.json: format: expected \"shearcast-session\"" \
  "$bin" render --state "$tmp/fmt.json" -o "$tmp/x.png"
echo '[1, 2]' >"$tmp/arr.json"
expect_error "not an object" "$tmp/arr.json: not a session document: expected a JSON object" \
  "$bin" render --state "$tmp/arr.json" -o "$tmp/x.png"
sed 's/"integrate": "ea"/"integrate": "eaa"/' "$s" >"$tmp/h.json"
expect_error "unknown handler" "$tmp/h.json: handlers.integrate: unknown handler 'eaa' (valid:" \
  "$bin" render --state "$tmp/h.json" -o "$tmp/x.png"
sed 's/"shade.phong.shininess"/"shade.phong.shine"/' "$s" >"$tmp/p.json"
expect_error "unknown parameter" "$tmp/p.json: params.shade.phong.shine: phong has no parameter 'shine'" \
  "$bin" render --state "$tmp/p.json" -o "$tmp/x.png"
sed 's/"shade.phong.shininess": 7.5/"shade.phong.shininess": 1e9/' "$s" >"$tmp/r.json"
expect_error "parameter out of range" "$tmp/r.json: params.shade.phong.shininess: phong.shininess:" \
  "$bin" render --state "$tmp/r.json" -o "$tmp/x.png"
# edit OUT PYTHON: the document $s with d changed by PYTHON, into OUT
edit() { python3 -c "import json, sys; d = json.load(open(sys.argv[1])); $2; json.dump(d, open(sys.argv[2], 'w'))" "$s" "$1"; }
edit "$tmp/t.json" 'd["image"]["size"] = "72x64"' 
expect_error "a wrong type" "$tmp/t.json: image.size: expected [w, h]" \
  "$bin" render --state "$tmp/t.json" -o "$tmp/x.png"
sed 's/"camera": {/"camera": {"fov": 30, /' "$s" >"$tmp/u.json"
expect_error "an unknown member" "$tmp/u.json: camera: 'fov': unknown member (valid: view, pan, zoom)" \
  "$bin" render --state "$tmp/u.json" -o "$tmp/x.png"
sed 's/"params": {/"params": {"x": [1], /' "$s" >"$tmp/w.json"
expect_error "a parameter that is not a scalar" "$tmp/w.json: params.x: expected a number" \
  "$bin" render --state "$tmp/w.json" -o "$tmp/x.png"
expect_error "no such document" "$tmp/none.json: No such file" \
  "$bin" render --state "$tmp/none.json" -o "$tmp/x.png"
python3 -c "import sys; sys.stdout.write(' ' * (5 << 20))" >"$tmp/huge.json"
expect_error "a huge document" "over the limit of 4194304" \
  "$bin" render --state "$tmp/huge.json" -o "$tmp/x.png"

# ---- the write is atomic ----------------------------------------------
expect_error "a folder that does not exist: named" "$tmp/nodir/s.json" \
  "$bin" render demo --size 8x8 -o "$tmp/x.png" --save-state "$tmp/nodir/s.json"
[ ! -e "$tmp/nodir" ] && pass "nothing made for a missing folder" || fail "nodir exists"
mkdir -p "$tmp/isdir/x"
expect_error "a folder in the way" "$tmp/isdir: cannot write" \
  "$bin" render demo --size 8x8 -o "$tmp/x.png" --save-state "$tmp/isdir"
[ -z "$(ls -A "$tmp" | grep '\.tmp\.')" ] && pass "no temporary file left" ||
  fail "temporary files left: $(ls "$tmp" | grep '\.tmp\.')"
edit "$tmp/t2.json" 'd["engine"]["threads"] = 2.5'
expect_error "a real for an integer" "$tmp/t2.json: engine.threads: expected an integer 0..1024 or null" \
  "$bin" render --state "$tmp/t2.json" -o "$tmp/x.png"
edit "$tmp/t3.json" 'd["camera"]["view"] = [1, 2, 3, 4]'
expect_error "a view of four angles" "$tmp/t3.json: camera.view: expected [az, el, roll]" \
  "$bin" render --state "$tmp/t3.json" -o "$tmp/x.png"
edit "$tmp/t4.json" 'del d["volume"]["path"]'
expect_error "no volume path" "$tmp/t4.json: volume.path: missing" \
  "$bin" render --state "$tmp/t4.json" -o "$tmp/x.png"
edit "$tmp/t5.json" 'd["handlers"]["light"] = "phong"'
expect_error "an unknown stage" "$tmp/t5.json: handlers.light: unknown stage" \
  "$bin" render --state "$tmp/t5.json" -o "$tmp/x.png"
edit "$tmp/t6.json" 'd["engine"]["name"] = "gpu"'
expect_error "an unknown engine" "$tmp/t6.json: engine.name: " \
  "$bin" render --state "$tmp/t6.json" -o "$tmp/x.png"

# a failing write (the file size limit: EFBIG once SIGXFSZ is ignored)
# leaves the file there before untouched, and no temporary file
echo "before" >"$tmp/keep.json"
(trap '' XFSZ; ulimit -f 1; "$bin" render demo --size 8x8 -o "$tmp/k.png" \
  --save-state "$tmp/keep.json") 2>"$tmp/err"; rc=$?
if [ $rc -eq 2 ] && grep -q "$tmp/keep.json: cannot write" "$tmp/err" &&
   [ "$(cat "$tmp/keep.json")" = before ]; then
  pass "a failed write leaves the old file as it was: $(cat "$tmp/err")"
else
  fail "failed write: exit $rc, $(cat "$tmp/err"), file: $(head -c 40 "$tmp/keep.json")"
fi
[ -z "$(ls -A "$tmp" | grep 'keep.json.tmp')" ] && pass "and no temporary file" ||
  fail "temporary file left after EFBIG"
if [ "$(id -u)" != 0 ]; then
  mkdir -p "$tmp/ro"; chmod 555 "$tmp/ro"
  expect_error "a read-only folder" "$tmp/ro/s.json: cannot write" \
    "$bin" render demo --size 8x8 -o "$tmp/x.png" --save-state "$tmp/ro/s.json"
  chmod 755 "$tmp/ro"
  [ -z "$(ls -A "$tmp/ro")" ] && pass "nothing left in the read-only folder" || fail "ro folder"
fi

# ---- help --------------------------------------------------------------
"$bin" render --help | grep -q -- "--save-state FILE" && "$bin" render --help | grep -q -- "--state FILE" &&
  pass "render --help lists --state and --save-state" || fail "render --help"

[ "$fails" -eq 0 ] && echo "all passed" || { echo "$fails failed"; exit 1; }
