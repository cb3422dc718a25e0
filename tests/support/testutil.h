/* shearcast test support: scratch directory, rendering through the public
 * API, image comparison with PSNR and diff PNGs, the real brain volume and
 * a failure-counting check macro.
 *
 * Test support, not library code: these helpers print to stdout/stderr.
 */
#ifndef SHEARCAST_TESTUTIL_H
#define SHEARCAST_TESTUTIL_H

#include <stdio.h>
#include <shearcast/shearcast.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Exit status of a skipped test (CTest SKIP_RETURN_CODE). */
#define TU_SKIP 77

/* Number of failed checks so far (TU_CHECK, tu_compare, ...). */
extern int tu_failures;

/* Counts and reports a failed condition; the message is printf-style. */
#define TU_CHECK(cond, ...)                                                  \
    do {                                                                     \
        if (!(cond)) {                                                       \
            tu_failures++;                                                   \
            fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond); \
            fprintf(stderr, __VA_ARGS__);                                    \
            fputc('\n', stderr);                                             \
        }                                                                    \
    } while (0)

/* Checks that a library call returned SC_OK, reporting ctx's message. */
#define TU_OK(ctx, call)                                                     \
    do {                                                                     \
        int tu_st_ = (call);                                                 \
        if (tu_st_ != SC_OK) {                                               \
            tu_failures++;                                                   \
            fprintf(stderr, "FAIL %s:%d: %s -> %s: %s\n", __FILE__,          \
                    __LINE__, #call, sc_strerror(tu_st_), (ctx)->msg);       \
        }                                                                    \
    } while (0)

/* Counted checks, for tests that report how many they made (test_params,
 * test_handlers_json, test_factor): TU_COUNT counts every check in
 * tu_checks; a failed one counts in tu_failures and prints "FAIL: ..." on
 * stderr, the first tu_fail_print of them (default 300), then one line
 * saying the rest are not printed. */
extern int tu_checks, tu_fail_print;
#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
void tu_fail(const char *fmt, ...);
#define TU_COUNT(cond, ...)                                                  \
    do {                                                                     \
        tu_checks++;                                                         \
        if (!(cond))                                                         \
            tu_fail(__VA_ARGS__);                                            \
    } while (0)

/* Process exit status from the failure count: 0 or 1. */
int tu_exit_status(void);

/* The scratch directory: $SC_TEST_TMP (created with mkdir -p), or
 * ${TMPDIR:-/tmp}/shearcast-test.  Never NULL. */
const char *tu_tmpdir(void);
/* Writes "<tmpdir>/<name>" into buf; returns buf. */
char *tu_tmp_path(char *buf, size_t size, const char *name);
/* mkdir -p; 0 on success. */
int tu_mkdir_p(const char *path);

/* Non-zero when the environment variable is set and not "" or "0". */
int tu_env_flag(const char *name);
/* $SC_TEST_QUICK: reduce the set of cases. */
int tu_quick(void);

/* A gzip (RFC 1952) copy of n bytes (malloc'ed, *outn its length), or
 * NULL when out of memory. */
unsigned char *tu_gzip(const void *in, size_t n, size_t *outn);

/* Monotonic wall clock in milliseconds. */
double tu_ms(void);

/* What to render.  NULL names keep the pipeline's default handler. */
typedef struct tu_render_spec {
    sc_engine engine;
    const char *mode;        /* SC_INTEGRATE handler, e.g. "mip" */
    const char *classify;    /* SC_CLASSIFY handler, e.g. "ramp" */
    const char *resample;    /* SC_RESAMPLE handler, e.g. "bilinear" */
    const char *warp;        /* SC_WARP handler, e.g. "bilinear" */
    const char *shade;       /* SC_SHADE handler */
    const char *const *params; /* NULL-terminated "KEY=VALUE" list */
    sc_view view;
    int width, height;       /* 0: 256 */
    double zoom;             /* <= 0: fit */
    double ray_step;         /* raycast only; <= 0: default */
} tu_render_spec;

/* Builds a committed pipeline for spec (handlers and parameters). */
int tu_pipeline(sc_context *ctx, const tu_render_spec *spec,
                sc_pipeline **out);

/* Renders vol per spec into *out (created or reused; owned by the caller).
 * stats may be NULL. */
int tu_render(sc_context *ctx, const sc_volume *vol,
              const tu_render_spec *spec, sc_image **out,
              sc_frame_stats *stats);

/* Result of comparing a test image with a reference image. */
typedef struct tu_diff {
    double psnr;        /* dB over the compared pixels, INFINITY if equal */
    double frac_over;   /* fraction of channel values off by > levels */
    int max_diff;       /* largest difference in 8-bit levels */
    int64_t count;      /* pixels compared */
} tu_diff;

/* Compares every pixel whose skip[] entry is 0 (skip may be NULL). */
tu_diff tu_image_diff(const sc_image *test, const sc_image *ref, int levels,
                      const uint8_t *skip);

/* The contract's domain footprint: mask[v*w+u] = 1 where the ray of final
 * pixel (u,v) meets the volume's box (voxel centres, slabs of ±0.5 voxel),
 * computed here from the contract's formulas.  zoom <= 0: sc_fit_zoom.
 * Returns a malloc'ed w*h array (NULL when out of memory). */
uint8_t *tu_box_mask(const sc_volume *vol, const sc_view *view, double zoom,
                     int w, int h);
/* The one-pixel fringe of a mask: 1 where the 3×3 neighbourhood holds both
 * hit and miss pixels (the pixels a shear-warp's final resampling may spill
 * into or darken).  malloc'ed w*h array. */
uint8_t *tu_fringe(const uint8_t *mask, int w, int h);

/* Writes <tmpdir>/<label>_test.png, _ref.png and _diff.png (a side-by-side
 * strip: test | reference | |test-ref| amplified ×4, red where test is
 * brighter, green where the reference is) and prints their paths.  label
 * is sanitised into a file name.  0 on success. */
int tu_write_diff(const char *label, const sc_image *test,
                  const sc_image *ref);

/* Compares test with ref on the pixels outside `fringe` (may be NULL):
 * passes when that PSNR >= min_psnr and that frac_over (levels) <=
 * max_frac.  Prints one table row (PSNR of all pixels, then the interior
 * figures, then the off fraction in the fringe); on failure counts a
 * failure, writes the diff images and returns 0; returns 1 on pass.
 * *all and *interior (each may be NULL) receive the two diffs. */
int tu_compare(const char *label, const sc_image *test, const sc_image *ref,
               int levels, double min_psnr, double max_frac,
               const uint8_t *fringe, tu_diff *all, tu_diff *interior);
/* Header line for tu_compare's rows. */
void tu_compare_header(void);

/* Fraction of pixels with any channel > 0 (8-bit). */
double tu_nonblack_fraction(const sc_image *img);
/* Intensity-weighted centroid of the image (mean of the channels) in pixel
 * coordinates, column cx and row cy, with pixel centres at integer+0.5
 * (so the contract's ray of pixel (u,v) sits at (u+0.5, v+0.5)).  Returns
 * the total weight (0 for a black image). */
double tu_centroid(const sc_image *img, double *cx, double *cy);

/* The real brain: /usr/share/mricron/templates/ch2.nii.gz (or $SC_BRAIN).
 * Returns 0 with *out loaded, TU_SKIP when the file is missing and $CI is
 * unset, or 1 (after printing why) when it is missing under CI or fails to
 * load. */
int tu_load_brain(sc_context *ctx, sc_volume **out);
const char *tu_brain_path(void);

#ifdef __cplusplus
}
#endif
#endif
