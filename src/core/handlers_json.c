/* The handler list as JSON: a generic walk over the registry and the
 * parameter tables (what `shearcast handlers --json` prints and the server
 * sends to clients), with the engine classes and their options. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <jansson.h>
#include <shearcast/handler.h>
#include <shearcast/render.h>

static json_t *param_json(const sc_param *p)
{
    json_t *o = json_object();
    json_object_set_new(o, "name", json_string(p->name));
    json_object_set_new(o, "type", json_string(sc_param_type_name(p->type)));
    json_object_set_new(o, "help", json_string(p->help));
    /* what a person reads; the name is the protocol's key */
    json_object_set_new(o, "label", json_string(p->label ? p->label : p->name));
    switch (p->type) {
    case SC_PARAM_BOOL:
        json_object_set_new(o, "default", json_boolean(p->def.i));
        break;
    case SC_PARAM_INT:
        json_object_set_new(o, "default", json_integer(p->def.i));
        json_object_set_new(o, "min", json_real(p->min));
        json_object_set_new(o, "max", json_real(p->max));
        break;
    case SC_PARAM_FLOAT:
        json_object_set_new(o, "default",
                            isnan(p->def.d) ? json_null() : json_real(p->def.d));
        json_object_set_new(o, "min", json_real(p->min));
        json_object_set_new(o, "max", json_real(p->max));
        break;
    case SC_PARAM_ENUM: {
        json_t *items = json_array();
        for (int i = 0; p->items && p->items[i].name; i++) {
            json_t *it = json_object();
            json_object_set_new(it, "name", json_string(p->items[i].name));
            json_object_set_new(it, "help",
                                json_string(p->items[i].help ? p->items[i].help : ""));
            json_array_append_new(items, it);
        }
        json_object_set_new(o, "default",
                            json_string(p->items ? p->items[p->def.i].name : ""));
        json_object_set_new(o, "choices", items);
        break;
    }
    case SC_PARAM_STRING:
        json_object_set_new(o, "default", json_string(p->def.s ? p->def.s : ""));
        break;
    }
    json_object_set_new(o, "runtime", json_boolean(p->flags & SC_PARAM_RUNTIME));
    json_object_set_new(o, "auto", json_boolean(p->flags & SC_PARAM_AUTO));
    json_object_set_new(o, "advanced", json_boolean(p->flags & SC_PARAM_ADVANCED));
    json_object_set_new(o, "file", json_boolean(p->flags & SC_PARAM_FILE));
    return o;
}

int sc_handlers_json(sc_context *ctx, char **out)
{
    json_t *root = json_object(), *stages = json_array();
    const sc_handler_class *const *reg = sc_handler_classes();
    *out = NULL;
    json_object_set_new(root, "version", json_integer(1));
    for (int s = 0; s < SC_STAGE_COUNT; s++) {
        json_t *st = json_object(), *hs = json_array();
        const char *def = NULL;
        for (const sc_handler_class *const *c = reg; *c; c++) {
            json_t *h, *ps;
            if ((int)(*c)->stage != s)
                continue;
            if (!def)
                def = (*c)->name;
            h = json_object();
            ps = json_array();
            json_object_set_new(h, "name", json_string((*c)->name));
            json_object_set_new(h, "help", json_string((*c)->help));
            for (const sc_param *p = (*c)->params; p && p->name; p++)
                json_array_append_new(ps, param_json(p));
            json_object_set_new(h, "params", ps);
            json_array_append_new(hs, h);
        }
        json_object_set_new(st, "name", json_string(sc_stage_name((sc_stage)s)));
        json_object_set_new(st, "default", json_string(def ? def : ""));
        json_object_set_new(st, "handlers", hs);
        json_array_append_new(stages, st);
    }
    json_object_set_new(root, "stages", stages);
    /* the pipeline's own parameters (crop and clip), a handler of no stage */
    {
        const sc_handler_class *c = sc_pipeline_region_class();
        json_t *h = json_object(), *ps = json_array();
        json_object_set_new(h, "name", json_string(c->name));
        json_object_set_new(h, "help", json_string(c->help));
        for (const sc_param *p = c->params; p && p->name; p++)
            json_array_append_new(ps, param_json(p));
        json_object_set_new(h, "params", ps);
        json_object_set_new(root, "region", h);
    }
    /* the engines: what --engine accepts, what runs where, their options */
    json_t *engines = json_array();
    for (int e = 0; e < SC_ENGINE_COUNT; e++) {
        const sc_engine_class *c = sc_engine_class_get((sc_engine)e);
        json_t *en = json_object(), *ps = json_array();
        json_object_set_new(en, "name", json_string(c->name));
        json_object_set_new(en, "help", json_string(c->help));
        json_object_set_new(en, "distributed", json_boolean(c->flags & SC_ENGINE_DISTRIBUTED));
        json_object_set_new(en, "threaded", json_boolean(c->flags & SC_ENGINE_THREADED));
        json_object_set_new(en, "shear_warp", json_boolean(c->flags & SC_ENGINE_SHEAR_WARP));
        json_object_set_new(en, "reference", json_boolean(c->flags & SC_ENGINE_REFERENCE));
        for (const sc_param *p = c->params; p && p->name; p++)
            json_array_append_new(ps, param_json(p));
        json_object_set_new(en, "params", ps);
        json_array_append_new(engines, en);
    }
    json_object_set_new(root, "engines", engines);
    *out = json_dumps(root, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(15));
    json_decref(root);
    if (!*out)
        return sc_error(ctx, SC_ENOMEM, "out of memory for the handler list");
    return SC_OK;
}
