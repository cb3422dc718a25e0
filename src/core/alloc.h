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

/* Tests: the n-th allocation from now fails (n >= 1; 0: none fails).
 * Returns how many allocations were made since the previous call. */
long sc_alloc_fail_at(long n);

#endif
