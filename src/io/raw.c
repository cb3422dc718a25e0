/* Raw voxel files: the layout comes from --raw "NXxNYxNZ:TYPE[:ENDIAN]". */
#include "io/io_internal.h"
#include <shearcast/io.h>

#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#define RAW_FORM "expected NXxNYxNZ:TYPE[:ENDIAN]"

/* Parses the spec into dims, type and byte order (1 = big endian).  The
 * message names the spec; the caller adds the file name. */
static int parse_spec(sc_context *ctx, const char *spec, int64_t dim[3],
                      sc_dtype *type, int *big)
{
    const char *p = spec;
    char tname[32], ename[32];
    const char *colon, *colon2;
    size_t len;

    for (int a = 0; a < 3; a++) {
        char *end;
        long long v;
        if (*p < '0' || *p > '9')
            return sc_error(ctx, SC_EINVAL, "--raw '%s': " RAW_FORM, spec);
        errno = 0;
        v = strtoll(p, &end, 10);
        if (errno == ERANGE || v < 1 || v > SC_MAX_DIM)
            return sc_error(ctx, SC_EINVAL,
                            "--raw '%s': %s=%.*s, expected 1..%d", spec,
                            a == 0 ? "NX" : a == 1 ? "NY" : "NZ",
                            (int)(end - p), p, SC_MAX_DIM);
        dim[a] = v;
        p = end;
        if (a < 2) {
            if (*p != 'x' && *p != 'X')
                return sc_error(ctx, SC_EINVAL, "--raw '%s': " RAW_FORM,
                                spec);
            p++;
        }
    }
    if (*p != ':')
        return sc_error(ctx, SC_EINVAL, "--raw '%s': " RAW_FORM
                        " (the data type is missing)", spec);
    p++;
    colon = strchr(p, ':');
    len = colon ? (size_t)(colon - p) : strlen(p);
    if (len == 0 || len >= sizeof tname)
        return sc_error(ctx, SC_EINVAL, "--raw '%s': " RAW_FORM
                        " (bad data type)", spec);
    memcpy(tname, p, len);
    tname[len] = '\0';
    if (sc_dtype_parse(ctx, tname, type) != SC_OK) {
        char tmp[128];
        snprintf(tmp, sizeof tmp, "--raw '%s'", spec);
        return sc_error_prefix(ctx, tmp);
    }
    *big = 0;
    if (colon) {
        colon2 = strchr(colon + 1, ':');
        len = strlen(colon + 1);
        if (colon2 || len == 0 || len >= sizeof ename)
            return sc_error(ctx, SC_EINVAL, "--raw '%s': " RAW_FORM, spec);
        memcpy(ename, colon + 1, len + 1);
        if (strcasecmp(ename, "le") == 0 || strcasecmp(ename, "little") == 0)
            *big = 0;
        else if (strcasecmp(ename, "be") == 0 ||
                 strcasecmp(ename, "big") == 0)
            *big = 1;
        else
            return sc_error(ctx, SC_EINVAL,
                            "--raw '%s': unknown byte order '%s' (expected "
                            "le, be, little or big)", spec, ename);
    }
    return SC_OK;
}

int sc_load_raw(sc_context *ctx, const char *path,
                const sc_load_options *opts, sc_volume **out)
{
    int64_t dim[3];
    sc_dtype type;
    int big, rc;
    FILE *f = NULL;
    struct stat st;
    size_t max_bytes, esize, nvox;
    int64_t bytes;
    sc_volume *vol = NULL;

    *out = NULL;
    if (!opts || !opts->raw)
        return sc_error(ctx, SC_EINVAL, "%s: raw data needs --raw "
                        "NXxNYxNZ:TYPE[:ENDIAN]", path);
    if ((rc = parse_spec(ctx, opts->raw, dim, &type, &big)) != SC_OK)
        return sc_error_prefix(ctx, path);
    if (opts->raw_offset < 0)
        return sc_error(ctx, SC_EINVAL, "%s: --raw-offset %lld, expected "
                        ">= 0", path, (long long)opts->raw_offset);
    max_bytes = opts->max_bytes ? opts->max_bytes : sc_default_max_bytes();

    f = fopen(path, "rb");
    if (!f)
        return sc_error(ctx, SC_EIO, "%s: cannot open: %s", path,
                        strerror(errno));
    if (fstat(fileno(f), &st) != 0) {
        rc = sc_error(ctx, SC_EIO, "%s: cannot stat: %s", path,
                      strerror(errno));
        goto fail;
    }
    if (S_ISDIR(st.st_mode)) {
        rc = sc_error(ctx, SC_EIO, "%s: cannot read: is a directory", path);
        goto fail;
    }
    esize = sc_dtype_size(type);
    /* dims <= 65535: the product fits in 48 bits, the bytes in 51. */
    nvox = (size_t)(dim[0] * dim[1] * dim[2]);
    bytes = (int64_t)(nvox * esize);
    if (opts->raw_offset > INT64_MAX - bytes ||
        (int64_t)st.st_size < opts->raw_offset + bytes) {
        rc = sc_error(ctx, SC_EFORMAT,
                      "%s: file has %lld bytes, expected %lld (offset %lld "
                      "+ %lldx%lldx%lld %s)", path, (long long)st.st_size,
                      opts->raw_offset > INT64_MAX - bytes
                          ? (long long)INT64_MAX
                          : (long long)(opts->raw_offset + bytes),
                      (long long)opts->raw_offset, (long long)dim[0],
                      (long long)dim[1], (long long)dim[2],
                      sc_dtype_name(type));
        goto fail;
    }
    if ((rc = sc_volume_create(ctx, dim, type, max_bytes, &vol)) != SC_OK) {
        sc_error_prefix(ctx, path);
        goto fail;
    }
    if (fseeko(f, (off_t)opts->raw_offset, SEEK_SET) != 0) {
        rc = sc_error(ctx, SC_EIO, "%s: cannot seek to offset %lld: %s", path,
                      (long long)opts->raw_offset, strerror(errno));
        goto fail;
    }
    if (fread(vol->data, esize, nvox, f) != nvox) {
        rc = ferror(f)
                 ? sc_error(ctx, SC_EIO, "%s: read error: %s", path,
                            strerror(errno))
                 : sc_error(ctx, SC_EFORMAT,
                            "%s: file ended before %lld bytes of voxel data "
                            "(truncated)", path, (long long)bytes);
        goto fail;
    }
    if (big != sc_host_is_big_endian())
        sc_swap_bytes(vol->data, nvox, esize);
fail:
    return sc_io_end(ctx, f, rc, &vol, path, "raw", out);
}
