/* The region a frame keeps (crop box ∩ clip half-spaces): parsing, the
 * half-spaces in a volume's index space, the one line-interval routine the
 * engines share, and the pipeline's `region` parameters as a handler
 * class of no stage (so set, state, copy and the listings walk them as
 * they walk every handler's). */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/render.h>
#include "core/internal.h"
#include "core/region.h"

static const char *const crop_names[6] = {"I0", "I1", "J0", "J1", "K0", "K1"};

int sc_region_parse_crop(sc_context *ctx, const char *text, sc_region_spec *out)
{
    double v[16];
    int n;
    out->has_crop = 0;
    if (!text || !text[0])
        return SC_OK;
    n = sc_parse_numbers(text, v, 16);
    if (n < 0)
        return sc_error(ctx, SC_EINVAL, "'%s' is not I0,I1,J0,J1,K0,K1 (6 comma-separated "
                        "integers)", text);
    if (n != 6)
        return sc_error(ctx, SC_EINVAL, "expected 6 integers I0,I1,J0,J1,K0,K1, got %d", n);
    for (int q = 0; q < 6; q++) {
        if (v[q] != floor(v[q]) || fabs(v[q]) > 1e15)
            return sc_error(ctx, SC_EINVAL, "%s = %g is not an integer", crop_names[q], v[q]);
        if (v[q] < 0)
            return sc_error(ctx, SC_EINVAL, "%s = %g is below 0 (the first index)",
                            crop_names[q], v[q]);
    }
    for (int a = 0; a < 3; a++)
        if (v[2 * a] > v[2 * a + 1])
            return sc_error(ctx, SC_EINVAL, "%s = %g > %s = %g: an empty range",
                            crop_names[2 * a], v[2 * a], crop_names[2 * a + 1], v[2 * a + 1]);
    for (int q = 0; q < 6; q++)
        out->crop[q] = (int64_t)v[q];
    out->has_crop = 1;
    return SC_OK;
}

int sc_region_parse_clip(sc_context *ctx, const char *text, sc_region_spec *out)
{
    int n = 0;
    out->nclip = 0;
    if (!text || !text[0])
        return SC_OK;
    for (const char *s = text; s;) {
        const char *semi = strchr(s, ';');
        size_t len = semi ? (size_t)(semi - s) : strlen(s);
        char part[256];
        double v[8];
        if (++n > SC_MAX_CLIP) {
            int total = n;
            for (const char *r = semi; r; r = strchr(r + 1, ';'))
                total++;
            return sc_error(ctx, SC_EINVAL, "%d planes, at most %d", total, SC_MAX_CLIP);
        }
        if (len >= sizeof part || (memcpy(part, s, len), part[len] = '\0',
                                   sc_parse_numbers(part, v, 8) != 4))
            return sc_error(ctx, SC_EINVAL, "plane %d '%.*s': expected NX,NY,NZ,D "
                            "(4 finite numbers)", n, (int)(len < 64 ? len : 64), s);
        if (v[0] == 0 && v[1] == 0 && v[2] == 0)
            return sc_error(ctx, SC_EINVAL, "plane %d '%s': the normal is zero", n, part);
        memcpy(out->clip[n - 1], v, 4 * sizeof *v);
        s = semi ? semi + 1 : NULL;
    }
    out->nclip = n;
    return SC_OK;
}

/* Appends a·q <= c with a scaled to unit length. */
static void add_half(sc_region *r, const double a[3], double c)
{
    double len = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    if (!(len > 0) || r->n == SC_REGION_MAX)
        return;
    for (int q = 0; q < 3; q++)
        r->a[r->n][q] = a[q] / len;
    r->c[r->n] = c / len;
    r->n++;
}

int sc_region_build(sc_context *ctx, const sc_region_spec *spec, const sc_volume *vol,
                    const sc_render_options *opt, sc_region *out)
{
    double S[3] = {1, 1, 1}, O[3] = {0, 0, 0};
    const int lod = opt && opt->lod_scale[0] > 0;
    memset(out, 0, sizeof *out);
    if (!spec)
        return SC_OK;
    if (lod)
        for (int a = 0; a < 3; a++) {
            S[a] = opt->lod_scale[a];
            O[a] = opt->lod_offset[a];
        }
    if (spec->has_crop) {
        static const char axis[3] = {'i', 'j', 'k'};
        for (int a = 0; a < 3; a++) {
            int64_t lo = spec->crop[2 * a], hi = spec->crop[2 * a + 1];
            double e[3] = {0, 0, 0};
            /* a coarse level's dims are not the full volume's: the full
             * frame checks the range */
            if (!lod && hi > vol->dim[a] - 1)
                return sc_error(ctx, SC_EINVAL, "region.crop: %s = %lld is past the last index "
                                "%c = %lld (dims %lldx%lldx%lld)", crop_names[2 * a + 1],
                                (long long)hi, axis[a], (long long)(vol->dim[a] - 1),
                                (long long)vol->dim[0], (long long)vol->dim[1],
                                (long long)vol->dim[2]);
            /* voxel I is the cell [I − ½, I + ½]: the samples kept lie in
             * lo − ½ <= S·i + O <= hi + ½ (index i of vol is S·i + O of the
             * cropped volume); a bound at or past the domain's end (the
             * voxel centres 0 and n − 1) cuts nothing */
            double clo = ((double)lo - 0.5 - O[a]) / S[a];
            double chi = ((double)hi + 0.5 - O[a]) / S[a];
            if (clo > 0) {
                e[a] = -1;
                add_half(out, e, -clo);
            }
            if (chi < (double)(vol->dim[a] - 1)) {
                e[a] = 1;
                add_half(out, e, chi);
            }
        }
    }
    if (spec->nclip) {
        double m[12], lin[9], t[3];
        int patient = sc_volume_patient(vol, m);
        for (int r = 0; r < 3; r++) {
            for (int a = 0; a < 3; a++)
                lin[3 * r + a] = m[4 * r + a];
            /* without an orientation: index × spacing of the cropped
             * volume's index (S·i + O), whose spacing is vol's over S */
            t[r] = patient ? m[4 * r + 3] : vol->spacing[r] * O[r] / S[r];
        }
        for (int k = 0; k < spec->nclip; k++) {
            const double *n = spec->clip[k];
            double a[3], c = n[3];
            /* n·(L·i + t) <= D  ⇔  (Lᵀ·n)·i <= D − n·t */
            for (int q = 0; q < 3; q++) {
                a[q] = n[0] * lin[q] + n[1] * lin[3 + q] + n[2] * lin[6 + q];
                c -= n[q] * t[q];
            }
            /* a plane that keeps every corner of the domain box cuts nothing */
            int cuts = 0;
            for (int corner = 0; corner < 8 && !cuts; corner++) {
                double d = 0;
                for (int q = 0; q < 3; q++) {
                    double lo, hi;
                    sc_axis_bounds(vol->dim[q], &lo, &hi);
                    d += a[q] * (corner >> q & 1 ? hi : lo);
                }
                cuts = d > c;
            }
            if (cuts)
                add_half(out, a, c);
        }
    }
    return SC_OK;
}

void sc_region_permute(const sc_region *in, const int perm[3], sc_region *out)
{
    out->n = in->n;
    for (int k = 0; k < in->n; k++) {
        for (int q = 0; q < 3; q++)
            out->a[k][q] = in->a[k][perm[q]];
        out->c[k] = in->c[k];
    }
}

int sc_region_line(const sc_region *r, const double q0[3], const double dq[3], double *t0,
                   double *t1)
{
    double lo = *t0, hi = *t1;
    for (int k = 0; k < r->n && lo <= hi; k++) {
        const double *a = r->a[k];
        double ad = a[0] * dq[0] + a[1] * dq[1] + a[2] * dq[2];
        double rhs = r->c[k] + SC_REGION_EPS - (a[0] * q0[0] + a[1] * q0[1] + a[2] * q0[2]);
        if (ad == 0.0) {
            if (!(rhs >= 0.0))
                return 0;
            continue;
        }
        double tb = rhs / ad;
        if (ad > 0.0) {
            if (tb < hi)
                hi = tb;
        } else if (tb > lo) {
            lo = tb;
        }
    }
    *t0 = lo;
    *t1 = hi;
    return lo <= hi;
}

/* ---- the pipeline's region parameters ----------------------------------- */

typedef struct region_priv {
    char *crop, *clip;
    sc_region_spec spec;
} region_priv;

static const sc_param region_params[] = {
    {"crop", "keep voxel index ranges I0,I1,J0,J1,K0,K1 (inclusive; empty: the whole volume)",
     SC_PARAM_STRING, offsetof(region_priv, crop), {.s = ""}, 0, 0, 0, NULL, "Crop box"},
    {"clip", "clip planes NX,NY,NZ,D in patient mm, ';' between planes (up to 6): keep "
     "the points p with n·p <= D (empty: none)",
     SC_PARAM_STRING, offsetof(region_priv, clip), {.s = ""}, 0, 0, 0, NULL, "Clip planes"},
    {NULL}};

int sc_region_parse_check(sc_context *ctx, const char *param, const char *text)
{
    sc_region_spec s;
    return !strcmp(param, "crop") ? sc_region_parse_crop(ctx, text, &s)
                                  : sc_region_parse_clip(ctx, text, &s);
}

int sc_region_check(sc_context *ctx, const char *param, const char *text)
{
    int rc = sc_region_parse_check(ctx, param, text);
    if (rc) {
        char owner[32];
        snprintf(owner, sizeof owner, "region.%s", param);
        return sc_error_prefix(ctx, owner);
    }
    return SC_OK;
}

static int region_init(sc_handler *h, sc_context *ctx)
{
    region_priv *p = h->priv;
    int rc;
    memset(&p->spec, 0, sizeof p->spec);
    if ((rc = sc_region_check(ctx, "crop", p->crop)) ||
        (rc = sc_region_check(ctx, "clip", p->clip)))
        return rc;
    sc_region_parse_crop(ctx, p->crop, &p->spec);
    sc_region_parse_clip(ctx, p->clip, &p->spec);
    return SC_OK;
}

const sc_handler_class sc_region_class = {
    .name = "region",
    .stage = SC_STAGE_COUNT,
    .help = "the part of the volume rendered: a crop box and clip planes (every engine)",
    .priv_size = sizeof(region_priv),
    .params = region_params,
    .init = region_init,
};

const sc_handler_class *sc_pipeline_region_class(void)
{
    return &sc_region_class;
}

const sc_region_spec *sc_region_spec_of(const sc_handler *h)
{
    return h ? &((const region_priv *)h->priv)->spec : NULL;
}
