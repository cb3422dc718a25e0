/* The anchors (bench/anchors/: VolPack, VTK): found where goals.json says,
 * run under timeout(1) alternately with ours, 3 rounds per case; their
 * JSON lines, the ratios, the table. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "suite.h"

typedef struct anchor_res {
    const char *status;    /* "ok", "absent", "missing", "timeout", "failed" */
    char why[256];
    double ms[ROUNDS], classify[ROUNDS];
    int n;
    json_t *rounds;        /* the parsed JSON lines */
    char *command;
} anchor_res;

/* One anchor case: a view and a mode, ours and both anchors. */
typedef struct acase {
    const bviewdef *vw;
    const bmode *bm;
    anchor_res vp, vtk;
    double ours[ROUNDS], ours1[ROUNDS], tf[ROUNDS], tf1[ROUNDS];
    double rat[2], tfr;    /* ours / VolPack, ours / VTK; VolPack TF / ours */
} acase;

void find_anchors(bench *b)
{
    b->have_volpack = access(b->volpack, X_OK) == 0;
    b->have_vtk = access(b->vtk, R_OK) == 0 && python_has(b, "vtk");
}

static void anchor_init(anchor_res *a, const char *status, const char *why)
{
    memset(a, 0, sizeof *a);
    a->status = status;
    snprintf(a->why, sizeof a->why, "%s", why ? why : "");
    a->rounds = json_array();
}

static void anchor_free(anchor_res *a)
{
    json_decref(a->rounds);
    free(a->command);
}

/* Records one round's JSON line, or why there is none. */
static void anchor_result(bench *b, anchor_res *a, const child *c, const char *log)
{
    if (c->status == 124 || c->status == 137) {
        a->status = "timeout";
        snprintf(a->why, sizeof a->why, "no result within %g s (see %s)", b->anchor_timeout,
                 log);
        return;
    }
    if (c->status != 0) {
        a->status = "failed";
        snprintf(a->why, sizeof a->why, "exit status %d (see %s)", c->status, log);
        return;
    }
    json_t *o = last_json_line(c->out);
    json_t *fm = o ? json_object_get(o, "frame_ms") : NULL;
    json_t *md = fm ? json_object_get(fm, "median") : NULL;
    if (!md || !json_is_number(md)) {
        a->status = "failed";
        snprintf(a->why, sizeof a->why, "no JSON line with frame_ms.median (see %s)", log);
        json_decref(o);
        return;
    }
    json_t *cl = json_object_get(o, "classify_ms");
    a->ms[a->n] = json_number_value(md);
    a->classify[a->n] = cl && json_is_number(cl) ? json_number_value(cl) : NAN;
    a->n++;
    json_object_set_new(o, "wall_ms", json_real(c->wall_ms));
    json_array_append_new(a->rounds, o);
    if (strcmp(a->status, "ok") && a->n == 1)
        a->status = "ok";
}

/* Runs one anchor round under timeout(1). */
static void anchor_round(bench *b, anchor_res *a, char *const argv[])
{
    char tmo[32], log[PATH_MAX + 32];
    char *full[40];
    int n = 0;
    child c;
    snprintf(tmo, sizeof tmo, "%g", b->anchor_timeout);
    snprintf(log, sizeof log, "%s/anchors/anchors.log", b->outdir);
    full[n++] = "timeout";
    full[n++] = "-k";
    full[n++] = "10";
    full[n++] = tmo;
    for (int i = 0; argv[i] && n < 39; i++)
        full[n++] = argv[i];
    full[n] = NULL;
    if (!a->command)
        a->command = join_argv(argv);
    if (run_child(full, log, &c)) {
        a->status = "missing";
        snprintf(a->why, sizeof a->why, "cannot run %s: %s", argv[0], strerror(errno));
        return;
    }
    anchor_result(b, a, &c, log);
    free(c.out);
}

static json_t *janchor(const anchor_res *a)
{
    double ms[ROUNDS], cl[ROUNDS];
    int ncl = 0;
    memcpy(ms, a->ms, sizeof ms);
    for (int i = 0; i < a->n; i++)
        if (isfinite(a->classify[i]))
            cl[ncl++] = a->classify[i];
    bstats s = stats_of(ms, a->n);
    double cmed = median_of(cl, ncl);
    json_t *o = json_object();
    json_object_set_new(o, "status", json_string(a->status));
    json_object_set_new(o, "why", a->why[0] ? json_string(a->why) : json_null());
    json_object_set_new(o, "command", a->command ? json_string(a->command) : json_null());
    json_object_set_new(o, "rounds", json_incref(a->rounds));
    json_object_set_new(o, "frame_ms", jstats(&s));
    json_object_set_new(o, "classify_ms", jnum(cmed));
    json_object_set_new(o, "tf_change_ms", jnum(cmed + s.med));
    return o;
}

/* Median over rounds of ours[r] / theirs[r] (side by side). */
static double round_ratio(const double *ours, const anchor_res *a, double *lo, double *hi)
{
    double v[ROUNDS];
    int n = a->n;
    for (int i = 0; i < n; i++)
        v[i] = ours[i] / a->ms[i];
    bstats s = stats_of(v, n);
    *lo = s.min;
    *hi = s.max;
    return s.med;
}

/* ROUNDS rounds: ours at N threads, ours at 1 thread, VolPack, VTK. */
static int anchor_rounds(bench *b, const bvol *v, const bengine *e, sc_pipeline *p,
                         acase *c)
{
    const bviewdef *vw = c->vw;
    const bmode *bm = c->bm;
    char viewtxt[64], frames[16], size[32], ert[32], png[PATH_MAX + 96];
    int rc = SC_OK;
    snprintf(ert, sizeof ert, "%g", bm->termination);
    snprintf(viewtxt, sizeof viewtxt, "%g,%g,%g", vw->view.az, vw->view.el, vw->view.roll);
    snprintf(frames, sizeof frames, "%d", v->frames);
    snprintf(size, sizeof size, "%dx%d", b->width, b->height);
    for (int r = 0; r < ROUNDS && !rc; r++) {
        brun run;
        if ((rc = measure(b, v->vol, p, e, b->threads_max, &vw->view, v->frames, bm, 0,
                          &run)))
            break;
        c->ours[r] = run.ms.med;
        c->tf[r] = run.have_tf ? run.tf.med : NAN;
        if (r == 0) {
            snprintf(png, sizeof png, "%s/anchors/ours_%s_%s.png", b->outdir, vw->name,
                     bm->name);
            if ((rc = sc_png_write(&b->ctx, png, b->img)))
                break;
        }
        if (b->threads_max > 1 && e->threaded &&
            (rc = measure(b, v->vol, p, e, 1, &vw->view, v->frames, bm, 0, &run)))
            break;
        c->ours1[r] = run.ms.med;
        c->tf1[r] = run.have_tf ? run.tf.med : NAN;
        if (!bm->no_volpack && b->have_volpack) {
            snprintf(png, sizeof png, "%s/anchors/volpack_%s_%s.png", b->outdir, vw->name,
                     bm->name);
            char *argv[] = {b->volpack, b->raw256, "--raw", "256x256x256:uint8", "--view",
                            viewtxt, "--size", size, "--frames", frames,
                            "--max-ray-opacity", ert, "--out", png,
                            (char *)bm->volpack_arg, NULL};
            anchor_round(b, &c->vp, argv);
        }
        if (!bm->no_vtk && b->have_vtk) {
            snprintf(png, sizeof png, "%s/anchors/vtk_%s_%s.png", b->outdir, vw->name,
                     bm->name);
            char *argv[] = {b->python, b->vtk, b->raw256, "--dims", "256x256x256", "--view",
                            viewtxt, "--size", size, "--frames", frames, "--mode",
                            (char *)bm->integrate, "--out", png, NULL};
            anchor_round(b, &c->vtk, argv);
        }
    }
    return rc;
}

static json_t *jours(const bengine *e, int threads, const double *ms, double tf_ms)
{
    double s[ROUNDS];
    memcpy(s, ms, sizeof s);
    bstats st = stats_of(s, ROUNDS);
    json_t *jo = json_object();
    json_object_set_new(jo, "engine", json_string(e->name));
    json_object_set_new(jo, "threads", json_integer(threads));
    json_object_set_new(jo, "round_median_ms",
                        json_pack("[o,o,o]", jnum(ms[0]), jnum(ms[1]), jnum(ms[2])));
    json_object_set_new(jo, "frame_ms", jstats(&st));
    json_object_set_new(jo, "tf_change_ms", jnum(tf_ms));
    return jo;
}

/* ours / theirs per anchor, per round side by side, the median; and
 * VolPack's classify + frame over our TF change (c->rat, c->tfr). */
static json_t *jratios(acase *c, double tfm)
{
    json_t *jr = json_object();
    const anchor_res *an[2] = {&c->vp, &c->vtk};
    const char *nm[2] = {"volpack", "vtk"};
    for (int k = 0; k < 2; k++) {
        double lo, hi, lo1, hi1, rat1;
        c->rat[k] = NAN;
        if (an[k]->n == 0) {
            json_object_set_new(jr, nm[k], json_null());
            continue;
        }
        c->rat[k] = round_ratio(c->ours, an[k], &lo, &hi);
        rat1 = round_ratio(c->ours1, an[k], &lo1, &hi1);
        json_object_set_new(
            jr, nm[k],
            json_pack("{s:o, s:o, s:o, s:o, s:o}", "ours_over_theirs", jnum(c->rat[k]),
                      "round_min", jnum(lo), "round_max", jnum(hi), "speedup",
                      jnum(1.0 / c->rat[k]), "ours_1thread_over_theirs", jnum(rat1)));
    }
    c->tfr = NAN;
    if (c->vp.n > 0 && c->bm->tf_key) {
        double cl[ROUNDS], fm[ROUNDS];
        int ncl = 0;
        for (int i = 0; i < c->vp.n; i++)
            if (isfinite(c->vp.classify[i]))
                cl[ncl++] = c->vp.classify[i];
        memcpy(fm, c->vp.ms, sizeof fm);
        c->tfr = (median_of(cl, ncl) + median_of(fm, c->vp.n)) / tfm;
    }
    json_object_set_new(jr, "tf_change_volpack_over_ours", jnum(c->tfr));
    return jr;
}

/* bench.json's anchors.cases[] entry. */
static json_t *janchor_case(bench *b, const bvol *v, const bengine *e, const char *id,
                            acase *c)
{
    const bmode *bm = c->bm;
    double tf_s[ROUNDS], tf1_s[ROUNDS];
    memcpy(tf_s, c->tf, sizeof tf_s);
    memcpy(tf1_s, c->tf1, sizeof tf1_s);
    double tfm = bm->tf_key ? median_of(tf_s, ROUNDS) : NAN;
    json_t *ja = json_object();
    json_object_set_new(ja, "id", json_string(id));
    json_object_set_new(ja, "volume", json_string(v->name));
    json_object_set_new(ja, "view_name", json_string(c->vw->name));
    json_object_set_new(ja, "view", jview(&c->vw->view));
    json_object_set_new(ja, "mode", json_string(bm->integrate));
    json_object_set_new(ja, "variant", json_string(bm->name));
    json_object_set_new(ja, "shade", json_string(bm->shade ? bm->shade : "none"));
    json_object_set_new(ja, "tf", bm->tf ? json_string(bm->tf) : json_null());
    json_object_set_new(ja, "termination", bm->ea ? json_real(bm->termination) : json_null());
    json_object_set_new(ja, "ours", jours(e, b->threads_max, c->ours, tfm));
    json_object_set_new(ja, "ours_1thread",
                        jours(e, 1, c->ours1, bm->tf_key ? median_of(tf1_s, ROUNDS) : NAN));
    json_object_set_new(ja, "volpack", janchor(&c->vp));
    json_object_set_new(ja, "vtk", janchor(&c->vtk));
    json_object_set_new(ja, "ratio", jratios(c, tfm));
    return ja;
}

static void print_anchor_case(bench *b, const acase *c)
{
    const bmode *bm = c->bm;
    const anchor_res *an[2] = {&c->vp, &c->vtk};
    char label[64];
    snprintf(label, sizeof label, "%s/%s", c->vw->name, bm->name);
    say(b, "  %-16s %-22s %-9s %9.2f %9.2f %9.2f %9s\n", label, "shearcast", "ok", c->ours[0],
        c->ours[1], c->ours[2], "");
    if (b->threads_max > 1)
        say(b, "  %-16s %-22s %-9s %9.2f %9.2f %9.2f\n", "", "shearcast 1 thread", "ok",
            c->ours1[0], c->ours1[1], c->ours1[2]);
    if (bm->tf_key)
        say(b, "  %-16s %-22s %-9s %9.2f %9.2f %9.2f   (TF change -> frame, ours)\n", "", "",
            "", c->tf[0], c->tf[1], c->tf[2]);
    for (int k = 0; k < 2; k++) {
        const anchor_res *a = an[k];
        say(b, "  %-16s %-22s %-9s", "",
            k ? "VTK fixed-point" : bm->shade ? "VolPack shaded" : "VolPack classified",
            a->status);
        for (int r = 0; r < ROUNDS; r++) {
            if (r < a->n)
                say(b, " %9.2f", a->ms[r]);
            else
                say(b, " %9s", "-");
        }
        if (k == 0 && a->n > 0) {
            double cl[ROUNDS];
            memcpy(cl, a->classify, sizeof cl);
            say(b, " %9.1f", median_of(cl, a->n));
        }
        if (a->n == 0 && a->why[0])
            say(b, "  %s", a->why);
        say(b, "\n");
    }
    char r0[32], r1[32], r2[32];
    fmt_num(r0, sizeof r0, c->rat[0]);
    fmt_num(r1, sizeof r1, c->rat[1]);
    fmt_num(r2, sizeof r2, c->tfr);
    say(b, "  %-16s ours/theirs (frame time, median of per-round ratios): VolPack %s, "
           "VTK %s; VolPack classify+frame / our TF change: %s\n",
        "", r0, r1, r2);
}

static void print_anchor_header(bench *b, const bvol *v)
{
    say(b, "\n== anchors: %s, %dx%d, bilinear, %d rounds of %d frames, "
           "alternating ours / VolPack / VTK ==\n",
        v->name, b->width, b->height, ROUNDS, v->frames);
    say(b, "  %-16s %-22s %-9s %9s %9s %9s %9s\n", "case", "renderer", "status", "round 1",
        "round 2", "round 3", "classify");
    say(b, "  %-16s %-22s %-9s %9s %9s %9s %9s\n", "", "", "", "", "", "", "(median)");
}

/* One view and mode: the rounds, the JSON entry, the table rows. */
static int anchor_case(bench *b, const bvol *v, const bengine *e, size_t iv, size_t m,
                       const char *id)
{
    acase c;
    sc_pipeline *p = NULL;
    int rc;
    memset(&c, 0, sizeof c);
    c.vw = &bviews[iv];
    c.bm = &bmodes[m];
    if ((rc = make_pipeline(&b->ctx, c.bm, "bilinear", &p)))
        return rc;
    if (c.bm->no_volpack)
        anchor_init(&c.vp, "absent", c.bm->no_volpack);
    else
        anchor_init(&c.vp, b->have_volpack ? "failed" : "missing",
                    b->have_volpack ? "" : "volpack_anchor not built (libvolpack1-dev)");
    if (c.bm->no_vtk)
        anchor_init(&c.vtk, "absent", c.bm->no_vtk);
    else
        anchor_init(&c.vtk, b->have_vtk ? "failed" : "missing",
                    b->have_vtk ? "" : "vtk_anchor.py or python3-vtk9 not found "
                                       "(scripts/setup-bench)");
    rc = anchor_rounds(b, v, e, p, &c);
    sc_pipeline_destroy(&p);
    if (!rc) {
        json_array_append_new(b->janchors, janchor_case(b, v, e, id, &c));
        print_anchor_case(b, &c);
        b->ratio_vp[iv][m] = c.rat[0];
        b->ratio_vtk[iv][m] = c.rat[1];
        b->ratio_tf_vp[iv][m] = c.tfr;
    }
    anchor_free(&c.vp);
    anchor_free(&c.vtk);
    return rc;
}

int run_anchors(bench *b, const bvol *v)
{
    const bengine *e = first_threaded(b);
    int rc = SC_OK, header = 0;
    if (!e)
        return SC_OK;
    for (size_t iv = 0; iv < 2 && !rc; iv++)
        for (size_t m = 0; m < BM_COUNT && !rc; m++) {
            char id[128];
            if (!bmodes[m].anchor)
                continue;
            snprintf(id, sizeof id, "%s/%s/%s/anchor", v->name, bviews[iv].name,
                     bmodes[m].name);
            if (!case_wanted(b, id))
                continue;
            if (!header) {
                print_anchor_header(b, v);
                header = 1;
            }
            rc = anchor_case(b, v, e, iv, m, id);
        }
    return rc;
}
