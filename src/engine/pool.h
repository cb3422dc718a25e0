/* A small persistent thread pool: every frame runs one function on all
 * workers at once (the caller is worker 0), then waits for them. */
#ifndef SC_POOL_H
#define SC_POOL_H

#include <shearcast/error.h>

typedef struct sc_pool sc_pool;
typedef void (*sc_pool_fn)(void *arg, int worker, int nworkers);

/* nworkers >= 1 (including the caller); 0 means the number of cores. */
int sc_pool_create(sc_context *ctx, int nworkers, sc_pool **out);
void sc_pool_destroy(sc_pool **pool);
int sc_pool_size(const sc_pool *pool);
/* Runs fn(arg, w, n) for w = 0..n-1 concurrently; returns when all end.
 * A NULL pool is the caller alone: fn(arg, 0, 1). */
void sc_pool_run(sc_pool *pool, sc_pool_fn fn, void *arg);
/* Inside a job: waits until every worker of the pool has arrived.  Spins
 * briefly, then yields (the machine may be oversubscribed). */
void sc_pool_barrier(sc_pool *pool);
/* Number of online cores (>= 1). */
int sc_cpu_count(void);

#endif
