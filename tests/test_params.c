/* Generic walk over every registered handler and every parameter
 * (handler.h, param.h, render.h), written from the headers alone.
 *
 * Nothing here names a handler or parameter except the list of handlers the
 * project promises to ship (required[] below); everything else is derived
 * from the registry's tables.  Exit status 1 when any check fails; every
 * failure is printed with its numbers, and the error messages the library
 * gives are printed so they can be read. */
#include <ctype.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "shearcast/handler.h"
#include "shearcast/param.h"
#include "shearcast/render.h"
#include "testutil.h"

#define CHECK(...) TU_COUNT(__VA_ARGS__)

static int verbose_msgs = 1;
static void show(const char *what, int rc, const sc_context *ctx)
{
    if (verbose_msgs)
        printf("  [%s] rc %d: %s\n", what, rc, ctx->msg);
}

/* ---- helpers ---- */

static int name_ok(const char *s, int allow_dash)
{
    if (!s || !*s)
        return 0;
    for (const char *c = s; *c; c++) {
        if ((*c >= 'a' && *c <= 'z') || (*c >= '0' && *c <= '9') || *c == '_')
            continue;
        if (allow_dash && *c == '-')
            continue;
        return 0;
    }
    return 1;
}

static int has(const char *hay, const char *needle)
{
    return hay && needle && strstr(hay, needle) != NULL;
}

/* Whether msg shows the number x in one of the usual spellings. */
static int has_number(const char *msg, double x)
{
    char buf[64];
    snprintf(buf, sizeof buf, "%g", x);
    if (has(msg, buf))
        return 1;
    snprintf(buf, sizeof buf, "%.17g", x);
    if (has(msg, buf))
        return 1;
    for (int prec = 1; prec <= 16; prec++) {
        snprintf(buf, sizeof buf, "%.*g", prec, x);
        if (strtod(buf, NULL) == x && has(msg, buf))
            return 1;
    }
    if (x == floor(x) && fabs(x) < 9.2e18) {
        snprintf(buf, sizeof buf, "%lld", (long long)x);
        if (has(msg, buf))
            return 1;
    }
    return 0;
}

static size_t type_size(sc_param_type t)
{
    switch (t) {
    case SC_PARAM_BOOL:
    case SC_PARAM_INT:
    case SC_PARAM_ENUM:
        return sizeof(int);
    case SC_PARAM_FLOAT:
        return sizeof(double);
    case SC_PARAM_STRING:
        return sizeof(char *);
    }
    return 0;
}

static int enum_count(const sc_enum_item *items)
{
    int n = 0;
    if (!items)
        return 0;
    while (items[n].name)
        n++;
    return n;
}

static int stage_valid(int s) { return s >= 0 && s < SC_STAGE_COUNT; }

/* The registry as an array. */
static const sc_handler_class *classes[256];
static int nclasses;

static int stage_name_count(const char *name)
{
    int n = 0;
    for (int k = 0; k < nclasses; k++)
        if (strcmp(classes[k]->name, name) == 0)
            n++;
    return n;
}

/* Private state big enough for the table, zeroed. */
static void *alloc_priv(const sc_handler_class *cls)
{
    size_t need = cls->priv_size;
    for (const sc_param *p = cls->params; p && p->name; p++)
        if (p->offset + type_size(p->type) > need)
            need = p->offset + type_size(p->type);
    return calloc(1, need ? need : 1);
}

/* Compares the stored value of p in two private states. */
static int same_value(const sc_param *p, const void *a, const void *b)
{
    const char *pa = (const char *)a + p->offset;
    const char *pb = (const char *)b + p->offset;
    switch (p->type) {
    case SC_PARAM_BOOL:
    case SC_PARAM_INT:
    case SC_PARAM_ENUM:
        return *(const int *)pa == *(const int *)pb;
    case SC_PARAM_FLOAT: {
        double x = *(const double *)pa, y = *(const double *)pb;
        return x == y || (isnan(x) && isnan(y));
    }
    case SC_PARAM_STRING: {
        const char *x = *(char *const *)pa, *y = *(char *const *)pb;
        if (!x || !y)
            return x == y;
        return strcmp(x, y) == 0;
    }
    }
    return 0;
}

/* Whether the stored value equals the declared default. */
static int is_default(const sc_param *p, const void *priv)
{
    const char *q = (const char *)priv + p->offset;
    switch (p->type) {
    case SC_PARAM_BOOL:
    case SC_PARAM_INT:
    case SC_PARAM_ENUM:
        return *(const int *)q == p->def.i;
    case SC_PARAM_FLOAT: {
        double x = *(const double *)q;
        return x == p->def.d || (isnan(x) && isnan(p->def.d));
    }
    case SC_PARAM_STRING: {
        const char *x = *(char *const *)q;
        if (!x || !p->def.s)
            return (x == NULL || !*x) && (p->def.s == NULL || !*p->def.s);
        return strcmp(x, p->def.s) == 0;
    }
    }
    return 0;
}

static const char *required[][2] = {
    {"resample", "nearest"}, {"resample", "bilinear"},
    {"classify", "window"},  {"classify", "ramp"},
    {"classify", "lut"},     {"shade", "none"},
    {"shade", "phong"},      {"integrate", "xray"},
    {"integrate", "mip"},    {"integrate", "ea"},
    {"integrate", "minip"},  {"integrate", "average"},
    {"warp", "nearest"},     {"warp", "bilinear"},
};

/* ------------------------------------------------------------------ */

static void test_registry(void)
{
    static const char *stage_names[SC_STAGE_COUNT] = {
        "resample", "classify", "shade", "integrate", "warp"};
    for (int s = 0; s < SC_STAGE_COUNT; s++) {
        const char *n = sc_stage_name((sc_stage)s);
        CHECK(n && strcmp(n, stage_names[s]) == 0, "sc_stage_name(%d) = '%s'",
              s, n ? n : "(null)");
    }
    static const char *type_names[] = {"bool", "int", "float", "enum",
                                       "string"};
    for (int t = 0; t <= SC_PARAM_STRING; t++) {
        const char *n = sc_param_type_name((sc_param_type)t);
        CHECK(n && strcmp(n, type_names[t]) == 0,
              "sc_param_type_name(%d) = '%s'", t, n ? n : "(null)");
    }

    const sc_handler_class *const *reg = sc_handler_classes();
    CHECK(reg != NULL, "sc_handler_classes() is NULL");
    if (!reg)
        return;
    for (nclasses = 0; reg[nclasses]; nclasses++) {
        if (nclasses == 255) {
            tu_fail("registry has more than 255 entries (not NULL-terminated?)");
            break;
        }
        classes[nclasses] = reg[nclasses];
    }
    printf("registry: %d handlers\n", nclasses);

    int per_stage[SC_STAGE_COUNT] = {0};
    for (int k = 0; k < nclasses; k++) {
        const sc_handler_class *c = classes[k];
        CHECK(name_ok(c->name, 1), "handler %d: name '%s' not [a-z0-9_-]+", k,
              c->name ? c->name : "(null)");
        if (!c->name)
            continue;
        CHECK(stage_valid((int)c->stage), "handler %s: stage %d", c->name,
              (int)c->stage);
        if (!stage_valid((int)c->stage))
            continue;
        per_stage[c->stage]++;
        CHECK(c->help && *c->help, "handler %s: empty help", c->name);
        for (int j = 0; j < k; j++)
            CHECK(!(classes[j]->stage == c->stage &&
                    strcmp(classes[j]->name, c->name) == 0),
                  "handler name '%s' twice in stage %s", c->name,
                  sc_stage_name(c->stage));
        /* the lookup returns the registered class */
        const sc_handler_class *f = sc_handler_class_find(c->stage, c->name);
        CHECK(f == c, "sc_handler_class_find(%s, %s) = %p, registry has %p",
              sc_stage_name(c->stage), c->name, (const void *)f,
              (const void *)c);
        printf("  %-9s %-10s %2d params  %s\n", sc_stage_name(c->stage),
               c->name, sc_param_count(c->params), c->help ? c->help : "");
    }
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        CHECK(per_stage[s] >= 1, "stage %s has no handler",
              sc_stage_name((sc_stage)s));
    for (size_t r = 0; r < sizeof required / sizeof required[0]; r++) {
        int s;
        for (s = 0; s < SC_STAGE_COUNT; s++)
            if (strcmp(stage_names[s], required[r][0]) == 0)
                break;
        const sc_handler_class *f =
            sc_handler_class_find((sc_stage)s, required[r][1]);
        CHECK(f != NULL && (int)f->stage == s && strcmp(f->name, required[r][1]) == 0,
              "required handler %s.%s missing", required[r][0], required[r][1]);
    }
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        CHECK(sc_handler_class_find((sc_stage)s, "no_such_handler") == NULL,
              "sc_handler_class_find(%s, no_such_handler) is not NULL",
              stage_names[s]);
}

/* What the table declares for p: name, help, lookup, type, storage,
 * default, range, items, flags.  0 when the type is not one to go on with. */
static int check_param_decl(const sc_handler_class *c, const sc_param *p,
                            const void *dflt)
{
    const sc_param *tab = c->params;
    const char *h = c->name, *pn = p->name;
    CHECK(name_ok(pn, 0), "%s: param name '%s' not [a-z0-9_]+", h, pn);
    CHECK(p->help && *p->help, "%s.%s: empty help", h, pn);
    CHECK(sc_param_find(tab, pn) == p, "%s.%s: sc_param_find gives %p",
          h, pn, (const void *)sc_param_find(tab, pn));
    for (const sc_param *q = tab; q < p; q++)
        CHECK(strcmp(q->name, pn) != 0, "%s: param '%s' twice", h, pn);
    int tvalid = (int)p->type >= SC_PARAM_BOOL &&
                 (int)p->type <= SC_PARAM_STRING;
    CHECK(tvalid, "%s.%s: type %d", h, pn, (int)p->type);
    if (!tvalid)
        return 0;
    CHECK(p->offset + type_size(p->type) <= c->priv_size,
          "%s.%s: offset %zu + %zu beyond priv_size %zu", h, pn, p->offset,
          type_size(p->type), c->priv_size);
    CHECK(is_default(p, dflt), "%s.%s: sc_param_defaults did not store "
          "the default", h, pn);

    switch (p->type) {
    case SC_PARAM_BOOL:
        CHECK(p->def.i == 0 || p->def.i == 1, "%s.%s: bool default %lld",
              h, pn, (long long)p->def.i);
        break;
    case SC_PARAM_INT:
        CHECK(!(p->min > p->max), "%s.%s: min %g > max %g", h, pn, p->min,
              p->max);
        CHECK((double)p->def.i >= p->min && (double)p->def.i <= p->max,
              "%s.%s: default %lld outside [%g, %g]", h, pn,
              (long long)p->def.i, p->min, p->max);
        CHECK(p->def.i >= -2147483647 - 1 && p->def.i <= 2147483647,
              "%s.%s: int default %lld does not fit an int", h, pn,
              (long long)p->def.i);
        break;
    case SC_PARAM_FLOAT:
        CHECK(!(p->min > p->max), "%s.%s: min %g > max %g", h, pn, p->min,
              p->max);
        if (isnan(p->def.d))
            CHECK(p->flags & SC_PARAM_AUTO,
                  "%s.%s: NaN default without SC_PARAM_AUTO", h, pn);
        else
            CHECK(p->def.d >= p->min && p->def.d <= p->max,
                  "%s.%s: default %.17g outside [%g, %g]", h, pn, p->def.d,
                  p->min, p->max);
        break;
    case SC_PARAM_ENUM: {
        int ne = enum_count(p->items);
        CHECK(ne > 0, "%s.%s: enum without items", h, pn);
        CHECK(p->def.i >= 0 && p->def.i < ne,
              "%s.%s: enum default %lld outside [0,%d)", h, pn,
              (long long)p->def.i, ne);
        for (int k = 0; k < ne; k++) {
            CHECK(p->items[k].name[0] != 0, "%s.%s: empty enum item %d", h,
                  pn, k);
            for (int j = 0; j < k; j++)
                CHECK(strcmp(p->items[j].name, p->items[k].name) != 0,
                      "%s.%s: enum item '%s' twice", h, pn,
                      p->items[k].name);
        }
        break;
    }
    case SC_PARAM_STRING:
        break;
    }
    if (p->type != SC_PARAM_FLOAT)
        CHECK(!(p->flags & SC_PARAM_AUTO),
              "%s.%s: SC_PARAM_AUTO on a non-float", h, pn);
    return 1;
}

/* The default's text (snprintf-like) parses back to the default, and is
 * what formatting the default state gives.  text receives it. */
static void check_param_default_text(sc_context *ctx, const sc_handler_class *c,
                                     const sc_param *p, void *priv,
                                     const void *dflt, char text[512])
{
    const char *h = c->name, *pn = p->name;
    int rc;

    /* default text parses back to the default */
    int len = sc_param_format_default(p, text, 512);
    CHECK(len >= 0 && (size_t)len < 512,
          "%s.%s: sc_param_format_default returned %d", h, pn, len);
    /* snprintf semantics: a short buffer gives the same length */
    char tiny[2];
    int len2 = sc_param_format_default(p, tiny, sizeof tiny);
    CHECK(len2 == len, "%s.%s: format_default into 2 bytes returned %d, "
          "full %d", h, pn, len2, len);
    sc_error_clear(ctx);
    rc = sc_param_parse(ctx, h, p, text, priv);
    CHECK(rc == SC_OK, "%s.%s: default text '%s' does not parse: rc %d "
          "(%s)", h, pn, text, rc, ctx->msg);
    CHECK(rc != SC_OK || is_default(p, priv),
          "%s.%s: default text '%s' parses to another value", h, pn, text);
    char text2[512];
    sc_param_format(p, dflt, text2, 5122);
    CHECK(strcmp(text, text2) == 0,
          "%s.%s: format of the default '%s' != format_default '%s'", h,
          pn, text2, text);
}

/* An int or float: the bounds are inclusive, one past them is refused with
 * a message naming the range, text that is no number is refused; auto. */
static void check_param_number(sc_context *ctx, const sc_handler_class *c,
                               const sc_param *p, void *priv)
{
    const char *h = c->name, *pn = p->name;
    int rc;

    double bounds[2] = {p->min, p->max};
    for (int side = 0; side < 2; side++) {
        double b = bounds[side];
        if (!isfinite(b) || fabs(b) > 9e15)
            continue;
        char in[64], out[64];
        double o = side ? b + 1 : b - 1;
        if (p->type == SC_PARAM_INT) {
            snprintf(in, sizeof in, "%lld", (long long)b);
            snprintf(out, sizeof out, "%lld", (long long)o);
        } else {
            snprintf(in, sizeof in, "%.17g", b);
            snprintf(out, sizeof out, "%.17g", o);
        }
        /* the bound itself is inclusive */
        sc_error_clear(ctx);
        rc = sc_param_parse(ctx, h, p, in, priv);
        CHECK(rc == SC_OK, "%s.%s: bound %s rejected: rc %d (%s)", h,
              pn, in, rc, ctx->msg);
        if (rc == SC_OK) {
            const char *q = (const char *)priv + p->offset;
            double got = p->type == SC_PARAM_INT
                             ? (double)*(const int *)q
                             : *(const double *)q;
            CHECK(got == b, "%s.%s: '%s' stored as %.17g", h, pn, in,
                  got);
        }
        if (o == b)
            continue; /* not representable past the bound */
        sc_error_clear(ctx);
        rc = sc_param_parse(ctx, h, p, out, priv);
        CHECK(rc == SC_EINVAL, "%s.%s: out-of-range '%s' gives rc %d",
              h, pn, out, rc);
        CHECK(has(ctx->msg, h) && has(ctx->msg, pn) &&
                  has_number(ctx->msg, p->min) &&
                  has_number(ctx->msg, p->max),
              "%s.%s: out-of-range message lacks handler, param or "
              "range [%g, %g]: '%s'",
              h, pn, p->min, p->max, ctx->msg);
        show(out, rc, ctx);
    }
    /* wrong type */
    const char *badnum[] = {"abc", "", "1x", "nan"};
    for (int k = 0; k < 4; k++) {
        /* "nan" is the same as "auto" only for AUTO floats? not
         * promised: skip it there */
        if (k == 3 && (p->flags & SC_PARAM_AUTO))
            continue;
        sc_error_clear(ctx);
        rc = sc_param_parse(ctx, h, p, badnum[k], priv);
        CHECK(rc == SC_EINVAL && has(ctx->msg, pn),
              "%s.%s: '%s' gives rc %d (%s)", h, pn, badnum[k], rc,
              ctx->msg);
        if (k == 0)
            show(badnum[k], rc, ctx);
    }
    if (p->type == SC_PARAM_INT) {
        sc_error_clear(ctx);
        rc = sc_param_parse(ctx, h, p, "1.5", priv);
        printf("  [%s.%s = 1.5 (int)] rc %d: %s (unspecified)\n", h, pn,
               rc, ctx->msg);
    }
    if (p->flags & SC_PARAM_AUTO) {
        sc_error_clear(ctx);
        rc = sc_param_parse(ctx, h, p, "auto", priv);
        CHECK(rc == SC_OK &&
                  isnan(*(const double *)((const char *)priv + p->offset)),
              "%s.%s: 'auto' gives rc %d (%s) or not NaN", h, pn, rc,
              ctx->msg);
        char buf[32];
        sc_param_format(p, priv, buf, sizeof buf);
        CHECK(strcmp(buf, "auto") == 0, "%s.%s: NaN formats as '%s'",
              h, pn, buf);
    }
}

/* A bool: true and false, and "maybe" refused. */
static void check_param_bool(sc_context *ctx, const sc_handler_class *c,
                             const sc_param *p, void *priv)
{
    const char *h = c->name, *pn = p->name;
    int rc;

    const char *good[] = {"true", "false"};
    for (int k = 0; k < 2; k++) {
        sc_error_clear(ctx);
        rc = sc_param_parse(ctx, h, p, good[k], priv);
        CHECK(rc == SC_OK &&
                  *(const int *)((const char *)priv + p->offset) == !k,
              "%s.%s: '%s' gives rc %d (%s)", h, pn, good[k], rc,
              ctx->msg);
    }
    sc_error_clear(ctx);
    rc = sc_param_parse(ctx, h, p, "maybe", priv);
    CHECK(rc == SC_EINVAL && has(ctx->msg, h) && has(ctx->msg, pn),
          "%s.%s: 'maybe' gives rc %d (%s)", h, pn, rc, ctx->msg);
    show("maybe", rc, ctx);
}

/* An enum: every item parses and formats back, an unknown one is refused
 * with a message listing them all. */
static void check_param_enum(sc_context *ctx, const sc_handler_class *c,
                             const sc_param *p, void *priv)
{
    const char *h = c->name, *pn = p->name;
    int rc;

    int ne = enum_count(p->items);
    for (int k = 0; k < ne; k++) {
        sc_error_clear(ctx);
        rc = sc_param_parse(ctx, h, p, p->items[k].name, priv);
        CHECK(rc == SC_OK &&
                  *(const int *)((const char *)priv + p->offset) == k,
              "%s.%s: item '%s' gives rc %d (%s)", h, pn,
              p->items[k].name, rc, ctx->msg);
        char buf[256];
        sc_param_format(p, priv, buf, sizeof buf);
        CHECK(strcmp(buf, p->items[k].name) == 0,
              "%s.%s: item %d formats as '%s', expected '%s'", h, pn,
              k, buf, p->items[k].name);
    }
    sc_error_clear(ctx);
    rc = sc_param_parse(ctx, h, p, "no_such_item", priv);
    int all = has(ctx->msg, h) && has(ctx->msg, pn);
    for (int k = 0; k < ne; k++)
        all = all && has(ctx->msg, p->items[k].name);
    CHECK(rc == SC_EINVAL && all,
          "%s.%s: unknown item gives rc %d, message must name the "
          "handler, the param and every item: '%s'",
          h, pn, rc, ctx->msg);
    show("no_such_item", rc, ctx);
}

static void test_param_table(const sc_handler_class *c)
{
    const sc_param *tab = c->params;
    int n = 0;
    for (const sc_param *p = tab; p && p->name; p++)
        n++;
    CHECK(sc_param_count(tab) == n, "%s: sc_param_count %d, table has %d",
          c->name, sc_param_count(tab), n);
    if (!tab)
        return;

    void *priv = alloc_priv(c);
    void *dflt = alloc_priv(c);
    sc_context ctx = {0};
    int rc = sc_param_defaults(&ctx, tab, dflt);
    CHECK(rc == SC_OK, "%s: sc_param_defaults rc %d (%s)", c->name, rc,
          ctx.msg);
    rc = sc_param_defaults(&ctx, tab, priv);

    for (const sc_param *p = tab; p->name; p++) {
        char text[512];
        if (!check_param_decl(c, p, dflt))
            continue;
        check_param_default_text(&ctx, c, p, priv, dflt, text);
        if (p->type == SC_PARAM_INT || p->type == SC_PARAM_FLOAT)
            check_param_number(&ctx, c, p, priv);
        else if (p->type == SC_PARAM_BOOL)
            check_param_bool(&ctx, c, p, priv);
        else if (p->type == SC_PARAM_ENUM)
            check_param_enum(&ctx, c, p, priv);
        /* a failed parse leaves a valid state; restore the default */
        rc = sc_param_parse(&ctx, c->name, p, text, priv);
    }

    /* copy */
    void *cp = alloc_priv(c);
    sc_error_clear(&ctx);
    rc = sc_param_copy(&ctx, tab, cp, dflt);
    CHECK(rc == SC_OK, "%s: sc_param_copy rc %d (%s)", c->name, rc, ctx.msg);
    for (const sc_param *p = tab; p->name; p++)
        CHECK(same_value(p, cp, dflt), "%s.%s: sc_param_copy lost the value",
              c->name, p->name);
    for (const sc_param *p = tab; p->name; p++)
        if (p->type == SC_PARAM_STRING) {
            char *a = *(char **)((char *)cp + p->offset);
            char *b = *(char **)((char *)dflt + p->offset);
            CHECK(!a || a != b, "%s.%s: sc_param_copy is shallow", c->name,
                  p->name);
        }
    sc_param_free(tab, cp);
    sc_param_free(tab, priv);
    sc_param_free(tab, dflt);
    free(cp);
    free(priv);
    free(dflt);
}

/* A valid value other than the default, as text; 0 when there is none. */
static int alt_value(const sc_param *p, char *buf, size_t size)
{
    switch (p->type) {
    case SC_PARAM_BOOL:
        snprintf(buf, size, "%s", p->def.i ? "false" : "true");
        return 1;
    case SC_PARAM_INT: {
        long long v = (long long)p->def.i;
        if ((double)(v + 1) <= p->max)
            v++;
        else if ((double)(v - 1) >= p->min)
            v--;
        else
            return 0;
        snprintf(buf, size, "%lld", v);
        return 1;
    }
    case SC_PARAM_FLOAT: {
        double lo = isfinite(p->min) ? p->min : -100;
        double hi = isfinite(p->max) ? p->max : 100;
        double base = isnan(p->def.d) ? (lo + hi) / 2 : p->def.d;
        double v = base < hi ? (base + hi) / 2 : (base + lo) / 2;
        if (v == base)
            return 0;
        snprintf(buf, size, "%.17g", v);
        return 1;
    }
    case SC_PARAM_ENUM: {
        int ne = enum_count(p->items);
        if (ne < 2)
            return 0;
        snprintf(buf, size, "%s", p->items[p->def.i == ne - 1 ? 0 : ne - 1].name);
        return 1;
    }
    case SC_PARAM_STRING:
        return 0;
    }
    return 0;
}

/* Every parameter set to its default text, in both key forms, and the
 * short key of a name used in several stages. */
static void pipeline_keys(sc_context *ctx, sc_pipeline *pl)
{
    int rc;

    /* every parameter with its default text, both key forms */
    for (int k = 0; k < nclasses; k++) {
        const sc_handler_class *c = classes[k];
        const char *sn = sc_stage_name(c->stage);
        for (const sc_param *p = c->params; p && p->name; p++) {
            char text[512], key[256], arg[800];
            sc_param_format_default(p, text, sizeof text);
            snprintf(key, sizeof key, "%s.%s.%s", sn, c->name, p->name);
            sc_error_clear(ctx);
            rc = sc_pipeline_set(ctx, pl, key, text);
            CHECK(rc == SC_OK, "sc_pipeline_set(%s, '%s') rc %d (%s)", key,
                  text, rc, ctx->msg);
            snprintf(arg, sizeof arg, "%s=%s", key, text);
            sc_error_clear(ctx);
            rc = sc_pipeline_set_arg(ctx, pl, arg);
            CHECK(rc == SC_OK, "sc_pipeline_set_arg(%s) rc %d (%s)", arg, rc,
                  ctx->msg);

            snprintf(key, sizeof key, "%s.%s", c->name, p->name);
            sc_error_clear(ctx);
            rc = sc_pipeline_set(ctx, pl, key, text);
            if (stage_name_count(c->name) == 1) {
                CHECK(rc == SC_OK, "sc_pipeline_set(%s, '%s') rc %d (%s)", key,
                      text, rc, ctx->msg);
                snprintf(arg, sizeof arg, "%s=%s", key, text);
                sc_error_clear(ctx);
                rc = sc_pipeline_set_arg(ctx, pl, arg);
                CHECK(rc == SC_OK, "sc_pipeline_set_arg(%s) rc %d (%s)", arg,
                      rc, ctx->msg);
            } else {
                /* the name is used in several stages: truly ambiguous when
                 * another same-named handler has this param too */
                int with_param = 0;
                for (int j = 0; j < nclasses; j++)
                    if (strcmp(classes[j]->name, c->name) == 0 &&
                        sc_param_find(classes[j]->params, p->name))
                        with_param++;
                if (with_param > 1) {
                    CHECK(rc != SC_OK && has(ctx->msg, c->name),
                          "ambiguous key %s accepted (rc %d, %s)", key, rc,
                          ctx->msg);
                } else {
                    printf("  [%s: the name is in %d stages, only one has "
                           "the param] rc %d: %s\n",
                           key, stage_name_count(c->name), rc, ctx->msg);
                }
                show(key, rc, ctx);
            }
        }
    }
    /* names used in several stages, whether or not they have params: the
     * short key cannot say which is meant (print what happens) */
    for (int k = 0; k < nclasses; k++) {
        const sc_handler_class *c = classes[k];
        int first = 1;
        for (int j = 0; j < k; j++)
            if (strcmp(classes[j]->name, c->name) == 0)
                first = 0;
        if (!first || stage_name_count(c->name) < 2)
            continue;
        char key[256];
        snprintf(key, sizeof key, "%s.no_such_param", c->name);
        sc_error_clear(ctx);
        rc = sc_pipeline_set(ctx, pl, key, "1");
        CHECK(rc != SC_OK, "%s: rc %d", key, rc);
        printf("  [%s, a name in %d stages] rc %d: %s\n", key,
               stage_name_count(c->name), rc, ctx->msg);
    }
    sc_error_clear(ctx);
    rc = sc_pipeline_commit(ctx, pl);
    CHECK(rc == SC_OK, "commit after setting defaults rc %d (%s)", rc, ctx->msg);
}

/* A staged value reaches the instance at commit, and not before. */
static void pipeline_staged(sc_context *ctx, sc_pipeline *pl)
{
    int rc;

    /* a staged value reaches the instance at commit, and not before */
    for (int k = 0; k < nclasses; k++) {
        const sc_handler_class *c = classes[k];
        const char *sn = sc_stage_name(c->stage);
        for (const sc_param *p = c->params; p && p->name; p++) {
            char alt[128], key[256], dtext[512];
            if (!alt_value(p, alt, sizeof alt))
                continue;
            sc_param_format_default(p, dtext, sizeof dtext);
            snprintf(key, sizeof key, "%s.%s.%s", sn, c->name, p->name);
            sc_error_clear(ctx);
            rc = sc_pipeline_set(ctx, pl, key, alt);
            CHECK(rc == SC_OK, "set %s=%s rc %d (%s)", key, alt, rc, ctx->msg);
            if (rc != SC_OK)
                continue;
            sc_handler *h = sc_pipeline_handler(pl, c->stage, c->name);
            if (h && h->priv)
                CHECK(is_default(p, h->priv),
                      "%s: staged value applied before commit", key);
            sc_error_clear(ctx);
            rc = sc_pipeline_commit(ctx, pl);
            if (rc != SC_OK) {
                printf("  note: commit after %s=%s failed: %s\n", key, alt,
                       ctx->msg);
            } else {
                /* expected text: parse alt into a scratch state, format */
                void *scratch = alloc_priv(c);
                sc_context c2 = {0};
                sc_param_defaults(&c2, c->params, scratch);
                sc_param_parse(&c2, c->name, p, alt, scratch);
                char want[256], got[256] = "";
                sc_param_format(p, scratch, want, sizeof want);
                h = sc_pipeline_handler(pl, c->stage, c->name);
                if (h && h->priv)
                    sc_param_format(p, h->priv, got, sizeof got);
                CHECK(strcmp(want, got) == 0,
                      "%s=%s: after commit the instance holds '%s', expected "
                      "'%s'",
                      key, alt, got, want);
                sc_param_free(c->params, scratch);
                free(scratch);
            }
            sc_error_clear(ctx);
            rc = sc_pipeline_set(ctx, pl, key, dtext);
            CHECK(rc == SC_OK, "restore %s=%s rc %d (%s)", key, dtext, rc,
                  ctx->msg);
            rc = sc_pipeline_commit(ctx, pl);
            CHECK(rc == SC_OK, "commit restoring %s=%s rc %d (%s)", key, dtext,
                  rc, ctx->msg);
        }
    }
}

/* Unknown handlers, stages and malformed keys: refused, naming what
 * there is. */
static void pipeline_bad_keys(sc_context *ctx, sc_pipeline *pl)
{
    int rc;

    /* errors through the pipeline */
    printf("pipeline error messages:\n");
    sc_error_clear(ctx);
    rc = sc_pipeline_set(ctx, pl, "no_such_handler.x", "1");
    int all = 1;
    for (int k = 0; k < nclasses; k++)
        all = all && has(ctx->msg, classes[k]->name);
    CHECK(rc == SC_EINVAL && all,
          "unknown handler: rc %d, message must list every handler "
          "name: '%s'",
          rc, ctx->msg);
    show("no_such_handler.x", rc, ctx);

    for (int s = 0; s < SC_STAGE_COUNT; s++) {
        char key[128];
        snprintf(key, sizeof key, "%s.no_such_handler.x",
                 sc_stage_name((sc_stage)s));
        sc_error_clear(ctx);
        rc = sc_pipeline_set(ctx, pl, key, "1");
        all = 1;
        for (int k = 0; k < nclasses; k++)
            if ((int)classes[k]->stage == s)
                all = all && has(ctx->msg, classes[k]->name);
        CHECK(rc == SC_EINVAL && all,
              "%s: rc %d, message must list the stage's handlers: '%s'",
              key, rc, ctx->msg);
        show(key, rc, ctx);
    }

    sc_error_clear(ctx);
    rc = sc_pipeline_set(ctx, pl, "no_such_stage.mip.x", "1");
    all = 1;
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        all = all && has(ctx->msg, sc_stage_name((sc_stage)s));
    CHECK(rc == SC_EINVAL && all,
          "unknown stage: rc %d, message must list the stages: '%s'", rc,
          ctx->msg);
    show("no_such_stage.mip.x", rc, ctx);

    const char *badkeys[] = {"nodot", "", ".", "a.b.c.d", "..x"};
    for (int k = 0; k < 5; k++) {
        sc_error_clear(ctx);
        rc = sc_pipeline_set(ctx, pl, badkeys[k], "1");
        CHECK(rc == SC_EINVAL, "key '%s': rc %d (%s)", badkeys[k], rc,
              ctx->msg);
        show(badkeys[k], rc, ctx);
    }
}

/* Unknown parameters and values out of range or of the wrong kind:
 * refused, naming the handler, the parameter and what it takes. */
static void pipeline_bad_values(sc_context *ctx, sc_pipeline *pl)
{
    int rc, all;

    for (int k = 0; k < nclasses; k++) {
        const sc_handler_class *c = classes[k];
        const char *sn = sc_stage_name(c->stage);
        char key[256];
        snprintf(key, sizeof key, "%s.%s.no_such_param", sn, c->name);
        sc_error_clear(ctx);
        rc = sc_pipeline_set(ctx, pl, key, "1");
        all = has(ctx->msg, c->name);
        for (const sc_param *p = c->params; p && p->name; p++)
            all = all && has(ctx->msg, p->name);
        CHECK(rc == SC_EINVAL && all,
              "%s: rc %d, message must name the handler and list its "
              "params: '%s'",
              key, rc, ctx->msg);
        if (k < 3 || !c->params)
            show(key, rc, ctx);

        for (const sc_param *p = c->params; p && p->name; p++) {
            snprintf(key, sizeof key, "%s.%s.%s", sn, c->name, p->name);
            if ((p->type == SC_PARAM_INT || p->type == SC_PARAM_FLOAT)) {
                double bounds[2] = {p->min, p->max};
                for (int side = 0; side < 2; side++) {
                    double b = bounds[side];
                    double o = side ? b + 1 : b - 1;
                    if (!isfinite(b) || fabs(b) > 9e15 || o == b)
                        continue;
                    char out[64];
                    if (p->type == SC_PARAM_INT)
                        snprintf(out, sizeof out, "%lld", (long long)o);
                    else
                        snprintf(out, sizeof out, "%.17g", o);
                    sc_error_clear(ctx);
                    rc = sc_pipeline_set(ctx, pl, key, out);
                    CHECK(rc == SC_EINVAL && has(ctx->msg, c->name) &&
                              has(ctx->msg, p->name) &&
                              has_number(ctx->msg, p->min) &&
                              has_number(ctx->msg, p->max),
                          "set %s=%s: rc %d, message must name handler, "
                          "param and range [%g, %g]: '%s'",
                          key, out, rc, p->min, p->max, ctx->msg);
                }
                sc_error_clear(ctx);
                rc = sc_pipeline_set(ctx, pl, key, "abc");
                CHECK(rc == SC_EINVAL && has(ctx->msg, p->name),
                      "set %s=abc: rc %d (%s)", key, rc, ctx->msg);
            } else if (p->type == SC_PARAM_BOOL) {
                sc_error_clear(ctx);
                rc = sc_pipeline_set(ctx, pl, key, "maybe");
                CHECK(rc == SC_EINVAL && has(ctx->msg, p->name),
                      "set %s=maybe: rc %d (%s)", key, rc, ctx->msg);
            } else if (p->type == SC_PARAM_ENUM) {
                sc_error_clear(ctx);
                rc = sc_pipeline_set(ctx, pl, key, "no_such_item");
                all = has(ctx->msg, p->name);
                for (int j = 0; p->items && p->items[j].name; j++)
                    all = all && has(ctx->msg, p->items[j].name);
                CHECK(rc == SC_EINVAL && all,
                      "set %s=no_such_item: rc %d, message must list the "
                      "items: '%s'",
                      key, rc, ctx->msg);
            }
        }
    }
}

/* Malformed KEY=VALUE; then nothing a failed set left staged breaks the
 * commit or changed a value. */
static void pipeline_bad_args(sc_context *ctx, sc_pipeline *pl)
{
    int rc;

    /* set_arg forms */
    const char *badargs[] = {"noequals", "mip", "=1", ""};
    for (int k = 0; k < 4; k++) {
        sc_error_clear(ctx);
        rc = sc_pipeline_set_arg(ctx, pl, badargs[k]);
        CHECK(rc == SC_EINVAL && ctx->msg[0], "set_arg('%s'): rc %d (%s)",
              badargs[k], rc, ctx->msg);
        show(badargs[k], rc, ctx);
    }
    /* a failed set leaves nothing staged that breaks the commit */
    sc_error_clear(ctx);
    rc = sc_pipeline_commit(ctx, pl);
    CHECK(rc == SC_OK, "commit after failed sets rc %d (%s)", rc, ctx->msg);
    for (int k = 0; k < nclasses; k++) {
        sc_handler *h = sc_pipeline_handler(pl, classes[k]->stage,
                                            classes[k]->name);
        if (h && h->priv)
            for (const sc_param *p = classes[k]->params; p && p->name; p++)
                CHECK(is_default(p, h->priv),
                      "%s.%s: a rejected set changed the value",
                      classes[k]->name, p->name);
    }
}

/* Selecting every handler of every stage; unknown or other-stage names
 * refused without changing the stage. */
static void pipeline_select(sc_context *ctx, sc_pipeline *pl)
{
    int rc;

    /* select every handler of every stage */
    for (int k = 0; k < nclasses; k++) {
        const sc_handler_class *c = classes[k];
        sc_error_clear(ctx);
        rc = sc_pipeline_select(ctx, pl, c->stage, c->name);
        CHECK(rc == SC_OK, "select %s %s rc %d (%s)", sc_stage_name(c->stage),
              c->name, rc, ctx->msg);
        sc_error_clear(ctx);
        rc = sc_pipeline_commit(ctx, pl);
        CHECK(rc == SC_OK, "commit after select %s %s rc %d (%s)",
              sc_stage_name(c->stage), c->name, rc, ctx->msg);
        sc_handler *a = sc_pipeline_active(pl, c->stage);
        CHECK(a && a->cls == c && strcmp(a->cls->name, c->name) == 0,
              "after select %s %s the active handler is %s",
              sc_stage_name(c->stage), c->name,
              a && a->cls ? a->cls->name : "(none)");
    }
    for (int s = 0; s < SC_STAGE_COUNT; s++) {
        sc_handler *before = sc_pipeline_active(pl, (sc_stage)s);
        sc_error_clear(ctx);
        rc = sc_pipeline_select(ctx, pl, (sc_stage)s, "no_such_handler");
        int all = 1;
        for (int k = 0; k < nclasses; k++)
            if ((int)classes[k]->stage == s)
                all = all && has(ctx->msg, classes[k]->name);
        CHECK(rc == SC_EINVAL && all,
              "select %s no_such_handler: rc %d, message must list the "
              "stage's handlers: '%s'",
              sc_stage_name((sc_stage)s), rc, ctx->msg);
        show("select no_such_handler", rc, ctx);
        /* a name that exists only in another stage */
        for (int k = 0; k < nclasses; k++) {
            if ((int)classes[k]->stage == s ||
                sc_handler_class_find((sc_stage)s, classes[k]->name))
                continue;
            sc_error_clear(ctx);
            rc = sc_pipeline_select(ctx, pl, (sc_stage)s, classes[k]->name);
            CHECK(rc == SC_EINVAL, "select %s %s (a %s handler): rc %d",
                  sc_stage_name((sc_stage)s), classes[k]->name,
                  sc_stage_name(classes[k]->stage), rc);
            break;
        }
        sc_error_clear(ctx);
        rc = sc_pipeline_commit(ctx, pl);
        CHECK(rc == SC_OK && sc_pipeline_active(pl, (sc_stage)s) == before,
              "a failed select changed stage %s (commit rc %d)",
              sc_stage_name((sc_stage)s), rc);
    }
}

static void test_pipeline(void)
{
    sc_context ctx = {0};
    sc_pipeline *pl = NULL;
    int rc = sc_pipeline_create(&ctx, &pl);
    CHECK(rc == SC_OK && pl, "sc_pipeline_create rc %d (%s)", rc, ctx.msg);
    if (rc != SC_OK || !pl)
        return;
    rc = sc_pipeline_commit(&ctx, pl);
    CHECK(rc == SC_OK, "first commit rc %d (%s)", rc, ctx.msg);
    for (int s = 0; s < SC_STAGE_COUNT; s++) {
        sc_handler *a = sc_pipeline_active(pl, (sc_stage)s);
        CHECK(a && a->cls && (int)a->cls->stage == s,
              "stage %s: no active handler after create+commit",
              sc_stage_name((sc_stage)s));
        if (a && a->cls)
            printf("default %s: %s\n", sc_stage_name((sc_stage)s), a->cls->name);
    }
    for (int k = 0; k < nclasses; k++) {
        const sc_handler_class *c = classes[k];
        sc_handler *h = sc_pipeline_handler(pl, c->stage, c->name);
        CHECK(h && h->cls == c, "sc_pipeline_handler(%s, %s) = %p",
              sc_stage_name(c->stage), c->name, (void *)h);
        if (h && h->priv)
            for (const sc_param *p = c->params; p && p->name; p++)
                CHECK(is_default(p, h->priv),
                      "%s.%s: pipeline instance does not hold the default",
                      c->name, p->name);
    }
    CHECK(sc_pipeline_handler(pl, SC_RESAMPLE, "no_such_handler") == NULL,
          "sc_pipeline_handler of an unknown name is not NULL");

    pipeline_keys(&ctx, pl);
    pipeline_staged(&ctx, pl);
    pipeline_bad_keys(&ctx, pl);
    pipeline_bad_values(&ctx, pl);
    pipeline_bad_args(&ctx, pl);
    pipeline_select(&ctx, pl);

    sc_pipeline_destroy(&pl);
    CHECK(pl == NULL, "sc_pipeline_destroy did not clear the pointer");
    sc_pipeline_destroy(&pl); /* NULL is fine */
}

/* The registry may not use every parameter type (today: no INT, no ENUM),
 * so the generic code is also walked over a synthetic table that has each
 * type.  This is the only place the test names parameters. */
struct fake_priv {
    int flag;
    int count;
    double level;
    double lo;
    int mode;
    char *label;
    int wide;
};
static const sc_enum_item fake_items[] = {
    {"alpha", "first"}, {"beta", "second"}, {"gamma", "third"}, {NULL, NULL}};
static const sc_param fake_params[] = {
    {"flag", "a bool", SC_PARAM_BOOL, offsetof(struct fake_priv, flag),
     {.i = 1}, 0, 1, SC_PARAM_RUNTIME, NULL},
    {"count", "a bounded int", SC_PARAM_INT, offsetof(struct fake_priv, count),
     {.i = 4}, 1, 16, 0, NULL},
    {"level", "a bounded float", SC_PARAM_FLOAT,
     offsetof(struct fake_priv, level), {.d = 1.0 / 3.0}, -2.5, 7.75, 0, NULL},
    {"lo", "an auto float", SC_PARAM_FLOAT, offsetof(struct fake_priv, lo),
     {.d = NAN}, -INFINITY, INFINITY, SC_PARAM_AUTO, NULL},
    {"mode", "an enum", SC_PARAM_ENUM, offsetof(struct fake_priv, mode),
     {.i = 1}, 0, 0, 0, fake_items},
    {"label", "a string", SC_PARAM_STRING, offsetof(struct fake_priv, label),
     {.s = "hello"}, 0, 0, 0, NULL},
    {"wide", "an unbounded int", SC_PARAM_INT,
     offsetof(struct fake_priv, wide), {.i = -3}, -INFINITY, INFINITY, 0,
     NULL},
    {NULL, NULL, SC_PARAM_BOOL, 0, {.i = 0}, 0, 0, 0, NULL},
};
static const sc_handler_class fake_class = {
    .name = "fake-test",
    .stage = SC_CLASSIFY,
    .help = "a synthetic table with every parameter type",
    .priv_size = sizeof(struct fake_priv),
    .params = fake_params,
};

static void test_synthetic(void)
{
    printf("synthetic table:\n");
    test_param_table(&fake_class);
    /* an int whose bounds are infinite still has to fit its int storage */
    struct fake_priv st;
    memset(&st, 0, sizeof st);
    const sc_param *w = sc_param_find(fake_params, "wide");
    const char *big[] = {"3000000000", "-3000000000", "99999999999999999999"};
    for (int k = 0; k < 3; k++) {
        sc_context ctx = {0};
        st.wide = 7;
        int rc = sc_param_parse(&ctx, "fake-test", w, big[k], &st);
        CHECK(rc == SC_EINVAL,
              "fake-test.wide: '%s' does not fit an int but gives rc %d "
              "(stored %d)",
              big[k], rc, st.wide);
        show(big[k], rc, &ctx);
    }
    {
        sc_context ctx = {0};
        int rc = sc_param_parse(&ctx, "fake-test", w, "2147483647", &st);
        CHECK(rc == SC_OK && st.wide == 2147483647,
              "fake-test.wide: INT_MAX gives rc %d (%s)", rc, ctx.msg);
    }
    const sc_param *b = sc_param_find(fake_params, "flag");
    const char *bools[] = {"1", "0", "yes", "no", "on", "off", "TRUE"};
    for (int k = 0; k < 7; k++) {
        sc_context ctx = {0};
        int rc = sc_param_parse(&ctx, "fake-test", b, bools[k], &st);
        printf("  [flag = %s] rc %d value %d (unspecified)\n", bools[k], rc,
               st.flag);
    }
    sc_param_free(fake_params, &st);
}

int main(void)
{
    tu_fail_print = 400;
    test_registry();
    for (int k = 0; k < nclasses; k++)
        test_param_table(classes[k]);
    test_synthetic();
    test_pipeline();
    printf("test_params: %d checks, %d failed\n", tu_checks, tu_failures);
    return tu_failures ? 1 : 0;
}
