#!/usr/bin/env bash
# Deadlines, not hangs (issue 16, docs/distributed.md "Deadlines"): one
# rank of a running `mpirun -n 3` job is stopped (SIGSTOP) or killed
# (SIGKILL), and the job must end within --mpi-timeout plus a margin,
# nonzero, with a message naming that rank:
#   - render --repeat, rank 1 stopped: rank 0's step waits 3 s, pings the
#     ranks and says "no answer from rank 1 (its process N is stopped
#     ...)"; while it waits it naps (state S), it does not spin (state R);
#   - render, rank 1 killed: rank 0's step names rank 1 ("has ended") —
#     after its deadline, or sooner when OpenMPI's launcher SIGTERMs it
#     (sc_mpi_interrupt); mpirun names it too;
#   - serve with a `client --latency` rendering: rank 1 stopped, then (a
#     new job) killed: the client gets an error naming rank 1 before the
#     close, and prints the samples it measured before it;
#   - serve with a client connected but idle (stopped): rank 1 killed, the
#     client must then read the rank_lost error naming it.
# mpirun gets --mca odls_base_sigkill_timeout 2: the launcher waits 2 s
# (default 1) before each of its signals to the ranks, so on a loaded
# 2-core machine rank 0 still finishes its check first.
#   tests/cli_mpi_deadline.sh path/to/shearcast
set -u
SC=${1:?usage: cli_mpi_deadline.sh path/to/shearcast}
mkdir -p "${SC_TEST_TMP:-/tmp}"
TMP=$(mktemp -d "${SC_TEST_TMP:-/tmp}/run.XXXXXX") || exit 1
trap 'rm -rf "$TMP"; [ -n "${mpid:-}" ] && kill -9 $mpid 2>/dev/null; [ -n "${stopped:-}" ] && kill -CONT $stopped 2>/dev/null' EXIT
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
cd "$TMP" || exit 1

ENGINE=mpi-columns
. "$HERE/mpi_setup.bash"

T=3          # --mpi-timeout
MARGIN=12    # the check (0.75 s), MPI_Abort, a loaded machine
MPI=(mpirun --oversubscribe --mca odls_base_sigkill_timeout 2 -n 3)

# rank_pid TAG R: the pid of rank R of the job whose command line has TAG
# (every TAG holds this script's pid: other checkouts may run this test on
# the same machine at the same time, and their ranks must not be signalled)
rank_pid() {
  local p
  for p in $(pgrep -f -- "$1"); do
    tr '\0' '\n' < /proc/$p/environ 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=$2" && { echo $p; return; }
  done
}
ticks() { [ -n "$1" ] && [ -r /proc/$1/stat ] && awk '{print $14 + $15}' /proc/$1/stat 2>/dev/null || echo 0; }
vcsw() { awk '/^voluntary_ctxt_switches/ {print $2}' /proc/$1/status 2>/dev/null || echo 0; }
# wait_pid TAG R: rank_pid, retried for up to 30 s
wait_pid() {
  local _ p
  for _ in $(seq 300); do p=$(rank_pid "$1" "$2"); [ -n "$p" ] && { echo $p; return; }; sleep 0.1; done
}
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }

# ready TAG: every rank of the job is past MPI_Init and rendering (rank 0
# has used 0.6 s of CPU); the pid of rank 0 in $r0
ready() {
  local _
  r0=
  for _ in $(seq 300); do
    r0=$(rank_pid "$1" 0)
    if [ -n "$r0" ] && [ -n "$(rank_pid "$1" 2)" ] && [ "$(ticks $r0)" -ge 60 ]; then return 0; fi
    sleep 0.1
  done
  return 1
}

# ---- render ----------------------------------------------------------------
for sig in STOP KILL; do
  tag="dl-render-$sig-$$.png"
  timeout 60 "${MPI[@]}" "$SC" render demo:marschner-lobb:48 --size 64x64 -o "$tag" \
    --engine mpi-columns --repeat 100000 --mpi-timeout $T >out.txt 2>err.txt &
  mpid=$!
  if ! ready "$tag"; then bad "render $sig: the job did not start"; kill -9 $mpid; wait $mpid; mpid=; continue; fi
  r1=$(wait_pid "$tag" 1)
  [ -n "$r1" ] || { bad "render $sig: no rank 1"; kill -9 $mpid; wait $mpid; mpid=; continue; }
  t0=$(now)
  kill -$sig $r1
  [ $sig = STOP ] && stopped=$r1
  if [ $sig = STOP ]; then
    # while rank 0 waits for rank 1 it naps (nanosleep: a voluntary
    # context switch each, ~1000 a second), it does not spin: over 2 s,
    # at least 200 switches and under 0.4 s of CPU (a spinning rank has
    # almost no voluntary switches, and all the CPU it can get)
    sleep 0.5
    v0=$(vcsw $r0) c0=$(ticks $r0)
    sleep 2
    v1=$(vcsw $r0) c1=$(ticks $r0)
    if [ $((v1 - v0)) -lt 200 ] || [ $((c1 - c0)) -ge 40 ]; then
      bad "render STOP: rank 0 while waiting: $((v1 - v0)) voluntary switches, $((c1 - c0)) ticks of CPU in 2 s (busy-polling)"
    else
      echo "ok: render STOP: rank 0 while waiting: $((v1 - v0)) voluntary switches and $((c1 - c0))0 ms of CPU in 2 s"
    fi
  fi
  wait $mpid
  rc=$?
  t1=$(now)
  mpid= stopped=
  dt=$(elapsed $t0 $t1)
  lines=$(grep '^shearcast:' err.txt)
  if [ $rc -eq 124 ]; then bad "render $sig: the job hung (60 s)"
  elif [ $rc -eq 0 ]; then bad "render $sig: exit 0"
  elif awk -v d=$dt -v m=$((T + MARGIN)) 'BEGIN { exit !(d > m) }'; then bad "render $sig: ended ${dt} s after the signal (more than $T + $MARGIN)"
  elif [ $sig = STOP ] && ! grep -q "^shearcast: rank 0: .* waited [0-9.]* s (--mpi-timeout): no answer from rank 1 (its process $r1 is stopped" err.txt; then
    bad "render STOP: message: $lines"
  elif [ $sig = KILL ] && ! grep -q "^shearcast: rank 0: .*: no answer from rank 1 (its process $r1 has ended)" err.txt; then
    bad "render KILL: message: $lines / $(grep 'process rank' err.txt)"
  elif printf '%s\n' "$lines" | grep -v "rank 1 (its process" | grep -q .; then
    bad "render $sig: a line that does not name rank 1: $lines"
  else
    echo "ok: render $sig: exit $rc ${dt} s after the signal: $lines"
    pass=$((pass + 1))
  fi
done

# ---- serve with a client ---------------------------------------------------
for sig in STOP KILL; do
  rm -f url.txt
  tag="dl-serve-$sig-$$"
  timeout 60 "${MPI[@]}" "$SC" serve --port 0 --mpi-timeout $T --token "$tag-0123456789abcdef" >url.txt 2>serr.txt &
  mpid=$!
  for _ in $(seq 300); do [ -s url.txt ] && break; sleep 0.1; done
  url=$(head -1 url.txt)
  case "$url" in http://127.0.0.1:*) ;; *) bad "serve $sig: no URL ($(cat serr.txt))"; kill -9 $mpid; wait $mpid; mpid=; continue ;; esac
  "$SC" client "$url" --open demo:marschner-lobb:40 --size 48x48 --latency 100000 --timeout 60 >lat.txt 2>cerr.txt &
  cpid=$!
  # a few frames first (the samples it must print)
  s0=$(wait_pid "$tag" 0)
  for _ in $(seq 300); do [ "$(ticks "$s0")" -ge 80 ] && break; sleep 0.1; done
  sleep 1
  r1=$(wait_pid "$tag" 1)
  [ -n "$r1" ] || { bad "serve $sig: no rank 1"; kill -9 $mpid $cpid; wait; mpid=; continue; }
  t0=$(now)
  kill -$sig $r1
  [ $sig = STOP ] && stopped=$r1
  wait $cpid
  crc=$?
  t1=$(now)
  wait $mpid
  rc=$?
  t2=$(now)
  mpid= stopped=
  dc=$(elapsed $t0 $t1) dj=$(elapsed $t0 $t2)
  n=$(python3 -c 'import json,sys; d=json.load(open("lat.txt"))["latency"]; print(d["jpeg"]["n"] if len(d["jpeg"]["samples_ms"]) == d["jpeg"]["n"] and "rank 1" in d["error"] else -1)' 2>/dev/null)
  if [ $rc -eq 124 ]; then bad "serve $sig: the job hung (60 s)"
  elif [ $rc -eq 0 ] || [ $crc -eq 0 ]; then bad "serve $sig: exit $rc, client exit $crc"
  elif awk -v d=$dj -v m=$((T + MARGIN)) 'BEGIN { exit !(d > m) }'; then bad "serve $sig: ended ${dj} s after the signal"
  elif ! grep -q "^shearcast: server: [a-z_]*: rank 0: .*no answer from rank 1 (its process $r1 " cerr.txt; then
    bad "serve $sig: the client's error: $(cat cerr.txt)"
  elif [ -z "$n" ] || [ "$n" -lt 1 ]; then
    bad "serve $sig: the client printed no samples and error: $(head -c 300 lat.txt)"
  else
    echo "ok: serve $sig: client ended ${dc} s, job ${dj} s after the signal; $n samples, then: $(cat cerr.txt)"
    pass=$((pass + 1))
  fi
done

# ---- serve, a client connected but idle: the launcher's SIGTERM ------------
# The client is stopped between frames (connected, sending nothing) when
# rank 1 is killed: rank 0 is idle, learns of it from the launcher's
# SIGTERM, checks the ranks, and queues one rank_lost error naming rank 1
# before the close; the client, resumed, must print it.
rm -f url.txt
tag="dl-serve-idle-$$"
timeout 60 "${MPI[@]}" "$SC" serve --port 0 --mpi-timeout 30 --token "$tag-0123456789abcdef" >url.txt 2>serr.txt &
mpid=$!
for _ in $(seq 300); do [ -s url.txt ] && break; sleep 0.1; done
url=$(head -1 url.txt)
case "$url" in
  http://127.0.0.1:*)
    "$SC" client "$url" --open demo:marschner-lobb:40 --size 48x48 --latency 100000 --timeout 60 >lat.txt 2>cerr.txt &
    cpid=$!
    s0=$(wait_pid "$tag" 0)
    for _ in $(seq 300); do [ "$(ticks "$s0")" -ge 80 ] && break; sleep 0.1; done
    kill -STOP $cpid
    sleep 1   # the frame in flight is rendered and sent: rank 0 idles
    r1=$(wait_pid "$tag" 1)
    t0=$(now)
    kill -KILL $r1
    wait $mpid
    rc=$?
    t1=$(now)
    mpid=
    kill -CONT $cpid
    wait $cpid
    crc=$?
    dj=$(elapsed $t0 $t1)
    if [ $rc -eq 124 ] || [ $rc -eq 0 ] || [ $crc -eq 0 ]; then bad "serve idle KILL: exit $rc, client exit $crc"
    elif ! grep -q "^shearcast: server: rank_lost: rank 0: .*no answer .*from rank 1 (its process $r1 has ended)" cerr.txt; then
      bad "serve idle KILL: the client's error: $(cat cerr.txt) / server: $(grep '^shearcast' serr.txt)"
    else
      echo "ok: serve idle KILL: job ended ${dj} s after the signal; the client then read: $(cat cerr.txt)"
      pass=$((pass + 1))
    fi ;;
  *) bad "serve idle: no URL ($(cat serr.txt))"; kill -9 $mpid; wait $mpid; mpid= ;;
esac

echo "$pass passed"
exit $fail
