/* The thread pool behind the threaded engines. */
#include "engine/pool.h"
#include "core/alloc.h"

#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <unistd.h>

struct sc_pool {
    int n;                  /* workers including the caller */
    pthread_t *threads;     /* n - 1 */
    int started;            /* threads actually created */
    pthread_mutex_t mu;
    pthread_cond_t go, done;
    unsigned long generation;
    int pending;            /* workers still running the current job */
    int quit;
    sc_pool_fn fn;
    void *arg;
    /* sense-reversing barrier for jobs */
    atomic_int bar_count;
    atomic_int bar_sense;
};

struct start { sc_pool *pool; int index; };

int sc_cpu_count(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : (int)n;
}

static void *worker_main(void *p)
{
    struct start *st = p;
    sc_pool *pool = st->pool;
    int index = st->index;
    unsigned long seen = 0;
    free(st);
    pthread_mutex_lock(&pool->mu);
    for (;;) {
        while (!pool->quit && pool->generation == seen)
            pthread_cond_wait(&pool->go, &pool->mu);
        if (pool->quit)
            break;
        seen = pool->generation;
        sc_pool_fn fn = pool->fn;
        void *arg = pool->arg;
        pthread_mutex_unlock(&pool->mu);
        fn(arg, index, pool->n);
        pthread_mutex_lock(&pool->mu);
        if (--pool->pending == 0)
            pthread_cond_signal(&pool->done);
    }
    pthread_mutex_unlock(&pool->mu);
    return NULL;
}

int sc_pool_create(sc_context *ctx, int nworkers, sc_pool **out)
{
    sc_pool *pool;
    *out = NULL;
    if (nworkers <= 0)
        nworkers = sc_cpu_count();
    if (nworkers > 1024)
        return sc_error(ctx, SC_EINVAL, "--threads %d: expected 1..1024", nworkers);
    pool = sc_calloc(1, sizeof *pool);
    if (!pool)
        return sc_error(ctx, SC_ENOMEM, "out of memory for a thread pool");
    pool->n = nworkers;
    pthread_mutex_init(&pool->mu, NULL);
    pthread_cond_init(&pool->go, NULL);
    pthread_cond_init(&pool->done, NULL);
    if (nworkers > 1) {
        pool->threads = sc_calloc((size_t)nworkers - 1, sizeof *pool->threads);
        if (!pool->threads) {
            sc_pool_destroy(&pool);
            return sc_error(ctx, SC_ENOMEM, "out of memory for a thread pool");
        }
    }
    for (int i = 1; i < nworkers; i++) {
        struct start *st = sc_malloc(sizeof *st);
        if (!st || (st->pool = pool, st->index = i,
                    pthread_create(&pool->threads[i - 1], NULL, worker_main, st))) {
            free(st);
            sc_pool_destroy(&pool);
            return sc_error(ctx, SC_ENOMEM, "cannot start thread %d of %d", i + 1,
                            nworkers);
        }
        pool->started = i;
    }
    *out = pool;
    return SC_OK;
}

void sc_pool_destroy(sc_pool **pp)
{
    sc_pool *pool;
    if (!pp || !(pool = *pp))
        return;
    pthread_mutex_lock(&pool->mu);
    pool->quit = 1;
    pthread_cond_broadcast(&pool->go);
    pthread_mutex_unlock(&pool->mu);
    for (int i = 0; i < pool->started; i++)
        pthread_join(pool->threads[i], NULL);
    pthread_mutex_destroy(&pool->mu);
    pthread_cond_destroy(&pool->go);
    pthread_cond_destroy(&pool->done);
    free(pool->threads);
    free(pool);
    *pp = NULL;
}

void sc_pool_barrier(sc_pool *pool)
{
    if (pool->n == 1)
        return;
    int sense = atomic_load(&pool->bar_sense);
    if (atomic_fetch_add(&pool->bar_count, 1) == pool->n - 1) {
        atomic_store(&pool->bar_count, 0);
        atomic_store(&pool->bar_sense, !sense);
        return;
    }
    for (int spin = 0; atomic_load(&pool->bar_sense) == sense; spin++)
        if (spin > 200)
            sched_yield();
}

int sc_pool_size(const sc_pool *pool)
{
    return pool->n;
}

void sc_pool_run(sc_pool *pool, sc_pool_fn fn, void *arg)
{
    if (!pool || pool->n == 1) {
        fn(arg, 0, 1);
        return;
    }
    pthread_mutex_lock(&pool->mu);
    pool->fn = fn;
    pool->arg = arg;
    pool->pending = pool->n - 1;
    pool->generation++;
    pthread_cond_broadcast(&pool->go);
    pthread_mutex_unlock(&pool->mu);
    fn(arg, 0, pool->n);
    pthread_mutex_lock(&pool->mu);
    while (pool->pending > 0)
        pthread_cond_wait(&pool->done, &pool->mu);
    pthread_mutex_unlock(&pool->mu);
}
