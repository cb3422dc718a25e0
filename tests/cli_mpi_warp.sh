#!/usr/bin/env bash
# No rank-0 bottleneck (docs/distributed.md, "The end of a frame without a
# rank-0 bottleneck"): mpi-columns reduce-scatters the retired rays into
# strips, mpi-bricks' binary swap leaves each region on its rank, every
# rank warps the final pixels whose source it owns (a one-pixel halo from
# its neighbours), rank 0 gathers final pixels only.
#  - images: rank counts the other MPI tests do not run (5, 7, 8 for
#    columns; 5, 7, 9 for bricks with binary swap), a zoomed-in and a
#    zoomed-out view (the halo and ranks without final pixels), the
#    nearest warp and a grey mode through a colour map (the transfer after
#    the warp): columns cmp-identical to the threads engine (the ranks run
#    its fast path: pre-integrated ea); bricks mip cmp, ea within
#    cli_mpi_bricks.sh's tolerance;
#  - bytes (render --timings json, "image_bytes"): into rank 0 at most the
#    final image (3 floats a pixel), and the most any other rank sends and
#    receives falls from 2 to 4 ranks, for both engines.
#   tests/cli_mpi_warp.sh path/to/shearcast
set -u
SC=${1:?usage: cli_mpi_warp.sh path/to/shearcast}
TMP=${SC_TEST_TMP:-$(mktemp -d)}
mkdir -p "$TMP"
cd "$TMP" || exit 1

ENGINE=mpi-columns
. "$(dirname "${BASH_SOURCE[0]}")/mpi_setup.bash"

# check NAME RANKS ENGINE TOLERANCE -- render arguments: the MPI image
# against the threads engine's (TOLERANCE cmp, or ae: no pixel off by more
# than 0.5%)
check() {
  local name=$1 n=$2 eng=$3 tol=$4; shift 5
  "$SC" render "$@" -o ref.png --engine threads 2>err.txt || { bad "$name: threads: $(cat err.txt)"; return; }
  if ! $MPIRUN -n "$n" "$SC" render "$@" -o mpi.png --engine "$eng" >out.txt 2>err.txt; then
    bad "$name $eng -n $n: $(head -3 err.txt)"; return
  fi
  if [ "$tol" = cmp ]; then
    cmp -s ref.png mpi.png || { bad "$name $eng -n $n: image differs from threads"; return; }
  else
    ae=$(compare -metric AE -fuzz 0.5% ref.png mpi.png null: 2>&1)
    [ "$ae" = 0 ] || { bad "$name $eng -n $n: $ae pixels differ from threads by more than 0.5%"; return; }
  fi
  pass=$((pass + 1))
}

ML=(demo:marschner-lobb:37 --size 97x83)
for n in 5 7 8; do
  check "ml37 20,70,0 mip" $n mpi-columns cmp -- "${ML[@]}" --view 20,70,0 --mode mip
  check "ml37 30,20,40 ea" $n mpi-columns cmp -- "${ML[@]}" --view 30,20,40 --mode ea
done
check "ml37 zoom 6 45,30,0 ea" 5 mpi-columns cmp -- "${ML[@]}" --view 45,30,0 --mode ea --zoom 6
check "ml37 zoom 0.7 45,30,0 xray" 7 mpi-columns cmp -- "${ML[@]}" --view 45,30,0 --mode xray \
  --zoom 0.7
check "ml37 nearest warp 30,20,40 mip" 4 mpi-columns cmp -- "${ML[@]}" --view 30,20,40 --mode mip \
  --warp nearest --zoom 4
check "ml37 mip hot 200,-60,30" 3 mpi-columns cmp -- "${ML[@]}" --view 200,-60,30 --mode mip \
  --tf hot
check "raw 89,0,0 ea term .99" 8 mpi-columns cmp -- v.raw "${RAW[@]}" --size 97x83 --view 89,0,0 \
  --mode ea --set ea.termination=0.99
for n in 5 7 9; do
  check "ml37 swap 30,20,40 mip" $n mpi-bricks cmp -- "${ML[@]}" --view 30,20,40 --mode mip \
    --mpi-composite swap
  check "ml37 swap 20,70,0 ea" $n mpi-bricks ae -- "${ML[@]}" --view 20,70,0 --mode ea \
    --mpi-composite swap
done
check "ml37 swap zoom 6 nearest 45,30,0 mip" 4 mpi-bricks cmp -- "${ML[@]}" --view 45,30,0 \
  --mode mip --zoom 6 --warp nearest --mpi-composite swap
check "ml37 swap mip hot 200,-60,30" 6 mpi-bricks cmp -- "${ML[@]}" --view 200,-60,30 --mode mip \
  --tf hot --mpi-composite swap
echo "ok: $pass images"

# bytes N ENGINE [ARGS]: the frame's image bytes (render --timings json)
bytes() {
  local n=$1 eng=$2; shift 2
  $MPIRUN -n "$n" "$SC" render demo:marschner-lobb:64 --size 256x256 --view 45,30,0 --mode mip \
    -o b.png --engine "$eng" --timings json "$@" 2>err.txt | tail -1 > "b-$eng-$n.json" ||
    bad "bytes $eng -n $n: $(head -3 err.txt)"
}
for eng in mpi-columns mpi-bricks; do
  extra=()
  [ $eng = mpi-bricks ] && extra=(--mpi-composite swap)
  for n in 2 4; do bytes $n $eng "${extra[@]}"; done
  if msg=$(python3 - "b-$eng-2.json" "b-$eng-4.json" <<'PY'
import json, sys
d = [json.load(open(p)) for p in sys.argv[1:]]
final = 12 * 256 * 256
for n, x in zip((2, 4), d):
    b = x["image_bytes"]
    assert b["final_image"] == final, f"final_image {b['final_image']}, expected {final}"
    if b["into_rank0"] > final:
        sys.exit(f"{n} ranks: {b['into_rank0']} bytes into rank 0, more than the final image ({final})")
    if b["into_rank0"] < final // 4:
        sys.exit(f"{n} ranks: {b['into_rank0']} bytes into rank 0: rank 0 gathers no final pixels?")
# what the other ranks move (compositing, halo, their final pixels) falls with N
m = [max(r["image_sent_bytes"] + r["image_recv_bytes"] for r in x["ranks"][1:]) for x in d]
if m[1] >= m[0]:
    sys.exit(f"the most a rank but 0 sends and receives does not fall: {m[0]} at 2 ranks, {m[1]} at 4")
print(f"into rank 0 {d[0]['image_bytes']['into_rank0']} / {d[1]['image_bytes']['into_rank0']}, "
      f"most through another rank {m[0]} / {m[1]} (2 / 4 ranks; final image {final})")
PY
  ); then echo "ok: $eng bytes: $msg"; else bad "$eng bytes: $msg"; fi
done
[ $fail = 0 ] || exit 1
echo "cli_mpi_warp: ok"
