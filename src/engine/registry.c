/* src/engine/ owns the engines: the shear-warp engines (serial, threads,
 * grid, mpi-columns, mpi-bricks) and what they share.  This file is their
 * registry: one line per engine, in sc_engine order (the reference ray
 * caster's class lives in src/reference/raycast.c). */
#include <stdio.h>
#include <string.h>
#include <shearcast/io.h>
#include "core/internal.h"
#include "engine/engine.h"

static const sc_engine_class *const engines[SC_ENGINE_COUNT] = {
    [SC_ENGINE_SERIAL] = &sc_engine_serial_class,
    [SC_ENGINE_RAYCAST] = &sc_engine_raycast_class,
    [SC_ENGINE_THREADS] = &sc_engine_threads_class,
    [SC_ENGINE_GRID] = &sc_engine_grid_class,
    [SC_ENGINE_MPI_COLUMNS] = &sc_engine_mpi_columns_class,
    [SC_ENGINE_MPI_BRICKS] = &sc_engine_mpi_bricks_class,
};

const sc_engine_class *sc_engine_class_get(sc_engine e)
{
    return (unsigned)e < SC_ENGINE_COUNT ? engines[e] : NULL;
}

const char *sc_engine_name(sc_engine e)
{
    const sc_engine_class *c = sc_engine_class_get(e);
    return c ? c->name : "invalid";
}

const char *sc_engine_help(sc_engine e)
{
    const sc_engine_class *c = sc_engine_class_get(e);
    return c ? c->help : "";
}

void sc_engine_list(unsigned with, unsigned without, char *buf, size_t size)
{
    int n = 0, k = 0;
    for (int e = 0; e < SC_ENGINE_COUNT; e++)
        n += (engines[e]->flags & with) == with && !(engines[e]->flags & without);
    if (size)
        buf[0] = '\0';
    for (int e = 0; e < SC_ENGINE_COUNT && size; e++) {
        if ((engines[e]->flags & with) != with || (engines[e]->flags & without))
            continue;
        size_t len = strlen(buf);
        snprintf(buf + len, size - len, "%s%s", k == 0 ? "" : k == n - 1 ? " or " : ", ",
                 engines[e]->name);
        k++;
    }
}

int sc_engine_parse(sc_context *ctx, const char *name, sc_engine *out)
{
    char valid[160];
    for (int e = 0; e < SC_ENGINE_COUNT; e++)
        if (strcmp(name, engines[e]->name) == 0) {
            *out = (sc_engine)e;
            return SC_OK;
        }
    sc_engine_list(0, 0, valid, sizeof valid);
    return sc_error(ctx, SC_EINVAL, "unknown engine '%s' (valid: %s)", name, valid);
}

int sc_engine_volume_load(sc_context *ctx, sc_engine e, const char *path,
                          const sc_load_options *opts, sc_volume **out)
{
    const sc_engine_class *c = sc_engine_class_get(e);
    if (!c)
        return sc_error(ctx, SC_EINVAL, "invalid engine %d", (int)e);
    return c->load ? c->load(ctx, path, opts, out) : sc_volume_load(ctx, path, opts, out);
}
