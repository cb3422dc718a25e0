#!/usr/bin/env bash
# shearcast bench, in its hidden --tiny mode (a 48^3 phantom, 128x128, no
# real volumes, no anchors): it runs, writes bench.json with the documented
# keys (bench/README.md) and bench.txt, honours --cases, and rejects bad
# options with exit status 2.  Nothing here depends on timings.
#   tests/cli_bench.sh path/to/shearcast
set -u
SC=${1:?usage: cli_bench.sh path/to/shearcast}
TMP=${SC_TEST_TMP:-$(mktemp -d)}
mkdir -p "$TMP"
fail=0
bad() { echo "FAIL: $*"; fail=1; }
PY=$(command -v python3 || true)

# 1. The whole tiny suite (every section but the anchors), no plots.
out="$TMP/all"
rm -rf "$out"
"$SC" bench --tiny --quick --frames 2 --threads-max 2 --no-anchors --no-plot \
  --out "$out" >"$TMP/all.log" 2>&1 || { bad "bench --tiny exit $?"; cat "$TMP/all.log"; }
[ -s "$out/bench.json" ] || bad "no $out/bench.json"
[ -s "$out/bench.txt" ] || bad "no $out/bench.txt"
grep -q "Per-handler breakdown" "$TMP/all.log" || bad "no per-handler table on the console"
grep -Eq "^  frontal/ea-lit +[0-9.]+ +[0-9.]+ +[0-9.]+ " "$TMP/all.log" \
  || bad "no frontal/ea-lit row with numbers in the headline"
grep -q "sweep of 36 azimuths" "$TMP/all.log" || bad "no sweep table on the console"
grep -q "bench.json" "$TMP/all.log" || bad "the console does not say where the JSON is"

if [ -n "$PY" ] && [ -s "$out/bench.json" ]; then
  "$PY" - "$out/bench.json" <<'EOF' || bad "bench.json content (above)"
import json, sys
d = json.load(open(sys.argv[1]))
errs = []
def need(obj, keys, where):
    for k in keys:
        if k not in obj:
            errs.append("%s: no key %r" % (where, k))
need(d, ["schema", "version", "command", "date", "host", "settings", "volumes", "cases",
         "sweep", "anchors", "goals", "peak_rss_kib", "total_s", "plots"], "top")
if d.get("schema") != "shearcast-bench/1":
    errs.append("schema %r" % d.get("schema"))
need(d["settings"], ["frames", "threads_max", "image", "engines", "tf", "termination"],
     "settings")
if [v["name"] for v in d["volumes"]] != ["tiny"]:
    errs.append("volumes %r" % [v["name"] for v in d["volumes"]])
ids = [c["id"] for c in d["cases"]]
# 2 views x 3 modes x 2 resamplers, the termination=1 case, and the lit and
# sharp modes (ea-lit, ea-mr, ea-mr-lit, ea-iso) at 2 views, bilinear
if len(ids) != 21 or len(set(ids)) != 21:
    errs.append("%d cases: %r" % (len(ids), ids))
byid = {c["id"]: c for c in d["cases"]}
want_modes = {"ea-lit": ("phong", "ramp:0.156863,0.784314,1"), "ea-mr": ("none", "mr-default"),
              "ea-mr-lit": ("phong", "mr-default"), "ea-iso": ("none", "ramp:0.3,0.45,1")}
for view in ("frontal", "diagonal"):
    for variant, (shade, tf) in want_modes.items():
        cid = "tiny/%s/%s/bilinear" % (view, variant)
        c = byid.get(cid)
        if not c:
            errs.append("no case " + cid)
            continue
        if (c.get("mode"), c.get("variant"), c.get("shade"), c.get("tf")) != ("ea", variant, shade, tf):
            errs.append("%s: mode %r variant %r shade %r tf %r" % (cid, c.get("mode"),
                        c.get("variant"), c.get("shade"), c.get("tf")))
        for r in c["runs"]:
            med = r.get("frame_ms", {}).get("median")
            if not isinstance(med, (int, float)) or not med > 0:
                errs.append("%s %s: frame_ms.median %r" % (cid, r.get("engine"), med))
            if shade == "phong" and r.get("handlers") and \
                    r["handlers"]["stages"]["shade"]["handler"] != "phong":
                errs.append("%s %s: the shade stage is %r, not phong" % (cid, r.get("engine"),
                            r["handlers"]["stages"]["shade"]["handler"]))
    if "tiny/%s/ea-lit/nearest" % view in byid:
        errs.append("ea-lit runs nearest too; it is bilinear only")
engines = [e["name"] for e in d["settings"]["engines"]]
threaded = [e["name"] for e in d["settings"]["engines"] if e["threaded"]]
if "serial" not in engines or "threads" not in engines:
    errs.append("engines %r" % engines)
want_runs = 1 * engines.count("serial") + 2 * len(threaded)
for c in d["cases"]:
    need(c, ["id", "volume", "view_name", "view", "mode", "resample", "warp", "runs"], c["id"])
    if len(c["runs"]) != want_runs:
        errs.append("%s: %d runs, want %d" % (c["id"], len(c["runs"]), want_runs))
    for r in c["runs"]:
        where = "%s %s x%d" % (c["id"], r.get("engine"), r.get("threads", 0))
        need(r, ["engine", "threads", "frames", "frame_ms", "samples", "samples_per_s",
                 "tf_change_ms", "speedup_vs_serial", "speedup_vs_1thread", "handlers"], where)
        fm = r.get("frame_ms", {})
        need(fm, ["median", "min", "max", "q1", "q3", "iqr", "n"], where + " frame_ms")
        if fm.get("n") != 2:
            errs.append(where + ": frame_ms.n %r" % fm.get("n"))
        if not (fm.get("min", -1) <= fm.get("median", -2) <= fm.get("max", -3)):
            errs.append(where + ": min <= median <= max fails: %r" % fm)
        if r.get("samples", 0) <= 0:
            errs.append(where + ": no samples")
        if (c["mode"] == "ea") != (r.get("tf_change_ms") is not None):
            errs.append(where + ": tf_change_ms only and always for ea")
        h = r.get("handlers")
        if c["view_name"] in ("frontal", "diagonal"):
            if not h:
                errs.append(where + ": no handler breakdown")
            else:
                need(h, ["frames", "frame_ms", "stages", "setup_ms", "setup_pct",
                         "overhead_ms", "overhead_pct"], where + " handlers")
                need(h.get("stages", {}), ["resample", "classify", "shade", "integrate",
                                           "warp"], where + " stages")
if len(d["sweep"]) != 2:
    errs.append("%d sweeps, want 2 (ea, mip)" % len(d["sweep"]))
for s in d["sweep"]:
    need(s, ["id", "mode", "engine", "azimuth", "by_threads"], "sweep")
    if s.get("azimuth") != list(range(0, 360, 10)):
        errs.append("sweep azimuths %r" % s.get("azimuth"))
    if [t["threads"] for t in s.get("by_threads", [])] != [1, 2]:
        errs.append("sweep thread counts")
    for t in s.get("by_threads", []):
        if len(t["median_ms"]) != 36 or any(x is None or x <= 0 for x in t["median_ms"]):
            errs.append("sweep %s: median_ms %r" % (s["mode"], t["median_ms"]))
if d["anchors"].get("enabled") or d["anchors"].get("cases"):
    errs.append("anchors ran with --no-anchors")
for e in errs:
    print("  " + e)
sys.exit(1 if errs else 0)
EOF
else
  [ -n "$PY" ] || echo "note: no python3, bench.json not parsed"
fi

# 2. --cases: only the matching cases, none of the sweep.
out="$TMP/some"
rm -rf "$out"
"$SC" bench --tiny --frames 1 --threads-max 1 --no-anchors --no-plot \
  --cases 'tiny/frontal/mip/*,diagonal/ea/bilinear' --out "$out" >"$TMP/some.log" 2>&1 \
  || { bad "bench --cases exit $?"; cat "$TMP/some.log"; }
if [ -n "$PY" ] && [ -s "$out/bench.json" ]; then
  "$PY" - "$out/bench.json" <<'EOF' || bad "--cases selection (above)"
import json, sys
d = json.load(open(sys.argv[1]))
ids = sorted(c["id"] for c in d["cases"])
want = ["tiny/diagonal/ea/bilinear", "tiny/frontal/mip/bilinear", "tiny/frontal/mip/nearest"]
ok = ids == want and d["sweep"] == []
if not ok:
    print("  cases %r, sweep %d; want %r and no sweep" % (ids, len(d["sweep"]), want))
sys.exit(0 if ok else 1)
EOF
fi

# 3. --opt=value is --opt value.
out="$TMP/eq"
rm -rf "$out"
"$SC" bench --tiny --frames=1 --threads-max=1 --no-anchors --no-plot \
  --cases=tiny/frontal/mip/nearest --out="$out" >"$TMP/eq.log" 2>&1 \
  || { bad "bench --opt=value exit $?"; cat "$TMP/eq.log"; }
grep -q "frontal/mip/nearest" "$TMP/eq.log" || bad "--cases=...: no frontal/mip/nearest row"

# 4. Bad options: exit 2 with one line naming the option.  Flags take the
# project's bool values like every command's (--quick=false), nothing else.
expect2() {
  local what=$1; shift
  "$SC" bench "$@" >"$TMP/err.out" 2>"$TMP/err.txt"
  local rc=$?
  [ $rc = 2 ] || bad "$what: exit $rc, want 2"
  grep -q "shearcast: bench" "$TMP/err.txt" || bad "$what: message '$(cat "$TMP/err.txt")'"
}
expect2 "unknown option" --tiny --bogus
expect2 "--frames 0" --tiny --frames 0
expect2 "--frames x" --tiny --frames x
expect2 "--threads-max 0" --tiny --threads-max 0
expect2 "--frames without value" --tiny --frames
expect2 "--engines nope" --tiny --engines serial,nope
expect2 "--size 0x5" --tiny --size 0x5
expect2 "--out unwritable" --tiny --out /proc/no/such/dir
expect2 "a flag with a non-bool value" --tiny --quick=maybe
expect2 "--frames=0" --tiny --frames=0
expect2 "--out without value" --tiny --out --frames 1
expect2 "--anchor-timeout 0" --tiny --anchor-timeout 0
expect2 "an operand" --tiny extra

# 4b. The help: exit 0, the options listed (sc_option_help), --tiny hidden.
"$SC" bench --help >"$TMP/help.txt" 2>&1 || bad "bench --help exit $?"
grep -q -- "--threads-max N" "$TMP/help.txt" || bad "bench --help: no --threads-max"
grep -q -- "--tiny" "$TMP/help.txt" && bad "bench --help lists the hidden --tiny"
"$SC" bench --mpi --help >"$TMP/help.txt" 2>&1 || bad "bench --mpi --help exit $?"
grep -q -- "--mpi-composite auto|direct|swap" "$TMP/help.txt" || bad "bench --mpi --help: no --mpi-composite"

# 5. bench/goals.json (the goals and paths) is checked before anything runs.
mkdir -p "$TMP/src/bench"
echo '{"paths": {}, "goals": {}}' >"$TMP/src/bench/goals.json"
SC_SOURCE_DIR="$TMP/src" expect2 "goals.json without paths" --tiny --no-plot --out "$TMP/g"
grep -q "goals.json: paths.ch2" "$TMP/err.txt" || bad "goals.json message '$(cat "$TMP/err.txt")'"

# 6. The lit anchor case on the real brain (skipped without it): ours has a
# finite median, VolPack shaded reports a time (or "missing" when
# volpack_anchor is not built), VTK is "absent" (vtk_anchor.py is unshaded).
CH2=/usr/share/mricron/templates/ch2.nii.gz
if [ -r "$CH2" ] && [ -n "$PY" ]; then
  out="$TMP/lit"
  rm -rf "$out"
  "$SC" bench --quick --frames 1 --threads-max 1 --engines threads --no-plot \
    --cases ch2-256/frontal/ea-lit/anchor --out "$out" >"$TMP/lit.log" 2>&1 \
    || { bad "bench lit anchor exit $?"; cat "$TMP/lit.log"; }
  grep -q "VolPack shaded" "$TMP/lit.log" || bad "no 'VolPack shaded' row on the console"
  if [ -s "$out/bench.json" ]; then
    "$PY" - "$out/bench.json" <<'EOF' || bad "lit anchor case (above)"
import json, math, sys
d = json.load(open(sys.argv[1]))
errs = []
def finite(x):
    return isinstance(x, (int, float)) and math.isfinite(x) and x > 0
cs = d["anchors"]["cases"]
if [c["id"] for c in cs] != ["ch2-256/frontal/ea-lit/anchor"] or d["cases"]:
    errs.append("anchor cases %r, cases %d" % ([c["id"] for c in cs], len(d["cases"])))
for c in cs:
    if (c.get("variant"), c.get("shade")) != ("ea-lit", "phong"):
        errs.append("variant %r shade %r" % (c.get("variant"), c.get("shade")))
    if not finite(c["ours"]["frame_ms"]["median"]):
        errs.append("ours: frame_ms.median %r" % c["ours"]["frame_ms"]["median"])
    vp = c["volpack"]
    if vp["status"] == "ok":
        if not finite(vp["frame_ms"]["median"]) or not vp["rounds"] or \
                not all(r.get("shade") is True for r in vp["rounds"]):
            errs.append("volpack ok without a shaded time: %r" % vp)
        if not finite(c["ratio"]["volpack"]["ours_over_theirs"]):
            errs.append("no ours/VolPack ratio: %r" % c["ratio"])
    elif vp["status"] != "missing":
        errs.append("volpack status %r: %r" % (vp["status"], vp.get("why")))
    if c["vtk"]["status"] != "absent":
        errs.append("vtk status %r, want absent" % c["vtk"]["status"])
names = [g["goal"] for g in d["goals"]]
for want in ("frontal lit ea frame / unlit ea frame", "frontal lit: VolPack shaded frame / ours"):
    if want not in names:
        errs.append("no goal %r" % want)
for g in d["goals"]:
    if g["goal"] == "frontal lit: VolPack shaded frame / ours" and cs and \
            cs[0]["volpack"]["status"] == "ok" and not finite(g["value"]):
        errs.append("goal %r not measured" % g["goal"])
for e in errs:
    print("  " + e)
sys.exit(1 if errs else 0)
EOF
  fi
else
  echo "note: $CH2 or python3 missing; the lit anchor case not tested"
fi

[ $fail = 0 ] && echo "ok: shearcast bench"
exit $fail
