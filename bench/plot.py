#!/usr/bin/python3
"""plot.py -- the plots of `shearcast bench`, written next to its JSON.

    /usr/bin/python3 bench/plot.py OUT/bench.json OUT

Writes OUT/sweep.png (ms per frame against azimuth, ea and mip, one line per
thread count) and OUT/threads.png (speed-up against threads for frontal and
diagonal x mip/xray/ea, bilinear, one panel per threaded engine), and prints
the paths written, one per line.  `shearcast bench` runs it at the end.

Needs matplotlib (Debian python3-matplotlib, scripts/setup-bench); exits
with status 3 and a one-line message when it is missing, 2 on bad input.
"""

import json
import os
import sys


def main():
    if len(sys.argv) != 3:
        sys.stderr.write("usage: plot.py BENCH.json OUTDIR\n")
        return 2
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        sys.stderr.write("plot.py: no matplotlib (scripts/setup-bench installs "
                         "python3-matplotlib)\n")
        return 3
    try:
        with open(sys.argv[1]) as f:
            doc = json.load(f)
    except (OSError, ValueError) as e:
        sys.stderr.write("plot.py: %s: %s\n" % (sys.argv[1], e))
        return 2
    out = sys.argv[2]
    written = []
    host = doc.get("host", {})
    note = "%s, %s cores" % (host.get("cpu_model", "?"), host.get("cpus", "?"))
    size = doc.get("settings", {}).get("image", ["?", "?"])

    # sweep.png: ms per frame against azimuth
    sweeps = doc.get("sweep", [])
    if sweeps:
        fig, axes = plt.subplots(1, len(sweeps), figsize=(6 * len(sweeps), 4.2),
                                 squeeze=False)
        for ax, s in zip(axes[0], sweeps):
            az = s["azimuth"]
            for bt in s["by_threads"]:
                ys = [float("nan") if y is None else y for y in bt["median_ms"]]
                lo = [float("nan") if y is None else y for y in bt["min_ms"]]
                hi = [float("nan") if y is None else y for y in bt["max_ms"]]
                line, = ax.plot(az, ys, marker="o", ms=3,
                                label="%d thread%s" % (bt["threads"],
                                                       "" if bt["threads"] == 1 else "s"))
                ax.fill_between(az, lo, hi, color=line.get_color(), alpha=0.15, lw=0)
            ax.set_title("%s %s, %s engine, elevation 0" % (s["volume"], s["mode"],
                                                            s["engine"]))
            ax.set_xlabel("azimuth (degrees)")
            ax.set_ylabel("ms per frame (median; band: min..max)")
            ax.set_xticks(range(0, 361, 45))
            ax.set_ylim(bottom=0)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        fig.suptitle("shearcast bench: sweep of 36 azimuths, %sx%s, bilinear (%s)"
                     % (size[0], size[1], note), fontsize=9)
        fig.tight_layout()
        path = os.path.join(out, "sweep.png")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)

    # threads.png: speed-up against threads
    cases = [c for c in doc.get("cases", []) if c.get("resample") == "bilinear"]
    vols = [v["name"] for v in doc.get("volumes", [])]
    vol = next((v for v in ("ch2-256", "tiny") if v in vols), vols[0] if vols else None)
    cases = [c for c in cases if c.get("volume") == vol and c.get("variant") != "ea-t1"]
    engines = []
    for c in cases:
        for r in c["runs"]:
            if r.get("speedup_vs_1thread") is not None and r["engine"] not in engines:
                engines.append(r["engine"])
    if cases and engines:
        fig, axes = plt.subplots(1, len(engines), figsize=(5.5 * len(engines), 4.2),
                                 squeeze=False)
        colours = {"mip": "tab:blue", "xray": "tab:green", "ea": "tab:red"}
        styles = {"frontal": "-", "diagonal": "--"}
        for ax, eng in zip(axes[0], engines):
            tmax = 1
            for c in cases:
                pts = sorted((r["threads"], r["speedup_vs_1thread"]) for r in c["runs"]
                             if r["engine"] == eng and r["speedup_vs_1thread"] is not None)
                if not pts:
                    continue
                tmax = max(tmax, pts[-1][0])
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o",
                        color=colours.get(c["mode"], "black"),
                        ls=styles.get(c["view_name"], ":"),
                        label="%s %s" % (c["view_name"], c["mode"]))
            ax.plot([1, tmax], [1, tmax], color="grey", lw=0.8, ls=":", label="ideal")
            ax.set_title("%s, %s engine" % (vol, eng))
            ax.set_xlabel("threads")
            ax.set_ylabel("speed-up over 1 thread (median ms)")
            ax.set_xticks(range(1, tmax + 1))
            ax.set_ylim(bottom=0)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        fig.suptitle("shearcast bench: speed-up against threads, %sx%s, bilinear (%s)"
                     % (size[0], size[1], note), fontsize=9)
        fig.tight_layout()
        path = os.path.join(out, "threads.png")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)

    for p in written:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
