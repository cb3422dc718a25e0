/* The engine class table (include/shearcast/render.h, src/engine/registry.c)
 * is what the CLI, the server's hello, `shearcast handlers` and the docs
 * walk: every entry is well formed, names parse back, the option tables
 * point inside sc_render_options with in-range defaults, the handler JSON
 * lists every engine, sc_render refuses what is not an engine, and every
 * engine that runs in one process renders through the table (the
 * shear-warp ones the serial engine's bits for mip, as before the table);
 * the MPI engines, shear-warp too, refuse outside mpirun from their
 * geometry hook, before sc_render factors anything. */
#include <stddef.h>
#include <string.h>
#include <jansson.h>
#include <shearcast/mpi.h>
#include "testutil.h"

static void check_class(sc_engine e)
{
    const sc_engine_class *c = sc_engine_class_get(e);
    sc_context ctx = {0};
    sc_engine back = SC_ENGINE_COUNT;

    TU_CHECK(c != NULL, "engine %d has no class", (int)e);
    if (!c)
        return;
    TU_CHECK(c->id == e, "%s: id %d in slot %d", c->name, (int)c->id, (int)e);
    TU_CHECK(c->name && c->name[0] && c->help && c->help[0] && c->render,
             "engine %d: name, help and render are required", (int)e);
    TU_CHECK(!strcmp(sc_engine_name(e), c->name) && !strcmp(sc_engine_help(e), c->help),
             "%s: sc_engine_name/help disagree with the class", c->name);
    TU_OK(&ctx, sc_engine_parse(&ctx, c->name, &back));
    TU_CHECK(back == e, "%s parses to %d", c->name, (int)back);
    if (c->flags & SC_ENGINE_DISTRIBUTED) {
        TU_CHECK(c->load != NULL, "%s: a distributed engine needs its load", c->name);
        TU_CHECK(!(c->flags & SC_ENGINE_SHEAR_WARP) || c->geometry != NULL,
                 "%s: a distributed shear-warp engine needs its geometry", c->name);
    } else
        TU_CHECK(c->load == NULL && c->geometry == NULL,
                 "%s: load/geometry are for distributed engines", c->name);
    for (const sc_param *p = c->params; p && p->name; p++) {
        size_t size = p->type == SC_PARAM_FLOAT ? sizeof(double) : sizeof(int);
        TU_CHECK(p->offset + size <= sizeof(sc_render_options),
                 "%s.%s: offset %zu outside sc_render_options", c->name, p->name, p->offset);
        TU_CHECK(p->type != SC_PARAM_STRING && p->type != SC_PARAM_ENUM,
                 "%s.%s: engine options are numbers or flags", c->name, p->name);
        if (p->type == SC_PARAM_INT)
            TU_CHECK(p->def.i >= p->min && p->def.i <= p->max, "%s.%s: default %lld "
                     "outside [%g, %g]", c->name, p->name, (long long)p->def.i, p->min, p->max);
        if (p->type == SC_PARAM_FLOAT)
            TU_CHECK(p->def.d >= p->min && p->def.d <= p->max, "%s.%s: default %g "
                     "outside [%g, %g]", c->name, p->name, p->def.d, p->min, p->max);
        TU_CHECK(p->help && p->help[0], "%s.%s: no help", c->name, p->name);
    }
    for (int o = 0; o < (int)e; o++)
        TU_CHECK(strcmp(sc_engine_name((sc_engine)o), c->name) != 0,
                 "engine name %s twice", c->name);
}

static void check_lists(void)
{
    sc_context ctx = {0};
    sc_engine e;
    char buf[160], small[8];

    TU_CHECK(sc_engine_class_get(SC_ENGINE_COUNT) == NULL, "past the table");
    TU_CHECK(sc_engine_class_get((sc_engine)-1) == NULL, "negative engine");
    TU_CHECK(sc_engine_parse(&ctx, "gpu", &e) == SC_EINVAL &&
                 !strcmp(ctx.msg, "unknown engine 'gpu' (valid: serial, raycast, threads, "
                                  "grid, mpi-columns or mpi-bricks)"),
             "unknown engine: %s", ctx.msg);
    sc_engine_list(SC_ENGINE_DISTRIBUTED, 0, buf, sizeof buf);
    TU_CHECK(!strcmp(buf, "mpi-columns or mpi-bricks"), "distributed: '%s'", buf);
    sc_engine_list(0, SC_ENGINE_DISTRIBUTED, buf, sizeof buf);
    TU_CHECK(!strcmp(buf, "serial, raycast, threads or grid"), "local: '%s'", buf);
    sc_engine_list(SC_ENGINE_THREADED, SC_ENGINE_DISTRIBUTED, buf, sizeof buf);
    TU_CHECK(!strcmp(buf, "threads or grid"), "threaded: '%s'", buf);
    sc_engine_list(0, 0, small, sizeof small);
    TU_CHECK(strlen(small) == sizeof small - 1, "truncated list: '%s'", small);
}

static void check_json(void)
{
    sc_context ctx = {0};
    char *text = NULL;
    json_t *root, *engines;

    TU_OK(&ctx, sc_handlers_json(&ctx, &text));
    root = text ? json_loads(text, 0, NULL) : NULL;
    engines = json_object_get(root, "engines");
    TU_CHECK(json_is_array(engines) && json_array_size(engines) == SC_ENGINE_COUNT,
             "handler JSON: 'engines' lists %zu engines", json_array_size(engines));
    for (int e = 0; e < SC_ENGINE_COUNT && json_is_array(engines); e++) {
        const sc_engine_class *c = sc_engine_class_get((sc_engine)e);
        json_t *en = json_array_get(engines, (size_t)e);
        json_t *ps = json_object_get(en, "params");
        TU_CHECK(!strcmp(json_string_value(json_object_get(en, "name")), c->name),
                 "engines[%d] is not %s", e, c->name);
        TU_CHECK(json_is_true(json_object_get(en, "distributed")) ==
                     !!(c->flags & SC_ENGINE_DISTRIBUTED), "%s: distributed", c->name);
        TU_CHECK((int)json_array_size(ps) == (c->params ? sc_param_count(c->params) : 0),
                 "%s: %zu params in JSON", c->name, json_array_size(ps));
    }
    json_decref(root);
    free(text);
}

/* Every local engine renders through the table; the shear-warp ones give
 * the serial engine's bits for mip (the factorization is sc_render's). */
static void check_renders(void)
{
    sc_context ctx = {0};
    sc_volume *vol = NULL;
    sc_pipeline *p = NULL;
    sc_image *ref = NULL;

    TU_OK(&ctx, sc_phantom_create(&ctx, "marschner-lobb", 24, 0, &vol));
    TU_OK(&ctx, sc_pipeline_create(&ctx, &p));
    if (!vol || !p)
        goto done;
    for (int e = 0; e < SC_ENGINE_COUNT; e++) {
        const sc_engine_class *c = sc_engine_class_get((sc_engine)e);
        sc_render_options ro = {0};
        sc_frame_stats st;
        sc_image *img = NULL;
        if (c->flags & SC_ENGINE_DISTRIBUTED) {
            /* tests/cli_mpi*.sh run them under mpirun; here MPI is not
             * initialised (or not built), which the geometry hook says */
            const char *want = sc_mpi_built() ? "MPI is not initialised" : "not built";
            ro.engine = (sc_engine)e;
            ro.width = ro.height = 8;
            TU_CHECK(sc_render(&ctx, vol, p, &ro, &img, NULL) == SC_EINVAL &&
                         strstr(ctx.msg, c->name) && strstr(ctx.msg, want),
                     "%s outside mpirun: %s", c->name, ctx.msg);
            sc_image_destroy(&img);
            continue;
        }
        ro.engine = (sc_engine)e;
        ro.width = 40;
        ro.height = 36;
        ro.view = (sc_view){30, 20, 10};
        ro.threads = 2;
        TU_OK(&ctx, sc_render(&ctx, vol, p, &ro, &img, &st));
        TU_CHECK(img && st.frame_ms > 0 && st.samples > 0, "%s: no frame", c->name);
        if (img && e == SC_ENGINE_SERIAL)
            ref = img, img = NULL;
        else if (img && ref && (c->flags & SC_ENGINE_SHEAR_WARP))
            TU_CHECK(!memcmp(img->px, ref->px, sizeof(float) * 3 * 40 * 36),
                     "%s: not the serial engine's image", c->name);
        sc_image_destroy(&img);
        /* a view that cannot be factored fails the same way in every
         * shear-warp engine: the factorization is sc_render's */
        ro.view.az = 1.0 / 0.0;
        if (c->flags & SC_ENGINE_SHEAR_WARP)
            TU_CHECK(sc_render(&ctx, vol, p, &ro, &img, NULL) == SC_EINVAL &&
                         !strcmp(ctx.msg, "view inf,20,10: angles must be finite numbers"),
                     "%s: bad view: %s", c->name, ctx.msg);
        sc_image_destroy(&img);
    }
    {
        sc_render_options ro = {0};
        sc_image *img = NULL;
        ro.engine = SC_ENGINE_COUNT;
        ro.width = ro.height = 8;
        TU_CHECK(sc_render(&ctx, vol, p, &ro, &img, NULL) == SC_EINVAL &&
                     strstr(ctx.msg, "invalid engine"), "no such engine: %s", ctx.msg);
        sc_image_destroy(&img);
    }
done:
    sc_image_destroy(&ref);
    sc_pipeline_destroy(&p);
    sc_volume_destroy(&vol);
}

int main(void)
{
    for (int e = 0; e < SC_ENGINE_COUNT; e++)
        check_class((sc_engine)e);
    check_lists();
    check_json();
    check_renders();
    return tu_exit_status();
}
