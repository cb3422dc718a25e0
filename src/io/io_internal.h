/* Helpers the volume readers share. */
#ifndef SC_IO_INTERNAL_H
#define SC_IO_INTERNAL_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

static inline int sc_host_is_big_endian(void)
{
    const uint16_t one = 1;
    unsigned char b;
    memcpy(&b, &one, 1);
    return b == 0;
}

/* Reverses the bytes of each of n elements of esize bytes. */
static inline void sc_swap_bytes(void *data, size_t n, size_t esize)
{
    unsigned char *p = data;
    if (esize < 2)
        return;
    for (size_t i = 0; i < n; i++, p += esize)
        for (size_t a = 0, b = esize - 1; a < b; a++, b--) {
            unsigned char t = p[a];
            p[a] = p[b];
            p[b] = t;
        }
}

#endif
