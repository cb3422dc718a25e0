/* What a volume is, for people and programs: the JSON object of
 * `shearcast info --json` (also the server's `volume` message), and the
 * histogram of its data values (the transfer-function editor's backdrop). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <jansson.h>
#include <shearcast/preset.h>
#include <shearcast/volume.h>
#include "core/internal.h"

int sc_volume_info_json(sc_context *ctx, const sc_volume *v, const char *name,
                        char **out)
{
    size_t bytes = sc_volume_bytes(v);
    json_t *o;
    *out = NULL;
    o = json_pack("{s:s, s:s, s:[I,I,I], s:s, s:[f,f,f], s:{s:f, s:f}, "
                  "s:{s:f, s:f}, s:I, s:f, s:s}",
                  "file", name ? name : "", "format", v->format, "dims",
                  (json_int_t)v->dim[0], (json_int_t)v->dim[1],
                  (json_int_t)v->dim[2], "type", sc_dtype_name(v->type),
                  "spacing", v->spacing[0], v->spacing[1], v->spacing[2],
                  "range", "min", v->vmin, "max", v->vmax, "scaling", "slope",
                  v->slope, "inter", v->inter, "bytes", (json_int_t)bytes,
                  "mib", (double)bytes / 1048576.0, "orientation",
                  v->orientation);
    if (o) {
        /* voxel index to RAS millimetres, rows of a 3x4; null: voxel space */
        json_t *m = v->has_patient ? json_array() : json_null();
        for (int r = 0; v->has_patient && m && r < 3; r++)
            json_array_append_new(m, json_pack("[f,f,f,f]", v->to_patient[4 * r],
                                               v->to_patient[4 * r + 1],
                                               v->to_patient[4 * r + 2],
                                               v->to_patient[4 * r + 3]));
        if (json_object_set_new(o, "to_patient", m) ||
            json_object_set_new(o, "patient_from", json_string(v->patient_from)) ||
            json_object_set_new(o, "form_gap", isfinite(v->form_gap)
                                                   ? json_real(v->form_gap)
                                                   : json_string("inf"))) {
            json_decref(o);
            o = NULL;
        }
    }
    if (!o)
        return sc_error(ctx, SC_ENOMEM, "volume info: cannot build the JSON "
                        "object (the name is not UTF-8, or out of memory)");
    *out = json_dumps(o, JSON_INDENT(2) | JSON_PRESERVE_ORDER |
                             JSON_REAL_PRECISION(10));
    json_decref(o);
    if (!*out)
        return sc_error(ctx, SC_ENOMEM, "volume info: out of memory");
    return SC_OK;
}

int sc_volume_histogram(sc_context *ctx, const sc_volume *v, int bins,
                        uint64_t *counts)
{
    /* Halves: hi - lo overflows for float64 data near +-DBL_MAX, and the
     * halved differences are the same bits (scaling by 2 is exact). */
    const double lo = v->vmin, hi = v->vmax, half = hi / 2 - lo / 2;
    const double scale = hi > lo ? (double)bins / half : 0.0;
    const int64_t n = sc_volume_voxels(v);
    if (bins < 1 || bins > SC_HISTOGRAM_MAX_BINS)
        return sc_error(ctx, SC_EINVAL, "histogram: bins %d outside 1..%d",
                        bins, SC_HISTOGRAM_MAX_BINS);
    memset(counts, 0, (size_t)bins * sizeof *counts);
    SC_FOR_EACH_TYPE(v->type, T, {
        const T *d = (const T *)v->data;
        for (int64_t i = 0; i < n; i++) {
            double x = (double)d[i] * v->slope + v->inter;
            if (!isfinite(x))
                continue;
            double b = (x / 2 - lo / 2) * scale;
            /* a range so small that scale is infinite: 0 * inf is NaN for
             * x == lo, which belongs in bin 0 */
            int k = !(b > 0) ? 0 : b >= bins ? bins - 1 : (int)b;
            counts[k]++;
        }
    })
    return SC_OK;
}

int sc_volume_percentiles(sc_context *ctx, const sc_volume *v, int n,
                          const double *q, double *out)
{
    const int bins = SC_HISTOGRAM_MAX_BINS;
    uint64_t *counts = malloc((size_t)bins * sizeof *counts), total = 0;
    int rc;
    if (!counts)
        return sc_error(ctx, SC_ENOMEM, "percentiles: out of memory");
    if ((rc = sc_volume_histogram(ctx, v, bins, counts))) {
        free(counts);
        return rc;
    }
    for (int b = 0; b < bins; b++)
        total += counts[b];
    for (int i = 0; i < n; i++) {
        double want, below = 0;
        int b = 0;
        if (!(q[i] >= 0 && q[i] <= 100)) {
            free(counts);
            return sc_error(ctx, SC_EINVAL, "percentile %g outside 0..100", q[i]);
        }
        /* the bin holding the q-th fraction, and how far into it */
        want = q[i] / 100.0 * (double)total;
        while (b < bins - 1 && below + (double)counts[b] < want)
            below += (double)counts[b++];
        {
            double frac = counts[b] ? (want - below) / (double)counts[b] : 0.0;
            frac = frac < 0 ? 0 : frac > 1 ? 1 : frac;
            out[i] = v->vmin + ((double)b + frac) / bins * (v->vmax - v->vmin);
        }
    }
    free(counts);
    return SC_OK;
}
