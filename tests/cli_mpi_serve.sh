#!/usr/bin/env bash
# mpirun -n N shearcast serve: rank 0 serves, every rank renders
# (mpi-columns).  For 1, 2 and 3 ranks, still frames fetched with
# shearcast client are byte for byte the serial engine's PNG (the
# columns engine is bit-identical to serial), for an uncompressed NIfTI
# read by offset (no rank holds it), a big-endian raw file, and a phantom
# rank 0 reads and scatters; the clients run one after the other on
# different volumes, so the ranks reload between sessions.  SIGTERM to
# mpirun stops rank 0 cleanly ("stopped"), which releases the others.
#   tests/cli_mpi_serve.sh path/to/shearcast
set -u
SC=${1:?usage: cli_mpi_serve.sh path/to/shearcast}
mkdir -p "${SC_TEST_TMP:-/tmp}"
TMP=$(mktemp -d "${SC_TEST_TMP:-/tmp}/run.XXXXXX") || exit 1
trap 'rm -rf "$TMP"; [ -n "${mpid:-}" ] && kill $mpid 2>/dev/null' EXIT
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
cd "$TMP" || exit 1

ENGINE=mpi-columns
. "$HERE/mpi_setup.bash"

mkdir data
cp v.nii data/v.nii
tail -c +8 v.raw > data/v.raw   # without mpi_setup's 7-byte header

cases=(
  "v.nii|--mode mip --size 97x83"
  "v.raw|--raw 29x23x17:uint16:be --mode ea --tf ramp:0.2,0.9,0.3 --set ea.sampling=slice --view 30,20,0 --size 64x50"
  "v.nii|--mode xray --view 89,0,0 --size 61x61"
  "demo:marschner-lobb:37|--mode mip --view 20,70,0 --size 70x70"
  "v.raw|--raw 29x23x17:uint16:be --mode minip --view 0,90,0 --size 50x40"
)
for n in 1 2 3; do
  rm -f url.txt
  # no timeout wrapper: the server runs until the SIGTERM below
  mpirun --oversubscribe -n $n "$SC" serve --port 0 --data data >url.txt 2>serr.txt &
  mpid=$!
  for _ in $(seq 150); do [ -s url.txt ] && break; sleep 0.2; done
  url=$(head -1 url.txt)
  case "$url" in http://127.0.0.1:*) ;; *) bad "-n $n: no URL ($(cat serr.txt))"; kill $mpid; continue ;; esac
  for c in "${cases[@]}"; do
    vol=${c%%|*}; opts=${c#*|}
    src=data/$vol; case $vol in demo*) src=$vol ;; esac
    ropts=$(printf '%s' "$opts" | sed 's/--raw [^ ]*//')
    raw=(); case $opts in *--raw*) raw=(--raw 29x23x17:uint16:be) ;; esac
    # shellcheck disable=SC2086
    if ! "$SC" client "$url" --open "$vol" "${raw[@]}" $ropts -o c.png --timeout 60 2>cerr.txt; then
      bad "-n $n $vol $opts: client: $(cat cerr.txt)"
    elif ! "$SC" render "$src" "${raw[@]}" $ropts -o r.png --engine serial 2>rerr.txt; then
      bad "-n $n $vol: render: $(cat rerr.txt)"
    elif ! cmp -s c.png r.png; then
      bad "-n $n $vol $opts: the served frame differs from serial"
    else
      pass=$((pass + 1))
    fi
  done
  kill -TERM $mpid
  for _ in $(seq 100); do kill -0 $mpid 2>/dev/null || break; sleep 0.1; done
  if kill -0 $mpid 2>/dev/null; then
    bad "-n $n: still running 10 s after SIGTERM"; kill -9 $mpid
  elif ! grep -q "shearcast: stopped" serr.txt; then
    bad "-n $n: no clean stop: $(cat serr.txt)"
  else
    echo "ok: -n $n: $(grep -c . serr.txt) lines on stderr, stopped"
  fi
  wait $mpid 2>/dev/null
  mpid=
done
echo "$pass passed"
exit $fail
