/* The sweep: 36 azimuths (elevation 0), ea and mip, bilinear, the first
 * threaded engine at 1..N threads side by side for each azimuth. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "suite.h"

enum { NAZ = 36 };

/* med[(m * MAX_THREADS + t) * NAZ + a]: the median of mode m (0 ea, 1 mip)
 * at t + 1 threads and azimuth 10·a. */
static double max_over_min(const double *med, int m, int t)
{
    double lo = INFINITY, hi = 0;
    for (int a = 0; a < NAZ; a++) {
        double x = med[(m * MAX_THREADS + t) * NAZ + a];
        lo = x < lo ? x : lo;
        hi = x > hi ? x : hi;
    }
    return hi / lo;
}

/* One mode's sweep: its entry of bench.json's sweep[]. */
static int sweep_mode(bench *b, const bvol *v, const bengine *e, int m, int tmax,
                      int frames, double *med)
{
    const bmode *bm = m ? &bmodes[BM_MIP] : &bmodes[BM_EA];
    char id[128];
    sc_pipeline *p = NULL;
    int rc;
    snprintf(id, sizeof id, "%s/sweep/%s", v->name, bm->name);
    if ((rc = make_pipeline(&b->ctx, bm, "bilinear", &p)))
        return rc;
    json_t *js = json_object(), *jt = json_array();
    json_object_set_new(js, "id", json_string(id));
    json_object_set_new(js, "volume", json_string(v->name));
    json_object_set_new(js, "mode", json_string(bm->integrate));
    json_object_set_new(js, "resample", json_string("bilinear"));
    json_object_set_new(js, "termination", bm->ea ? json_real(bm->termination) : json_null());
    json_object_set_new(js, "engine", json_string(e->name));
    json_object_set_new(js, "frames", json_integer(frames));
    json_t *jaz = json_array();
    for (int a = 0; a < NAZ; a++)
        json_array_append_new(jaz, json_integer(10 * a));
    json_object_set_new(js, "azimuth", jaz);
    json_object_set_new(js, "elevation", json_real(0));
    json_t *jmed[MAX_THREADS], *jmin[MAX_THREADS], *jmax[MAX_THREADS];
    for (int t = 0; t < tmax; t++) {
        jmed[t] = json_array();
        jmin[t] = json_array();
        jmax[t] = json_array();
    }
    /* azimuth outside, threads inside: thread counts side by side */
    for (int a = 0; a < NAZ && !rc; a++) {
        sc_view view = {10.0 * a, 0, 0};
        for (int t = 1; t <= tmax && !rc; t++) {
            brun r;
            rc = measure(b, v->vol, p, e, t, &view, frames, NULL, 0, &r);
            if (rc)
                break;
            med[(m * MAX_THREADS + (t - 1)) * NAZ + a] = r.ms.med;
            json_array_append_new(jmed[t - 1], jnum(r.ms.med));
            json_array_append_new(jmin[t - 1], jnum(r.ms.min));
            json_array_append_new(jmax[t - 1], jnum(r.ms.max));
        }
    }
    for (int t = 0; t < tmax; t++) {
        double ratio = max_over_min(med, m, t);
        json_array_append_new(
            jt, json_pack("{s:i, s:o, s:o, s:o, s:o}", "threads", t + 1, "median_ms", jmed[t],
                          "min_ms", jmin[t], "max_ms", jmax[t], "max_over_min", jnum(ratio)));
        if (t == tmax - 1)
            b->sweep_ratio[m] = ratio;
    }
    json_object_set_new(js, "by_threads", jt);
    json_array_append_new(b->jsweep, js);
    sc_pipeline_destroy(&p);
    return rc;
}

static void print_sweep(bench *b, const bvol *v, const bengine *e, int tmax, int frames,
                        const double *med, const int *done)
{
    say(b, "\n== %s: sweep of 36 azimuths (elevation 0), bilinear, %s engine, "
           "median ms of %d frames ==\n  %5s",
        v->name, e->name, frames, "az");
    for (int m = 0; m < 2; m++)
        for (int t = 1; t <= tmax && done[m]; t++)
            say(b, "  %4s %2dthr", m ? "mip" : "ea", t);
    say(b, "\n");
    for (int a = 0; a < NAZ; a++) {
        say(b, "  %5d", 10 * a);
        for (int m = 0; m < 2; m++)
            for (int t = 0; t < tmax && done[m]; t++)
                say(b, "  %10.2f", med[(m * MAX_THREADS + t) * NAZ + a]);
        say(b, "\n");
    }
    say(b, "  %5s", "max/min");
    for (int m = 0; m < 2; m++)
        for (int t = 0; t < tmax && done[m]; t++)
            say(b, "  %10.2f", max_over_min(med, m, t));
    say(b, "\n");
}

int run_sweep(bench *b, const bvol *v)
{
    const bengine *e = first_threaded(b);
    int tmax = e && e->threaded ? b->threads_max : 1;
    int frames = v->frames > 2 ? (v->frames + 1) / 2 : v->frames;
    double *med = calloc((size_t)(2 * MAX_THREADS * NAZ), sizeof *med);
    int done[2] = {0, 0}, rc = SC_OK;
    if (!med)
        return sc_error(&b->ctx, SC_ENOMEM, "bench: out of memory");
    if (!e) {
        free(med);
        return SC_OK;
    }
    for (int m = 0; m < 2 && !rc; m++) {
        char id[128];
        snprintf(id, sizeof id, "%s/sweep/%s", v->name, m ? "mip" : "ea");
        if (!case_wanted(b, id))
            continue;
        if ((rc = sweep_mode(b, v, e, m, tmax, frames, med)))
            break;
        done[m] = 1;
    }
    if (!rc && (done[0] || done[1]))
        print_sweep(b, v, e, tmax, frames, med, done);
    free(med);
    return rc;
}
