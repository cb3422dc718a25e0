/* The library's allocations, with a test hook that fails the N-th one. */
#define _DEFAULT_SOURCE
#include "core/alloc.h"

#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static atomic_long count;     /* allocations since sc_alloc_fail_at */
static atomic_long fail_at;   /* the one that fails; 0: none */

static int fails(void)
{
    long n = atomic_fetch_add(&count, 1) + 1;
    long f = atomic_load(&fail_at);
    return f && n == f;
}

void *sc_malloc(size_t n)
{
    return fails() ? NULL : malloc(n ? n : 1);
}

void *sc_calloc(size_t count_, size_t size)
{
    return fails() ? NULL : calloc(count_ ? count_ : 1, size ? size : 1);
}

void *sc_realloc(void *p, size_t n)
{
    return fails() ? NULL : realloc(p, n ? n : 1);
}

char *sc_strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = sc_malloc(n);
    if (d)
        memcpy(d, s, n);
    return d;
}

long sc_alloc_fail_at(long n)
{
    long made = atomic_exchange(&count, 0);
    atomic_store(&fail_at, n > 0 ? n : 0);
    return made;
}

int sc_reserve(void *bufp, size_t *cap, size_t need, size_t first)
{
    size_t c = *cap ? *cap : first ? first : 1;
    void *old, *p;
    if (need <= *cap)
        return 0;
    while (c < need) {
        if (c > SIZE_MAX / 2)
            return -1;
        c *= 2;
    }
    memcpy(&old, bufp, sizeof old);   /* any object pointer type */
    if (!(p = sc_realloc(old, c)))
        return -1;
    memcpy(bufp, &p, sizeof p);
    *cap = c;
    return 0;
}
