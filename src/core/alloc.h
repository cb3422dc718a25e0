/* Every allocation of the library goes through these, so that a test can
 * make the N-th one fail (sc_alloc_fail_at) and walk N over a load, a
 * render or a session: each failure must be an error, leak nothing and
 * leave the context usable.  Memory from them is released with free(). */
#ifndef SC_ALLOC_H
#define SC_ALLOC_H

#include <stddef.h>

void *sc_malloc(size_t n);
void *sc_calloc(size_t count, size_t size);
void *sc_realloc(void *p, size_t n);
char *sc_strdup(const char *s);

/* Grows the buffer *bufp (the address of any object pointer) of *cap bytes to hold at least need bytes: the
 * capacity doubles from first (or from *cap) until it does, in one
 * sc_realloc.  Returns 0, or -1 (buffer and capacity unchanged) when out
 * of memory or when the size would overflow. */
int sc_reserve(void *bufp, size_t *cap, size_t need, size_t first);

/* Tests: the n-th allocation from now fails (n >= 1; 0: none fails).
 * Returns how many allocations were made since the previous call. */
long sc_alloc_fail_at(long n);

#endif
