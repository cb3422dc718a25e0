#!/usr/bin/python3
"""Writes the DICOM series (and their NIfTI twins) that cli_dicom.sh reads.

Usage: dicom_series.py OUTDIR

One anatomy, nx*ny*nz int16 voxels each holding its own value, stored as:
  axial/        LPS axial slices (IOP 1,0,0,0,1,0), the files named and
                InstanceNumber'ed in a shuffled order, spacing 0.75 x 1.25 x 1.5
  axial.nii     its NIfTI twin: the same voxels and the RAS sform
  reversed/     the same slices with InstanceNumber and names running
                against the position
  rescale/      stored (value + 1000) / 2 with RescaleSlope 2, intercept -1000;
                rescale.nii the twin with scl_slope/inter
  unsigned8/    uint8 voxels (value mod 200), unsigned8.nii
  unsigned16/   uint16 voxels (value + 40000), signed8/ int8 (value mod 200
                - 100), and their NIfTI twins
  unit/         spacing 1 axial, and sagittal/ the same anatomy acquired
                sagittally (IOP 0,1,0,0,0,-1, slices along x)
  two/          two series in one folder (descriptions "first", "second")
  bad-*/        hostile folders (truncated file, absurd Rows/Columns,
                a missing ImagePositionPatient, a missing slice, mixed sizes,
                no DICOM at all)
pydicom and numpy from Debian (python3-pydicom, python3-numpy).
"""
import os
import random
import struct
import sys

import numpy as np
import pydicom
from pydicom.dataset import Dataset, FileDataset, FileMetaDataset
from pydicom.uid import ExplicitVRLittleEndian, generate_uid

NX, NY, NZ = 6, 5, 7
CT = "1.2.840.10008.5.1.4.1.1.2"


def anatomy():
    """values[k, j, i] (z, row, column), all different, signed"""
    k, j, i = np.meshgrid(np.arange(NZ), np.arange(NY), np.arange(NX), indexing="ij")
    return (i + 10 * j + 100 * k - 300).astype(np.int16)


def write_slice(path, pixels, ipp, iop, spacing, series, desc, number,
                slope=None, inter=None, rows=None, cols=None):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = CT
    meta.MediaStorageSOPInstanceUID = generate_uid()
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    ds = FileDataset(path, {}, file_meta=meta, preamble=b"\0" * 128)
    ds.is_little_endian = True
    ds.is_implicit_VR = False
    ds.SOPClassUID = CT
    ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.Modality = "CT"
    ds.PatientName = "Test^Anatomy"
    ds.StudyInstanceUID = generate_uid()
    ds.SeriesInstanceUID = series
    ds.SeriesDescription = desc
    ds.InstanceNumber = number
    if ipp is not None:
        ds.ImagePositionPatient = [repr(float(v)) for v in ipp]
    ds.ImageOrientationPatient = [repr(float(v)) for v in iop]
    ds.PixelSpacing = [repr(float(spacing[0])), repr(float(spacing[1]))]
    ds.SliceThickness = repr(float(spacing[2]))
    ds.Rows = rows if rows is not None else pixels.shape[0]
    ds.Columns = cols if cols is not None else pixels.shape[1]
    ds.SamplesPerPixel = 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    signed = pixels.dtype.kind == "i"
    ds.BitsAllocated = ds.BitsStored = 8 * pixels.dtype.itemsize
    ds.HighBit = ds.BitsStored - 1
    ds.PixelRepresentation = 1 if signed else 0
    if slope is not None:
        ds.RescaleSlope = repr(float(slope))
        ds.RescaleIntercept = repr(float(inter))
    ds.PixelData = pixels.astype(pixels.dtype.newbyteorder("<")).tobytes()
    ds.save_as(path, write_like_original=False)


def series_of(out, name, vol, spacing, origin, iop=(1, 0, 0, 0, 1, 0), order=None,
              desc=None, uid=None, **kw):
    """vol[k] is slice k at origin + k*spacing[2]*normal (LPS); spacing is
    (between columns, between rows, between slices)."""
    d = os.path.join(out, name)
    os.makedirs(d, exist_ok=True)
    uid = uid or generate_uid()
    row, col = np.array(iop[:3], float), np.array(iop[3:], float)
    normal = np.cross(row, col)
    n = vol.shape[0]
    order = order if order is not None else list(range(n))
    for pos, k in enumerate(order):
        ipp = np.array(origin, float) + k * spacing[2] * normal
        # DICOM PixelSpacing is (between rows, between columns)
        write_slice(os.path.join(d, "im%03d.dcm" % pos), vol[k], ipp, iop,
                    (spacing[1], spacing[0], spacing[2]), uid, desc or name,
                    pos + 1, **kw)
    return uid


def nifti(path, vol, srow, slope=0.0, inter=0.0):
    """vol[k, j, i] as a NIfTI-1 (i fastest), sform srow (3x4, RAS)"""
    nz, ny, nx = vol.shape
    code = {np.dtype(np.int16): (4, 16), np.dtype(np.uint8): (2, 8),
            np.dtype(np.uint16): (512, 16), np.dtype(np.int8): (256, 8)}[vol.dtype]
    h = bytearray(352)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, nx, ny, nz, 1, 1, 1, 1)
    struct.pack_into("<hh", h, 70, *code)
    struct.pack_into("<8f", h, 76, 1, 1, 1, 1, 1, 1, 1, 1)
    struct.pack_into("<fff", h, 108, 352, slope, inter)
    h[123] = 2
    struct.pack_into("<h", h, 254, 1)
    struct.pack_into("<12f", h, 280, *[float(v) for v in np.ravel(srow)])
    h[344:348] = b"n+1\0"
    with open(path, "wb") as f:
        f.write(bytes(h))
        f.write(vol.astype(vol.dtype.newbyteorder("<")).tobytes())


def lps_twin(spacing, origin):
    """the RAS sform of an axial LPS series: x and y negated"""
    sx, sy, sz = spacing
    return [[-sx, 0, 0, -origin[0]], [0, -sy, 0, -origin[1]], [0, 0, sz, origin[2]]]


def main(out):
    os.makedirs(out, exist_ok=True)
    rnd = random.Random(13)
    vol = anatomy()
    sp, org = (0.75, 1.25, 1.5), (-2.5, 3.75, -6.0)
    shuffled = list(range(NZ))
    rnd.shuffle(shuffled)
    series_of(out, "axial", vol, sp, org, order=shuffled)
    nifti(os.path.join(out, "axial.nii"), vol, lps_twin(sp, org))
    series_of(out, "reversed", vol, sp, org, order=list(reversed(range(NZ))))
    stored = ((vol.astype(np.int32) + 1000) // 2).astype(np.int16)
    series_of(out, "rescale", stored, sp, org, slope=2, inter=-1000)
    nifti(os.path.join(out, "rescale.nii"), stored, lps_twin(sp, org), 2.0, -1000.0)
    u8 = (vol.astype(np.int32) % 200).astype(np.uint8)
    series_of(out, "unsigned8", u8, sp, org)
    nifti(os.path.join(out, "unsigned8.nii"), u8, lps_twin(sp, org))
    # uint16 past int16's range, int8 with negative values
    u16 = (vol.astype(np.int32) + 40000).astype(np.uint16)
    series_of(out, "unsigned16", u16, sp, org)
    nifti(os.path.join(out, "unsigned16.nii"), u16, lps_twin(sp, org))
    s8 = (vol.astype(np.int32) % 200 - 100).astype(np.int8)
    series_of(out, "signed8", s8, sp, org)
    nifti(os.path.join(out, "signed8.nii"), s8, lps_twin(sp, org))

    # spacing 1: axial, and the same anatomy acquired sagittally: rows
    # along +y (posterior), columns along -z (superior first), so the
    # normal is -x: slice m at LPS x = org_x + NX-1 - m holds axial column
    # NX-1-m
    one = (1.0, 1.0, 1.0)
    series_of(out, "unit", vol, one, org)
    sag = np.empty((NX, NZ, NY), np.int16)   # [slice][row: z desc][col: y]
    for m in range(NX):
        sag[m] = vol[::-1, :, NX - 1 - m]
    top = (org[0] + NX - 1, org[1], org[2] + NZ - 1)
    series_of(out, "sagittal", sag, one, top, iop=(0, 1, 0, 0, 0, -1),
              order=list(reversed(range(NX))))

    # two series in one folder
    a = series_of(out, "two", vol, sp, org, desc="first", uid="1.2.826.0.1.3680043.13.1")
    b = series_of(os.path.join(out, "two-b"), "", vol[:3], sp, org, desc="second",
                  uid="1.2.826.0.1.3680043.13.2")
    for f in os.listdir(os.path.join(out, "two-b")):
        os.rename(os.path.join(out, "two-b", f), os.path.join(out, "two", "b-" + f))
    os.rmdir(os.path.join(out, "two-b"))

    # hostile folders
    series_of(out, "bad-truncated", vol, sp, org)
    p = os.path.join(out, "bad-truncated", "im003.dcm")
    with open(p, "rb") as f:
        data = f.read()
    with open(p, "wb") as f:
        f.write(data[: len(data) - 40])
    series_of(out, "bad-dims", vol[:2], sp, org, rows=60000, cols=60000)
    d = os.path.join(out, "bad-noipp")
    series_of(out, "bad-noipp", vol[:3], sp, org)
    ds = pydicom.dcmread(os.path.join(d, "im001.dcm"))
    del ds.ImagePositionPatient
    ds.save_as(os.path.join(d, "im001.dcm"))
    series_of(out, "bad-gap", vol, sp, org)
    os.remove(os.path.join(out, "bad-gap", "im003.dcm"))
    uid = series_of(out, "bad-mixed", vol[:3], sp, org)
    write_slice(os.path.join(out, "bad-mixed", "im009.dcm"), vol[0][:4, :4],
                (org[0], org[1], org[2] + 3 * sp[2]), (1, 0, 0, 0, 1, 0),
                (sp[1], sp[0], sp[2]), uid, "bad-mixed", 9)
    os.makedirs(os.path.join(out, "bad-empty"), exist_ok=True)
    with open(os.path.join(out, "bad-empty", "README.txt"), "w") as f:
        f.write("not DICOM\n")


if __name__ == "__main__":
    main(sys.argv[1])
