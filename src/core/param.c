/* Self-describing parameters: defaults, parsing with type and range checks,
 * formatting.  Everything is a generic walk over a handler's table. */
#include <shearcast/param.h>
#include "core/alloc.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define FIELD(priv, p, T) ((T *)((char *)(priv) + (p)->offset))
#define CFIELD(priv, p, T) ((const T *)((const char *)(priv) + (p)->offset))

const sc_param *sc_param_find(const sc_param *table, const char *name)
{
    for (const sc_param *p = table; p && p->name; p++)
        if (strcmp(p->name, name) == 0)
            return p;
    return NULL;
}

int sc_param_count(const sc_param *table)
{
    int n = 0;
    for (const sc_param *p = table; p && p->name; p++)
        n++;
    return n;
}

const char *sc_param_type_name(sc_param_type t)
{
    switch (t) {
    case SC_PARAM_BOOL: return "bool";
    case SC_PARAM_INT: return "int";
    case SC_PARAM_FLOAT: return "float";
    case SC_PARAM_ENUM: return "enum";
    case SC_PARAM_STRING: return "string";
    }
    return "invalid";
}

static int store_string(sc_context *ctx, const sc_param *p, void *priv,
                        const char *s)
{
    char **slot = FIELD(priv, p, char *);
    char *copy = NULL;
    if (s) {
        copy = sc_strdup(s);
        if (!copy)
            return sc_error(ctx, SC_ENOMEM, "out of memory for parameter %s",
                            p->name);
    }
    free(*slot);
    *slot = copy;
    return SC_OK;
}

/* Stores a value of p's type into priv: the default (from NULL) or src's
 * field; strings are copied. */
static int store(sc_context *ctx, const sc_param *p, void *priv, const void *src)
{
    switch (p->type) {
    case SC_PARAM_BOOL:
    case SC_PARAM_INT:
    case SC_PARAM_ENUM:
        *FIELD(priv, p, int) = src ? *CFIELD(src, p, int) : (int)p->def.i;
        break;
    case SC_PARAM_FLOAT:
        *FIELD(priv, p, double) = src ? *CFIELD(src, p, double) : p->def.d;
        break;
    case SC_PARAM_STRING:
        return store_string(ctx, p, priv, src ? *CFIELD(src, p, char *) : p->def.s);
    }
    return SC_OK;
}

int sc_param_defaults(sc_context *ctx, const sc_param *table, void *priv)
{
    for (const sc_param *p = table; p && p->name; p++)
        if (store(ctx, p, priv, NULL))
            return ctx ? ctx->code : SC_ENOMEM;
    return SC_OK;
}

void sc_param_free(const sc_param *table, void *priv)
{
    for (const sc_param *p = table; p && p->name; p++)
        if (p->type == SC_PARAM_STRING) {
            char **slot = FIELD(priv, p, char *);
            free(*slot);
            *slot = NULL;
        }
}

int sc_param_copy(sc_context *ctx, const sc_param *table, void *dst,
                  const void *src)
{
    for (const sc_param *p = table; p && p->name; p++) {
        int rc = store(ctx, p, dst, src);
        if (rc)
            return rc;
    }
    return SC_OK;
}

static int range_error(sc_context *ctx, const char *label, const sc_param *p,
                       const char *text)
{
    if (p->type == SC_PARAM_INT)
        return sc_error(ctx, SC_EINVAL,
                        "%s: %s is out of range [%.0f, %.0f]", label,
                        text, p->min, p->max);
    return sc_error(ctx, SC_EINVAL, "%s: %s is out of range [%g, %g]%s",
                    label, text, p->min, p->max,
                    (p->flags & SC_PARAM_AUTO) ? " or auto" : "");
}

int sc_param_parse_as(sc_context *ctx, const char *label, const sc_param *p,
                      const char *text, void *priv)
{
    char *end;
    if (!text)
        text = "";
    switch (p->type) {
    case SC_PARAM_BOOL: {
        static const char *const yes[] = {"1", "true", "yes", "on"};
        static const char *const no[] = {"0", "false", "no", "off"};
        for (int i = 0; i < 4; i++) {
            if (strcasecmp(text, yes[i]) == 0) {
                *FIELD(priv, p, int) = 1;
                return SC_OK;
            }
            if (strcasecmp(text, no[i]) == 0) {
                *FIELD(priv, p, int) = 0;
                return SC_OK;
            }
        }
        return sc_error(ctx, SC_EINVAL,
                        "%s: '%s' is not a bool (expected true or false)",
                        label, text);
    }
    case SC_PARAM_INT: {
        long long v;
        errno = 0;
        v = strtoll(text, &end, 10);
        if (end == text || *end != '\0' || errno == ERANGE)
            return sc_error(ctx, SC_EINVAL,
                            "%s: '%s' is not an integer (range [%.0f, %.0f])",
                            label, text, p->min, p->max);
        if ((double)v < p->min || (double)v > p->max || v < INT_MIN ||
            v > INT_MAX)
            return range_error(ctx, label, p, text);
        *FIELD(priv, p, int) = (int)v;
        return SC_OK;
    }
    case SC_PARAM_FLOAT: {
        double v;
        if ((p->flags & SC_PARAM_AUTO) && strcasecmp(text, "auto") == 0) {
            *FIELD(priv, p, double) = NAN;
            return SC_OK;
        }
        v = strtod(text, &end);
        if (end == text || *end != '\0' || !isfinite(v))
            return sc_error(ctx, SC_EINVAL,
                            "%s: '%s' is not a finite number (range [%g, %g]%s)",
                            label, text, p->min, p->max,
                            (p->flags & SC_PARAM_AUTO) ? " or auto" : "");
        if (v < p->min || v > p->max)
            return range_error(ctx, label, p, text);
        *FIELD(priv, p, double) = v;
        return SC_OK;
    }
    case SC_PARAM_ENUM: {
        char names[512];
        size_t len = 0;
        for (int i = 0; p->items && p->items[i].name; i++)
            if (strcmp(text, p->items[i].name) == 0) {
                *FIELD(priv, p, int) = i;
                return SC_OK;
            }
        names[0] = '\0';
        for (int i = 0; p->items && p->items[i].name; i++)
            len += (size_t)snprintf(names + len,
                                    len < sizeof names ? sizeof names - len : 0,
                                    "%s%s", i ? ", " : "", p->items[i].name);
        return sc_error(ctx, SC_EINVAL, "%s: unknown value '%s' (valid: %s)",
                        label, text, names);
    }
    case SC_PARAM_STRING:
        if (strlen(text) > SC_PARAM_STRING_MAX)
            return sc_error(ctx, SC_EINVAL, "%s: value longer than %d bytes",
                            label, SC_PARAM_STRING_MAX);
        return store_string(ctx, p, priv, text);
    }
    return sc_error(ctx, SC_EINTERNAL, "%s: invalid parameter type", label);
}

int sc_param_parse(sc_context *ctx, const char *owner, const sc_param *p,
                   const char *text, void *priv)
{
    char label[128];
    snprintf(label, sizeof label, "%s.%s", owner, p->name);
    return sc_param_parse_as(ctx, label, p, text, priv);
}

static int format_value(const sc_param *p, int iv, double dv, const char *sv,
                        char *buf, size_t size)
{
    switch (p->type) {
    case SC_PARAM_BOOL:
        return snprintf(buf, size, "%s", iv ? "true" : "false");
    case SC_PARAM_INT:
        return snprintf(buf, size, "%d", iv);
    case SC_PARAM_FLOAT:
        if (isnan(dv))
            return snprintf(buf, size, "auto");
        {
            /* shortest text that reads back as the same double */
            char tmp[40];
            snprintf(tmp, sizeof tmp, "%.15g", dv);
            if (strtod(tmp, NULL) != dv)
                snprintf(tmp, sizeof tmp, "%.17g", dv);
            return snprintf(buf, size, "%s", tmp);
        }
    case SC_PARAM_ENUM: {
        int n = 0;
        while (p->items && p->items[n].name)
            n++;
        return snprintf(buf, size, "%s",
                        iv >= 0 && iv < n ? p->items[iv].name : "");
    }
    case SC_PARAM_STRING:
        return snprintf(buf, size, "%s", sv ? sv : "");
    }
    return snprintf(buf, size, "?");
}

int sc_param_format(const sc_param *p, const void *priv, char *buf,
                    size_t size)
{
    int iv = 0;
    double dv = 0;
    const char *sv = NULL;
    switch (p->type) {
    case SC_PARAM_BOOL:
    case SC_PARAM_INT:
    case SC_PARAM_ENUM: iv = *CFIELD(priv, p, int); break;
    case SC_PARAM_FLOAT: dv = *CFIELD(priv, p, double); break;
    case SC_PARAM_STRING: sv = *CFIELD(priv, p, char *); break;
    }
    return format_value(p, iv, dv, sv, buf, size);
}

int sc_param_format_default(const sc_param *p, char *buf, size_t size)
{
    return format_value(p, (int)p->def.i, p->def.d, p->def.s, buf, size);
}

double sc_param_get_float(const sc_param *table, const void *priv,
                          const char *name, double fallback)
{
    const sc_param *p = sc_param_find(table, name);
    if (!p)
        return fallback;
    switch (p->type) {
    case SC_PARAM_FLOAT: return *CFIELD(priv, p, double);
    case SC_PARAM_BOOL:
    case SC_PARAM_INT:
    case SC_PARAM_ENUM: return *CFIELD(priv, p, int);
    default: return fallback;
    }
}

int sc_parse_numbers(const char *text, double *out, int max)
{
    const char *s = text;
    for (int i = 0; i < max; i++) {
        char *end;
        out[i] = strtod(s, &end);
        if (end == s || !isfinite(out[i]))
            return -1;
        s = end;
        if (!*s)
            return i + 1;
        if (*s++ != ',')
            return -1;
    }
    return -1;   /* more than max */
}
