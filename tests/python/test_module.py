"""The Python module against the command (issue 14): shearcast.render gives
the pixels `shearcast render` writes with the same options (defaults
included), for loaded files and for numpy arrays in (z, y, x) order (the
command reading the same bytes as a raw file); arrays are borrowed without
a copy; load() gives what `shearcast info --json` says; errors are
shearcast.Error with the command's message; the handler table is the
command's; turntable() gives the frames and views of `shearcast render
--turntable N`, and webp() of them the command's animation, byte for byte.
Run: python3 test_module.py SHEARCAST_BINARY TMPDIR."""
import json
import os
import subprocess
import sys

import numpy as np

import shearcast

cli, tmp = sys.argv[1], sys.argv[2]
os.makedirs(tmp, exist_ok=True)
fails = 0
brain = os.environ.get("SC_BRAIN", "/usr/share/mricron/templates/ch2.nii.gz")


def check(ok, what):
    global fails
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        fails += 1


def cli_render(inp, args, name):
    out = os.path.join(tmp, name + ".png")
    subprocess.run([cli, "render", inp, "-o", out] + args, check=True)
    return out


def same_as_cli(img, inp, args, name):
    out = cli_render(inp, args, name)
    ref = shearcast.read_png(out)
    eq = img.shape == ref.shape and np.array_equal(img, ref)
    diff = "" if eq else " (%s vs %s, %d values differ)" % (
        img.shape, ref.shape, int(np.sum(img != ref)) if img.shape == ref.shape else -1)
    check(eq, "%s: render(%s) = shearcast render %s %s%s" % (name, inp, inp, " ".join(args), diff))
    return out


inputs = ["demo:shepp-logan:80"]
if os.path.exists(brain):
    inputs.append(brain)
elif os.environ.get("CI"):
    check(False, brain + " missing under CI (install mricron-data)")

for inp in inputs:
    tag = os.path.basename(inp).replace(":", "_").split(".")[0]
    vol = shearcast.load(inp)
    info = json.loads(subprocess.run([cli, "info", inp, "--json"], check=True,
                                     capture_output=True, text=True).stdout)
    check(list(vol.dims) == info["dims"] and vol.type == info["type"] and
          list(vol.spacing) == info["spacing"] and
          list(vol.range) == [info["range"]["min"], info["range"]["max"]] and
          list(vol.scaling) == [info["scaling"]["slope"], info["scaling"]["inter"]] and
          vol.format == info["format"] and vol.orientation == info["orientation"] and
          (info["to_patient"] is None) == (not vol.has_transform),
          "%s: load() dims %s type %s spacing %s range %s = shearcast info" %
          (tag, vol.dims, vol.type, vol.spacing, vol.range))
    if info["to_patient"] is not None:
        check(np.array_equal(vol.transform[:3], np.array(info["to_patient"])) and
              np.array_equal(vol.transform[3], [0, 0, 0, 1]),
              "%s: transform is shearcast info's to_patient" % tag)
    arr = np.asarray(vol)
    check(arr.shape == tuple(reversed(vol.dims)) and arr.dtype == np.dtype(vol.type),
          "%s: numpy.asarray(volume) is (z, y, x) %s %s" % (tag, arr.shape, arr.dtype))
    img = shearcast.render(vol)
    check(isinstance(img, np.ndarray) and img.dtype == np.uint8 and img.shape == (512, 512, 3),
          "%s: render() is uint8 (512, 512, 3)" % tag)
    out = same_as_cli(img, inp, [], tag + "-defaults")
    with open(out, "rb") as f:
        check(img._repr_png_() == f.read(), "%s: _repr_png_() is the command's PNG file" % tag)
    same_as_cli(shearcast.render(vol, mode="ea", tf="bone", shade="phong", view=(30, 20, 5),
                                 size=(320, 240)),
                inp, ["--mode", "ea", "--tf", "bone", "--shade", "phong", "--view", "30,20,5",
                      "--size", "320x240"], tag + "-ea")
    lo, hi = vol.range[0] + 10, vol.range[1] * 0.6
    same_as_cli(shearcast.render(vol, mode="xray", window=(lo, hi), xray_gain=0.05,
                                 engine="serial", view="left"),
                inp, ["--mode", "xray", "--window", "%r,%r" % (lo, hi), "--set",
                      "xray.gain=0.05", "--engine", "serial", "--view", "left"], tag + "-xray")
    same_as_cli(shearcast.render(vol, preset="mr-brain", view=(0, -90, 0), zoom=1.5,
                                 pan=(3, -2), threads=2),
                inp, ["--preset", "mr-brain", "--view", "0,-90,0", "--zoom", "1.5",
                      "--pan", "3,-2", "--threads", "2"], tag + "-preset")
    same_as_cli(shearcast.render(vol, mode="ea", tf="ramp:0.2,0.9,0.4", set=["lut.colormap=hot"],
                                 engine="raycast", size=(96, 64), space="voxel"),
                inp, ["--mode", "ea", "--tf", "ramp:0.2,0.9,0.4", "--set", "lut.colormap=hot",
                      "--engine", "raycast", "--size", "96x64", "--space", "voxel"],
                tag + "-raycast")

# numpy arrays, (z, y, x): the command reads the same bytes as raw (x
# fastest).  Axes of different lengths so a swapped axis shows.
rng = np.random.default_rng(7)
z, y, x = np.mgrid[0:40, 0:56, 0:72]
blob = np.exp(-(((x - 44) / 14.0) ** 2 + ((y - 20) / 9.0) ** 2 + ((z - 25) / 7.0) ** 2))
for dtype, scale in (("uint8", 250), ("int16", 3000), ("uint16", 60000), ("float32", 1.0),
                     ("float64", 1.0)):
    a = (blob * scale + rng.uniform(0, scale / 50, blob.shape)).astype(dtype)
    raw = os.path.join(tmp, "arr-%s.raw" % dtype)
    a.tofile(raw)
    spec = "72x56x40:%s" % dtype
    spacing = (1.0, 1.5, 2.0)
    vol = shearcast.Volume(a, spacing=spacing)
    check(vol.dims == (72, 56, 40) and np.shares_memory(np.asarray(vol), a),
          "%s array: Volume dims %s, numpy.asarray(volume) shares the array's memory" %
          (dtype, vol.dims))
    check(vol.format == "array" and vol.type == dtype, "%s array: type %s" % (dtype, vol.type))
    img = shearcast.render(a, spacing=spacing, view=(25, 15, 0), size=(200, 150))
    out = os.path.join(tmp, "arr-%s.png" % dtype)
    # the raw reader's spacing is 1: the array with its default spacing
    img1 = shearcast.render(a, view=(25, 15, 0), size=(200, 150))
    subprocess.run([cli, "render", raw, "--raw", spec, "-o", out, "--view", "25,15,0",
                    "--size", "200x150"], check=True)
    check(np.array_equal(img1, shearcast.read_png(out)),
          "%s array (z, y, x) = shearcast render --raw %s" % (dtype, spec))
    check(not np.array_equal(img, img1), "%s array: spacing (1, 1.5, 2) changes the image" % dtype)
# a transposed (non-contiguous) array is copied, still in (z, y, x) meaning
a = (blob * 250).astype("uint8")
t = np.ascontiguousarray(a.transpose(2, 1, 0)).transpose(2, 1, 0)   # same values, F order
check(not t.flags.c_contiguous and np.array_equal(shearcast.render(t), shearcast.render(a)),
      "a Fortran-ordered array renders as its C-ordered copy")

# errors: shearcast.Error with the command's message
# turntables: the command's frames (numbered PNGs), views (--print-views)
# and animation (the same WebP bytes)
ttdir = os.path.join(tmp, "turntable")
os.makedirs(ttdir, exist_ok=True)
targs = ["--size", "96x80", "--mode", "ea", "--tf", "ramp:0.1,0.6,0.2", "--view", "30,20,10",
         "--turntable", "6"]
printed = subprocess.run([cli, "render", "demo:shepp-logan:64", "-o",
                          os.path.join(ttdir, "%d.png"), "--print-views"] + targs,
                         check=True, capture_output=True, text=True).stdout.split("\n")
subprocess.run([cli, "render", "demo:shepp-logan:64", "-o", os.path.join(ttdir, "spin.webp"),
                "--fps", "10"] + targs, check=True)
frames = shearcast.turntable(shearcast.load("demo:shepp-logan:64"), 6, view=(30, 20, 10),
                             size=(96, 80), mode="ea", tf="ramp:0.1,0.6,0.2")
same = [np.array_equal(f, shearcast.read_png(os.path.join(ttdir, "%d.png" % k)))
        for k, f in enumerate(frames)]
check(len(frames) == 6 and all(same), "turntable(6) = render --turntable 6 frames (%s)" % same)
views = ["%d %.6f,%.6f,%.6f" % ((k,) + tuple(f.angles)) for k, f in enumerate(frames)]
printed = [" ".join(line.split()[:2]) for line in printed[:6]]   # less the file name
check(views == printed, "turntable(6) views = --print-views: %s" % views[:2])
with open(os.path.join(ttdir, "spin.webp"), "rb") as f:
    spin = f.read()
mine = shearcast.webp(frames, fps=10)
check(mine == spin, "webp(turntable(6), fps=10) = render --turntable 6 -o spin.webp "
      "(%d and %d bytes)" % (len(mine), len(spin)))
try:
    shearcast.turntable(shearcast.load("demo"), 0)
    check(False, "turntable(0) accepted")
except ValueError as e:
    check("1..3600" in str(e), "turntable(0): ValueError '%s'" % e)

missing = os.path.join(tmp, "missing.nii")
for args, call in ((["render", missing, "-o", os.path.join(tmp, "m.png")],
                    lambda: shearcast.load(missing)),
                   (["render", "demo", "--mode", "nope", "-o", os.path.join(tmp, "m.png")],
                    lambda: shearcast.render(shearcast.load("demo"), mode="nope")),
                   (["render", "demo", "--set", "xray.gain=-1", "-o", os.path.join(tmp, "m.png")],
                    lambda: shearcast.render(shearcast.load("demo"), xray_gain=-1))):
    r = subprocess.run([cli] + args, capture_output=True, text=True)
    want = r.stderr.strip()
    try:
        call()
        check(False, "no exception for %s" % args)
    except shearcast.Error as e:
        got = "shearcast: " + str(e)
        ok = got == want or want.endswith(str(e))
        check(ok and e.code in (1, 2, 3) and isinstance(e.name, str),
              "shearcast.Error '%s' (code %d, %s) ~ the command's '%s'" % (e, e.code, e.name, want))
try:
    shearcast.render(np.zeros((4, 4)))
    check(False, "a 2-D array accepted")
except ValueError as e:
    check("3-D" in str(e), "a 2-D array: ValueError '%s'" % e)
try:
    shearcast.render(np.zeros((4, 4, 4), dtype=np.complex64))
    check(False, "a complex array accepted")
except TypeError as e:
    check("uint8" in str(e), "a complex array: TypeError '%s'" % e)
try:
    shearcast.render(shearcast.load("demo"), nohandler_x=1)
    check(False, "an unknown keyword accepted")
except TypeError as e:
    check("nohandler_x" in str(e), "an unknown keyword: TypeError '%s'" % e)

# introspection: the command's handler table, engines, presets
table = json.loads(subprocess.run([cli, "handlers", "--json"], check=True, capture_output=True,
                                  text=True).stdout)
check(shearcast.handlers() == table, "handlers() is shearcast handlers --json (%d stages)" %
      len(table["stages"]))
names = [e["name"] for e in shearcast.engines()]
check("threads" in names and "serial" in names, "engines(): %s" % ", ".join(names))
check(any(p["name"] == "mr-brain" for p in shearcast.presets()), "presets() has mr-brain")
check(shearcast.__version__ == subprocess.run([cli, "--version"], capture_output=True,
                                              text=True).stdout.split()[1],
      "__version__ %s = shearcast --version" % shearcast.__version__)

print("%d failed" % fails if fails else "all passed")
sys.exit(1 if fails else 0)
