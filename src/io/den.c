/* VolPack .den density files (the format of VolPack's examples/denfile.c).
 *
 * Header: 29 shorts (map_version; orig_min/max/len, extr_min/max/len,
 * map_min/max/len, 3 each; map_warps) and one 32-bit map_length, 62 bytes
 * in all, in the byte order of the machine that wrote it: map_version is 1,
 * or 0x0100 when the file was written with the other byte order.  Then
 * map_length uint8 densities, x fastest.
 */
#include "io/io_internal.h"

#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#define DEN_HEADER 62
#define DEN_VERSION 1

static unsigned get16(const unsigned char *b, int big)
{
    return big ? (unsigned)b[0] << 8 | b[1] : (unsigned)b[1] << 8 | b[0];
}

static uint32_t get32(const unsigned char *b, int big)
{
    return big ? (uint32_t)b[0] << 24 | (uint32_t)b[1] << 16 |
                     (uint32_t)b[2] << 8 | b[3]
               : (uint32_t)b[3] << 24 | (uint32_t)b[2] << 16 |
                     (uint32_t)b[1] << 8 | b[0];
}

int sc_load_den(sc_context *ctx, const char *path,
                const sc_load_options *opts, sc_volume **out)
{
    unsigned char h[DEN_HEADER];
    FILE *f;
    struct stat st;
    size_t got, max_bytes;
    int big, rc;
    int64_t dim[3], nvox;
    uint32_t map_length;
    sc_volume *vol = NULL;

    *out = NULL;
    max_bytes = opts && opts->max_bytes ? opts->max_bytes
                                        : sc_default_max_bytes();
    if ((rc = sc_io_open(ctx, path, &f)) != SC_OK)
        return rc;
    got = fread(h, 1, sizeof h, f);
    if (got < sizeof h) {
        rc = ferror(f) ? sc_error(ctx, SC_EIO, "%s: read error: %s", path,
                                  strerror(errno))
                       : sc_error(ctx, SC_EFORMAT,
                                  "%s: file has %zu bytes, too short for the "
                                  "%d-byte .den header", path, got,
                                  DEN_HEADER);
        goto fail;
    }
    /* Byte order as in denfile.c: the version reads as 1 natively or as
     * 0x0100 from a file of the other order.  Decoding both explicitly
     * keeps the reader independent of the host's order. */
    if (get16(h, 0) == DEN_VERSION) {
        big = 0;
    } else if (get16(h, 1) == DEN_VERSION) {
        big = 1;
    } else {
        rc = sc_error(ctx, SC_EFORMAT,
                      "%s: map_version=0x%04x, expected 1: not a VolPack "
                      ".den file", path, get16(h, 0));
        goto fail;
    }
    nvox = 1;
    for (int a = 0; a < 3; a++) {
        /* map_len is shorts 25..27; signed in the file, so > 32767 is a
         * negative length. */
        int v = (int16_t)get16(h + 2 * (25 + a), big);
        if (v < 1) {
            rc = sc_error(ctx, SC_EFORMAT,
                          "%s: map_len[%d]=%d, expected 1..32767", path, a,
                          v);
            goto fail;
        }
        dim[a] = v;
        nvox *= v;
    }
    map_length = get32(h + 58, big);
    if ((int64_t)map_length != nvox) {
        rc = sc_error(ctx, SC_EFORMAT,
                      "%s: map_length=%lu, expected %lld (map_len "
                      "%lldx%lldx%lld)", path, (unsigned long)map_length,
                      (long long)nvox, (long long)dim[0], (long long)dim[1],
                      (long long)dim[2]);
        goto fail;
    }
    if (fstat(fileno(f), &st) == 0 && S_ISREG(st.st_mode) &&
        (int64_t)st.st_size < DEN_HEADER + nvox) {
        rc = sc_error(ctx, SC_EFORMAT,
                      "%s: file has %lld bytes, expected %lld (%d-byte "
                      "header + %lldx%lldx%lld voxels): truncated", path,
                      (long long)st.st_size, (long long)(DEN_HEADER + nvox),
                      DEN_HEADER, (long long)dim[0], (long long)dim[1],
                      (long long)dim[2]);
        goto fail;
    }
    if ((rc = sc_volume_create(ctx, dim, SC_U8, max_bytes, &vol)) != SC_OK) {
        sc_error_prefix(ctx, path);
        goto fail;
    }
    got = fread(vol->data, 1, (size_t)nvox, f);
    if (got != (size_t)nvox) {
        rc = ferror(f) ? sc_error(ctx, SC_EIO, "%s: read error: %s", path,
                                  strerror(errno))
                       : sc_error(ctx, SC_EFORMAT,
                                  "%s: file has %zu of %lld voxel bytes: "
                                  "truncated", path, got, (long long)nvox);
        goto fail;
    }
fail:
    return sc_io_end(ctx, f, rc, &vol, path, "den", out);
}
