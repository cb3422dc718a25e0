"""shearcast: shear-warp volume rendering from Python (docs/library.md).

    import shearcast
    vol = shearcast.load("/usr/share/mricron/templates/ch2.nii.gz")
    img = shearcast.render(vol, mode="ea", tf="bone", shade="phong")
    img.shape        # (512, 512, 3), uint8: the pixels `shearcast render` writes

render() takes a loaded Volume or a numpy array in (z, y, x) order (x
fastest, as NIfTI stores voxels; borrowed without a copy when it is
C-contiguous uint8, int8, uint16, int16, int32, float32 or float64) and
the options of `shearcast render` with the same defaults, applied in the
same order: preset, then the handler selections, tf, window, gain, then
every handler parameter (HANDLER_PARAM=value keywords and set=[...]).
Library errors are raised as shearcast.Error with the library's message.
"""
import json as _json

import numpy as _np

from . import _core
from ._core import Error, __version__

__all__ = ["Error", "Image", "Volume", "load", "render", "turntable", "webp", "handlers",
           "engines", "presets", "read_png", "__version__"]


class Volume(_core.Volume):
    """A volume: shearcast.load(path), or Volume(array, spacing=(sx, sy, sz))
    for a numpy array in (z, y, x) order, borrowed without a copy.
    numpy.asarray(volume) is its voxels, (z, y, x), without a copy."""

    def __init__(self, array, spacing=(1.0, 1.0, 1.0)):
        array = _as_voxels(array)
        super().__init__(array, tuple(float(s) for s in spacing))
        self._array = array   # the borrowed memory lives as long as we do

    @property
    def transform(self):
        """The voxel-to-patient matrix (4x4, RAS millimetres): the file's,
        or diag(spacing) when it has none (see has_transform)."""
        m = _np.eye(4)
        m[:3, :] = _np.array(self.transform_rows)
        return m

    @property
    def dtype(self):
        return _np.dtype(self.type)

    def __array__(self, dtype=None):
        a = _np.asarray(memoryview(self))
        return a if dtype is None else a.astype(dtype)

    def __repr__(self):
        return ("<shearcast.Volume %s %s, spacing %s, range %s, %s>"
                % ("x".join(str(d) for d in self.dims), self.type,
                   self.spacing, self.range, self.format))


def _as_voxels(array):
    a = _np.asarray(array)
    if a.ndim != 3:
        raise ValueError("a volume is a 3-D array (z, y, x), not %d-D" % a.ndim)
    if a.dtype == _np.bool_:
        a = a.astype(_np.uint8)
    if a.dtype.kind not in "uif" or a.dtype.itemsize > 8 or \
            a.dtype.name not in ("uint8", "int8", "uint16", "int16", "int32",
                                 "float32", "float64"):
        raise TypeError("voxel type %s: uint8, int8, uint16, int16, int32, float32 or "
                        "float64" % a.dtype)
    # a copy only where the library cannot read the memory as it is
    return _np.ascontiguousarray(a, dtype=a.dtype.newbyteorder("="))


def load(path, raw=None, raw_offset=0, volume=0, max_memory=0):
    """Reads a volume file (.nii .nii.gz .nrrd .nhdr .den, raw with
    raw="NXxNYxNZ:TYPE[:ENDIAN]") or a built-in phantom ("demo",
    "demo:marschner-lobb:64"), as `shearcast render` does."""
    return _core.load(path, raw, raw_offset, volume, max_memory, Volume)


class Image(_np.ndarray):
    """An (h, w, 3) uint8 image; Jupyter shows it (_repr_png_: the PNG that
    `shearcast render -o x.png` writes for these pixels)."""

    def _repr_png_(self):
        a = _np.ascontiguousarray(self, dtype=_np.uint8)
        if a.ndim != 3 or a.shape[2] != 3:
            return None
        return _core.encode_png(a.tobytes(), a.shape[1], a.shape[0])

    def png(self):
        """The PNG bytes of the image."""
        return self._repr_png_()

    def webp(self, quality=0):
        """The WebP bytes of the image: lossless (quality 0, the PNG's
        pixels exactly), else lossy at quality 1..100."""
        return webp([self], quality=quality)


def _stages():
    return [s["name"] for s in handlers()["stages"]]


def _text(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return ",".join(_text(v) for v in value)
    return str(value)


def render(volume, mode=None, view=(0.0, 0.0, 0.0), size=(512, 512), window=None,
           tf=None, shade=None, spacing=None, engine="threads", threads=0,
           zoom=None, pan=(0.0, 0.0), space="patient", preset=None, resample=None,
           warp=None, classify=None, gain=None, ray_step=None, generic=False, set=(),
           **handler_params):
    """Renders one frame: an Image, numpy uint8 (h, w, 3), row 0 at the top.

    volume: a Volume (shearcast.load) or a numpy array (z, y, x) with
    spacing=(sx, sy, sz).  The other options are `shearcast render`'s:
    mode (mip, xray, ea, minip, average), view (az, el, roll) in degrees
    or a named view ("anterior", ...), size (w, h), window (lo, hi), tf
    ("ramp:T0,T1,AMAX", a colour map name, FILE.json), shade ("phong"),
    engine, threads (0: all cores), zoom (None: fit), pan (x, y), space
    ("patient" or "voxel"), preset, resample, warp, classify, gain,
    ray_step, generic.  Any handler parameter as HANDLER_PARAM=value
    (xray_gain=0.05, lut_colormap="hot") or set=["xray.gain=0.05"]; see
    shearcast.handlers()."""
    rgb, height, width = _core.render(*_render_args(
        volume, mode, view, size, window, tf, shade, spacing, engine, threads, zoom, pan,
        space, preset, resample, warp, classify, gain, ray_step, generic, set,
        handler_params))
    return _np.frombuffer(rgb, dtype=_np.uint8).reshape(height, width, 3).view(Image)


def turntable(volume, frames, view="anterior", **options):
    """A turntable, as `shearcast render --turntable N`: a list of frames
    Images, frame k the view turned 360 k / frames degrees about the
    patient's superior axis from view (default "anterior"), all rendered
    with one pipeline.  Each Image's .angles is its view (az, el, roll), which
    render(view=...) turns into the same pixels.  options: render()'s.
    shearcast.webp(frames, fps=25) makes the animation."""
    frames = int(frames)
    if not 1 <= frames <= 3600:
        raise ValueError("turntable: %d frames, expected 1..3600" % frames)
    out = []
    args = _render_args(volume, view=view, **options)
    for rgb, height, width, v in _core.render(*args, frames):
        img = _np.frombuffer(rgb, dtype=_np.uint8).reshape(height, width, 3).view(Image)
        img.angles = v
        out.append(img)
    return out


def webp(frames, fps=25, quality=0):
    """The WebP bytes of a list of (h, w, 3) uint8 images of one size: an
    animation at fps frames a second, looping (one image: a still), as
    `shearcast render --turntable N -o x.webp` writes it; lossless for
    quality 0 (each frame the PNG's pixels exactly), else lossy."""
    arrays = [_np.ascontiguousarray(f, dtype=_np.uint8) for f in frames]
    if not arrays or any(a.ndim != 3 or a.shape[2] != 3 or a.shape != arrays[0].shape
                         for a in arrays):
        raise ValueError("webp: a list of (h, w, 3) images of one size")
    h, w = arrays[0].shape[:2]
    return _core.encode_webp([a.tobytes() for a in arrays], w, h, float(fps), int(quality))


def _render_args(volume, mode=None, view=(0.0, 0.0, 0.0), size=(512, 512), window=None,
                 tf=None, shade=None, spacing=None, engine="threads", threads=0,
                 zoom=None, pan=(0.0, 0.0), space="patient", preset=None, resample=None,
                 warp=None, classify=None, gain=None, ray_step=None, generic=False, set=(),
                 handler_params=None, **more):
    """render()'s options as _core.render's arguments."""
    handler_params = dict(handler_params or {}, **more)
    if not isinstance(volume, _core.Volume):
        volume = Volume(volume, spacing if spacing is not None else (1.0, 1.0, 1.0))
    elif spacing is not None:
        raise ValueError("spacing is for arrays; a Volume has its own")
    steps = []
    if preset is not None:
        steps.append(("preset", str(preset)))
    for stage, name in (("integrate", mode), ("resample", resample), ("warp", warp),
                        ("shade", shade), ("classify", classify)):
        if name is not None:
            steps.append(("select", stage, str(name)))
    if tf is not None:
        steps.append(("tf", str(tf)))
    if window is not None:
        lo, hi = window
        steps.append(("window", float(lo), float(hi)))
    if gain is not None:
        steps.append(("set", "xray.gain", _text(gain)))
    for arg in ([set] if isinstance(set, str) else set):
        key, eq, value = str(arg).partition("=")
        if not eq:
            raise ValueError("set: '%s' is not HANDLER.PARAM=VALUE" % arg)
        steps.append(("set", key, value))
    known = {h["name"] for s in handlers()["stages"] for h in s["handlers"]}
    for key, value in handler_params.items():
        name, _, param = key.partition("_")
        if name not in known or not param:
            raise TypeError("render() got an unexpected keyword '%s' (a handler parameter "
                            "is HANDLER_PARAM: one of the handlers %s, see "
                            "shearcast.handlers())" % (key, ", ".join(sorted(known))))
        steps.append(("set", name + "." + param, _text(value)))
    if isinstance(view, str):
        view_text = view
    else:
        view_text = ",".join(repr(float(a)) for a in view)
    w, h = size
    return (volume, steps, str(engine), int(w), int(h), float(zoom) if zoom else 0.0,
            view_text, float(pan[0]), float(pan[1]), str(space), int(threads),
            float(ray_step) if ray_step else 0.0, bool(generic))


def read_png(path):
    """An 8-bit PNG's pixels as an (h, w, 3) uint8 Image (the library's reader)."""
    rgb, height, width = _core.read_png(path)
    return _np.frombuffer(rgb, dtype=_np.uint8).reshape(height, width, 3).view(Image)


_handlers = None


def handlers():
    """The stages, their handlers and every parameter's descriptor (name,
    type, help, default, min, max, ...): what `shearcast handlers --json`
    prints and the server sends."""
    global _handlers
    if _handlers is None:
        _handlers = _json.loads(_core.handlers_json())
    return _handlers


def engines():
    """The engines: name, help, threaded, distributed."""
    return _core.engines()


def presets():
    """The rendering presets: name, label, help, modality."""
    return _core.presets()
