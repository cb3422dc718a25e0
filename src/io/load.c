/* src/io: reading volumes and ParaView colour maps, writing PNG and JPEG.
 *
 * sc_volume_load: picks the reader from --raw, "demo..." or the extension. */
#include "io/io_internal.h"

#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#define MIN_DEFAULT_BYTES ((size_t)256 << 20)

size_t sc_default_max_bytes(void)
{
    long pages = sysconf(_SC_PHYS_PAGES);
    long psize = sysconf(_SC_PAGESIZE);
    uint64_t half;
    if (pages <= 0 || psize <= 0)
        return MIN_DEFAULT_BYTES;
    /* pages * psize cannot overflow 64 bits for any real machine, but a
     * 32-bit size_t can be smaller than half the RAM: clamp. */
    half = (uint64_t)pages / 2 * (uint64_t)psize;
    if (half > SIZE_MAX)
        half = SIZE_MAX;
    return half < MIN_DEFAULT_BYTES ? MIN_DEFAULT_BYTES : (size_t)half;
}

static const sc_volume_ext volume_exts[] = {
    {".nii", sc_load_nifti, 0},
    {".nii.gz", sc_load_nifti, 0},
    {".nrrd", sc_load_nrrd, 0},
    {".nhdr", sc_load_nrrd, SC_EXT_DETACHED},
    {".den", sc_load_den, 0},
    {".raw", NULL, SC_EXT_RAW},
};
#define VOLUME_EXT_COUNT (sizeof volume_exts / sizeof volume_exts[0])

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

const sc_volume_ext *sc_volume_ext_match(const char *name, unsigned skip)
{
    for (size_t i = 0; i < VOLUME_EXT_COUNT; i++)
        if (!(volume_exts[i].flags & skip) &&
            ends_with(name, volume_exts[i].ext))
            return &volume_exts[i];
    return NULL;
}

char *sc_volume_ext_list(char *buf, size_t size, unsigned skip)
{
    size_t len = 0, n = 0, k = 0;
    for (size_t i = 0; i < VOLUME_EXT_COUNT; i++)
        n += !(volume_exts[i].flags & skip);
    if (size)
        buf[0] = '\0';
    for (size_t i = 0; i < VOLUME_EXT_COUNT && len < size; i++) {
        if (volume_exts[i].flags & skip)
            continue;
        k++;
        len += (size_t)snprintf(buf + len, size - len, "%s%s",
                                k == 1 ? "" : k == n ? " or " : ", ",
                                volume_exts[i].ext);
    }
    return buf;
}

int sc_io_open(sc_context *ctx, const char *path, FILE **out)
{
    struct stat st;
    FILE *f = fopen(path, "rb");
    *out = NULL;
    if (!f)
        return sc_error(ctx, SC_EIO, "%s: cannot open: %s", path,
                        strerror(errno));
    if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
        fclose(f);
        return sc_error(ctx, SC_EIO, "%s: cannot read: is a directory", path);
    }
    *out = f;
    return SC_OK;
}

int sc_io_end(sc_context *ctx, FILE *f, int rc, sc_volume **vol, const char *path,
              const char *format, sc_volume **out)
{
    if (f)
        fclose(f);
    if (rc == SC_OK && (rc = sc_volume_finish(ctx, *vol, path, format)) == SC_OK) {
        *out = *vol;
        *vol = NULL;
        return SC_OK;
    }
    sc_volume_destroy(vol);
    return rc;
}

int sc_is_dicom(const char *path)
{
    struct stat st;
    unsigned char b[132];
    FILE *f;
    size_t got;
    if (stat(path, &st) != 0)
        return 0;
    if (S_ISDIR(st.st_mode) || ends_with(path, ".dcm"))
        return 1;
    if (!S_ISREG(st.st_mode) || !(f = fopen(path, "rb")))
        return 0;
    got = fread(b, 1, sizeof b, f);
    fclose(f);
    return got == sizeof b && memcmp(b + 128, "DICM", 4) == 0;
}

int sc_dicom_folder(const char *dir, uint64_t *bytes)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0, seen = 0;
    *bytes = 0;
    if (!d)
        return 0;
    /* a folder of a server's data directory: a bounded look */
    while ((e = readdir(d)) && seen++ < 100000) {
        char p[PATH_MAX];
        struct stat st;
        if (e->d_name[0] == '.' ||
            snprintf(p, sizeof p, "%s/%s", dir, e->d_name) >= (int)sizeof p ||
            lstat(p, &st) != 0 || !S_ISREG(st.st_mode) || !sc_is_dicom(p))
            continue;
        n++;
        *bytes += (uint64_t)st.st_size;
    }
    closedir(d);
    return n;
}

/* "demo", "demo:NAME", "demo:NAME:N". */
static int load_demo(sc_context *ctx, const char *spec, size_t max_bytes,
                     sc_volume **out)
{
    char name[128] = "shepp-logan";
    int64_t n = 0;
    const char *p = spec + 4;
    int rc;

    if (*p == ':') {
        const char *colon = strchr(p + 1, ':');
        size_t len = colon ? (size_t)(colon - (p + 1)) : strlen(p + 1);
        if (len == 0)
            return sc_error(ctx, SC_EINVAL,
                            "%s: empty phantom name (expected demo, "
                            "demo:NAME or demo:NAME:N)", spec);
        if (len >= sizeof name)
            return sc_error(ctx, SC_EINVAL, "%s: phantom name too long",
                            spec);
        memcpy(name, p + 1, len);
        name[len] = '\0';
        if (colon) {
            char *end;
            long long v;
            errno = 0;
            v = strtoll(colon + 1, &end, 10);
            if (colon[1] == '\0' || *end != '\0' || errno == ERANGE ||
                v < 0 || v > SC_MAX_DIM)
                return sc_error(ctx, SC_EINVAL,
                                "%s: size '%s' is not an integer in 2..%d",
                                spec, colon + 1, SC_MAX_DIM);
            n = v;
        }
    } else if (*p != '\0') {
        return sc_error(ctx, SC_EINTERNAL, "%s: not a demo spec", spec);
    }
    rc = sc_phantom_create(ctx, name, n, max_bytes, out);
    if (rc != SC_OK)
        return sc_error_prefix(ctx, spec);
    return SC_OK;
}

int sc_volume_load(sc_context *ctx, const char *path,
                   const sc_load_options *opts, sc_volume **out)
{
    sc_load_options o = {0};
    const sc_volume_ext *ext;
    char list[128];
    int rc;

    *out = NULL;
    if (!path || !*path)
        return sc_error(ctx, SC_EINVAL, "no volume file given");
    if (opts)
        o = *opts;
    if (!o.max_bytes)
        o.max_bytes = sc_default_max_bytes();

    if (o.raw)
        rc = sc_load_raw(ctx, path, &o, out);
    else if (strcmp(path, "demo") == 0 || strncmp(path, "demo:", 5) == 0)
        return load_demo(ctx, path, o.max_bytes, out);
    else if ((ext = sc_volume_ext_match(path, SC_EXT_RAW)))
        rc = ext->load(ctx, path, &o, out);
    else if (sc_is_dicom(path))
        rc = sc_load_dicom(ctx, path, &o, out);
    else
        return sc_error(ctx, SC_EUNSUPPORTED,
                        "%s: unknown file type (expected %s, a DICOM file or "
                        "folder; use --raw NXxNYxNZ:TYPE[:ENDIAN] for raw data, "
                        "or demo[:NAME])",
                        path, sc_volume_ext_list(list, sizeof list,
                                                 SC_EXT_RAW));
    return rc;   /* every reader ends with sc_volume_finish */
}
