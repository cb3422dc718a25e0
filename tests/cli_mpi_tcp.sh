#!/usr/bin/env bash
# The MPI test set over a real network transport (issue 16): OpenMPI's TCP
# BTL between ranks placed in network namespaces this test creates, instead
# of the shared memory ranks on one host use.
#
# Three namespaces joined by veth pairs on a bridge, with private addresses
# that exist only inside them: "head" (10.213.0.1, runs mpirun and no rank)
# and two "hosts" (10.213.0.2 and .3).  mpirun starts rank r through
# `ip netns exec` in host r mod 2 (one app context per rank; its PMIx
# server listens on the bridge address, not loopback), so neighbouring
# ranks are on different hosts and their exchanges cross a veth; they talk
# over --mca btl tcp,self on 10.213.0.0/24 only (the ob1 PML: no UCX,
# whose shared memory would reach across namespaces; no shared memory
# BTL).  (Orteds started in the namespaces through an rsh agent were tried
# first: 2-7% of those launches hung in ORTE's routing.)  The same scripts as the shared
# memory run then run unchanged with $SC_MPIRUN set to that launcher:
# cli_mpi.sh (columns vs the threads engine, cmp), cli_mpi_bricks.sh and
# cli_mpi_region.sh (crop/clip; under ASan only this one).  Last, one
# job's veth byte count must be at least the bytes its ranks say they sent
# each other, so a run that silently used shared memory cannot pass.
#
# Skips (77, also under CI: a container may not be allowed to create
# namespaces) when `ip netns add` is not permitted, with the reason.
#   tests/cli_mpi_tcp.sh path/to/shearcast
set -u
SC=${1:?usage: cli_mpi_tcp.sh path/to/shearcast}
SC=$(cd "$(dirname "$SC")" && pwd)/$(basename "$SC")
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
mkdir -p "${SC_TEST_TMP:-/tmp}"
TMP=$(mktemp -d "${SC_TEST_TMP:-/tmp}/tcp.XXXXXX") || exit 1

P=sc$$               # namespace and device prefix (device names <= 15 chars)
NS=("${P}h" "${P}a" "${P}b")
cleanup() {
  local n
  for n in "${NS[@]}"; do ip netns del "$n" 2>/dev/null; done
  rm -rf "$TMP"
}
trap cleanup EXIT

command -v ip >/dev/null 2>&1 || { echo "skip: no ip command (apt-get install iproute2)"; exit 77; }
command -v mpirun >/dev/null 2>&1 || { echo "skip: mpirun missing (apt-get install openmpi-bin)"; exit 77; }
if ! err=$(ip netns add "${NS[0]}" 2>&1); then
  echo "skip: network namespaces are not permitted here: ip netns add: $err"
  exit 77
fi
set -e
ip netns add "${NS[1]}"
ip netns add "${NS[2]}"
for n in "${NS[@]}"; do ip -n "$n" link set lo up; done
ip -n "${NS[0]}" link add "${P}br" type bridge
ip -n "${NS[0]}" addr add 10.213.0.1/24 dev "${P}br"
ip -n "${NS[0]}" link set "${P}br" up
for k in 1 2; do
  ip link add "${P}v$k" type veth peer name "${P}p$k"
  ip link set "${P}v$k" netns "${NS[$k]}"
  ip link set "${P}p$k" netns "${NS[0]}"
  ip -n "${NS[0]}" link set "${P}p$k" master "${P}br"
  ip -n "${NS[0]}" link set "${P}p$k" up
  ip -n "${NS[$k]}" addr add "10.213.0.$((k + 1))/24" dev "${P}v$k"
  ip -n "${NS[$k]}" link set "${P}v$k" up
done
set +e

# The launcher: "mpirun -n N CMD..." becomes N app contexts of one rank,
# rank r's CMD run by `ip netns exec` in host r mod 2.  mpirun (in the
# head namespace) starts them itself: no ssh, no orted.  Its PMIx server
# listens on the bridge (10.213.0.1) instead of loopback, which the ranks
# in the other namespaces could not reach.
cat > "$TMP/mpirun" <<'EOF'
#!/usr/bin/env bash
[ "${1:-}" = -n ] && [ -n "${2:-}" ] || { echo "cli_mpi_tcp launcher: usage: mpirun -n N CMD..." >&2; exit 2; }
n=$2
shift 2
hosts=(@A@ @B@)
apps=()
for ((r = 0; r < n; r++)); do
  [ $r -gt 0 ] && apps+=(:)
  apps+=(-n 1 ip netns exec "${hosts[r % 2]}" "$@")
done
export PMIX_MCA_ptl_tcp_remote_connections=1 PMIX_MCA_ptl_tcp_if_include=10.213.0.0/24
timeout 90 ip netns exec @HEAD@ mpirun --oversubscribe --mca pml ob1 --mca btl tcp,self \
  --mca btl_tcp_if_include 10.213.0.0/24 --mca oob_tcp_if_include 10.213.0.0/24 "${apps[@]}"
rc=$?
[ $rc -eq 124 ] && echo "cli_mpi_tcp launcher: mpirun -n $n $* timed out after 90 s" >&2
exit $rc
EOF
sed -i "s|@HEAD@|${NS[0]}|; s|@A@|${NS[1]}|; s|@B@|${NS[2]}|" "$TMP/mpirun"
chmod +x "$TMP/mpirun"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# Leak checking off for the ranks this script starts itself, as
# tests/mpi_setup.bash does for the others: OpenMPI keeps allocations of
# its own until exit.
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"

rx() { ip -n "$1" -s -j link show "$2" | python3 -c 'import json,sys; print(json.load(sys.stdin)[0]["stats64"]["rx"]["bytes"])'; }
veth() { echo $(( $(rx "${NS[1]}" "${P}v1") + $(rx "${NS[2]}" "${P}v2") )); }

# The launcher works and places rank 1 on the other host; what it moves
# across the veths itself (PMIx, stdout), without any MPI traffic, is
# the launch cost subtracted below.
v0=$(veth)
where=$("$TMP/mpirun" -n 2 sh -c 'echo "$OMPI_COMM_WORLD_RANK $(ip -4 -o addr show scope global | awk "{print \$4}")"' 2>&1)
if ! printf '%s\n' "$where" | grep -qx '0 10.213.0.2/24' ||
   ! printf '%s\n' "$where" | grep -qx '1 10.213.0.3/24'; then
  echo "FAIL: the namespace launcher: ranks not placed one per host: $where"
  exit 1
fi
launch=$(( $(veth) - v0 ))
echo "ok: rank 0 on 10.213.0.2, rank 1 on 10.213.0.3 (a launch moves $launch bytes)"

before=$(veth)

fail=0
export SC_MPIRUN="$TMP/mpirun"
# Under AddressSanitizer (about 3x slower) only the crop/clip set runs, to
# keep CI's time; the Release build runs all four.  $SC_TCP_SETS: a
# space-separated list instead.
sets=(cli_mpi cli_mpi_bricks cli_mpi_region cli_mpi_warp)
if ldd "$SC" 2>/dev/null | grep -q libasan; then sets=(cli_mpi_region); fi
if [ -n "${SC_TCP_SETS:-}" ]; then read -ra sets <<< "$SC_TCP_SETS"; fi
for t in "${sets[@]}"; do
  echo "== $t over TCP"
  start=$(date +%s)
  SC_TEST_TMP="$TMP/$t" bash "$HERE/$t.sh" "$SC" > "$TMP/$t.log" 2>&1
  rc=$?
  grep -E '^(FAIL|skip)' "$TMP/$t.log"
  tail -n 1 "$TMP/$t.log"
  echo "   exit $rc, $(( $(date +%s) - start )) s"
  [ $rc -eq 0 ] || fail=1
done

# One job whose exchange is large against a launch's own traffic (the
# placement probe above): the bytes crossing the veths, less a launch's,
# must be at least the bytes the engine says its ranks sent each other.
mid=$(veth)
if ! "$TMP/mpirun" -n 2 "$SC" render demo:marschner-lobb:128 --view 20,70,0 --size 400x400 \
     --engine mpi-columns --timings json -o "$TMP/big.png" > "$TMP/big.json" 2> "$TMP/big.err"; then
  echo "FAIL: the 2-rank render over TCP: $(head -3 "$TMP/big.err")"
  fail=1
fi
after=$(veth)
sent=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["comm_bytes"])' "$TMP/big.json" 2>/dev/null || echo 0)
if [ "$sent" -lt 400000 ]; then
  echo "FAIL: the engine reported $sent bytes between ranks (expected more than 400 kB)"
  fail=1
elif [ $((after - mid - launch)) -lt "$sent" ]; then
  echo "FAIL: $((after - mid)) bytes crossed the veths, less a launch's $launch, is less than the $sent the ranks sent: not over TCP"
  fail=1
else
  echo "ok: $((after - mid)) bytes crossed the veths for a job whose ranks sent $sent"
fi
echo "ok: $((after - before)) bytes crossed the veths in all"
[ $fail -eq 0 ] && echo "PASS: the MPI tests over TCP between namespaces"
exit $fail
