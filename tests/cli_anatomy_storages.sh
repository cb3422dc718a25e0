#!/usr/bin/env bash
# One anatomy stored as files seven ways (NIfTI RAS, LPS, permuted, qform
# only; NRRD in LPS space; an axial and a sagittal DICOM series) renders the
# RAS file's picture for every named view and an angle view, and slices it
# byte for byte, the marker where a radiologist expects it: see
# tests/anatomy_storages.py.
# Usage: cli_anatomy_storages.sh PATH/TO/shearcast.  Exit 0 pass, 1 fail,
# 77 skip (python3-pydicom or python3-numpy missing outside CI).
set -u
SC=${1:?usage: cli_anatomy_storages.sh SHEARCAST}
T=${SC_TEST_TMP:-/tmp/sc_cli_anatomy_storages}
PY=/usr/bin/python3
rm -rf "$T" && mkdir -p "$T" || { echo "FAIL: cannot create $T"; exit 1; }
if ! "$PY" -c 'import pydicom, numpy' 2>/dev/null; then
    echo "missing python3-pydicom or python3-numpy"
    [ -n "${CI:-}" ] && exit 1
    exit 77
fi
exec "$PY" -W ignore "$(dirname "$0")/anatomy_storages.py" "$SC" "$T"
