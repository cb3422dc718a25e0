#!/usr/bin/python3
"""vtk_anchor.py -- VTK's CPU ray caster (vtkFixedPointVolumeRayCastMapper)
on shearcast's volume, view, image size and transfer function, timed, for
`shearcast bench` (issue 3; bench/anchors/README.md).

    /usr/bin/python3 bench/anchors/vtk_anchor.py VOLUME.raw --dims 256x256x256 \
        --view 45,30,0 --size 512x512 --frames 10 --mode ea --out vtk.png

Run it with Debian's /usr/bin/python3 (python3-vtk9; scripts/setup-bench).
VTK 9.1 on Debian needs an X display even for an offscreen window: without
DISPLAY the script re-runs itself under `xvfb-run -a`.

Input: a raw uint8 file, i fastest (--dims NXxNYxNZ; what
`volpack_anchor --save-volume` writes), or a NIfTI file (.nii, .nii.gz,
vtkNIFTIImageReader, first component, index space).  Spacing is 1,1,1 for
raw files (--spacing SX,SY,SZ to change it), the header's for NIfTI.

Camera (shared/CONTRACT.md): the volume's origin is put at -(n-1)/2*spacing
so VTK world coordinates are shearcast's object coordinates p; with
R = Rz(roll)Rx(el)Ry(az) (rows = eye axes in object space) the camera looks
along -R[2] from +R[2], view-up R[1] (so screen right is R[0]), parallel
projection with ParallelScale = H/(2*zoom), zoom = shearcast's default
(the box diagonal fits the smaller image side) unless --zoom.

Transfer function: ea -- scalar opacity 0 at 0..40, linear to 1 at 200, 1
to 255, per unit length (ScalarOpacityUnitDistance 1 = one voxel at spacing
1), colour = value/255 grey, no shading, linear interpolation; VTK
interpolates and then classifies (post-classification, like shearcast).
mip -- SetBlendModeToMaximumIntensity, opacity 1, colour = value/255:
pixel = max value/255, shearcast's --mode mip --window 0,255.

Timing: F calls of RenderWindow.Render(), each after camera.Modified() (the
mapper re-casts every ray on every Render; nothing is cached between frames).
The first Render (texture and buffer set-up) is not counted.  Prints one
JSON line; writes the last frame as PNG.
"""

import argparse
import json
import math
import os
import shutil
import statistics
import sys
import time

RAMP_LO, RAMP_HI = 40.0, 200.0


def reexec_under_xvfb():
    if os.environ.get("DISPLAY") or os.environ.get("VTK_ANCHOR_NO_XVFB"):
        return
    xvfb = shutil.which("xvfb-run")
    if not xvfb:
        sys.exit("vtk_anchor: no DISPLAY and no xvfb-run (scripts/setup-bench installs xvfb)")
    os.environ["VTK_ANCHOR_NO_XVFB"] = "1"
    args = [xvfb, "-a", "-s", "-screen 0 1280x1024x24", sys.executable] + sys.argv
    os.execv(xvfb, args)


def parse_triple(text, name, conv=float, default=0.0):
    parts = text.split(",")
    if len(parts) > 3:
        sys.exit("vtk_anchor: %s %s: at most three values" % (name, text))
    try:
        vals = [conv(p) for p in parts]
    except ValueError:
        sys.exit("vtk_anchor: %s %s: not numbers" % (name, text))
    return vals + [default] * (3 - len(vals))


def rotation(az, el, roll):
    """R = Rz(roll) Rx(el) Ry(az), rows are the eye axes in object space."""
    a, b, c = (math.radians(x) for x in (az, el, roll))
    ry = [[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]]
    rx = [[1, 0, 0], [0, math.cos(b), -math.sin(b)], [0, math.sin(b), math.cos(b)]]
    rz = [[math.cos(c), -math.sin(c), 0], [math.sin(c), math.cos(c), 0], [0, 0, 1]]

    def mul(p, q):
        return [[sum(p[i][k] * q[k][j] for k in range(3)) for j in range(3)] for i in range(3)]

    return mul(rz, mul(rx, ry))


def fit_zoom(dims, spacing, w, h):
    d2 = 0.0
    for n, s in zip(dims, spacing):
        ext = (n - 1 if n > 1 else 1) * s
        d2 += ext * ext
    diam = math.sqrt(d2)
    return min(w, h) / diam if diam > 0 else 1.0


def load_volume(vtk, args):
    if args.input.endswith((".nii", ".nii.gz")):
        reader = vtk.vtkNIFTIImageReader()
        reader.SetFileName(args.input)
        reader.Update()
        img = vtk.vtkImageData()
        img.DeepCopy(reader.GetOutput())
        dims = list(img.GetDimensions())
        spacing = [abs(s) for s in img.GetSpacing()]
        if args.spacing:
            spacing = parse_triple(args.spacing, "--spacing", float, 1.0)
        img.SetSpacing(spacing)
        return img, dims, spacing
    import numpy as np
    from vtk.util import numpy_support

    if not args.dims:
        sys.exit("vtk_anchor: %s: a raw file needs --dims NXxNYxNZ" % args.input)
    try:
        dims = [int(x) for x in args.dims.lower().split("x")]
        assert len(dims) == 3 and min(dims) >= 1
    except (ValueError, AssertionError):
        sys.exit("vtk_anchor: --dims %s: need NXxNYxNZ" % args.dims)
    data = np.fromfile(args.input, dtype=np.uint8)
    if data.size != dims[0] * dims[1] * dims[2]:
        sys.exit("vtk_anchor: %s: %d bytes, --dims %s needs %d" %
                 (args.input, data.size, args.dims, dims[0] * dims[1] * dims[2]))
    spacing = parse_triple(args.spacing, "--spacing", float, 1.0) if args.spacing else [1.0, 1.0, 1.0]
    img = vtk.vtkImageData()
    img.SetDimensions(*dims)
    img.SetSpacing(*spacing)
    arr = numpy_support.numpy_to_vtk(data, deep=True, array_type=vtk.VTK_UNSIGNED_CHAR)
    arr.SetName("value")
    img.GetPointData().SetScalars(arr)
    return img, dims, spacing


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("input")
    ap.add_argument("--dims", help="NXxNYxNZ of a raw uint8 file")
    ap.add_argument("--spacing", help="SX,SY,SZ (raw default 1,1,1)")
    ap.add_argument("--view", default="0,0,0")
    ap.add_argument("--size", default="512x512")
    ap.add_argument("--zoom", type=float, default=0.0)
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--mode", choices=["ea", "mip"], default="ea")
    ap.add_argument("--sample-distance", type=float, default=1.0,
                    help="ray step in world units (VTK's default 1)")
    ap.add_argument("--threads", type=int, default=0,
                    help="mapper threads (0: VTK's default, all cores)")
    ap.add_argument("--out", "-o", required=True)
    args = ap.parse_args()
    try:
        w, h = (int(x) for x in args.size.lower().split("x"))
        assert w > 0 and h > 0
    except (ValueError, AssertionError):
        sys.exit("vtk_anchor: --size %s: need WxH" % args.size)
    if args.frames < 1:
        sys.exit("vtk_anchor: --frames must be >= 1")
    az, el, roll = parse_triple(args.view, "--view")

    reexec_under_xvfb()
    import vtk

    img, dims, spacing = load_volume(vtk, args)
    img.SetOrigin(*[-(n - 1) / 2.0 * s for n, s in zip(dims, spacing)])
    zoom = args.zoom if args.zoom > 0 else fit_zoom(dims, spacing, w, h)

    opacity = vtk.vtkPiecewiseFunction()
    colour = vtk.vtkColorTransferFunction()
    colour.AddRGBPoint(0.0, 0.0, 0.0, 0.0)
    colour.AddRGBPoint(255.0, 1.0, 1.0, 1.0)
    if args.mode == "ea":
        opacity.AddPoint(0.0, 0.0)
        opacity.AddPoint(RAMP_LO, 0.0)
        opacity.AddPoint(RAMP_HI, 1.0)
        opacity.AddPoint(255.0, 1.0)
    else:
        opacity.AddPoint(0.0, 1.0)
        opacity.AddPoint(255.0, 1.0)

    prop = vtk.vtkVolumeProperty()
    prop.SetColor(colour)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(1.0)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()

    mapper = vtk.vtkFixedPointVolumeRayCastMapper()
    mapper.SetInputData(img)
    if args.mode == "mip":
        mapper.SetBlendModeToMaximumIntensity()
    else:
        mapper.SetBlendModeToComposite()
    mapper.SetAutoAdjustSampleDistances(0)
    mapper.SetSampleDistance(args.sample_distance)
    mapper.SetImageSampleDistance(1.0)
    if args.threads > 0:
        mapper.SetNumberOfThreads(args.threads)

    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)

    ren = vtk.vtkRenderer()
    ren.SetBackground(0.0, 0.0, 0.0)
    ren.AddVolume(volume)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(w, h)
    win.SetMultiSamples(0)
    win.AddRenderer(ren)

    R = rotation(az, el, roll)
    radius = 0.5 * math.sqrt(sum(((n - 1) * s) ** 2 for n, s in zip(dims, spacing))) or 1.0
    cam = ren.GetActiveCamera()
    cam.ParallelProjectionOn()
    cam.SetFocalPoint(0.0, 0.0, 0.0)
    dist = 4.0 * radius
    cam.SetPosition(*[dist * R[2][k] for k in range(3)])
    cam.SetViewUp(*R[1])
    cam.SetParallelScale(h / (2.0 * zoom))
    cam.SetClippingRange(dist - 2.0 * radius, dist + 2.0 * radius)

    win.Render()  # set-up frame, not timed
    ms = []
    for _ in range(args.frames):
        cam.Modified()
        t0 = time.perf_counter()
        win.Render()
        ms.append((time.perf_counter() - t0) * 1e3)

    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    grab.Update()
    writer = vtk.vtkPNGWriter()
    writer.SetFileName(args.out)
    writer.SetInputConnection(grab.GetOutputPort())
    writer.Write()

    print(json.dumps({
        "renderer": "vtk",
        "mode": args.mode,
        "frame_ms": {"median": round(statistics.median(ms), 3),
                     "min": round(min(ms), 3), "max": round(max(ms), 3)},
        "frames": args.frames,
        "size": [w, h],
        "view": [az, el, roll],
        "dims": dims,
        "zoom": round(zoom, 6),
        "sample_distance": args.sample_distance,
        "threads": mapper.GetNumberOfThreads(),
        "vtk": vtk.vtkVersion.GetVTKVersion(),
    }, separators=(",", ":")))


if __name__ == "__main__":
    main()
