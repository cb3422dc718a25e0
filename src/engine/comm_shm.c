/* The grid's hand-over on shared memory: double-buffered mailboxes and one
 * barrier per exchange.  Exchange k writes mailbox set k mod 2, waits for
 * everyone, and reads; a worker can only write set k mod 2 again at
 * exchange k+2, after everyone passed exchange k+1's barrier, i.e. after
 * they all finished reading exchange k. */
#include <sched.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include "engine/comm.h"
#include "core/alloc.h"

typedef struct shm_comm {
    sc_comm base;
    int n, max_pixels;
    float *box;                 /* [2][n][SC_DIRS][max_pixels * 4] */
    int *count;                 /* [2][n][SC_DIRS] */
    int *parity;                /* [n]: each worker's next set */
    atomic_int bar_count, bar_sense;
} shm_comm;

static void barrier(shm_comm *c)
{
    int sense = atomic_load(&c->bar_sense);
    if (atomic_fetch_add(&c->bar_count, 1) == c->n - 1) {
        atomic_store(&c->bar_count, 0);
        atomic_store(&c->bar_sense, !sense);
        return;
    }
    for (int spin = 0; atomic_load(&c->bar_sense) == sense; spin++)
        if (spin > 200)
            sched_yield();
}

static float *slot(shm_comm *c, int set, int w, int d)
{
    return c->box + (((size_t)set * c->n + w) * SC_DIRS + d) * (size_t)c->max_pixels * 4;
}

static int shm_exchange(sc_comm *base, int w, const sc_strip send[SC_DIRS],
                        sc_strip recv[SC_DIRS])
{
    shm_comm *c = (shm_comm *)base;
    int set = c->parity[w], rc = SC_OK;
    for (int d = 0; d < SC_DIRS; d++) {
        int cnt = send[d].count;
        if (cnt > c->max_pixels) {
            /* a strip too long is an error, but the others wait at the
             * barrier: send nothing (they see too few pixels and fail
             * too) and still go through it */
            rc = SC_EINTERNAL;
            cnt = 0;
        }
        if (cnt)
            memcpy(slot(c, set, w, d), send[d].px, sizeof(float) * 4 * (size_t)cnt);
        c->count[((size_t)set * c->n + w) * SC_DIRS + d] = cnt;
    }
    barrier(c);
    for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
            int d = sc_dir(dx, dy);
            if (d == 4) {
                recv[d].count = 0;
                continue;
            }
            /* the neighbour in direction d sent towards us: direction −d */
            int nb = sc_comm_neighbour(base, w, dx, dy), od = sc_dir(-dx, -dy);
            recv[d].count = c->count[((size_t)set * c->n + nb) * SC_DIRS + od];
            recv[d].px = slot(c, set, nb, od);
        }
    c->parity[w] = !set;
    return rc;
}

static void shm_destroy(sc_comm *base)
{
    shm_comm *c = (shm_comm *)base;
    if (!c)
        return;
    free(c->box);
    free(c->count);
    free(c->parity);
    free(c);
}

static const sc_comm_ops shm_ops = {shm_exchange, shm_destroy};

int sc_comm_shm_create(sc_context *ctx, int px, int py, int max_pixels,
                       sc_comm **out)
{
    shm_comm *c = sc_calloc(1, sizeof *c);
    int n = px * py;
    *out = NULL;
    if (!c)
        return sc_error(ctx, SC_ENOMEM, "out of memory for the worker grid");
    c->base.ops = &shm_ops;
    c->base.px = px;
    c->base.py = py;
    c->n = n;
    c->max_pixels = max_pixels > 0 ? max_pixels : 1;
    c->box = sc_malloc(sizeof(float) * 2 * (size_t)n * SC_DIRS * (size_t)c->max_pixels * 4);
    c->count = sc_calloc(2 * (size_t)n * SC_DIRS, sizeof(int));
    c->parity = sc_calloc((size_t)n, sizeof(int));
    if (!c->box || !c->count || !c->parity) {
        shm_destroy(&c->base);
        return sc_error(ctx, SC_ENOMEM, "out of memory for the grid's mailboxes");
    }
    atomic_init(&c->bar_count, 0);
    atomic_init(&c->bar_sense, 0);
    *out = &c->base;
    return SC_OK;
}
