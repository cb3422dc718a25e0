/* Helpers every fuzz target shares (fuzz.h). */
#define _DEFAULT_SOURCE
#include "fuzz.h"

#include <dirent.h>
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

static char tmpdir[4096];

static void remove_tree(const char *dir, int depth)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    if (d) {
        while ((e = readdir(d))) {
            char p[8192];
            if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
                continue;
            snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
            if (unlink(p) != 0 && errno == EISDIR && depth < 4)
                remove_tree(p, depth + 1);
        }
        closedir(d);
    }
    rmdir(dir);
}

static void cleanup(void)
{
    if (tmpdir[0])
        remove_tree(tmpdir, 0);
}

void fuzz_init(void)
{
    static int done;
    const char *t;
    if (done)
        return;
    done = 1;
    if (!freopen("/dev/null", "r", stdin))
        fuzz_fail("cannot read stdin from /dev/null");
    t = getenv("TMPDIR");
    snprintf(tmpdir, sizeof tmpdir, "%s/sc-fuzz-XXXXXX", t && t[0] ? t : "/tmp");
    if (!mkdtemp(tmpdir))
        fuzz_fail("%s: mkdtemp: %s", tmpdir, strerror(errno));
    atexit(cleanup);
}

int fuzz_verbose(void)
{
    static int v = -1;
    if (v < 0) {
        const char *e = getenv("SC_FUZZ_VERBOSE");
        v = e && e[0] && strcmp(e, "0") != 0;
    }
    return v;
}

const char *fuzz_tmpdir(void)
{
    fuzz_init();
    return tmpdir;
}

const char *fuzz_path(int slot, const char *name)
{
    static char buf[4][4200];
    slot &= 3;
    snprintf(buf[slot], sizeof buf[slot], "%s/%s", fuzz_tmpdir(), name);
    return buf[slot];
}

void fuzz_write(const char *path, const void *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f || (n && fwrite(data, 1, n, f) != n) || fclose(f) != 0)
        fuzz_fail("%s: cannot write: %s", path, strerror(errno));
}

unsigned char *fuzz_gzip(const void *data, size_t n, size_t *outn)
{
    z_stream z;
    uLong cap = compressBound((uLong)n) + 64;
    unsigned char *out = malloc(cap);
    memset(&z, 0, sizeof z);
    if (!out || deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
        fuzz_fail("gzip: out of memory");
    z.next_in = (unsigned char *)(uintptr_t)data;
    z.avail_in = (uInt)n;
    z.next_out = out;
    z.avail_out = (uInt)cap;
    if (deflate(&z, Z_FINISH) != Z_STREAM_END)
        fuzz_fail("gzip: deflate failed");
    *outn = z.total_out;
    deflateEnd(&z);
    return out;
}

char *fuzz_strndup(const uint8_t *data, size_t n)
{
    char *s = malloc(n + 1);
    if (!s)
        fuzz_fail("out of memory");
    if (n)
        memcpy(s, data, n);
    s[n] = '\0';
    return s;
}

void fuzz_fail(const char *fmt, ...)
{
    va_list ap;
    fputs("fuzz: invariant broken: ", stderr);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    abort();
}

/* ---- volumes ------------------------------------------------------------ */

#include <shearcast/shearcast.h>

/* Renders vol small with the default pipeline: the engines see whatever
 * the reader let through (extreme spacing, NaN and infinite values). */
static void render_small(const sc_volume *vol)
{
    static sc_pipeline *pipe;
    sc_context ctx = {0};
    sc_render_options ro = {0};
    sc_image *img = NULL;
    if (!pipe && sc_pipeline_create(&ctx, &pipe))
        fuzz_fail("sc_pipeline_create: %s", ctx.msg);
    ro.engine = SC_ENGINE_SERIAL;
    ro.width = 12;
    ro.height = 10;
    ro.view.az = 30;
    ro.view.el = 20;
    sc_pipeline_drop_cache(pipe);   /* a new volume, maybe at the old address */
    /* (the pixels' encoding is fuzz_options' and fuzz_server's: zlib's
     * state costs more than the rest of a small load) */
    if (sc_render(&ctx, vol, pipe, &ro, &img, NULL) != SC_OK && !ctx.msg[0]) {
        fuzz_fail("sc_render failed without a message");
    }
    sc_image_destroy(&img);
}

int fuzz_load(const char *path, const char *raw, int64_t raw_offset,
              int volume_index)
{
    sc_context ctx = {0};
    sc_load_options o = {0};
    sc_volume *vol = NULL;
    int rc;
    o.max_bytes = FUZZ_MAX_BYTES;
    o.raw = raw;
    o.raw_offset = raw_offset;
    o.volume_index = volume_index;
    rc = sc_volume_load(&ctx, path, &o, &vol);
    if (fuzz_verbose())
        fprintf(stderr, "fuzz: load (volume %d): %s\n", volume_index,
                rc ? ctx.msg : "ok");
    if (rc != SC_OK) {
        if (vol)
            fuzz_fail("%s: failed (%d) but returned a volume", path, rc);
        if (!ctx.code || !ctx.msg[0])
            fuzz_fail("%s: failed (%d) without a code and a message", path, rc);
        return rc;
    }
    if (!vol)
        fuzz_fail("%s: SC_OK without a volume", path);
    if (sc_volume_validate(&ctx, vol) != SC_OK)
        fuzz_fail("%s: loaded volume is invalid: %s", path, ctx.msg);
    {
        const unsigned char *b = vol->data;
        size_t n = sc_volume_bytes(vol);
        unsigned sum = 0;
        char *info = NULL;
        uint64_t counts[64];
        for (size_t i = 0; i < n; i++)
            sum += b[i];
        /* keep the loop */
        __asm__ volatile("" : : "r"(sum));
        if (sc_volume_info_json(&ctx, vol, "fuzz", &info) != SC_OK)
            fuzz_fail("%s: sc_volume_info_json: %s", path, ctx.msg);
        free(info);
        if (sc_volume_histogram(&ctx, vol, 64, counts) != SC_OK)
            fuzz_fail("%s: sc_volume_histogram: %s", path, ctx.msg);
        if (sc_volume_voxels(vol) <= 65536)
            render_small(vol);
    }
    sc_volume_destroy(&vol);
    return SC_OK;
}

static int contains(const uint8_t *data, size_t size, const char *s)
{
    size_t n = strlen(s);
    for (size_t i = 0; i + n <= size; i++)
        if (data[i] == (uint8_t)s[0] && !memcmp(data + i, s, n))
            return 1;
    return 0;
}

int fuzz_names_special_file(const uint8_t *data, size_t size)
{
    return contains(data, size, "/dev/") || contains(data, size, "/proc/") ||
           contains(data, size, "/sys/");
}
