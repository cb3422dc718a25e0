#!/usr/bin/env python3
"""The scaling model of mpi-columns (docs/distributed.md, "A scaling
model"): fitted to `bench --mpi` results, checked against the points it was
not fitted to, and used to predict frame time and bytes per frame for
1024^3-4096^3 volumes on 16-1024 ranks.

    for n in 1 2 4 8 16; do
      mpirun --oversubscribe -n $n build/shearcast bench --mpi \\
        --engines mpi-columns --frames 7 --out out/scale
    done
    python3 bench/scaling.py out/scale [MODE]      # MODE: mip (default), ea

One frame, a volume of n^3 voxels on N = px x py ranks (the engine's
grid), W x H = P final pixels; the slowest rank:

  T(N) = t_s * S / N             samples: S = occ * n^3 taken (the rest skipped)
       + c_P * (P / P0) / N      finishing and warping its share of the image
       + t_0                     the collectives of a distributed frame (N > 1)
       + X * t_m                 X strip exchanges, one per slice off the frontal
                                 view (a neighbour exchange: no N in it)
       + t_b * (s(N) + r(N))     its bytes

  s(N) = 16 (n - 1) (fx n / py + fy n / px)        strips a rank sends
  all ranks' strips: 16 (n - 1) n ((px - 1) fx + (py - 1) fy)
  into rank 0: r0(N) = 12 P_nb (N - 1) / N + 16 I_r (N - 1) / N^2
               (the other ranks' final pixels; their retired rays in its strip)
  r(N) = 12 P_nb / N + 16 I_r / N                  any other rank

Fitted here: t_s and c_P from N = 1 at two volume sizes, per view; t_0 from
N = 2 frontal (the mean residual of both sizes); t_m from N = 2 diagonal at
the smaller size; t_b assumed (T_B below: on 2 cores it could not be told
apart from t_0); fx, fy from
the strips at N = 2 and 4; P_nb (final pixels that are not black) and I_r
(retired intermediate pixels) from rank 0's intake at N = 2 and 4.  Not
fitted, so a check: the larger volume's diagonal at N = 2 (time), every N = 8 and 16
(bytes: at N > 2 on 2 cores the times are oversubscription's, not the
model's).
"""
import glob
import json
import math
import os
import sys

# The cost of a byte between ranks: not separable here from the fixed cost
# of a distributed frame (2 cores, the ranks' waits), so an assumption, a
# 10 GB/s link; SC_T_B_NS overrides it (ns per byte).
T_B = float(os.environ.get("SC_T_B_NS", "0.1")) * 1e-6

def load(folder, mode):
    runs, vols, settings = {}, {}, None
    for f in sorted(glob.glob(os.path.join(folder, "bench-mpi-*.json"))):
        d = json.load(open(f))
        settings = d["settings"]
        for v in d["volumes"]:
            vols[v["name"]] = round(v["bytes"] ** (1 / 3))
        for c in d["cases"]:
            if c.get("engine") == "mpi-columns" and c.get("mode") == mode and "view" in c:
                runs[(c["volume"], c["view"], d["ranks"])] = c
    if not runs:
        sys.exit(f"scaling.py: no mpi-columns {mode} cases in {folder}")
    return runs, vols, settings["image"][0] * settings["image"][1]


def ms(c):
    return c["ms"]["median"]


def taken(c):
    return sum(r["samples"] for r in c["per_rank"])


def solve2(a, b, c, d, e, f):
    """x, y with a x + b y = e, c x + d y = f"""
    det = a * d - b * c
    return (e * d - b * f) / det, (a * f - e * c) / det


def fit(runs, vols, P0):
    small, large = sorted(vols, key=vols.get)[0], sorted(vols, key=vols.get)[-1]
    if small == large:
        sys.exit("scaling.py: needs two volume sizes (bench --mpi without --tiny)")
    n = vols[small]
    m = {"occ": {v: taken(runs[(v, "frontal", 1)]) / vols[v] ** 3 for v in vols}}
    for view in ("frontal", "diagonal"):   # a sheared slice costs more a sample
        a, b = runs[(small, view, 1)], runs[(large, view, 1)]
        m[view] = solve2(taken(a), 1, taken(b), 1, ms(a), ms(b))
    base = lambda c, view: m[view][0] * max(r["samples"] for r in c["per_rank"]) + m[view][1] / 2
    # what a distributed frame costs beyond its samples and pixels: the
    # frontal frames (no exchanges) give t_0 (their mean residual, bytes at
    # T_B each taken out); the diagonal ones then t_m per exchange
    m["t_b"] = T_B
    res = [ms(c) - base(c, "frontal") - T_B * rank_bytes(c)
           for c in (runs[(v, "frontal", 2)] for v in vols)]
    m["t_0"] = max(sum(res) / len(res), 0.0)
    m["res0"] = res
    d2 = runs[(small, "diagonal", 2)]
    m["t_m"] = (max(ms(d2) - base(d2, "diagonal") - m["t_0"] - T_B * rank_bytes(d2), 0)
                / max(d2["exchanges"], 1))
    # strips: all ranks' = 16 X n ((px-1) fx + (py-1) fy), at N = 2 (2x1) and 4 (2x2)
    d4 = runs[(small, "diagonal", 4)]
    unit = 16 * d2["exchanges"] * n
    fx = d2["strip_bytes"] / unit / (d2["grid_x"] - 1)
    fy = (d4["strip_bytes"] / unit - (d4["grid_x"] - 1) * fx) / (d4["grid_y"] - 1)
    m["fx"], m["fy"] = fx, fy
    # rank 0's intake at N = 2 and 4, per view and volume: P_nb, I_r
    m["img"] = {}
    for (v, view, N), c in runs.items():
        if N == 2 and (v, view, 4) in runs:
            a, b = runs[(v, view, 2)], runs[(v, view, 4)]
            pnb, ir = solve2(12 / 2, 16 / 4, 12 * 3 / 4, 16 * 3 / 16,
                             a["image_bytes_into_rank0"], b["image_bytes_into_rank0"])
            m["img"][(v, view)] = (pnb, ir)
    return m


def rank_bytes(c):
    """the most one rank sent or received: strips and image bytes"""
    return max(max(r["image_bytes_sent"], r["image_bytes_received"]) + r["strip_bytes_sent"]
               for r in c["per_rank"])


def grid(N):
    py = int(math.sqrt(N))
    while N % py:
        py -= 1
    return N // py, py


def strips_all(m, n, N, X):
    px, py = grid(N)
    return 16 * X * n * ((px - 1) * m["fx"] + (py - 1) * m["fy"])


def into0(pnb, ir, N):
    return 12 * pnb * (N - 1) / N + 16 * ir * (N - 1) / N ** 2


def frame_ms(m, n, N, P, P0, occ, X, pnb, ir):
    t_s, c_P = m["diagonal" if X else "frontal"]
    px, py = grid(N)
    s = 16 * X * (m["fx"] * n / py + m["fy"] * n / px) if N > 1 else 0
    r = into0(pnb, ir, N) if N > 1 else 0   # rank 0 takes in the most
    return (t_s * occ * n ** 3 / N + c_P * P / P0 / N
            + (m["t_0"] + X * m["t_m"] + m["t_b"] * (s + r) if N > 1 else 0)), s + r


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    mode = sys.argv[2] if len(sys.argv) == 3 else "mip"
    runs, vols, P0 = load(sys.argv[1], mode)
    m = fit(runs, vols, P0)
    print(f"## mpi-columns {mode}: costs fitted\n")
    print(f"t_s {m['frontal'][0] * 1e6:.2f} (frontal) and {m['diagonal'][0] * 1e6:.2f} "
          f"(diagonal) ns/sample, c_P {m['frontal'][1]:.2f} and {m['diagonal'][1]:.2f} ms per "
          f"{P0} pixels, t_0 {m['t_0']:.2f} ms/frame (residuals "
          + " ".join(f"{r:.2f}" for r in m["res0"]) + f"), t_b {m['t_b'] * 1e6:.2f} ns/byte, t_m {m['t_m'] * 1e3:.1f} us/exchange, "
          f"fx {m['fx']:.3f}, fy {m['fy']:.3f}, "
          + ", ".join(f"{v} occupancy {o:.2f}" for v, o in sorted(m["occ"].items())) + "\n")
    print("| volume | view | N | ms measured | ms model | strips all ranks: measured | model "
          "| into rank 0: measured | model |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (v, view, N), c in sorted(runs.items(), key=lambda kv: (vols[kv[0][0]], kv[0][1], kv[0][2])):
        n = vols[v]
        pnb, ir = m["img"].get((v, view), (0, 0))
        t, _ = frame_ms(m, n, N, P0, P0, taken(c) / n ** 3, c["exchanges"], pnb, ir)
        tm = f"{ms(c):.1f}" if N <= 2 else f"({ms(c):.0f}, oversubscribed)"
        print(f"| {n}³ | {view} | {N} | {tm} | {t:.1f} | {c['strip_bytes']:,} | "
              f"{strips_all(m, n, N, c['exchanges']):,.0f} | {c['image_bytes_into_rank0']:,} | "
              f"{into0(pnb, ir, N) if N > 1 else 0:,.0f} |")
    big = sorted(vols, key=vols.get)[-1]
    pnb, ir = m["img"][(big, "diagonal")]
    n0 = vols[big]
    P = 1024 * 1024
    print(f"\n## Predicted: diagonal view, 1024×1024 image, {mode}, occupancy of {big}\n")
    print("| volume | ranks | ms per frame | of it samples | exchanges | MB the busiest rank moves "
          "| MB into rank 0 |")
    print("|---|---|---|---|---|---|---|")
    for n in (1024, 2048, 4096):
        # images scale with the picture, retired rays with the volume's face
        pn, irn = pnb * P / P0, ir * (n / n0) ** 2
        for N in (16, 64, 256, 1024):
            t, b = frame_ms(m, n, N, P, P0, m["occ"][big], n - 1, pn, irn)
            print(f"| {n}³ | {N} | {t:,.0f} | {m['diagonal'][0] * m['occ'][big] * n ** 3 / N:,.0f} | "
                  f"{(n - 1) * m['t_m']:.1f} | {b / 1e6:.1f} | {into0(pn, irn, N) / 1e6:.1f} |")


if __name__ == "__main__":
    main()
