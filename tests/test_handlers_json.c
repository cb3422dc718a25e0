/* The handlers' JSON (sc_handlers_json: what `shearcast handlers --json`
 * prints and the server sends) against the registry's tables it is a walk
 * over: every stage, handler and parameter, with its type, help, runtime
 * flag, default, range and choices.  Written from the headers alone, like
 * test_params.c, and lenient about the JSON's layout: a handler is found
 * wherever it sits tied to its stage. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "shearcast/handler.h"
#include "shearcast/param.h"
#include "shearcast/render.h"
#include "testutil.h"

#define CHECK(...) TU_COUNT(__VA_ARGS__)

static const char *jstr(json_t *o, const char *key)
{
    json_t *v = json_object_get(o, key);
    return json_is_string(v) ? json_string_value(v) : NULL;
}

/* Finds the object describing handler c: an object whose "name" is the
 * handler's and which is tied to its stage, either by a "stage" member or
 * by sitting below a key or an object named after the stage. */
static json_t *find_handler(json_t *j, const sc_handler_class *c,
                            int in_stage)
{
    const char *sn = sc_stage_name(c->stage);
    if (json_is_object(j)) {
        const char *name = jstr(j, "name");
        const char *st = jstr(j, "stage");
        if (name && strcmp(name, c->name) == 0 &&
            ((st && strcmp(st, sn) == 0) || (!st && in_stage)))
            return j;
        int here = in_stage;
        if (name && strcmp(name, sn) == 0)
            here = 1;
        /* an object for another stage */
        for (int s = 0; s < SC_STAGE_COUNT; s++)
            if (name && s != (int)c->stage &&
                strcmp(name, sc_stage_name((sc_stage)s)) == 0)
                here = 0;
        const char *key;
        json_t *v;
        json_object_foreach(j, key, v) {
            int sub = here;
            if (strcmp(key, sn) == 0)
                sub = 1;
            json_t *r = find_handler(v, c, sub);
            if (r)
                return r;
        }
    } else if (json_is_array(j)) {
        size_t i;
        json_t *v;
        json_array_foreach(j, i, v) {
            json_t *r = find_handler(v, c, in_stage);
            if (r)
                return r;
        }
    }
    return NULL;
}

/* Finds the object describing parameter name inside a handler object: an
 * object with "name" == name and a "type", or a member keyed name whose
 * value has a "type". */
static json_t *find_param(json_t *j, const char *name, json_t *self)
{
    if (json_is_object(j)) {
        const char *n = jstr(j, "name");
        if (j != self && n && strcmp(n, name) == 0 &&
            json_object_get(j, "type"))
            return j;
        const char *key;
        json_t *v;
        json_object_foreach(j, key, v) {
            if (strcmp(key, name) == 0 && json_is_object(v) &&
                json_object_get(v, "type"))
                return v;
            json_t *r = find_param(v, name, self);
            if (r)
                return r;
        }
    } else if (json_is_array(j)) {
        size_t i;
        json_t *v;
        json_array_foreach(j, i, v) {
            json_t *r = find_param(v, name, self);
            if (r)
                return r;
        }
    }
    return NULL;
}

static int json_has_string(json_t *j, const char *s)
{
    if (json_is_string(j))
        return strcmp(json_string_value(j), s) == 0;
    if (json_is_object(j)) {
        const char *key;
        json_t *v;
        json_object_foreach(j, key, v) {
            if (strcmp(key, s) == 0 || json_has_string(v, s))
                return 1;
        }
    } else if (json_is_array(j)) {
        size_t i;
        json_t *v;
        json_array_foreach(j, i, v) if (json_has_string(v, s)) return 1;
    }
    return 0;
}

static void check_json_bound(const char *what, json_t *v, double b)
{
    if (isfinite(b)) {
        CHECK(json_is_number(v) && fabs(json_number_value(v) - b) <=
                                       1e-12 * (1 + fabs(b)),
              "json %s: %g expected, got %s", what, b,
              v ? (json_is_number(v) ? "another number" : "a non-number")
                : "nothing");
    } else {
        /* JSON has no infinity: accept null, a string, or absence */
        CHECK(!v || json_is_null(v) || json_is_string(v),
              "json %s: infinite bound given as a number", what);
    }
}

static void test_json(void)
{
    sc_context ctx = {0};
    char *text = NULL;
    int rc = sc_handlers_json(&ctx, &text);
    CHECK(rc == SC_OK && text, "sc_handlers_json rc %d (%s)", rc, ctx.msg);
    if (rc != SC_OK || !text)
        return;
    json_error_t err;
    json_t *root = json_loads(text, 0, &err);
    CHECK(root != NULL, "sc_handlers_json: invalid JSON at line %d col %d: %s",
          err.line, err.column, err.text);
    if (!root) {
        fprintf(stderr, "%.2000s\n", text);
        free(text);
        return;
    }
    printf("handlers json: %zu bytes\n", strlen(text));

    for (int s = 0; s < SC_STAGE_COUNT; s++)
        CHECK(json_has_string(root, sc_stage_name((sc_stage)s)),
              "json: stage '%s' not listed", sc_stage_name((sc_stage)s));

    for (const sc_handler_class *const *k = sc_handler_classes(); *k; k++) {
        const sc_handler_class *c = *k;
        json_t *h = find_handler(root, c, 0);
        CHECK(h != NULL, "json: handler %s.%s not found (tied to its stage)",
              sc_stage_name(c->stage), c->name);
        if (!h)
            continue;
        const char *help = jstr(h, "help");
        CHECK(help && *help, "json %s: no help", c->name);
        for (const sc_param *p = c->params; p && p->name; p++) {
            char what[160];
            snprintf(what, sizeof what, "%s.%s.%s", sc_stage_name(c->stage),
                     c->name, p->name);
            json_t *o = find_param(h, p->name, h);
            CHECK(o != NULL, "json %s: parameter not found", what);
            if (!o)
                continue;
            const char *t = jstr(o, "type");
            CHECK(t && strcmp(t, sc_param_type_name(p->type)) == 0,
                  "json %s: type '%s', expected '%s'", what, t ? t : "(none)",
                  sc_param_type_name(p->type));
            const char *ph = jstr(o, "help");
            CHECK(ph && *ph, "json %s: no help", what);
            /* the Options panel shows the label, the name in a tooltip */
            const char *pl = jstr(o, "label");
            CHECK(p->label && *p->label, "%s: the table gives no label", what);
            CHECK(pl && p->label && strcmp(pl, p->label) == 0,
                  "json %s: label '%s', the table's is '%s'", what,
                  pl ? pl : "(none)", p->label ? p->label : "(none)");
            json_t *adv = json_object_get(o, "advanced");
            CHECK(json_is_boolean(adv) &&
                      json_is_true(adv) == !!(p->flags & SC_PARAM_ADVANCED),
                  "json %s: advanced must be the boolean %s", what,
                  (p->flags & SC_PARAM_ADVANCED) ? "true" : "false");
            json_t *rt = json_object_get(o, "runtime");
            CHECK(json_is_boolean(rt) &&
                      json_is_true(rt) == !!(p->flags & SC_PARAM_RUNTIME),
                  "json %s: runtime must be the boolean %s", what,
                  (p->flags & SC_PARAM_RUNTIME) ? "true" : "false");
            json_t *d = json_object_get(o, "default");
            CHECK(d != NULL, "json %s: no default", what);
            if (d) {
                char dt[512];
                sc_param_format_default(p, dt, sizeof dt);
                int ok = 0;
                if (json_is_string(d))
                    ok = strcmp(json_string_value(d), dt) == 0;
                else if (json_is_boolean(d))
                    ok = p->type == SC_PARAM_BOOL &&
                         json_is_true(d) == (p->def.i != 0);
                else if (json_is_number(d))
                    ok = (p->type == SC_PARAM_FLOAT &&
                          fabs(json_number_value(d) - p->def.d) <=
                              1e-12 * (1 + fabs(p->def.d))) ||
                         ((p->type == SC_PARAM_INT || p->type == SC_PARAM_ENUM) &&
                          json_number_value(d) == (double)p->def.i);
                else if (json_is_null(d))
                    ok = (p->type == SC_PARAM_FLOAT && isnan(p->def.d)) ||
                         (p->type == SC_PARAM_STRING && !p->def.s);
                CHECK(ok, "json %s: default does not match '%s'", what, dt);
            }
            if (p->type == SC_PARAM_INT || p->type == SC_PARAM_FLOAT) {
                char w2[200];
                snprintf(w2, sizeof w2, "%s min", what);
                check_json_bound(w2, json_object_get(o, "min"), p->min);
                snprintf(w2, sizeof w2, "%s max", what);
                check_json_bound(w2, json_object_get(o, "max"), p->max);
            }
            if (p->type == SC_PARAM_ENUM) {
                json_t *ch = json_object_get(o, "choices");
                CHECK(json_is_array(ch), "json %s: no \"choices\" array", what);
                if (json_is_array(ch)) {
                    int ne = 0;
                    while (p->items && p->items[ne].name)
                        ne++;
                    CHECK((int)json_array_size(ch) == ne,
                          "json %s: %zu choices, table has %d", what,
                          json_array_size(ch), ne);
                    for (int j = 0; p->items && p->items[j].name; j++)
                        CHECK(json_has_string(ch, p->items[j].name),
                              "json %s: choice '%s' missing", what,
                              p->items[j].name);
                }
            }
        }
    }
    json_decref(root);
    free(text);
}

/* The engines' options have labels too (the JSON carries them as the
 * handlers' do: one param_json for both). */
static void test_engine_labels(void)
{
    for (int e = 0; e < SC_ENGINE_COUNT; e++) {
        const sc_engine_class *c = sc_engine_class_get((sc_engine)e);
        for (const sc_param *p = c->params; p && p->name; p++)
            CHECK(p->label && *p->label, "engine %s.%s: no label", c->name,
                  p->name);
    }
}

int main(void)
{
    tu_fail_print = 400;
    test_json();
    test_engine_labels();
    printf("test_handlers_json: %d checks, %d failed\n", tu_checks,
           tu_failures);
    return tu_failures ? 1 : 0;
}
