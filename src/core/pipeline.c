/* src/core: errors, memory, volumes, images, parameters, registry, pipeline.
 *
 * The pipeline: one instance of every registered handler, the active one
 * per stage, and staged changes applied together at commit (the frame
 * boundary), like OSPRay's set-then-commit. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <shearcast/render.h>
#include "core/internal.h"
#include "core/alloc.h"

typedef struct instance {
    sc_handler h;
    void *pending;     /* staged parameter values (a copy of priv), or NULL */
    int reinit;        /* a staged non-runtime parameter changed */
} instance;

struct sc_pipeline {
    instance *inst;
    int count;
    int active[SC_STAGE_COUNT];   /* committed: index into inst */
    int staged[SC_STAGE_COUNT];   /* selected, applied at commit */
    void *cache;                  /* the engines' per-pipeline state */
    void (*cache_free)(void *cache);
    void *engine_state[SC_ENGINE_COUNT];   /* per engine class, its own */
    int no_files;                 /* refuse parameters that read files */
};

void **sc_pipeline_cache(sc_pipeline *p, void (*free_fn)(void *))
{
    p->cache_free = free_fn;
    return &p->cache;
}

void **sc_pipeline_engine_state(sc_pipeline *p, const sc_engine_class *c)
{
    return &p->engine_state[c->id];
}

static void engine_states_free(sc_pipeline *p)
{
    for (int e = 0; e < SC_ENGINE_COUNT; e++) {
        const sc_engine_class *c = sc_engine_class_get((sc_engine)e);
        if (p->engine_state[e] && c && c->state_free)
            c->state_free(p->engine_state[e]);
        p->engine_state[e] = NULL;
    }
}

static int init_instance(sc_context *ctx, instance *in)
{
    const sc_handler_class *c = in->h.cls;
    if (c->init) {
        int rc = c->init(&in->h, ctx);   /* its message names the handler */
        if (rc)
            return rc;
    }
    in->h.initialised = 1;
    return SC_OK;
}

static void terminate_instance(instance *in)
{
    if (in->h.cls->terminate && in->h.priv)
        in->h.cls->terminate(&in->h);
    in->h.initialised = 0;
}

static void drop_pending(instance *in)
{
    if (in->pending) {
        sc_param_free(in->h.cls->params, in->pending);
        free(in->pending);
        in->pending = NULL;
    }
    in->reinit = 0;
}

int sc_pipeline_create(sc_context *ctx, sc_pipeline **out)
{
    const sc_handler_class *const *reg = sc_handler_classes();
    sc_pipeline *p;
    int n = 0, rc = SC_OK;
    *out = NULL;
    while (reg[n])
        n++;
    p = sc_calloc(1, sizeof *p);
    if (!p || !(p->inst = sc_calloc((size_t)n, sizeof *p->inst))) {
        free(p);
        return sc_error(ctx, SC_ENOMEM, "out of memory for the pipeline");
    }
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        p->active[s] = p->staged[s] = -1;
    for (int i = 0; i < n; i++) {
        instance *in = &p->inst[i];
        in->h.cls = reg[i];
        p->count = i + 1;
        in->h.priv = sc_calloc(1, reg[i]->priv_size ? reg[i]->priv_size : 1);
        if (!in->h.priv) {
            rc = sc_error(ctx, SC_ENOMEM, "out of memory for handler %s",
                          reg[i]->name);
            break;
        }
        if ((rc = sc_param_defaults(ctx, reg[i]->params, in->h.priv)))
            break;
        if ((rc = init_instance(ctx, in)))
            break;
        if (p->active[reg[i]->stage] < 0)
            p->active[reg[i]->stage] = p->staged[reg[i]->stage] = i;
    }
    if (rc) {
        sc_pipeline_destroy(&p);
        return rc;
    }
    *out = p;
    return SC_OK;
}

void sc_pipeline_destroy(sc_pipeline **pp)
{
    sc_pipeline *p;
    if (!pp || !(p = *pp))
        return;
    if (p->cache && p->cache_free)
        p->cache_free(p->cache);
    engine_states_free(p);
    for (int i = 0; i < p->count; i++) {
        instance *in = &p->inst[i];
        terminate_instance(in);
        drop_pending(in);
        if (in->h.priv) {
            sc_param_free(in->h.cls->params, in->h.priv);
            free(in->h.priv);
        }
    }
    free(p->inst);
    free(p);
    *pp = NULL;
}

/* Comma-separated names of the handlers of a stage (or of all stages). */
static void list_handlers(const sc_pipeline *p, int stage, char *buf,
                          size_t size)
{
    size_t len = 0;
    buf[0] = '\0';
    for (int i = 0; i < p->count; i++) {
        const sc_handler_class *c = p->inst[i].h.cls;
        if (stage >= 0 && (int)c->stage != stage)
            continue;
        if (len < size)
            len += (size_t)snprintf(buf + len, size - len, "%s%s%s%s",
                                    len ? ", " : "",
                                    stage < 0 ? sc_stage_name(c->stage) : "",
                                    stage < 0 ? "." : "", c->name);
    }
}

static int find_stage(const char *name)
{
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        if (strcmp(name, sc_stage_name((sc_stage)s)) == 0)
            return s;
    return -1;
}

static int find_instance(const sc_pipeline *p, int stage, const char *name)
{
    for (int i = 0; i < p->count; i++)
        if ((int)p->inst[i].h.cls->stage == stage &&
            strcmp(p->inst[i].h.cls->name, name) == 0)
            return i;
    return -1;
}

int sc_pipeline_select(sc_context *ctx, sc_pipeline *p, sc_stage stage,
                       const char *name)
{
    char names[512];
    int i;
    if ((unsigned)stage >= SC_STAGE_COUNT)
        return sc_error(ctx, SC_EINVAL, "invalid stage %d", (int)stage);
    i = find_instance(p, (int)stage, name);
    if (i < 0) {
        list_handlers(p, (int)stage, names, sizeof names);
        return sc_error(ctx, SC_EINVAL, "unknown %s handler '%s' (valid: %s)",
                        sc_stage_name(stage), name, names);
    }
    p->staged[stage] = i;
    return SC_OK;
}

static void list_params(const sc_handler_class *c, char *buf, size_t size)
{
    size_t len = 0;
    buf[0] = '\0';
    for (const sc_param *q = c->params; q && q->name; q++)
        if (len < size)
            len += (size_t)snprintf(buf + len, size - len, "%s%s",
                                    len ? ", " : "", q->name);
}

int sc_pipeline_set(sc_context *ctx, sc_pipeline *p, const char *key,
                    const char *text)
{
    char buf[256], names[1024], owner[128];
    char *parts[3] = {NULL, NULL, NULL};
    int nparts = 0, idx = -1;
    const sc_param *param;
    instance *in;

    if (strlen(key) >= sizeof buf)
        return sc_error(ctx, SC_EINVAL, "parameter name too long: %.40s...", key);
    strcpy(buf, key);
    parts[0] = buf;
    nparts = 1;
    for (char *c = buf; *c; c++)
        if (*c == '.') {
            if (nparts == 3) {
                nparts = 4;   /* too many dots */
                break;
            }
            *c = '\0';
            parts[nparts++] = c + 1;
        }
    if (nparts < 2 || nparts > 3 || !parts[0][0] || !parts[1][0] ||
        (nparts == 3 && !parts[2][0]))
        return sc_error(ctx, SC_EINVAL,
                        "parameter '%s': expected HANDLER.PARAM or "
                        "STAGE.HANDLER.PARAM", key);
    if (nparts == 3) {
        int st = find_stage(parts[0]);
        if (st < 0)
            return sc_error(ctx, SC_EINVAL,
                            "parameter '%s': unknown stage '%s' (valid: "
                            "resample, classify, shade, integrate, warp)",
                            key, parts[0]);
        idx = find_instance(p, st, parts[1]);
        if (idx < 0) {
            list_handlers(p, st, names, sizeof names);
            return sc_error(ctx, SC_EINVAL,
                            "parameter '%s': unknown %s handler '%s' (valid: %s)",
                            key, parts[0], parts[1], names);
        }
        parts[1] = parts[2];
    } else {
        /* HANDLER.PARAM: the handler name may exist in several stages; take
         * the one that has the parameter, and refuse if that is ambiguous. */
        int found = 0, with_param = 0;
        for (int i = 0; i < p->count; i++) {
            const sc_handler_class *c = p->inst[i].h.cls;
            if (strcmp(c->name, parts[0]) != 0)
                continue;
            found++;
            if (sc_param_find(c->params, parts[1])) {
                with_param++;
                idx = i;
            } else if (idx < 0 || !sc_param_find(p->inst[idx].h.cls->params, parts[1])) {
                idx = i;
            }
        }
        if (!found) {
            list_handlers(p, -1, names, sizeof names);
            return sc_error(ctx, SC_EINVAL,
                            "parameter '%s': unknown handler '%s' (valid: %s)",
                            key, parts[0], names);
        }
        if (with_param > 1)
            return sc_error(ctx, SC_EINVAL,
                            "parameter '%s': handler name '%s' is ambiguous; "
                            "write STAGE.%s.%s", key, parts[0], parts[0],
                            parts[1]);
    }
    in = &p->inst[idx];
    snprintf(owner, sizeof owner, "%s", in->h.cls->name);
    param = sc_param_find(in->h.cls->params, parts[1]);
    if (!param) {
        list_params(in->h.cls, names, sizeof names);
        if (!names[0])
            return sc_error(ctx, SC_EINVAL,
                            "%s %s has no parameters (asked for '%s')",
                            sc_stage_name(in->h.cls->stage), owner, parts[1]);
        return sc_error(ctx, SC_EINVAL,
                        "%s has no parameter '%s' (valid: %s)", owner,
                        parts[1], names);
    }
    if (p->no_files && (param->flags & SC_PARAM_FILE) && text[0] != '{' &&
        text[0] != '[' && strlen(text) >= 5 &&
        strcmp(text + strlen(text) - 5, ".json") == 0)
        return sc_error(ctx, SC_EINVAL,
                        "%s.%s: '%s' names a file, and this renderer reads "
                        "no files named by parameters (send the preset's "
                        "JSON text instead)", owner, param->name, text);
    if (p->no_files && (param->flags & SC_PARAM_PATH) && text[0] && !strchr(text, '\n'))
        return sc_error(ctx, SC_EINVAL,
                        "%s.%s: '%s' names a file, and this renderer reads "
                        "no files named by parameters (send the table's text "
                        "instead)", owner, param->name, text);
    if (!in->pending) {
        int rc;
        in->pending = sc_calloc(1, in->h.cls->priv_size);
        if (!in->pending)
            return sc_error(ctx, SC_ENOMEM, "out of memory");
        if ((rc = sc_param_copy(ctx, in->h.cls->params, in->pending, in->h.priv))) {
            drop_pending(in);
            return rc;
        }
    }
    {
        int rc = sc_param_parse(ctx, owner, param, text, in->pending);
        if (rc)
            return rc;
    }
    if (!(param->flags & SC_PARAM_RUNTIME))
        in->reinit = 1;
    return SC_OK;
}

int sc_pipeline_set_arg(sc_context *ctx, sc_pipeline *p, const char *arg)
{
    const char *eq = strchr(arg, '=');
    char key[256];
    if (!eq || eq == arg)
        return sc_error(ctx, SC_EINVAL,
                        "'%s': expected HANDLER.PARAM=VALUE", arg);
    if ((size_t)(eq - arg) >= sizeof key)
        return sc_error(ctx, SC_EINVAL, "--set: parameter name too long");
    memcpy(key, arg, (size_t)(eq - arg));
    key[eq - arg] = '\0';
    return sc_pipeline_set(ctx, p, key, eq + 1);
}

/* A parameter's field: its bytes in a private state (BOOL, INT, ENUM:
 * int; FLOAT: double; STRING: char *). */
static size_t field_size(const sc_param *q)
{
    switch (q->type) {
    case SC_PARAM_FLOAT: return sizeof(double);
    case SC_PARAM_STRING: return sizeof(char *);
    default: return sizeof(int);
    }
}

/* Exchanges the parameter fields of a and b (two private states of one
 * class), leaving everything else (what init made) where it is: applies
 * runtime parameters without allocating, so it cannot fail. */
static void swap_params(const sc_param *table, void *a, void *b)
{
    for (const sc_param *q = table; q && q->name; q++) {
        unsigned char tmp[sizeof(double) > sizeof(char *) ? sizeof(double) : sizeof(char *)];
        size_t n = field_size(q);
        memcpy(tmp, (char *)a + q->offset, n);
        memcpy((char *)a + q->offset, (char *)b + q->offset, n);
        memcpy((char *)b + q->offset, tmp, n);
    }
}

/* The commit, all or nothing.  First every staged change is checked
 * without touching a committed handler: an instance whose non-runtime
 * parameter changed (or that was never initialised) is initialised on
 * its staged state, which is what reads colour maps and files.  Only if
 * every one succeeded is anything applied, and applying cannot fail: the
 * staged state, initialised, replaces the handler's (the old one
 * terminated and freed), or, for runtime parameters, the fields are
 * exchanged.  On a failure the staged states are terminated and dropped,
 * the selections discarded, and the pipeline is exactly as it was. */
int sc_pipeline_commit(sc_context *ctx, sc_pipeline *p)
{
    int rc = SC_OK, failed = -1;
    for (int i = 0; i < p->count && !rc; i++) {
        instance *in = &p->inst[i];
        const sc_handler_class *c = in->h.cls;
        if (!in->pending || !(in->reinit || !in->h.initialised))
            continue;
        in->reinit = 1;   /* from here: "pending is an initialised state" */
        if (c->init) {
            sc_handler staged = in->h;
            staged.priv = in->pending;
            staged.initialised = 0;
            if ((rc = c->init(&staged, ctx)))
                failed = i;
        }
    }
    if (rc) {
        for (int i = 0; i <= failed; i++) {
            instance *in = &p->inst[i];
            if (in->pending && in->reinit && in->h.cls->terminate) {
                sc_handler staged = in->h;   /* terminate survives a partial init */
                staged.priv = in->pending;
                in->h.cls->terminate(&staged);
            }
        }
        sc_pipeline_discard(p);
        return rc;
    }
    for (int i = 0; i < p->count; i++) {
        instance *in = &p->inst[i];
        if (!in->pending)
            continue;
        if (in->reinit) {
            terminate_instance(in);
            sc_param_free(in->h.cls->params, in->h.priv);
            free(in->h.priv);
            in->h.priv = in->pending;
            in->pending = NULL;
            in->h.initialised = 1;
        } else {
            swap_params(in->h.cls->params, in->h.priv, in->pending);
        }
        drop_pending(in);
    }
    memcpy(p->active, p->staged, sizeof p->active);
    return SC_OK;
}

void sc_pipeline_forbid_files(sc_pipeline *p, int on)
{
    p->no_files = on != 0;
}

void sc_pipeline_discard(sc_pipeline *p)
{
    for (int i = 0; i < p->count; i++)
        drop_pending(&p->inst[i]);
    memcpy(p->staged, p->active, sizeof p->staged);
}

/* Whether a and b (two private states of one class) differ in a
 * parameter; *reinit is set when one of those is not SC_PARAM_RUNTIME. */
static int params_differ(const sc_param *table, const void *a, const void *b,
                         int *reinit)
{
    int differ = 0;
    for (const sc_param *p = table; p && p->name; p++) {
        const char *fa = (const char *)a + p->offset, *fb = (const char *)b + p->offset;
        int same = 1;
        switch (p->type) {
        case SC_PARAM_BOOL:
        case SC_PARAM_INT:
        case SC_PARAM_ENUM:
            same = *(const int *)fa == *(const int *)fb;
            break;
        case SC_PARAM_FLOAT: {
            double x = *(const double *)fa, y = *(const double *)fb;
            same = x == y || (isnan(x) && isnan(y));   /* NaN: auto */
            break;
        }
        case SC_PARAM_STRING: {
            const char *x = *(char *const *)fa, *y = *(char *const *)fb;
            same = x == y || (x && y && !strcmp(x, y));
            break;
        }
        }
        if (!same) {
            differ = 1;
            if (!(p->flags & SC_PARAM_RUNTIME))
                *reinit = 1;
        }
    }
    return differ;
}

int sc_pipeline_copy(sc_context *ctx, sc_pipeline *dst, const sc_pipeline *src)
{
    sc_pipeline_discard(dst);
    for (int i = 0; i < dst->count && i < src->count; i++) {
        instance *d = &dst->inst[i];
        const instance *s = &src->inst[i];
        int reinit = 0, rc;
        if (!params_differ(d->h.cls->params, d->h.priv, s->h.priv, &reinit) &&
            d->h.initialised)
            continue;
        /* staged like sc_pipeline_set, committed with the rest below */
        if (!(d->pending = sc_calloc(1, d->h.cls->priv_size ? d->h.cls->priv_size : 1))) {
            sc_pipeline_discard(dst);
            return sc_error(ctx, SC_ENOMEM, "out of memory");
        }
        if ((rc = sc_param_copy(ctx, d->h.cls->params, d->pending, s->h.priv))) {
            sc_pipeline_discard(dst);
            return rc;
        }
        d->reinit = reinit;
    }
    memcpy(dst->staged, src->active, sizeof dst->staged);
    return sc_pipeline_commit(ctx, dst);
}

void sc_pipeline_drop_cache(sc_pipeline *p)
{
    if (p->cache && p->cache_free)
        p->cache_free(p->cache);
    p->cache = NULL;
    engine_states_free(p);
}

/* Sets lo/hi on every classifier, so a switch of classifier keeps them. */
int sc_pipeline_set_window(sc_context *ctx, sc_pipeline *p, double lo, double hi)
{
    char key[128], vlo[64], vhi[64];
    if (isnan(lo) && isnan(hi)) {
        snprintf(vlo, sizeof vlo, "auto");
        snprintf(vhi, sizeof vhi, "auto");
    } else if (!isfinite(lo) || !isfinite(hi)) {
        return sc_error(ctx, SC_EINVAL, "window: expected finite numbers LO,HI");
    } else {
        snprintf(vlo, sizeof vlo, "%.17g", lo);
        snprintf(vhi, sizeof vhi, "%.17g", hi);
    }
    for (const sc_handler_class *const *c = sc_handler_classes(); *c; c++) {
        if ((*c)->stage != SC_CLASSIFY || !sc_param_find((*c)->params, "lo"))
            continue;
        snprintf(key, sizeof key, "classify.%s.lo", (*c)->name);
        if (sc_pipeline_set(ctx, p, key, vlo))
            return ctx ? ctx->code : SC_EINVAL;
        snprintf(key, sizeof key, "classify.%s.hi", (*c)->name);
        if (sc_pipeline_set(ctx, p, key, vhi))
            return ctx ? ctx->code : SC_EINVAL;
    }
    return SC_OK;
}

int sc_pipeline_apply_tf(sc_context *ctx, sc_pipeline *p, const char *spec)
{
    if (!strncmp(spec, "ramp:", 5)) {
        double v[3];
        char buf[3][64];
        if (sc_parse_numbers(spec + 5, v, 3) != 3)
            return sc_error(ctx, SC_EINVAL,
                            "'%s': expected ramp:T0,T1,AMAX (numbers)", spec);
        /* the contract clamps AMAX to [0,1] */
        v[2] = v[2] < 0 ? 0 : v[2] > 1 ? 1 : v[2];
        for (int i = 0; i < 3; i++)
            snprintf(buf[i], sizeof buf[i], "%.17g", v[i]);
        if (sc_pipeline_select(ctx, p, SC_CLASSIFY, "ramp") ||
            sc_pipeline_set(ctx, p, "ramp.t0", buf[0]) ||
            sc_pipeline_set(ctx, p, "ramp.t1", buf[1]) ||
            sc_pipeline_set(ctx, p, "ramp.max_opacity", buf[2]))
            return ctx ? ctx->code : SC_EINVAL;
        return SC_OK;
    }
    /* labels, labels:TABLE, or a table file by its extension */
    size_t n = strlen(spec);
    if (!strcmp(spec, "labels") || !strncmp(spec, "labels:", 7) ||
        (n > 4 && (!strcmp(spec + n - 4, ".lut") || !strcmp(spec + n - 4, ".txt")))) {
        const char *table = !strncmp(spec, "labels", 6) ? (spec[6] ? spec + 7 : NULL) : spec;
        if (sc_pipeline_select(ctx, p, SC_CLASSIFY, "labels") ||
            (table && sc_pipeline_set(ctx, p, "labels.table", table)))
            return ctx ? ctx->code : SC_EINVAL;
        return SC_OK;
    }
    if (sc_pipeline_select(ctx, p, SC_CLASSIFY, "lut") ||
        sc_pipeline_set(ctx, p, "lut.colormap", spec))
        return ctx ? ctx->code : SC_EINVAL;
    return SC_OK;
}

sc_handler *sc_pipeline_active(sc_pipeline *p, sc_stage stage)
{
    if ((unsigned)stage >= SC_STAGE_COUNT || p->active[stage] < 0)
        return NULL;
    return &p->inst[p->active[stage]].h;
}

sc_handler *sc_pipeline_handler(sc_pipeline *p, sc_stage stage,
                                const char *name)
{
    int i = find_instance(p, (int)stage, name);
    return i < 0 ? NULL : &p->inst[i].h;
}
