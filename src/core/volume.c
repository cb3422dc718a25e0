/* Volumes in memory: creation, typed access, range, validation. */
#include <shearcast/volume.h>
#include <shearcast/view.h>
#include "core/internal.h"
#include "core/alloc.h"

#include <math.h>
#include <stdio.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static const struct {
    const char *name;
    size_t size;
} dtypes[SC_DTYPE_COUNT] = {
    [SC_U8] = {"uint8", 1},     [SC_I8] = {"int8", 1},
    [SC_U16] = {"uint16", 2},   [SC_I16] = {"int16", 2},
    [SC_I32] = {"int32", 4},    [SC_F32] = {"float32", 4},
    [SC_F64] = {"float64", 8},
};

size_t sc_dtype_size(sc_dtype t)
{
    return (unsigned)t < SC_DTYPE_COUNT ? dtypes[t].size : 0;
}

const char *sc_dtype_name(sc_dtype t)
{
    return (unsigned)t < SC_DTYPE_COUNT ? dtypes[t].name : "invalid";
}

int sc_dtype_parse(sc_context *ctx, const char *name, sc_dtype *out)
{
    static const struct { const char *alias; sc_dtype t; } aliases[] = {
        {"u8", SC_U8},    {"uchar", SC_U8},   {"i8", SC_I8},
        {"char", SC_I8},  {"u16", SC_U16},    {"ushort", SC_U16},
        {"i16", SC_I16},  {"short", SC_I16},  {"i32", SC_I32},
        {"int", SC_I32},  {"f32", SC_F32},    {"float", SC_F32},
        {"f64", SC_F64},  {"double", SC_F64},
    };
    for (int t = 0; t < SC_DTYPE_COUNT; t++)
        if (strcasecmp(name, dtypes[t].name) == 0) {
            *out = (sc_dtype)t;
            return SC_OK;
        }
    for (size_t a = 0; a < sizeof aliases / sizeof aliases[0]; a++)
        if (strcasecmp(name, aliases[a].alias) == 0) {
            *out = aliases[a].t;
            return SC_OK;
        }
    return sc_error(ctx, SC_EINVAL,
                    "unknown data type '%s' (expected uint8, int8, uint16, "
                    "int16, int32, float32 or float64)", name);
}

int sc_volume_create(sc_context *ctx, const int64_t dim[3], sc_dtype type,
                     size_t max_bytes, sc_volume **out)
{
    size_t esize = sc_dtype_size(type);
    size_t bytes;
    sc_volume *v;

    *out = NULL;
    if (!esize)
        return sc_error(ctx, SC_EINVAL, "invalid data type %d", (int)type);
    for (int a = 0; a < 3; a++)
        if (dim[a] < 1 || dim[a] > SC_MAX_DIM)
            return sc_error(ctx, SC_EFORMAT,
                            "dim[%d]=%lld, expected 1..%d", a + 1,
                            (long long)dim[a], SC_MAX_DIM);
    /* dims <= 65535 each: the product fits in 48 bits, times 8 in 51. */
    bytes = (size_t)dim[0] * (size_t)dim[1] * (size_t)dim[2] * esize;
    if (max_bytes && bytes > max_bytes)
        return sc_error(ctx, SC_ELIMIT,
                        "%lldx%lldx%lld %s needs %.1f MiB, more than the "
                        "memory limit of %.1f MiB (--max-memory)",
                        (long long)dim[0], (long long)dim[1],
                        (long long)dim[2], sc_dtype_name(type),
                        (double)bytes / 1048576.0,
                        (double)max_bytes / 1048576.0);
    v = sc_calloc(1, sizeof *v);
    if (!v)
        return sc_error(ctx, SC_ENOMEM, "out of memory for a volume");
    v->data = sc_calloc(1, bytes ? bytes : 1);
    if (!v->data) {
        free(v);
        return sc_error(ctx, SC_ENOMEM, "out of memory: %.1f MiB of voxels",
                        (double)bytes / 1048576.0);
    }
    memcpy(v->dim, dim, sizeof v->dim);
    v->type = type;
    v->serial = sc_volume_new_serial();
    v->spacing[0] = v->spacing[1] = v->spacing[2] = 1.0;
    v->slope = 1.0;
    v->inter = 0.0;
    *out = v;
    return SC_OK;
}

uint64_t sc_volume_new_serial(void)
{
    static atomic_uint_fast64_t next = 1;
    return (uint64_t)atomic_fetch_add(&next, 1);
}

void sc_volume_destroy(sc_volume **vol)
{
    if (vol && *vol) {
        free((*vol)->data);
        free((*vol)->source);   /* one allocation (src/engine/mpi_volume.h) */
        free(*vol);
        *vol = NULL;
    }
}

int64_t sc_volume_voxels(const sc_volume *vol)
{
    return vol->dim[0] * vol->dim[1] * vol->dim[2];
}

size_t sc_volume_bytes(const sc_volume *vol)
{
    return (size_t)sc_volume_voxels(vol) * sc_dtype_size(vol->type);
}

double sc_volume_value(const sc_volume *vol, int64_t i, int64_t j, int64_t k)
{
    int64_t idx = i + vol->dim[0] * (j + vol->dim[1] * k);
    return sc_stored(vol, idx) * vol->slope + vol->inter;
}

int sc_volume_axes(const sc_volume *vol, sc_space space, double axes[9])
{
    const int patient = space == SC_SPACE_PATIENT && vol->has_patient;
    memset(axes, 0, 9 * sizeof *axes);
    for (int r = 0; r < 3; r++)
        for (int a = 0; a < 3; a++)
            axes[3 * r + a] = patient ? vol->to_patient[4 * r + a]
                                      : r == a ? vol->spacing[a] : 0.0;
    return patient;
}

int sc_volume_patient(const sc_volume *vol, double m[12])
{
    if (vol->has_patient) {
        memcpy(m, vol->to_patient, 12 * sizeof *m);
        return 1;
    }
    memset(m, 0, 12 * sizeof *m);
    for (int r = 0; r < 3; r++)
        m[4 * r + r] = vol->spacing[r];
    return 0;
}

void sc_volume_update_range(sc_volume *vol)
{
    int64_t n = sc_volume_voxels(vol);
    double lo = INFINITY, hi = -INFINITY;
    for (int64_t i = 0; i < n; i++) {
        double s = sc_stored(vol, i);
        if (isfinite(s)) {
            if (s < lo) lo = s;
            if (s > hi) hi = s;
        }
    }
    if (lo > hi)
        lo = hi = 0.0;   /* no finite voxel */
    lo = lo * vol->slope + vol->inter;
    hi = hi * vol->slope + vol->inter;
    vol->vmin = lo < hi ? lo : hi;   /* a negative slope swaps them */
    vol->vmax = lo < hi ? hi : lo;
}

int sc_volume_validate(sc_context *ctx, const sc_volume *vol)
{
    if (!vol || !vol->data)
        return sc_error(ctx, SC_EINTERNAL, "volume has no data");
    if (!sc_dtype_size(vol->type))
        return sc_error(ctx, SC_EFORMAT, "invalid data type %d",
                        (int)vol->type);
    for (int a = 0; a < 3; a++) {
        if (vol->dim[a] < 1 || vol->dim[a] > SC_MAX_DIM)
            return sc_error(ctx, SC_EFORMAT, "dim[%d]=%lld, expected 1..%d",
                            a + 1, (long long)vol->dim[a], SC_MAX_DIM);
        if (!isfinite(vol->spacing[a]) || vol->spacing[a] <= 0.0)
            return sc_error(ctx, SC_EFORMAT,
                            "spacing[%d]=%g, expected a finite value > 0",
                            a + 1, vol->spacing[a]);
    }
    if (!isfinite(vol->slope) || vol->slope == 0.0)
        return sc_error(ctx, SC_EFORMAT,
                        "scale slope=%g, expected finite and nonzero",
                        vol->slope);
    if (!isfinite(vol->inter))
        return sc_error(ctx, SC_EFORMAT, "scale intercept=%g, expected finite",
                        vol->inter);
    /* finite slope and intercept can still take finite voxels out of the
     * doubles (NIfTI scl_slope 9e307 on int8 data): the range, the
     * histogram and the classifiers need finite values */
    if (vol->has_patient) {
        const double *m = vol->to_patient;
        for (int i = 0; i < 12; i++)
            if (!isfinite(m[i]))
                return sc_error(ctx, SC_EFORMAT, "voxel-to-patient transform: "
                                "element (%d,%d) is %g, expected finite", i / 4 + 1,
                                i % 4 + 1, m[i]);
        double A[9], I[9];
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++)
                A[3 * r + c] = m[4 * r + c];
        if (!sc_axes_invert(A, I))
            return sc_error(ctx, SC_EFORMAT, "voxel-to-patient transform: its 3x3 "
                            "part is not invertible (columns of length %g, %g, %g, "
                            "(nearly) dependent)", sc_axis_length(A, 0),
                            sc_axis_length(A, 1), sc_axis_length(A, 2));
    }
    if (!isfinite(vol->vmin) || !isfinite(vol->vmax))
        return sc_error(ctx, SC_EFORMAT,
                        "scale slope=%g, intercept=%g: the data values overflow "
                        "(range %g..%g)", vol->slope, vol->inter, vol->vmin,
                        vol->vmax);
    return SC_OK;
}

int sc_volume_finish(sc_context *ctx, sc_volume *vol, const char *source,
                     const char *format)
{
    int rc;
    if (format)
        snprintf(vol->format, sizeof vol->format, "%s", format);
    sc_volume_update_range(vol);
    if ((rc = sc_volume_validate(ctx, vol)) != SC_OK && source)
        sc_error_prefix(ctx, source);
    return rc;
}
