/* shearcast._core: the Python module's C part, over the public API of
 * libshearcast.so only (the headers in include/shearcast/): volumes (loaded from a
 * file, or borrowing a buffer such as a numpy array, (z, y, x) with x
 * fastest, without a copy), one frame rendered into a bytearray of
 * h*w*3 bytes (the same 8-bit values as `shearcast render` writes), PNG
 * encoding and reading, and the handler, engine and preset tables.
 *
 * A C extension rather than ctypes: the structs it fills (sc_volume,
 * sc_render_options, sc_view) are compiled against the installed
 * headers, so a field added or moved there cannot silently break the
 * module; and it needs only Python.h (python3-dev), not numpy's headers:
 * arrays come in and go out through the buffer protocol.  numpy wraps the
 * results in __init__.py.  The GIL is released while loading and
 * rendering. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/shearcast.h>

static PyObject *sc_py_error;   /* shearcast.Error */

/* Raises shearcast.Error(message) with .code and .name from ctx. */
static PyObject *raise_ctx(const sc_context *ctx)
{
    PyObject *args = Py_BuildValue("(s)", ctx->msg[0] ? ctx->msg : sc_strerror(ctx->code));
    PyObject *e = args ? PyObject_Call(sc_py_error, args, NULL) : NULL;
    Py_XDECREF(args);
    if (!e)
        return NULL;
    PyObject *code = PyLong_FromLong(ctx->code);
    PyObject *name = PyUnicode_FromString(sc_strerror(ctx->code));
    if (code && name) {
        PyObject_SetAttrString(e, "code", code);
        PyObject_SetAttrString(e, "name", name);
    }
    Py_XDECREF(code);
    Py_XDECREF(name);
    PyErr_SetObject(sc_py_error, e);
    Py_DECREF(e);
    return NULL;
}

/* ---- Volume ------------------------------------------------------------ */

typedef struct {
    PyObject_HEAD
    sc_volume *vol;        /* owned (a loaded volume), or own_struct below */
    sc_volume own_struct;  /* a borrowed buffer's volume: data is view.buf */
    Py_buffer view;        /* the exporter's buffer, held while we live */
    int borrowed;
} VolumeObject;

static void Volume_dealloc(VolumeObject *self)
{
    if (self->borrowed)
        PyBuffer_Release(&self->view);
    else
        sc_volume_destroy(&self->vol);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* The buffer format character of each sc_dtype (native byte order). */
static const struct { sc_dtype t; char fmt; size_t size; } dtypes[] = {
    {SC_U8, 'B', 1}, {SC_I8, 'b', 1}, {SC_U16, 'H', 2}, {SC_I16, 'h', 2},
    {SC_I32, 'i', 4}, {SC_F32, 'f', 4}, {SC_F64, 'd', 8}};

static int dtype_of_format(const char *f, size_t itemsize, sc_dtype *out)
{
    if (f && (*f == '@' || *f == '=' || (*f == '<' && PY_LITTLE_ENDIAN) ||
              (*f == '>' && PY_BIG_ENDIAN)))
        f++;
    if (!f || !f[0] || f[1])
        return -1;
    for (size_t i = 0; i < sizeof dtypes / sizeof dtypes[0]; i++)
        if ((f[0] == dtypes[i].fmt || (f[0] == 'l' && dtypes[i].fmt == 'i' && itemsize == 4)) &&
            itemsize == dtypes[i].size) {
            *out = dtypes[i].t;
            return 0;
        }
    return -1;
}

static char format_of_dtype(sc_dtype t)
{
    for (size_t i = 0; i < sizeof dtypes / sizeof dtypes[0]; i++)
        if (dtypes[i].t == t)
            return dtypes[i].fmt;
    return 0;
}

/* Volume(array, spacing=(1, 1, 1)): borrows a C-contiguous 3-D buffer in
 * (z, y, x) order of uint8, int8, uint16, int16, int32, float32 or
 * float64 (native order).  __init__.py makes other arrays fit first. */
static int Volume_init(VolumeObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"array", "spacing", NULL};
    PyObject *obj, *spacing = NULL;
    sc_context ctx = {0};
    sc_volume *v = &self->own_struct;
    sc_dtype t;
    if (self->vol || self->borrowed) {
        PyErr_SetString(PyExc_TypeError, "Volume is already initialised");
        return -1;
    }
    if (!PyArg_ParseTupleAndKeywords(args, kw, "O|O", names, &obj, &spacing))
        return -1;
    if (PyObject_GetBuffer(obj, &self->view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_ND) < 0)
        return -1;
    self->borrowed = 1;
    if (self->view.ndim != 3) {
        PyErr_Format(PyExc_ValueError, "a volume is a 3-D array (z, y, x), not %d-D",
                     self->view.ndim);
        return -1;
    }
    if (dtype_of_format(self->view.format, (size_t)self->view.itemsize, &t)) {
        PyErr_Format(PyExc_TypeError, "voxel type '%s' (itemsize %zd): uint8, int8, uint16, "
                     "int16, int32, float32 or float64 in native byte order",
                     self->view.format, self->view.itemsize);
        return -1;
    }
    memset(v, 0, sizeof *v);
    for (int a = 0; a < 3; a++) {
        v->dim[a] = (int64_t)self->view.shape[2 - a];
        v->spacing[a] = 1.0;
    }
    if (spacing && spacing != Py_None &&
        !PyArg_ParseTuple(spacing, "ddd", &v->spacing[0], &v->spacing[1], &v->spacing[2])) {
        PyErr_SetString(PyExc_TypeError, "spacing is (sx, sy, sz): x fastest, as the dims");
        return -1;
    }
    v->type = t;
    v->slope = 1.0;
    v->data = self->view.buf;
    snprintf(v->format, sizeof v->format, "array");
    /* checks the dims before the range walks the data */
    for (int a = 0; a < 3; a++)
        if (v->dim[a] < 1 || v->dim[a] > SC_MAX_DIM) {
            PyErr_Format(PyExc_ValueError, "array axis %d has %lld voxels: 1..%d", 2 - a,
                         (long long)v->dim[a], SC_MAX_DIM);
            return -1;
        }
    sc_volume_update_range(v);
    if (sc_volume_validate(&ctx, v)) {
        raise_ctx(&ctx);
        return -1;
    }
    self->vol = v;
    return 0;
}

static int Volume_getbuffer(VolumeObject *self, Py_buffer *view, int flags)
{
    const sc_volume *v = self->vol;
    char *fmt;
    if (!v || !v->data) {
        PyErr_SetString(PyExc_BufferError, "the volume holds no voxels");
        return -1;
    }
    /* shape and strides (and the format) are allocated per view and freed
     * in releasebuffer: several views may be out at once */
    Py_ssize_t *dims = PyMem_Malloc(6 * sizeof *dims);
    if (!dims) {
        PyErr_NoMemory();
        return -1;
    }
    size_t es = sc_dtype_size(v->type);
    dims[0] = (Py_ssize_t)v->dim[2];
    dims[1] = (Py_ssize_t)v->dim[1];
    dims[2] = (Py_ssize_t)v->dim[0];
    dims[5] = (Py_ssize_t)es;
    dims[4] = dims[5] * dims[2];
    dims[3] = dims[4] * dims[1];
    fmt = PyMem_Malloc(2);
    if (!fmt) {
        PyMem_Free(dims);
        PyErr_NoMemory();
        return -1;
    }
    fmt[0] = format_of_dtype(v->type);
    fmt[1] = '\0';
    view->buf = v->data;
    view->obj = (PyObject *)self;
    Py_INCREF(self);
    view->len = (Py_ssize_t)sc_volume_bytes(v);
    view->readonly = 0;
    view->itemsize = (Py_ssize_t)es;
    view->format = fmt;
    view->ndim = 3;
    view->shape = dims;
    view->strides = dims + 3;
    view->suboffsets = NULL;
    view->internal = fmt;
    if (!(flags & PyBUF_FORMAT))
        view->format = NULL;   /* "B" is implied: only right for uint8 */
    return 0;
}

static void Volume_releasebuffer(VolumeObject *self, Py_buffer *view)
{
    (void)self;
    PyMem_Free(view->shape);
    PyMem_Free(view->internal);
}

static PyBufferProcs Volume_as_buffer = {
    (getbufferproc)Volume_getbuffer, (releasebufferproc)Volume_releasebuffer};

static PyObject *Volume_get(VolumeObject *self, void *what)
{
    const sc_volume *v = self->vol;
    const char *w = what;
    if (!v) {
        PyErr_SetString(PyExc_ValueError, "an empty Volume");
        return NULL;
    }
    if (!strcmp(w, "dims"))
        return Py_BuildValue("(LLL)", (long long)v->dim[0], (long long)v->dim[1],
                             (long long)v->dim[2]);
    if (!strcmp(w, "shape"))
        return Py_BuildValue("(LLL)", (long long)v->dim[2], (long long)v->dim[1],
                             (long long)v->dim[0]);
    if (!strcmp(w, "spacing"))
        return Py_BuildValue("(ddd)", v->spacing[0], v->spacing[1], v->spacing[2]);
    if (!strcmp(w, "type"))
        return PyUnicode_FromString(sc_dtype_name(v->type));
    if (!strcmp(w, "range"))
        return Py_BuildValue("(dd)", v->vmin, v->vmax);
    if (!strcmp(w, "scaling"))
        return Py_BuildValue("(dd)", v->slope, v->inter);
    if (!strcmp(w, "orientation"))
        return PyUnicode_FromString(v->orientation);
    if (!strcmp(w, "format"))
        return PyUnicode_FromString(v->format);
    if (!strcmp(w, "has_transform"))
        return PyBool_FromLong(v->has_patient);
    if (!strcmp(w, "transform_rows")) {
        double m[12];
        sc_volume_patient(v, m);
        return Py_BuildValue("((dddd)(dddd)(dddd))", m[0], m[1], m[2], m[3], m[4], m[5],
                             m[6], m[7], m[8], m[9], m[10], m[11]);
    }
    return NULL;
}

#define GET(name, doc) {name, (getter)Volume_get, NULL, doc, name}
static PyGetSetDef Volume_getset[] = {
    GET("dims", "(nx, ny, nz): voxels per axis, x fastest"),
    GET("shape", "(nz, ny, nx): the numpy shape of the voxels"),
    GET("spacing", "(sx, sy, sz): voxel size"),
    GET("type", "voxel type: uint8, int8, uint16, int16, int32, float32, float64"),
    GET("range", "(min, max) of the data values (after the scaling)"),
    GET("scaling", "(slope, inter): data value = stored * slope + inter"),
    GET("orientation", "e.g. 'RAS' from the file, '' when unknown"),
    GET("format", "nifti1, nifti2, nrrd, den, raw, demo, array"),
    GET("has_transform", "whether the file gives a voxel-to-patient transform"),
    GET("transform_rows", "the voxel-to-patient matrix, 3 rows of 4 (diag(spacing) "
        "without one)"),
    {NULL}};

static PyTypeObject VolumeType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "shearcast._core.Volume",
    .tp_doc = PyDoc_STR("A volume: from shearcast.load(path) or Volume(array, spacing); "
                        "numpy.asarray(volume) is its voxels, (z, y, x), no copy."),
    .tp_basicsize = sizeof(VolumeObject),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_BASETYPE,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Volume_init,
    .tp_dealloc = (destructor)Volume_dealloc,
    .tp_getset = Volume_getset,
    .tp_as_buffer = &Volume_as_buffer,
};

/* load(path, raw=None, raw_offset=0, volume=0, max_memory=0, cls=Volume):
 * an instance of cls (Volume or a subclass), its __init__ not called. */
static PyObject *py_load(PyObject *mod, PyObject *args, PyObject *kw)
{
    static char *names[] = {"path", "raw", "raw_offset", "volume", "max_memory", "cls",
                            NULL};
    PyTypeObject *cls = &VolumeType;
    const char *path, *raw = NULL;
    long long offset = 0;
    int index = 0, rc;
    Py_ssize_t max_memory = 0;
    PyObject *path_obj;
    sc_context ctx = {0};
    sc_load_options o = {0};
    sc_volume *vol = NULL;
    VolumeObject *self;
    (void)mod;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "O&|zLinO!", names, PyUnicode_FSConverter,
                                     &path_obj, &raw, &offset, &index, &max_memory,
                                     &PyType_Type, &cls))
        return NULL;
    if (!PyType_IsSubtype(cls, &VolumeType)) {
        Py_DECREF(path_obj);
        PyErr_SetString(PyExc_TypeError, "load: cls must be a Volume type");
        return NULL;
    }
    path = PyBytes_AS_STRING(path_obj);
    o.raw = raw;
    o.raw_offset = offset;
    o.volume_index = index;
    o.max_bytes = max_memory > 0 ? (size_t)max_memory : 0;
    Py_BEGIN_ALLOW_THREADS
    rc = sc_volume_load(&ctx, path, &o, &vol);
    Py_END_ALLOW_THREADS
    Py_DECREF(path_obj);
    if (rc)
        return raise_ctx(&ctx);
    self = (VolumeObject *)cls->tp_alloc(cls, 0);
    if (!self) {
        sc_volume_destroy(&vol);
        return NULL;
    }
    self->vol = vol;
    return (PyObject *)self;
}

/* ---- rendering ----------------------------------------------------------- */

/* One step of the pipeline, in the render command's order (__init__.py):
 * ("preset", NAME) ("select", STAGE, NAME) ("tf", SPEC) ("window", LO, HI)
 * ("set", "HANDLER.PARAM", VALUE). */
static int apply_step(sc_context *ctx, sc_pipeline *p, const sc_volume *vol, PyObject *step)
{
    const char *kind, *a = NULL, *b = NULL;
    double lo, hi;
    if (!PyTuple_Check(step) || PyTuple_GET_SIZE(step) < 2 ||
        !(kind = PyUnicode_AsUTF8(PyTuple_GET_ITEM(step, 0))))
        return sc_error(ctx, SC_EINVAL, "internal: a bad pipeline step");
    if (!strcmp(kind, "window")) {
        if (!PyArg_ParseTuple(step, "sdd", &kind, &lo, &hi))
            return -1;
        return sc_pipeline_set_window(ctx, p, lo, hi) ? sc_error_prefix(ctx, "window") : 0;
    }
    if (!PyArg_ParseTuple(step, "s|ss", &kind, &a, &b))
        return -1;
    if (!strcmp(kind, "preset"))
        return sc_pipeline_apply_preset(ctx, p, a, vol) ? sc_error_prefix(ctx, "preset") : 0;
    if (!strcmp(kind, "tf"))
        return sc_pipeline_apply_tf(ctx, p, a) ? sc_error_prefix(ctx, "tf") : 0;
    if (!strcmp(kind, "set"))
        return sc_pipeline_set(ctx, p, a, b) ? ctx->code : 0;
    if (!strcmp(kind, "select")) {
        for (int s = 0; s < SC_STAGE_COUNT; s++)
            if (!strcmp(sc_stage_name((sc_stage)s), a))
                return sc_pipeline_select(ctx, p, (sc_stage)s, b) ? ctx->code : 0;
        return sc_error(ctx, SC_EINVAL, "unknown stage '%s'", a);
    }
    return sc_error(ctx, SC_EINVAL, "internal: unknown pipeline step '%s'", kind);
}

/* (bytearray h*w*3, height, width): the image's 8-bit RGB, as the PNG
 * writer quantises it; destroys the image. */
static PyObject *rgb_result(sc_image **img)
{
    const sc_image *im = *img;
    PyObject *out = PyByteArray_FromStringAndSize(NULL, (Py_ssize_t)im->width * im->height * 3);
    PyObject *res = NULL;
    if (out) {
        sc_image_to_rgb8(im, (uint8_t *)PyByteArray_AS_STRING(out));
        res = Py_BuildValue("(Nii)", out, im->height, im->width);
    }
    sc_image_destroy(img);
    return res;
}

/* render(volume, steps, engine, width, height, zoom, view, pan_x, pan_y,
 *        space, threads, ray_step, generic, frames) -> (bytearray, height,
 * width); with frames > 0 a turntable (`shearcast render --turntable`):
 * a list of (bytearray, height, width, (az, el, roll)), frame k the view
 * sc_view_turntable(view, 360 k / frames), every frame from one pipeline. */
static PyObject *py_render(PyObject *mod, PyObject *args)
{
    VolumeObject *vo;
    PyObject *steps, *list = NULL;
    const char *engine, *view, *space;
    sc_render_options ro = {0};
    sc_context ctx = {0};
    sc_pipeline *p = NULL;
    sc_image *img = NULL;
    sc_view start;
    int rc = SC_OK, frames = 0;
    (void)mod;
    if (!PyArg_ParseTuple(args, "O!O!siidsddsidp|i", &VolumeType, &vo, &PyList_Type, &steps,
                          &engine, &ro.width, &ro.height, &ro.zoom, &view, &ro.view.pan[0],
                          &ro.view.pan[1], &space, &ro.threads, &ro.ray_step, &ro.generic,
                          &frames))
        return NULL;
    if (!vo->vol) {
        PyErr_SetString(PyExc_ValueError, "an empty Volume");
        return NULL;
    }
    if (frames < 0 || frames > SC_ANIM_MAX_FRAMES)
        return PyErr_Format(PyExc_ValueError, "turntable: %d frames, expected 1..%d", frames,
                            SC_ANIM_MAX_FRAMES);
    if (!strcmp(space, "patient"))
        ro.space = SC_SPACE_PATIENT;
    else if (!strcmp(space, "voxel"))
        ro.space = SC_SPACE_VOXEL;
    else
        rc = sc_error(&ctx, SC_EINVAL, "space '%s': patient or voxel", space);
    if (!rc && sc_engine_parse(&ctx, engine, &ro.engine))
        rc = sc_error_prefix(&ctx, "engine");
    if (!rc && sc_view_parse(&ctx, view, &ro.view))
        rc = sc_error_prefix(&ctx, "view");
    if (!rc)
        rc = sc_pipeline_create(&ctx, &p);
    for (Py_ssize_t i = 0; !rc && i < PyList_GET_SIZE(steps); i++)
        rc = apply_step(&ctx, p, vo->vol, PyList_GET_ITEM(steps, i));
    if (rc < 0) {   /* a Python error (a bad step tuple) */
        sc_pipeline_destroy(&p);
        return NULL;
    }
    if (!rc && frames == 0) {
        Py_BEGIN_ALLOW_THREADS
        rc = sc_render(&ctx, vo->vol, p, &ro, &img, NULL);
        Py_END_ALLOW_THREADS
    }
    if (!rc && frames > 0 && !(list = PyList_New(0))) {
        sc_pipeline_destroy(&p);
        return NULL;
    }
    start = ro.view;
    for (int k = 0; !rc && k < frames; k++) {
        PyObject *one, *item;
        if (sc_view_turntable(&ctx, &start, 360.0 * k / frames, &ro.view)) {
            rc = ctx.code;
            break;
        }
        Py_BEGIN_ALLOW_THREADS
        rc = sc_render(&ctx, vo->vol, p, &ro, &img, NULL);
        Py_END_ALLOW_THREADS
        if (rc)
            break;
        /* rgb_result takes the image; the next frame makes a new one */
        one = rgb_result(&img);
        item = one ? Py_BuildValue("(OOO(ddd))", PyTuple_GET_ITEM(one, 0),
                                   PyTuple_GET_ITEM(one, 1), PyTuple_GET_ITEM(one, 2),
                                   ro.view.az, ro.view.el, ro.view.roll) : NULL;
        Py_XDECREF(one);
        if (!item || PyList_Append(list, item)) {
            Py_XDECREF(item);
            Py_DECREF(list);
            sc_pipeline_destroy(&p);
            return NULL;
        }
        Py_DECREF(item);
    }
    sc_pipeline_destroy(&p);
    if (rc) {
        Py_XDECREF(list);
        sc_image_destroy(&img);
        return raise_ctx(&ctx);
    }
    return frames ? list : rgb_result(&img);
}

/* encode_webp(list of buffers of h*w*3 uint8, width, height, fps, quality)
 * -> bytes: one frame a still WebP, several an animation (sc_anim), as
 * `shearcast render -o x.webp` and `--turntable` write them. */
static PyObject *py_encode_webp(PyObject *mod, PyObject *args)
{
    PyObject *frames, *res = NULL;
    int w, h, quality;
    double fps;
    sc_context ctx = {0};
    sc_anim *anim = NULL;
    sc_image *img = NULL;
    uint8_t *data = NULL;
    size_t len = 0;
    (void)mod;
    if (!PyArg_ParseTuple(args, "O!iidi", &PyList_Type, &frames, &w, &h, &fps, &quality))
        return NULL;
    if (sc_image_create(&ctx, w, h, &img) || sc_anim_create(&ctx, w, h, fps, quality, &anim))
        goto done;
    for (Py_ssize_t k = 0; k < PyList_GET_SIZE(frames); k++) {
        Py_buffer b;
        if (PyObject_GetBuffer(PyList_GET_ITEM(frames, k), &b, PyBUF_SIMPLE))
            goto done;
        if (b.len != (Py_ssize_t)w * h * 3) {
            PyBuffer_Release(&b);
            PyErr_Format(PyExc_ValueError, "encode_webp: frame %zd has %zd bytes, not %dx%dx3",
                         k, b.len, w, h);
            goto done;
        }
        for (Py_ssize_t i = 0; i < b.len; i++)
            img->px[i] = (float)((const uint8_t *)b.buf)[i] / 255.0f;
        PyBuffer_Release(&b);
        if (sc_anim_add(&ctx, anim, img))
            goto done;
    }
    if (!sc_anim_encode(&ctx, anim, &data, &len))
        res = PyBytes_FromStringAndSize((const char *)data, (Py_ssize_t)len);
done:
    if (!res && !PyErr_Occurred())
        raise_ctx(&ctx);
    free(data);
    sc_anim_destroy(&anim);
    sc_image_destroy(&img);
    return res;
}

/* encode_png(buffer of h*w*3 uint8, width, height) -> bytes: the PNG that
 * `shearcast render` writes for these pixels. */
static PyObject *py_encode_png(PyObject *mod, PyObject *args)
{
    Py_buffer b;
    int w, h;
    sc_context ctx = {0};
    sc_image *img = NULL;
    uint8_t *png = NULL;
    size_t len = 0;
    PyObject *res;
    (void)mod;
    if (!PyArg_ParseTuple(args, "y*ii", &b, &w, &h))
        return NULL;
    if (w < 1 || h < 1 || b.len != (Py_ssize_t)w * h * 3) {
        PyBuffer_Release(&b);
        PyErr_SetString(PyExc_ValueError, "encode_png: h*w*3 bytes of RGB");
        return NULL;
    }
    if (sc_image_create(&ctx, w, h, &img)) {
        PyBuffer_Release(&b);
        return raise_ctx(&ctx);
    }
    for (Py_ssize_t i = 0; i < b.len; i++)   /* v/255 back to v exactly */
        img->px[i] = (float)((const uint8_t *)b.buf)[i] / 255.0f;
    PyBuffer_Release(&b);
    if (sc_png_encode(&ctx, img, &png, &len)) {
        sc_image_destroy(&img);
        return raise_ctx(&ctx);
    }
    sc_image_destroy(&img);
    res = PyBytes_FromStringAndSize((const char *)png, (Py_ssize_t)len);
    free(png);
    return res;
}

/* read_png(path) -> (bytearray h*w*3, height, width): an 8-bit PNG's RGB. */
static PyObject *py_read_png(PyObject *mod, PyObject *args)
{
    PyObject *path_obj;
    sc_context ctx = {0};
    sc_image *img = NULL;
    int rc;
    (void)mod;
    if (!PyArg_ParseTuple(args, "O&", PyUnicode_FSConverter, &path_obj))
        return NULL;
    rc = sc_png_read(&ctx, PyBytes_AS_STRING(path_obj), &img);
    Py_DECREF(path_obj);
    if (rc)
        return raise_ctx(&ctx);
    return rgb_result(&img);
}

static PyObject *py_handlers_json(PyObject *mod, PyObject *unused)
{
    sc_context ctx = {0};
    char *text = NULL;
    PyObject *res;
    (void)mod;
    (void)unused;
    if (sc_handlers_json(&ctx, &text))
        return raise_ctx(&ctx);
    res = PyUnicode_FromString(text);
    free(text);
    return res;
}

static PyObject *py_engines(PyObject *mod, PyObject *unused)
{
    PyObject *list = PyList_New(0);
    (void)mod;
    (void)unused;
    for (int e = 0; list && e < SC_ENGINE_COUNT; e++) {
        const sc_engine_class *c = sc_engine_class_get((sc_engine)e);
        PyObject *d = Py_BuildValue(
            "{s:s,s:s,s:O,s:O}", "name", c->name, "help", c->help, "threaded",
            (c->flags & SC_ENGINE_THREADED) ? Py_True : Py_False, "distributed",
            (c->flags & SC_ENGINE_DISTRIBUTED) ? Py_True : Py_False);
        if (!d || PyList_Append(list, d)) {
            Py_XDECREF(d);
            Py_DECREF(list);
            return NULL;
        }
        Py_DECREF(d);
    }
    return list;
}

static PyObject *py_presets(PyObject *mod, PyObject *unused)
{
    PyObject *list = PyList_New(0);
    (void)mod;
    (void)unused;
    for (const sc_preset *pr = sc_presets(); list && pr->name; pr++) {
        PyObject *d = Py_BuildValue("{s:s,s:s,s:s,s:s}", "name", pr->name, "label",
                                    pr->label, "help", pr->help, "modality", pr->modality);
        if (!d || PyList_Append(list, d)) {
            Py_XDECREF(d);
            Py_DECREF(list);
            return NULL;
        }
        Py_DECREF(d);
    }
    return list;
}

static PyMethodDef methods[] = {
    {"load", (PyCFunction)(void (*)(void))py_load, METH_VARARGS | METH_KEYWORDS,
     "load(path, raw=None, raw_offset=0, volume=0, max_memory=0) -> Volume"},
    {"render", py_render, METH_VARARGS, "the renderer under shearcast.render"},
    {"encode_png", py_encode_png, METH_VARARGS, "encode_png(rgb, w, h) -> PNG bytes"},
    {"encode_webp", py_encode_webp, METH_VARARGS,
     "encode_webp([rgb, ...], w, h, fps, quality) -> WebP bytes"},
    {"read_png", py_read_png, METH_VARARGS, "read_png(path) -> (rgb, h, w)"},
    {"handlers_json", py_handlers_json, METH_NOARGS, "the handler table as JSON text"},
    {"engines", py_engines, METH_NOARGS, "the engines"},
    {"presets", py_presets, METH_NOARGS, "the rendering presets"},
    {NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "shearcast._core",
                                    "shearcast's C part (see shearcast)", -1, methods};

PyMODINIT_FUNC PyInit__core(void);
PyMODINIT_FUNC PyInit__core(void)
{
    PyObject *m;
    if (PyType_Ready(&VolumeType) < 0 || !(m = PyModule_Create(&module)))
        return NULL;
    sc_py_error = PyErr_NewExceptionWithDoc(
        "shearcast.Error", "A shearcast library error: str() is the library's message; "
        ".code its status code, .name the code's name.", NULL, NULL);
    if (!sc_py_error) {
        Py_DECREF(m);
        return NULL;
    }
    Py_INCREF(sc_py_error);   /* one for the module, one kept here */
    Py_INCREF(&VolumeType);
    if (PyModule_AddObject(m, "Error", sc_py_error) ||
        PyModule_AddObject(m, "Volume", (PyObject *)&VolumeType) ||
        PyModule_AddStringConstant(m, "__version__", SC_VERSION)) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
