#!/usr/bin/env bash
# Interaction latency on loopback (issue 5's benchmark; not a test):
# camera change -> decoded frame in the client, JPEG (interactive) and PNG
# (still) frames, 512x512, median and 95th percentile, for the real brain
# in mip and ea.  Starts its own server (--threads as given, default all
# cores) and stops it.  Prints one JSON line per case and writes them to
# OUT (default out/latency.json).
#   bench/latency.sh [build/shearcast] [N frames, default 100] [OUT]
set -eu
SC=${1:-build/shearcast}
N=${2:-100}
OUT=${3:-out/latency.json}
brain=${SC_BRAIN:-/usr/share/mricron/templates/ch2.nii.gz}
[ -r "$brain" ] || { echo "latency: $brain missing (apt-get install mricron-data)"; exit 1; }
tmp=$(mktemp -d)
trap 'kill $pid 2>/dev/null; rm -rf "$tmp"' EXIT
cp "$brain" "$tmp/ch2.nii.gz"
"$SC" serve --port 0 --data "$tmp" >"$tmp/url" 2>/dev/null &
pid=$!
for _ in $(seq 100); do [ -s "$tmp/url" ] && break; sleep 0.1; done
url=$(head -1 "$tmp/url")
mkdir -p "$(dirname "$OUT")"
: >"$OUT"
for mode in mip "ea --tf ramp:0.3,0.9,0.1 --set ea.termination=0.99"; do
  # shellcheck disable=SC2086
  line=$("$SC" client "$url" --open ch2.nii.gz --size 512x512 --mode $mode --latency "$N")
  label=${mode%% *}
  echo "{\"case\": \"ch2 512x512 $label\", \"cores\": $(nproc), ${line#\{}" | tee -a "$OUT"
done
