#!/usr/bin/python3
"""One anatomy stored as files seven ways renders the same (issue 13).

Usage: anatomy_storages.py SHEARCAST OUTDIR

The anatomy is tests/test_anatomy.c's: a 21x25x17 RAS grid (spacing 1, 1.2,
1.5 mm), a dim ellipsoid "head" (60) and a bright marker cube (250) in its
right-anterior-superior corner, centred near the patient-space origin.  It
is written as files, each with the transform that says where its voxels are:

  ras.nii        NIfTI sform, the RAS grid as it is
  lps.nii        NIfTI sform, the i and j axes reversed (LPS storage)
  permuted.nii   NIfTI sform, the axes stored as (j, k, i)
  qform.nii      the LPS storage with a qform only (sform_code 0): the
                 quaternion (0, 0, 1) turns x and y, pixdim the spacing
  lps.nrrd       NRRD in space left-posterior-superior, the RAS grid
  dicom/         an axial DICOM series (LPS rows and columns), uint8,
                 its files in a shuffled order
  sagittal/      a sagittal DICOM acquisition (rows along -S, columns along
                 +P, slices along -L), uint16

and `shearcast render` must give the RAS file's picture for every named view
and an angle view within 35 dB PSNR (MIP, 96x96; the in-memory test's
bound: the sample positions differ by flips, so not bit for bit; a mirror
scores about 15), with the marker where a radiologist expects it (anterior:
the patient's right on the screen's left, superior up; posterior: right on
the right; left: anterior on the left; right: anterior on the right;
superior: right on the right, anterior up; inferior: right on the left,
anterior up).  `shearcast slice` through the marker in each plane must give
the RAS file's slice byte for byte (nearest: every storage samples the same
voxels), the marker at the radiological layout's place: axial anterior up
and the patient's right on the left, coronal superior up and right on the
left, sagittal superior up and anterior on the left.

Writes with pydicom and numpy from Debian; reads the PNGs with zlib.
"""
import os
import random
import struct
import subprocess
import sys
import zlib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from dicom_series import series_of  # noqa: E402

NI, NJ, NK = 21, 25, 17
SP = (1.0, 1.2, 1.5)
ORG = (-10.0, -14.4, -12.0)   # RAS position of grid voxel (0, 0, 0)
SIZE = 96
PSNR_MIN = 35.0


def anatomy():
    """a[k, j, i] of the RAS grid"""
    k, j, i = np.meshgrid(np.arange(NK), np.arange(NJ), np.arange(NI), indexing="ij")
    x, y, z = (i - 10.0) / 9.5, (j - 12.0) / 11.5, (k - 8.0) / 7.5
    a = np.where(x * x + y * y + z * z <= 1.0, 60, 0).astype(np.uint8)
    a[12:16, 18:23, 15:19] = 250
    return a


def nifti(path, vol, srow=None, quat=None, qoff=None):
    """vol[c, b, a] (a fastest); an sform (3x4) or a qform (b, c, d and the
    offsets, qfac 1); pixdim the column norms of the transform"""
    nz, ny, nx = vol.shape
    code = {np.dtype(np.uint8): (2, 8), np.dtype(np.uint16): (512, 16)}[vol.dtype]
    h = bytearray(352)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, nx, ny, nz, 1, 1, 1, 1)
    struct.pack_into("<hh", h, 70, *code)
    if srow is not None:
        m = np.array(srow, float)
        pix = [float(np.linalg.norm(m[:, c])) for c in range(3)]
    else:
        pix = list(PIX_Q)
    struct.pack_into("<8f", h, 76, 1, pix[0], pix[1], pix[2], 1, 1, 1, 1)
    struct.pack_into("<fff", h, 108, 352, 0, 0)
    h[123] = 2
    if srow is not None:
        struct.pack_into("<hh", h, 252, 0, 1)
        struct.pack_into("<12f", h, 280, *[float(v) for v in np.ravel(srow)])
    else:
        struct.pack_into("<hh", h, 252, 1, 0)
        struct.pack_into("<6f", h, 256, *quat, *qoff)
    h[344:348] = b"n+1\0"
    with open(path, "wb") as f:
        f.write(bytes(h))
        f.write(vol.astype(vol.dtype.newbyteorder("<")).tobytes())


PIX_Q = SP


def nrrd(path, vol):
    """the RAS grid in LPS space: directions and origin negated in x and y"""
    nz, ny, nx = vol.shape
    hdr = ("NRRD0004\ntype: uint8\ndimension: 3\nspace: left-posterior-superior\n"
           "sizes: %d %d %d\nspace directions: (-%g,0,0) (0,-%g,0) (0,0,%g)\n"
           "space origin: (%g,%g,%g)\nencoding: raw\n\n"
           % (nx, ny, nz, SP[0], SP[1], SP[2], -ORG[0], -ORG[1], ORG[2]))
    with open(path, "wb") as f:
        f.write(hdr.encode())
        f.write(vol.tobytes())


def write(out):
    os.makedirs(out, exist_ok=True)
    a = anatomy()
    far = [ORG[0] + SP[0] * (NI - 1), ORG[1] + SP[1] * (NJ - 1), ORG[2] + SP[2] * (NK - 1)]
    nifti(os.path.join(out, "ras.nii"), a,
          [[SP[0], 0, 0, ORG[0]], [0, SP[1], 0, ORG[1]], [0, 0, SP[2], ORG[2]]])
    lps = a[:, ::-1, ::-1].copy()   # stored (NI-1-i, NJ-1-j, k)
    nifti(os.path.join(out, "lps.nii"), lps,
          [[-SP[0], 0, 0, far[0]], [0, -SP[1], 0, far[1]], [0, 0, SP[2], ORG[2]]])
    perm = np.transpose(a, (2, 0, 1)).copy()   # perm[i, k, j]: stored (j, k, i)
    nifti(os.path.join(out, "permuted.nii"), perm,
          [[0, 0, SP[0], ORG[0]], [SP[1], 0, 0, ORG[1]], [0, SP[2], 0, ORG[2]]])
    # the qform: 180 degrees about z (quaternion a = 0, b = c = 0, d = 1)
    nifti(os.path.join(out, "qform.nii"), lps, quat=(0.0, 0.0, 1.0),
          qoff=(far[0], far[1], ORG[2]))
    nrrd(os.path.join(out, "lps.nrrd"), a)
    # axial DICOM: rows along +P, columns along +L (LPS), so pixel (r, c)
    # of slice k is grid (NI-1-c, NJ-1-r, k): the LPS storage
    order = list(range(NK))
    random.Random(13).shuffle(order)
    series_of(out, "dicom", lps, (SP[0], SP[1], SP[2]), (-far[0], -far[1], ORG[2]),
              order=order)
    # sagittal DICOM: columns along +P (grid j = NJ-1-c), rows along -S
    # (k = NK-1-r), slices along -L (the normal (-1, 0, 0) in LPS: slice m
    # is grid i = m)
    sag = np.empty((NI, NK, NJ), np.uint16)
    for m in range(NI):
        sag[m] = a[::-1, ::-1, m]
    series_of(out, "sagittal", sag, (SP[1], SP[2], SP[0]), (-ORG[0], -far[1], far[2]),
              iop=(0, 1, 0, 0, 0, -1), order=list(reversed(range(NI))))


def png(path):
    """an 8-bit grey/RGB/RGBA PNG as an (h, w, 3) uint8 array"""
    with open(path, "rb") as f:
        data = f.read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat = 8, b""
    while pos < len(data):
        n, = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    assert depth == 8 and ctype in (0, 2, 6), (path, depth, ctype)
    bpp = {0: 1, 2: 3, 6: 4}[ctype]
    raw = zlib.decompress(idat)
    stride = w * bpp
    img = np.zeros((h, stride), np.int32)
    prev = np.zeros(stride, np.int32)
    for y in range(h):
        ft = raw[y * (stride + 1)]
        line = np.frombuffer(raw, np.uint8, stride, y * (stride + 1) + 1).astype(np.int32)
        cur = np.zeros(stride, np.int32)
        for x in range(stride):
            left = cur[x - bpp] if x >= bpp else 0
            up = prev[x]
            ul = prev[x - bpp] if x >= bpp else 0
            if ft == 0:
                p = 0
            elif ft == 1:
                p = left
            elif ft == 2:
                p = up
            elif ft == 3:
                p = (left + up) // 2
            else:
                pa, pb, pc = abs(up - ul), abs(left - ul), abs(left + up - 2 * ul)
                p = left if pa <= pb and pa <= pc else (up if pb <= pc else ul)
            cur[x] = (line[x] + p) & 255
        img[y] = cur
        prev = cur
    img = img.reshape(h, w, bpp)
    if bpp == 1:
        img = np.repeat(img, 3, axis=2)
    return img[:, :, :3].astype(np.uint8)


def psnr(a, b):
    d = (a.astype(float) - b.astype(float)) ** 2
    m = d.mean()
    return float("inf") if m == 0 else 10 * np.log10(255.0 ** 2 / m)


def marker(img, level):
    """the centroid of pixels brighter than level: (x right, y up) in units
    of the image size about its centre"""
    ys, xs = np.nonzero(img[:, :, 0] > level)
    if len(xs) == 0:
        return None
    h, w = img.shape[:2]
    return (xs + 0.5).mean() / w - 0.5, 0.5 - (ys + 0.5).mean() / h


# where the right-anterior-superior marker must be: +1 right/up, -1 left/down
VIEWS = {"anterior": (-1, 1), "posterior": (1, 1), "left": (-1, 1), "right": (1, 1),
         "superior": (1, 1), "inferior": (-1, 1)}
# slices through the marker's centre: (plane, position mm, expected x, y)
MC = [ORG[c] + SP[c] * m for c, m in enumerate((16.5, 20.0, 13.5))]
PLANES = [("axial", MC[2], -1, 1), ("coronal", MC[1], -1, 1), ("sagittal", MC[0], -1, 1)]
STORAGES = ["lps.nii", "permuted.nii", "qform.nii", "lps.nrrd", "dicom", "sagittal"]


def main(sc, out):
    write(out)
    fails = []

    def run(*args):
        r = subprocess.run([sc] + list(args), capture_output=True, text=True)
        if r.returncode:
            fails.append("%s: status %d: %s" % (" ".join(args), r.returncode, r.stderr.strip()))
        return r.returncode == 0

    worst = float("inf")
    for view in list(VIEWS) + ["30,20,10"]:
        ref = os.path.join(out, "ras-%s.png" % view)
        if not run("render", os.path.join(out, "ras.nii"), "-o", ref, "--size",
                   "%dx%d" % (SIZE, SIZE), "--view", view):
            continue
        r = png(ref)
        if view in VIEWS:
            ex = VIEWS[view]
            at = marker(r, 150)
            if at is None or at[0] * ex[0] <= 0.05 or at[1] * ex[1] <= 0.05:
                fails.append("ras.nii view %s: the marker at %s, expected %s and %s"
                             % (view, at, "right" if ex[0] > 0 else "left",
                                "up" if ex[1] > 0 else "down"))
        for s in STORAGES:
            o = os.path.join(out, "%s-%s.png" % (s.replace(".", "_"), view))
            if not run("render", os.path.join(out, s), "-o", o, "--size",
                       "%dx%d" % (SIZE, SIZE), "--view", view):
                continue
            p = psnr(png(o), r)
            worst = min(worst, p)
            if p < PSNR_MIN:
                fails.append("%s view %s: %.1f dB from the RAS file's picture, want >= %g"
                             % (s, view, p, PSNR_MIN))
    # the transform is really applied: LPS in voxel space is the mirror
    o = os.path.join(out, "lps-voxel.png")
    if run("render", os.path.join(out, "lps.nii"), "-o", o, "--size", "%dx%d" % (SIZE, SIZE),
           "--view", "superior", "--space", "voxel"):
        p = psnr(png(o), png(os.path.join(out, "ras-superior.png")))
        if p >= 25:
            fails.append("lps.nii in voxel space is %.1f dB from the RAS picture: "
                         "the mirror should be far" % p)
    for plane, mm, ex, ey in PLANES:
        ref = os.path.join(out, "ras-%s.png" % plane)
        if not run("slice", os.path.join(out, "ras.nii"), "-o", ref, "--plane", plane,
                   "--position", "%.6g" % mm):
            continue
        r = png(ref)
        at = marker(r, 150)
        if at is None or at[0] * ex <= 0.05 or at[1] * ey <= 0.05:
            fails.append("ras.nii %s slice: the marker at %s, expected %s and up"
                         % (plane, at, "left" if ex < 0 else "right"))
        for s in STORAGES:
            o = os.path.join(out, "%s-%s.png" % (s.replace(".", "_"), plane))
            if run("slice", os.path.join(out, s), "-o", o, "--plane", plane,
                   "--position", "%.6g" % mm):
                im = png(o)
                if im.shape != r.shape or (im != r).any():
                    n = -1 if im.shape != r.shape else int((im != r).any(axis=2).sum())
                    fails.append("%s %s slice: %s pixels differ from the RAS file's"
                                 % (s, plane, "all" if n < 0 else n))
    for f in fails:
        print("FAIL", f)
    print("anatomy storages: %d files x 7 views, worst %.1f dB from the RAS file's "
          "picture; 3 slice planes byte for byte; %d failure(s)"
          % (len(STORAGES), worst, len(fails)))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
