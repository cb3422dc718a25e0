/* shearcast test support (see testutil.h). */
#include "testutil.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#include <zlib.h>

int tu_failures = 0;
int tu_checks = 0, tu_fail_print = 300;

void tu_fail(const char *fmt, ...)
{
    va_list ap;
    tu_failures++;
    if (tu_failures > tu_fail_print) {
        if (tu_failures == tu_fail_print + 1)
            fprintf(stderr, "... further failures not printed\n");
        return;
    }
    va_start(ap, fmt);
    fprintf(stderr, "FAIL: ");
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n");
    va_end(ap);
}

int tu_exit_status(void)
{
    if (tu_failures)
        fprintf(stderr, "%d check(s) failed\n", tu_failures);
    return tu_failures ? 1 : 0;
}

int tu_mkdir_p(const char *path)
{
    char buf[4096];
    size_t n = strlen(path);
    if (n == 0 || n >= sizeof buf)
        return -1;
    memcpy(buf, path, n + 1);
    for (size_t i = 1; i <= n; i++) {
        if (buf[i] == '/' || buf[i] == '\0') {
            char c = buf[i];
            buf[i] = '\0';
            if (mkdir(buf, 0777) != 0 && errno != EEXIST)
                return -1;
            buf[i] = c;
        }
    }
    return 0;
}

const char *tu_tmpdir(void)
{
    static char dir[4096];
    if (!dir[0]) {
        const char *e = getenv("SC_TEST_TMP"), *t = getenv("TMPDIR");
        if (e && *e)
            snprintf(dir, sizeof dir, "%s", e);
        else   /* not the working directory: keep checkouts clean */
            snprintf(dir, sizeof dir, "%s/shearcast-test",
                     t && *t ? t : "/tmp");
        if (tu_mkdir_p(dir) != 0)
            fprintf(stderr, "warning: cannot create scratch dir %s: %s\n",
                    dir, strerror(errno));
    }
    return dir;
}

char *tu_tmp_path(char *buf, size_t size, const char *name)
{
    snprintf(buf, size, "%s/%s", tu_tmpdir(), name);
    return buf;
}

int tu_env_flag(const char *name)
{
    const char *e = getenv(name);
    return e && *e && strcmp(e, "0") != 0;
}

int tu_quick(void) { return tu_env_flag("SC_TEST_QUICK"); }

double tu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

int tu_pipeline(sc_context *ctx, const tu_render_spec *spec,
                sc_pipeline **out)
{
    sc_pipeline *p = NULL;
    int st;
    struct { sc_stage stage; const char *name; } sel[] = {
        {SC_INTEGRATE, spec->mode},   {SC_CLASSIFY, spec->classify},
        {SC_RESAMPLE, spec->resample}, {SC_WARP, spec->warp},
        {SC_SHADE, spec->shade},
    };

    *out = NULL;
    st = sc_pipeline_create(ctx, &p);
    if (st != SC_OK)
        return st;
    for (size_t s = 0; s < sizeof sel / sizeof sel[0]; s++)
        if (sel[s].name) {
            st = sc_pipeline_select(ctx, p, sel[s].stage, sel[s].name);
            if (st != SC_OK)
                goto fail;
        }
    for (const char *const *kv = spec->params; kv && *kv; kv++) {
        st = sc_pipeline_set_arg(ctx, p, *kv);
        if (st != SC_OK)
            goto fail;
    }
    st = sc_pipeline_commit(ctx, p);
    if (st != SC_OK)
        goto fail;
    *out = p;
    return SC_OK;
fail:
    sc_pipeline_destroy(&p);
    return st;
}

int tu_render(sc_context *ctx, const sc_volume *vol,
              const tu_render_spec *spec, sc_image **out,
              sc_frame_stats *stats)
{
    sc_pipeline *p = NULL;
    sc_render_options opt;
    int st = tu_pipeline(ctx, spec, &p);
    if (st != SC_OK)
        return st;
    memset(&opt, 0, sizeof opt);
    opt.engine = spec->engine;
    opt.width = spec->width > 0 ? spec->width : 256;
    opt.height = spec->height > 0 ? spec->height : 256;
    opt.zoom = spec->zoom;
    opt.view = spec->view;
    opt.ray_step = spec->ray_step;
    st = sc_render(ctx, vol, p, &opt, out, stats);
    sc_pipeline_destroy(&p);
    return st;
}

tu_diff tu_image_diff(const sc_image *test, const sc_image *ref, int levels,
                      const uint8_t *skip)
{
    tu_diff d = {0.0, 0.0, 0, 0};
    double se = 0.0;
    size_t over = 0, n;
    if (test->width != ref->width || test->height != ref->height) {
        d.frac_over = 1.0;
        d.max_diff = 255;
        return d;
    }
    n = (size_t)test->width * (size_t)test->height;
    for (size_t i = 0; i < n; i++) {
        if (skip && skip[i])
            continue;
        for (int c = 0; c < 3; c++) {
            int x = abs((int)sc_to_u8(test->px[3 * i + c]) -
                        (int)sc_to_u8(ref->px[3 * i + c]));
            se += (double)x * x;
            if (x > levels) over++;
            if (x > d.max_diff) d.max_diff = x;
        }
        d.count++;
    }
    if (d.count == 0) {
        d.psnr = INFINITY;
        return d;
    }
    d.frac_over = (double)over / (3.0 * (double)d.count);
    d.psnr = se == 0.0 ? INFINITY
                       : 10.0 * log10(255.0 * 255.0 /
                                      (se / (3.0 * (double)d.count)));
    return d;
}

uint8_t *tu_box_mask(const sc_volume *vol, const sc_view *view, double zoom,
                     int w, int h)
{
    uint8_t *m = malloc((size_t)w * (size_t)h);
    double R[9], lo[3], hi[3], dq[3];
    if (!m)
        return NULL;
    if (!(zoom > 0.0))
        zoom = sc_fit_zoom(vol->dim, vol->spacing, w, h);
    sc_view_rotation(view, R);
    for (int c = 0; c < 3; c++) {
        /* index-space box and the ray direction R^T·(0,0,-1) in it */
        lo[c] = vol->dim[c] > 1 ? 0.0 : -0.5;
        hi[c] = vol->dim[c] > 1 ? (double)(vol->dim[c] - 1) : 0.5;
        dq[c] = -R[6 + c] / vol->spacing[c];
    }
    for (int v = 0; v < h; v++)
        for (int u = 0; u < w; u++) {
            double ex = (u + 0.5 - 0.5 * w) / zoom;
            double ey = (0.5 * h - v - 0.5) / zoom;
            double a = -INFINITY, b = INFINITY;
            int hit = 1;
            for (int c = 0; c < 3 && hit; c++) {
                double q0 = (R[c] * ex + R[3 + c] * ey) / vol->spacing[c] +
                            0.5 * (double)(vol->dim[c] - 1);
                if (dq[c] == 0.0) {
                    hit = q0 >= lo[c] && q0 <= hi[c];
                } else {
                    double t0 = (lo[c] - q0) / dq[c], t1 = (hi[c] - q0) / dq[c];
                    if (t0 > t1) { double x = t0; t0 = t1; t1 = x; }
                    if (t0 > a) a = t0;
                    if (t1 < b) b = t1;
                }
            }
            m[(size_t)v * w + u] = (uint8_t)(hit && b > a);
        }
    return m;
}

uint8_t *tu_fringe(const uint8_t *mask, int w, int h)
{
    uint8_t *f = calloc((size_t)w * (size_t)h, 1);
    if (!f)
        return NULL;
    for (int v = 0; v < h; v++)
        for (int u = 0; u < w; u++) {
            int any = 0, all = 1;
            for (int dv = -1; dv <= 1; dv++)
                for (int du = -1; du <= 1; du++) {
                    int x = u + du, y = v + dv, in;
                    in = (x >= 0 && y >= 0 && x < w && y < h)
                             ? mask[(size_t)y * w + x] : 0;
                    any |= in;
                    all &= in;
                }
            f[(size_t)v * w + u] = (uint8_t)(any && !all);
        }
    return f;
}

static void sanitise(char *dst, size_t size, const char *label)
{
    size_t o = 0;
    for (const char *c = label; *c && o + 1 < size; c++) {
        char ch = *c;
        int ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                 (ch >= '0' && ch <= '9') || ch == '-' || ch == '.';
        dst[o++] = ok ? ch : '_';
    }
    dst[o] = '\0';
}

int tu_write_diff(const char *label, const sc_image *test,
                  const sc_image *ref)
{
    char name[256], base[512], path[1024];
    sc_context ctx = {0};
    sc_image *strip = NULL;
    int w = test->width, h = test->height, rc = 0;

    sanitise(name, sizeof name, label);
    tu_tmp_path(base, sizeof base, name);
    snprintf(path, sizeof path, "%s_test.png", base);
    if (sc_png_write(&ctx, path, test) == SC_OK)
        printf("    wrote %s\n", path);
    else
        rc = -1;
    snprintf(path, sizeof path, "%s_ref.png", base);
    if (sc_png_write(&ctx, path, ref) == SC_OK)
        printf("    wrote %s\n", path);
    else
        rc = -1;
    if (ref->width == w && ref->height == h &&
        sc_image_create(&ctx, 3 * w, h, &strip) == SC_OK) {
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++) {
                const float *a = test->px + 3 * ((size_t)y * w + x);
                const float *b = ref->px + 3 * ((size_t)y * w + x);
                float *s0 = strip->px + 3 * ((size_t)y * 3 * w + x);
                float *s1 = s0 + 3 * (size_t)w, *s2 = s1 + 3 * (size_t)w;
                double da = 0.0, db = 0.0;
                for (int c = 0; c < 3; c++) {
                    s0[c] = a[c];
                    s1[c] = b[c];
                    da += a[c];
                    db += b[c];
                }
                /* mean channel difference, amplified, signed by colour */
                double d = 4.0 * (da - db) / 3.0;
                s2[0] = d > 0 ? (float)d : 0.0f;
                s2[1] = d < 0 ? (float)-d : 0.0f;
                s2[2] = 0.0f;
            }
        snprintf(path, sizeof path, "%s_diff.png", base);
        if (sc_png_write(&ctx, path, strip) == SC_OK)
            printf("    wrote %s (test | ref | 4x diff: red = test brighter)\n",
                   path);
        else
            rc = -1;
        sc_image_destroy(&strip);
    }
    if (rc)
        fprintf(stderr, "    could not write diff images for %s: %s\n", label,
                ctx.msg);
    return rc;
}

void tu_compare_header(void)
{
    printf("  %-40s %9s | %9s %8s %4s | %8s\n", "case", "PSNR all",
           "interior", ">16 lv", "max", "fringe>16");
}

int tu_compare(const char *label, const sc_image *test, const sc_image *ref,
               int levels, double min_psnr, double max_frac,
               const uint8_t *fringe, tu_diff *all, tu_diff *interior)
{
    tu_diff da = tu_image_diff(test, ref, levels, NULL);
    tu_diff di = fringe ? tu_image_diff(test, ref, levels, fringe) : da;
    double fr = 0.0;
    int pass = di.psnr >= min_psnr && di.frac_over <= max_frac;
    if (fringe && da.count > di.count) {
        /* off fraction within the fringe alone */
        size_t n = (size_t)test->width * (size_t)test->height, over = 0, m = 0;
        for (size_t i = 0; i < n; i++) {
            if (!fringe[i])
                continue;
            m++;
            for (int c = 0; c < 3; c++)
                if (abs((int)sc_to_u8(test->px[3 * i + c]) -
                        (int)sc_to_u8(ref->px[3 * i + c])) > levels)
                    over++;
        }
        fr = m ? (double)over / (3.0 * (double)m) : 0.0;
    }
    printf("  %-40s %6.2f dB | %6.2f dB %6.3f %% %4d | %6.2f %%  %s\n", label,
           da.psnr, di.psnr, 100.0 * di.frac_over, di.max_diff, 100.0 * fr,
           pass ? "ok" : "FAIL");
    if (all)
        *all = da;
    if (interior)
        *interior = di;
    if (!pass) {
        tu_failures++;
        fprintf(stderr,
                "FAIL %s: interior PSNR %.2f dB (need >= %.1f), %.3f %% off by "
                "> %d levels (need <= %.3f %%), max diff %d\n",
                label, di.psnr, min_psnr, 100.0 * di.frac_over, levels,
                100.0 * max_frac, di.max_diff);
        tu_write_diff(label, test, ref);
    }
    fflush(stdout);
    return pass;
}

double tu_nonblack_fraction(const sc_image *img)
{
    size_t n = (size_t)img->width * img->height, lit = 0;
    for (size_t i = 0; i < n; i++)
        if (sc_to_u8(img->px[3 * i]) || sc_to_u8(img->px[3 * i + 1]) ||
            sc_to_u8(img->px[3 * i + 2]))
            lit++;
    return n ? (double)lit / (double)n : 0.0;
}

double tu_centroid(const sc_image *img, double *cx, double *cy)
{
    double sw = 0.0, sx = 0.0, sy = 0.0;
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < img->width; x++) {
            const float *p = img->px + 3 * ((size_t)y * img->width + x);
            double w = ((double)p[0] + p[1] + p[2]) / 3.0;
            if (!(w > 0.0))
                continue;
            sw += w;
            sx += w * (x + 0.5);
            sy += w * (y + 0.5);
        }
    *cx = sw > 0.0 ? sx / sw : NAN;
    *cy = sw > 0.0 ? sy / sw : NAN;
    return sw;
}

const char *tu_brain_path(void)
{
    const char *e = getenv("SC_BRAIN");
    return e && *e ? e : "/usr/share/mricron/templates/ch2.nii.gz";
}

int tu_load_brain(sc_context *ctx, sc_volume **out)
{
    const char *path = tu_brain_path();
    int st;
    *out = NULL;
    if (access(path, R_OK) != 0) {
        if (tu_env_flag("CI")) {
            fprintf(stderr,
                    "FAIL: %s is missing under CI (install the mricron "
                    "package)\n",
                    path);
            return 1;
        }
        printf("SKIP: %s is missing (install mricron); CI unset\n", path);
        return TU_SKIP;
    }
    sc_load_options lo;
    memset(&lo, 0, sizeof lo);
    st = sc_volume_load(ctx, path, &lo, out);
    if (st != SC_OK) {
        fprintf(stderr, "FAIL: cannot load %s: %s\n", path, ctx->msg);
        return 1;
    }
    return 0;
}

unsigned char *tu_gzip(const void *in, size_t n, size_t *outn)
{
    z_stream z;
    size_t cap = n + n / 100 + 1024;
    unsigned char *out = malloc(cap);
    memset(&z, 0, sizeof z);
    *outn = 0;
    if (!out || deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8,
                             Z_DEFAULT_STRATEGY) != Z_OK) {
        free(out);
        return NULL;
    }
    z.next_in = (Bytef *)(uintptr_t)in;
    z.avail_in = (uInt)n;
    z.next_out = out;
    z.avail_out = (uInt)cap;
    deflate(&z, Z_FINISH);
    *outn = z.total_out;
    deflateEnd(&z);
    return out;
}
