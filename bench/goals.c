/* The summary: the headline table of the 256^3 brain and the goals of
 * bench/goals.json ("goals"), each a named measure against its target. */
#include <math.h>
#include <string.h>
#include "suite.h"

/* What a goal can measure, by the name goals.json uses.  A per-view
 * measure is taken for the frontal and the diagonal view (iv); `threads`
 * ones only exist with 2 threads or more. */
typedef struct gmeasure {
    const char *name;
    int per_view, threads;
    double (*value)(const bench *b, int iv);
} gmeasure;

/* At N threads, the first threaded engine, bilinear. */
static double median_ms(const bench *b, int iv, int m)
{
    return b->head_ms[iv][m][2];
}

static double ea_median(const bench *b, int iv)
{
    return median_ms(b, iv, BM_EA);
}

static double mip_median(const bench *b, int iv)
{
    return median_ms(b, iv, BM_MIP);
}

static double lit_median(const bench *b, int iv)
{
    return median_ms(b, iv, BM_EA_LIT);
}

static double lit_over_unlit(const bench *b, int iv)
{
    return median_ms(b, iv, BM_EA_LIT) / median_ms(b, iv, BM_EA);
}

static double ea_volpack_over_ours(const bench *b, int iv)
{
    return 1.0 / b->ratio_vp[iv][BM_EA];
}

static double lit_volpack_over_ours(const bench *b, int iv)
{
    return 1.0 / b->ratio_vp[iv][BM_EA_LIT];
}

static double ea_vtk_over_ours(const bench *b, int iv)
{
    return 1.0 / b->ratio_vtk[iv][BM_EA];
}

static double mip_vtk_over_ours(const bench *b, int iv)
{
    return 1.0 / b->ratio_vtk[iv][BM_MIP];
}

static double ea_tf_change(const bench *b, int iv)
{
    return b->head_tf[iv][BM_EA][2];
}

static double ea_volpack_tf_over_ours(const bench *b, int iv)
{
    return b->ratio_tf_vp[iv][BM_EA];
}

static double ea_thread_speedup(const bench *b, int iv)
{
    return b->head_ms[iv][BM_EA][1] / b->head_ms[iv][BM_EA][2];
}

static double mip_thread_speedup(const bench *b, int iv)
{
    return b->head_ms[iv][BM_MIP][1] / b->head_ms[iv][BM_MIP][2];
}

static double ea_diagonal_over_frontal(const bench *b, int iv)
{
    return median_ms(b, 1, BM_EA) / median_ms(b, 0, BM_EA);
}

static double mip_diagonal_over_frontal(const bench *b, int iv)
{
    return median_ms(b, 1, BM_MIP) / median_ms(b, 0, BM_MIP);
}

static const gmeasure measures[] = {
    {"ea_median_ms", 1, 0, ea_median},
    {"mip_median_ms", 1, 0, mip_median},
    {"lit_median_ms", 1, 0, lit_median},
    {"lit_over_unlit_ea", 1, 0, lit_over_unlit},
    {"ea_volpack_over_ours", 1, 0, ea_volpack_over_ours},
    {"lit_volpack_over_ours", 1, 0, lit_volpack_over_ours},
    {"ea_vtk_over_ours", 1, 0, ea_vtk_over_ours},
    {"mip_vtk_over_ours", 1, 0, mip_vtk_over_ours},
    {"ea_tf_change_ms", 1, 0, ea_tf_change},
    {"ea_volpack_tf_over_our_tf", 1, 0, ea_volpack_tf_over_ours},
    {"ea_threads_over_1thread", 1, 1, ea_thread_speedup},
    {"mip_threads_over_1thread", 1, 1, mip_thread_speedup},
    {"ea_diagonal_over_frontal", 0, 0, ea_diagonal_over_frontal},
    {"mip_diagonal_over_frontal", 0, 0, mip_diagonal_over_frontal},
};

static const gmeasure *find_measure(const char *name)
{
    for (size_t i = 0; i < sizeof measures / sizeof measures[0]; i++)
        if (!strcmp(measures[i].name, name))
            return &measures[i];
    return NULL;
}

static const char *const lists[2] = {"overall", "per_view"};

int goals_check(const bench *b, const json_t *goals)
{
    if (!json_is_object(goals))
        return bench_fail("bench: %s: \"goals\" must be an object", b->cfg_path);
    for (int per_view = 0; per_view < 2; per_view++) {
        json_t *list = json_object_get(goals, lists[per_view]), *g;
        size_t i;
        if (!json_is_array(list))
            return bench_fail("bench: %s: goals.%s must be an array", b->cfg_path,
                              lists[per_view]);
        json_array_foreach(list, i, g) {
            const char *name = json_string_value(json_object_get(g, "goal"));
            const char *what = json_string_value(json_object_get(g, "measure"));
            const char *cmp = json_string_value(json_object_get(g, "compare"));
            const gmeasure *m = what ? find_measure(what) : NULL;
            if (!name || !cmp || !json_string_value(json_object_get(g, "unit")) ||
                !json_is_number(json_object_get(g, "target")))
                return bench_fail("bench: %s: goals.%s[%zu]: needs strings goal, measure, "
                                  "compare, unit and a number target", b->cfg_path,
                                  lists[per_view], i);
            if (!m || m->per_view != per_view)
                return bench_fail("bench: %s: goals.%s[%zu]: measure '%s' is not one of the "
                                  "%s measures (bench/goals.c)", b->cfg_path, lists[per_view],
                                  i, what ? what : "", lists[per_view]);
            if (strcmp(cmp, "<=") && strcmp(cmp, ">="))
                return bench_fail("bench: %s: goals.%s[%zu]: compare '%s': expected <= or >=",
                                  b->cfg_path, lists[per_view], i, cmp);
        }
    }
    return BENCH_OK;
}

/* name with {view} and {threads} replaced. */
static void expand_name(char *out, size_t n, const char *name, const char *view, int threads)
{
    size_t k = 0;
    out[0] = 0;
    for (const char *s = name; *s && k + 1 < n;) {
        if (!strncmp(s, "{view}", 6)) {
            k += (size_t)snprintf(out + k, n - k, "%s", view);
            s += 6;
        } else if (!strncmp(s, "{threads}", 9)) {
            k += (size_t)snprintf(out + k, n - k, "%d", threads);
            s += 9;
        } else {
            out[k++] = *s++;
            out[k] = 0;
        }
    }
}

static void goal(bench *b, json_t *goals, const char *what, double value, double target,
                 int at_most, const char *unit)
{
    int met = isfinite(value) ? (at_most ? value <= target : value >= target) : -1;
    json_array_append_new(goals, json_pack("{s:s, s:o, s:f, s:s, s:s, s:o}", "goal", what,
                                           "value", jnum(value), "target", target, "compare",
                                           at_most ? "<=" : ">=", "unit", unit, "met",
                                           met < 0 ? json_null() : json_boolean(met)));
    if (isfinite(value))
        say(b, "  %-50s %9.2f %-2s (goal %s %g %s)  %s\n", what, value, unit,
            at_most ? "<=" : ">=", target, unit, met ? "met" : "MISSED");
    else
        say(b, "  %-50s %9s    (goal %s %g %s)  not measured\n", what, "-",
            at_most ? "<=" : ">=", target, unit);
}

/* Every goal of one list (goals_check has vouched for their shape). */
static void goals_of(bench *b, json_t *out, int per_view, int iv)
{
    json_t *list = json_object_get(json_object_get(b->cfg, "goals"), lists[per_view]), *g;
    size_t i;
    json_array_foreach(list, i, g) {
        const gmeasure *m = find_measure(json_string_value(json_object_get(g, "measure")));
        char name[160];
        if (m->threads && b->threads_max < 2)
            continue;
        expand_name(name, sizeof name, json_string_value(json_object_get(g, "goal")),
                    bviews[iv].name, b->threads_max);
        goal(b, out, name, m->value(b, iv), json_number_value(json_object_get(g, "target")),
             !strcmp(json_string_value(json_object_get(g, "compare")), "<="),
             json_string_value(json_object_get(g, "unit")));
    }
}

/* A row per bilinear mode measured (ea-t1 has its own line below). */
static void print_headline(bench *b, const char *vname, const bengine *e)
{
    char name[128], c[5][32];
    say(b, "\n== headline: %s, %dx%d, bilinear (ms per frame, median) ==\n", vname, b->width,
        b->height);
    say(b, "  %-20s %9s %9s %9s %9s %9s\n", "case", "serial", "1 thread", "N thread", "N min",
        "TF->frm");
    for (int iv = 0; iv < 2; iv++)
        for (int m = 0; m < BM_COUNT; m++) {
            const double *ms = b->head_ms[iv][m];
            if (m == BM_EA_T1 || !(isfinite(ms[0]) || isfinite(ms[1]) || isfinite(ms[2])))
                continue;
            snprintf(name, sizeof name, "%s/%s", bviews[iv].name, bmodes[m].name);
            for (int k = 0; k < 3; k++)
                fmt_num(c[k], sizeof c[k], ms[k]);
            fmt_num(c[3], sizeof c[3], b->head_tf[iv][m][2]);
            fmt_num(c[4], sizeof c[4], b->head_min[iv][m]);
            say(b, "  %-20s %9s %9s %9s %9s %9s\n", name, c[0], c[1], c[2], c[4], c[3]);
        }
    say(b, "  (N = %d threads, %s engine; N min = fastest frame at N threads, the least\n"
           "  disturbed by other work; TF->frm = transfer-function change to the next "
           "finished frame)\n",
        b->threads_max, e ? e->name : "-");
}

void summary(bench *b, const char *vname)
{
    const bengine *e = first_threaded(b);
    json_t *goals = json_array();
    int N = b->threads_max;
    print_headline(b, vname, e);
    const double *t1 = b->head_ms[0][BM_EA_T1], *ert = b->head_ms[0][BM_EA];
    if (isfinite(t1[2]))
        say(b, "  frontal ea with ea.termination=1 (no early termination): %.2f ms at %d "
               "threads vs %.2f ms at 0.99 (x%.2f); 1 thread %.2f vs %.2f ms\n",
            t1[2], N, ert[2], t1[2] / ert[2], t1[1], ert[1]);
    if (isfinite(b->sweep_ratio[0]) || isfinite(b->sweep_ratio[1]))
        say(b, "  sweep, slowest / fastest azimuth at %d threads: ea %.2f, mip %.2f\n", N,
            b->sweep_ratio[0], b->sweep_ratio[1]);
    if (!strcmp(vname, "ch2-256")) {
        say(b, "\n== goals (issues 3 and 12; %s engine, %d threads) ==\n",
            e ? e->name : "-", N);
        for (int iv = 0; iv < 2; iv++)
            goals_of(b, goals, 1, iv);
        goals_of(b, goals, 0, 0);
    }
    json_object_set_new(b->root, "goals", goals);
}
