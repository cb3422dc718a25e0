/* Command-line options described by tables (include/shearcast/option.h):
 * the argv walk, defaults, help text and the usual value parsers.  Plain
 * values go through sc_param_parse_as, so an option's type and range
 * checks and their messages are the handler parameters' own. */
#include <shearcast/option.h>
#include <shearcast/render.h>
#include <shearcast/view.h>
#include "core/alloc.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define HELP_COLUMN 24

static void *field_of(const sc_option *o, void *target)
{
    return (char *)target + o->p.offset;
}

const sc_option *sc_option_find(const sc_option *table, const char *name)
{
    for (const sc_option *o = table; o && o->p.name; o++)
        if (!strcmp(o->p.name, name))
            return o;
    return NULL;
}

int sc_option_set(sc_context *ctx, const sc_option *o, const char *label,
                  const char *text, void *target)
{
    void *field = field_of(o, target);
    if (o->parse)
        return o->parse(ctx, o, label, text, field);
    if (o->p.type == SC_PARAM_STRING) {
        *(const char **)field = text;   /* borrowed: see option.h */
        return SC_OK;
    }
    return sc_param_parse_as(ctx, label, &o->p, text, target);
}

int sc_option_defaults(sc_context *ctx, const sc_option_group *groups)
{
    for (const sc_option_group *g = groups; g->table; g++)
        for (const sc_option *o = g->table; o->p.name; o++) {
            void *field = field_of(o, g->target);
            char label[80];
            snprintf(label, sizeof label, "--%s default", o->p.name);
            if (o->parse) {
                if (o->p.def.s && o->parse(ctx, o, label, o->p.def.s, field))
                    return ctx ? ctx->code : SC_EINVAL;
                continue;
            }
            switch (o->p.type) {
            case SC_PARAM_BOOL:
            case SC_PARAM_INT:
            case SC_PARAM_ENUM: *(int *)field = (int)o->p.def.i; break;
            case SC_PARAM_FLOAT: *(double *)field = o->p.def.d; break;
            case SC_PARAM_STRING: *(const char **)field = o->p.def.s; break;
            }
        }
    return SC_OK;
}

/* The option an argument names ("--size", "--size=64x64", "-o"); *value
 * is the text after '=', or NULL. */
static const sc_option *lookup(const sc_option_group *groups, const char *arg,
                               const sc_option_group **group,
                               const char **value)
{
    *value = NULL;
    for (const sc_option_group *g = groups; g->table; g++)
        for (const sc_option *o = g->table; o->p.name; o++) {
            size_t n = strlen(o->p.name);
            int hit = 0;
            if (arg[1] == '-' && !strncmp(arg + 2, o->p.name, n) &&
                (arg[2 + n] == '\0' || arg[2 + n] == '=')) {
                hit = 1;
                if (arg[2 + n] == '=')
                    *value = arg + 3 + n;
            } else if (arg[1] != '-' && o->short_name && arg[1] == o->short_name &&
                       arg[2] == '\0') {
                hit = 1;
            }
            if (hit) {
                *group = g;
                return o;
            }
        }
    return NULL;
}

/* Whether the argument after an option can be its value: not another
 * option ("--x", a known short one), so "--raw -o x.png" is a missing
 * value while "--zoom -1" is a value to check. */
static int can_be_value(const sc_option_group *groups, const char *next)
{
    const sc_option_group *g;
    const char *v;
    if (!strncmp(next, "--", 2))
        return 0;
    if (next[0] == '-' && next[1] == 'h' && next[2] == '\0')
        return 0;
    return !(next[0] == '-' && next[1] && lookup(groups, next, &g, &v));
}

static int is_item(const sc_option *o, const char *text)
{
    for (int i = 0; o->p.items && o->p.items[i].name; i++)
        if (!strcmp(o->p.items[i].name, text))
            return 1;
    return 0;
}

int sc_option_parse(sc_context *ctx, const char *cmd, int argc, char **argv,
                    const sc_option_group *groups, sc_option_operand operand,
                    void *user, int *help)
{
    int options = 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *value;
        const sc_option_group *g = NULL;
        const sc_option *o;
        char label[80];
        if (!options || a[0] != '-' || a[1] == '\0') {
            if (!operand)
                return sc_error(ctx, SC_EINVAL, "%s: unexpected argument '%s' "
                                "(see shearcast %s --help)", cmd, a, cmd);
            if (operand(ctx, user, a))
                return ctx ? ctx->code : SC_EINVAL;
            continue;
        }
        if (!strcmp(a, "--")) {
            options = 0;
            continue;
        }
        if (help && (!strcmp(a, "--help") || !strcmp(a, "-h"))) {
            *help = 1;
            return SC_OK;
        }
        o = lookup(groups, a, &g, &value);
        if (!o)
            return sc_error(ctx, SC_EINVAL, "%s: unknown option '%.*s' (see "
                            "shearcast %s --help)", cmd,
                            (int)strcspn(a, "="), a, cmd);
        snprintf(label, sizeof label, "--%s", o->p.name);
        if (!value && !o->metavar) {
            value = "true";   /* a flag */
        } else if (!value && (o->flags & SC_OPTION_OPTIONAL)) {
            value = i + 1 < argc && is_item(o, argv[i + 1]) ? argv[++i]
                                                             : o->implicit;
        } else if (!value) {
            if (i + 1 >= argc || !can_be_value(groups, argv[i + 1]))
                return sc_error(ctx, SC_EINVAL, "%s: %s needs a value (%s)",
                                cmd, label, o->metavar);
            value = argv[++i];
        }
        if (!*value && o->p.type == SC_PARAM_STRING && !o->parse)   /* "--raw=" */
            return sc_error(ctx, SC_EINVAL, "%s: %s needs a value (%s)", cmd, label,
                            o->metavar);
        if (sc_option_set(ctx, o, label, value, g->target))
            return ctx ? ctx->code : SC_EINVAL;
    }
    return SC_OK;
}

/* ---- the help text ---------------------------------------------------- */

/* The help text grows in one buffer through sc_reserve (so that an
 * allocation failure is an error like any other: NULL). */
typedef struct help_buf {
    char *s;
    size_t len, cap;
    int failed;
} help_buf;

static void help_add(help_buf *b, const char *fmt, ...)
{
    va_list ap;
    int n;
    if (b->failed)
        return;
    va_start(ap, fmt);
    n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (n < 0 || sc_reserve(&b->s, &b->cap, b->len + (size_t)n + 1, 1024)) {
        b->failed = 1;
        return;
    }
    va_start(ap, fmt);
    vsnprintf(b->s + b->len, (size_t)n + 1, fmt, ap);
    va_end(ap);
    b->len += (size_t)n;
}

static void help_entry(help_buf *b, const sc_option *o)
{
    char head[96];
    int n;
    const char *h = o->p.help ? o->p.help : "";
    if (o->short_name)
        n = snprintf(head, sizeof head, "-%c, --%s", o->short_name, o->p.name);
    else
        n = snprintf(head, sizeof head, "--%s", o->p.name);
    if (o->metavar && n > 0 && (size_t)n < sizeof head)
        n += snprintf(head + n, sizeof head - (size_t)n, " %s", o->metavar);
    /* a head too long for its column keeps two spaces before the help */
    help_add(b, "  %-*s %s", HELP_COLUMN - 3, head, n > HELP_COLUMN - 3 ? " " : "");
    for (const char *s = h; *s; s++) {
        help_add(b, "%c", *s);
        if (*s == '\n' && s[1])
            help_add(b, "%*s", HELP_COLUMN, "");
    }
    if (!*h || h[strlen(h) - 1] != '\n')
        help_add(b, "\n");
}

char *sc_option_help(const sc_option_group *groups)
{
    help_buf b = {0};
    help_add(&b, "%s", "");   /* an empty help is "" */
    for (const sc_option_group *g = groups; g->table; g++) {
        if (g->title)
            help_add(&b, "%s%s\n", g == groups ? "" : "\n", g->title);
        for (const sc_option *o = g->table; o->p.name; o++)
            if (!(o->p.flags & SC_PARAM_ADVANCED))
                help_entry(&b, o);
    }
    if (b.failed) {
        free(b.s);
        return NULL;
    }
    return b.s;
}

/* ---- value parsers ---------------------------------------------------- */

int sc_option_wxh(sc_context *ctx, const sc_option *o, const char *label,
                  const char *text, void *field)
{
    int *wh = field, ok = 0;
    char *end;
    long a, b = 0;
    errno = 0;
    a = strtol(text, &end, 10);
    if (end != text && (*end == 'x' || *end == 'X')) {
        const char *t = end + 1;
        b = strtol(t, &end, 10);
        ok = end != t && *end == '\0';
    }
    if (!ok || errno == ERANGE || a < o->p.min || b < o->p.min ||
        a > o->p.max || b > o->p.max)
        return sc_error(ctx, SC_EINVAL, "%s '%s': expected WxH, each %.0f..%.0f",
                        label, text, o->p.min, o->p.max);
    wh[0] = (int)a;
    wh[1] = (int)b;
    return SC_OK;
}

int sc_option_pair(sc_context *ctx, const sc_option *o, const char *label,
                   const char *text, void *field)
{
    double v[2];
    if (sc_parse_numbers(text, v, 2) != 2)
        return sc_error(ctx, SC_EINVAL, "%s '%s': expected %s (numbers)", label,
                        text, o->metavar ? o->metavar : "A,B");
    memcpy(field, v, sizeof v);
    return SC_OK;
}

int sc_option_positive(sc_context *ctx, const sc_option *o, const char *label,
                       const char *text, void *field)
{
    char *end;
    double v = strtod(text, &end);
    if (end == text || *end || !isfinite(v) || v <= 0)
        return sc_error(ctx, SC_EINVAL, "%s '%s': expected a number > 0", label,
                        text);
    *(double *)field = v;
    return SC_OK;
}

static int bytes_at_least(sc_context *ctx, const sc_option *o, const char *label,
                          const char *text, size_t *out)
{
    if (sc_parse_bytes(ctx, text, out)) {
        sc_error_prefix(ctx, label);
        return ctx ? ctx->code : SC_EINVAL;
    }
    if ((double)*out < o->p.min)
        return sc_error(ctx, SC_EINVAL, "%s '%s': expected a size >= %.0f",
                        label, text, o->p.min);
    return SC_OK;
}

int sc_option_bytes(sc_context *ctx, const sc_option *o, const char *label,
                    const char *text, void *field)
{
    size_t n;
    int rc = bytes_at_least(ctx, o, label, text, &n);
    if (rc == SC_OK)
        *(size_t *)field = n;
    return rc;
}

int sc_option_offset(sc_context *ctx, const sc_option *o, const char *label,
                     const char *text, void *field)
{
    size_t n;
    int rc = bytes_at_least(ctx, o, label, text, &n);
    if (rc == SC_OK && (uint64_t)n > INT64_MAX)
        return sc_error(ctx, SC_EINVAL, "%s '%s' is too large", label, text);
    if (rc == SC_OK)
        *(int64_t *)field = (int64_t)n;
    return rc;
}

int sc_option_view(sc_context *ctx, const sc_option *o, const char *label,
                   const char *text, void *field)
{
    return sc_view_parse(ctx, text, field);
}

int sc_option_engine(sc_context *ctx, const sc_option *o, const char *label,
                     const char *text, void *field)
{
    if (sc_engine_parse(ctx, text, field)) {
        sc_error_prefix(ctx, label);
        return ctx ? ctx->code : SC_EINVAL;
    }
    return SC_OK;
}

int sc_option_append(sc_context *ctx, const sc_option *o, const char *label,
                     const char *text, void *field)
{
    sc_option_list *l = field;
    const char **v = sc_realloc(l->v, ((size_t)l->n + 1) * sizeof *v);
    if (!v)
        return sc_error(ctx, SC_ENOMEM, "%s: out of memory", label);
    v[l->n++] = text;
    l->v = v;
    return SC_OK;
}

void sc_option_list_free(sc_option_list *l)
{
    free(l->v);
    l->v = NULL;
    l->n = 0;
}

int sc_parse_bytes(sc_context *ctx, const char *text, size_t *out)
{
    const char *p = text;
    unsigned long long v;
    unsigned shift = 0;
    char *end;

    if (!text || !isdigit((unsigned char)*p))
        return sc_error(ctx, SC_EINVAL,
                        "size '%s': expected a number of bytes, optionally "
                        "with K, M, G or T (e.g. 512M)", text ? text : "");
    errno = 0;
    v = strtoull(p, &end, 10);
    if (errno == ERANGE)
        return sc_error(ctx, SC_EINVAL, "size '%s' is too large", text);
    switch (toupper((unsigned char)*end)) {
    case 'K': shift = 10; end++; break;
    case 'M': shift = 20; end++; break;
    case 'G': shift = 30; end++; break;
    case 'T': shift = 40; end++; break;
    default: break;
    }
    /* accept "512M", "512MB", "512MiB" and "100B" alike */
    if (shift && (end[0] == 'i' || end[0] == 'I') &&
        (end[1] == 'B' || end[1] == 'b'))
        end += 2;
    else if (*end == 'B' || *end == 'b')
        end++;
    if (*end != '\0')
        return sc_error(ctx, SC_EINVAL,
                        "size '%s': expected a number of bytes, optionally "
                        "with K, M, G or T (e.g. 512M)", text);
    if (shift && v > (SIZE_MAX >> shift))
        return sc_error(ctx, SC_EINVAL, "size '%s' is too large", text);
    if (v > SIZE_MAX)
        return sc_error(ctx, SC_EINVAL, "size '%s' is too large", text);
    *out = (size_t)(v << shift);
    return SC_OK;
}
