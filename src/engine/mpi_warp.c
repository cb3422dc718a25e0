/* The distributed end of an MPI frame (mpi_warp.h).
 *
 * Final pixel (x, y) samples the intermediate image at (u, v) =
 * sc_warp_point(x, y); it belongs to the rank that owns intermediate pixel
 * (clamp(floor(u)), clamp(floor(v))), clamped to the image.  Bilinear
 * reads floor(u) + {0, 1} (and v), nearest floor(u + 0.5), one of them;
 * reads outside the image are black.  So a rank owning the rectangle
 * [x0, x1) × [y0, y1) reads its own pixels plus column x1 and row y1 (a
 * halo, where they lie inside the image), which the owners of those pixels
 * send it after finishing them (one MPI_Alltoallv; every rank knows every
 * rectangle, so the counts need no message).  Along a row, u and v move
 * monotonically with x (w·x rounded to nearest is monotone in x, so is
 * the sum), hence so do their clamped floors: a rank's pixels of a row are
 * one run, found by bisection (sc_mpi_warp_row).  Each rank sends rank 0
 * its runs less their black ends (all bits 0: outside the projected box
 * or empty space), each with its row and start; rank 0 zeroes the image
 * and copies them in.
 *
 * Every final pixel is made by one rank through sc_engine_warp_part, which
 * evaluates the position, the transfer colours and the clip in the whole
 * images' coordinates: the same bits as rank 0 warping the whole image. */
#include <stdlib.h>
#include <string.h>
#include "engine/mpi_warp.h"
#include "engine/mpi_runtime.h"
#include "core/alloc.h"

static int rect_empty(sc_mpi_rect r)
{
    return r.x1 <= r.x0 || r.y1 <= r.y0;
}

static sc_mpi_rect rect_meet(sc_mpi_rect a, sc_mpi_rect b)
{
    sc_mpi_rect r = {a.x0 > b.x0 ? a.x0 : b.x0, a.y0 > b.y0 ? a.y0 : b.y0,
                     a.x1 < b.x1 ? a.x1 : b.x1, a.y1 < b.y1 ? a.y1 : b.y1};
    if (rect_empty(r))
        r.x0 = r.y0 = r.x1 = r.y1 = 0;
    return r;
}

static int64_t rect_area(sc_mpi_rect r)
{
    return rect_empty(r) ? 0 : (int64_t)(r.x1 - r.x0) * (r.y1 - r.y0);
}

/* What the rank owning r reads: r and its halo column and row. */
static sc_mpi_rect window_of(sc_mpi_rect r, int W, int H)
{
    if (rect_empty(r))
        return r;
    sc_mpi_rect w = {r.x0, r.y0, r.x1 < W ? r.x1 + 1 : W, r.y1 < H ? r.y1 + 1 : H};
    return w;
}

/* The clamped source column (q = 0) or row (q = 1) of final pixel (x, y). */
static int source(const double w[6], int W, int H, int x, int y, int q)
{
    double u, v;
    sc_warp_point(w, x, y, &u, &v);
    double c = floor(q ? v : u), n = q ? H : W;
    return c < 0 ? 0 : c > n - 1 ? (int)n - 1 : (int)c;
}

/* The first x in [0, n) with source(x) >= t (rising) or < t (falling);
 * n when none. */
static int first_x(const double w[6], int W, int H, int y, int q, int rising, int t, int n)
{
    int lo = 0, hi = n;
    while (lo < hi) {
        int m = lo + (hi - lo) / 2, s = source(w, W, H, m, y, q);
        if (rising ? s >= t : s < t)
            hi = m;
        else
            lo = m + 1;
    }
    return lo;
}

void sc_mpi_warp_row(const double warp[6], int W, int H, sc_mpi_rect r, int out_w, int y,
                     int *a, int *b)
{
    int lo = 0, hi = out_w;
    *a = *b = 0;
    if (rect_empty(r) || out_w <= 0)
        return;
    for (int q = 0; q < 2 && lo < hi; q++) {
        const int t0 = q ? r.y0 : r.x0, t1 = q ? r.y1 : r.x1;
        const int s0 = source(warp, W, H, 0, y, q), s1 = source(warp, W, H, out_w - 1, y, q);
        int ea, eb;
        if (s0 == s1) {               /* constant along the row */
            ea = 0;
            eb = s0 >= t0 && s0 < t1 ? out_w : 0;
        } else if (s0 < s1) {         /* rising: [first >= t0, first >= t1) */
            ea = first_x(warp, W, H, y, q, 1, t0, out_w);
            eb = first_x(warp, W, H, y, q, 1, t1, out_w);
        } else {                      /* falling: [first < t1, first < t0) */
            ea = first_x(warp, W, H, y, q, 0, t1, out_w);
            eb = first_x(warp, W, H, y, q, 0, t0, out_w);
        }
        if (ea > lo) lo = ea;
        if (eb < hi) hi = eb;
    }
    if (lo < hi) {
        *a = lo;
        *b = hi;
    }
}

/* Copies the pixels of r between two images of 3 floats a pixel whose
 * origins are (ax, ay) and (bx, by) (to: a into b). */
static void copy_rect(sc_mpi_rect r, const float *a, int aw, int ax, int ay, float *b, int bw,
                      int bx, int by)
{
    const size_t n = sizeof(float) * 3 * (size_t)(r.x1 - r.x0);
    for (int y = r.y0; y < r.y1; y++)
        memcpy(b + 3 * ((size_t)(y - by) * bw + (size_t)(r.x0 - bx)),
               a + 3 * ((size_t)(y - ay) * aw + (size_t)(r.x0 - ax)), n);
}

struct rows_job {
    const sc_mpi_warp *w;
    const sc_image *in;        /* this rank's window */
    sc_mpi_rect win;
    const int *ra, *rb;        /* per final row: this rank's run */
    const int64_t *at;         /* where row y's run goes in dst (pixels) */
    float *dst;
    int stride;                /* 0: dst packs the runs; else dst is the
                                  final image (rank 0) */
    uint64_t *wns;             /* per worker × stage */
};

static void rows_worker(void *arg, int wk, int n)
{
    struct rows_job *j = arg;
    const sc_mpi_warp *w = j->w;
    const int y0 = w->out_h * wk / n, y1 = w->out_h * (wk + 1) / n;
    uint64_t *ns = w->timing ? j->wns + (size_t)wk * SC_STAGE_COUNT : NULL;
    for (int y = y0; y < y1; y++) {
        const int a = j->ra[y], b = j->rb[y];
        if (a >= b)
            continue;
        float *px = j->stride ? j->dst + 3 * ((size_t)y * j->stride + (size_t)a)
                              : j->dst + 3 * (size_t)j->at[y];
        sc_image part = {b - a, 1, px};
        const sc_warp_window win = {a, y, j->win.x0, j->win.y0, w->W, w->H};
        sc_engine_warp_part(w->fr, w->h, w->need_rgba, j->in, &part, &win, ns);
    }
}

int sc_mpi_warp_run(sc_context *ctx, const sc_mpi_warp *w, sc_frame_stats *stats,
                    sc_mpi_traffic *tr)
{
    const int rank = sc_mpi_rank(), size = sc_mpi_size(), W = w->W, H = w->H;
    const int nw = w->pool ? sc_pool_size(w->pool) : 1;
    const sc_mpi_rect mine = w->own[rank], win = window_of(mine, W, H);
    const int ww = win.x1 - win.x0, wh = win.y1 - win.y0;
    int rc = SC_OK;
    float *img = NULL, *sbuf = NULL, *rbuf = NULL, *pix = NULL, *msg = NULL, *all = NULL;
    int *cnt = sc_calloc((size_t)size * 6, sizeof *cnt);
    int *ra = sc_calloc((size_t)(w->out_h + 1) * 2, sizeof *ra);
    int64_t *at = sc_calloc((size_t)w->out_h + 1, sizeof *at);
    uint64_t *wns = sc_calloc((size_t)nw * SC_STAGE_COUNT, sizeof *wns);
    int64_t area = 0, hs = 0, hr = 0, mp = 0, rows = 0, gather = 0;

    if (!cnt || !ra || !at || !wns)
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for the distributed warp's plan");
    for (int q = 0; !rc && q < size; q++)
        area += rect_area(w->own[q]);
    /* rank 0 owning it all (direct-send, one rank): no halo, no gather,
     * and every rank knows it */
    int solo = 1;
    for (int q = 1; q < size; q++)
        solo = solo && rect_empty(w->own[q]);
    if (!rc && area != (int64_t)W * H)
        rc = sc_error(ctx, SC_EINTERNAL, "the ranks' parts cover %lld of the %dx%d "
                      "intermediate image's pixels (a bug)", (long long)area, W, H);
    int *scount = cnt, *sdisp = cnt + size, *rcount = cnt + 2 * size, *rdisp = cnt + 3 * size;
    int *gcount = cnt + 4 * size, *gdisp = cnt + 5 * size;
    int *rb = ra + w->out_h + 1;
    /* the halo: what each rank sends and receives, from the rectangles */
    for (int q = 0; !rc && q < size; q++) {
        int64_t s = 0, r = 0;
        if (q != rank) {
            s = 3 * rect_area(rect_meet(window_of(w->own[q], W, H), mine));
            r = 3 * rect_area(rect_meet(win, w->own[q]));
        }
        scount[q] = (int)s;
        sdisp[q] = (int)hs;
        rcount[q] = (int)r;
        rdisp[q] = (int)hr;
        hs += s;
        hr += r;
    }
    /* this rank's runs of final pixels */
    for (int y = 0; !rc && y < w->out_h; y++) {
        sc_mpi_warp_row(w->fr->factor->warp, W, H, mine, w->out_w, y, &ra[y], &rb[y]);
        at[y] = mp;
        mp += rb[y] - ra[y];
        rows += rb[y] > ra[y];
    }
    if (!rc && rank != 0 && 3 * (mp + rows) > INT32_MAX)
        rc = sc_error(ctx, SC_ELIMIT, "%lld final pixels on one rank: more than MPI's int "
                      "counts", (long long)mp);
    if (!rc && ww > 0 && !(img = sc_malloc(sizeof(float) * 3 * (size_t)ww * (size_t)wh)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for this rank's %dx%d part of the "
                      "intermediate image", ww, wh);
    if (!rc && hs && !(sbuf = sc_malloc(sizeof(float) * (size_t)hs)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for the warp's halo");
    if (!rc && hr && !(rbuf = sc_malloc(sizeof(float) * (size_t)hr)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for the warp's halo");
    if (!rc && rank != 0 && mp &&
        (!(pix = sc_malloc(sizeof(float) * 3 * (size_t)mp)) ||
         !(msg = sc_malloc(sizeof(float) * 3 * (size_t)(mp + rows)))))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for this rank's %lld final pixels",
                      (long long)mp);
    if ((rc = sc_mpi_agree(ctx, rc)))
        goto done;

    /* 1. finish this rank's part */
    uint64_t t0 = w->timing ? sc_now_ns() : 0;
    for (int y = mine.y0; !rect_empty(mine) && y < mine.y1; y++)
        w->h[SC_INTEGRATE]->cls->finish(w->h[SC_INTEGRATE], mine.x1 - mine.x0,
                                        w->acc + 4 * ((size_t)y * W + (size_t)mine.x0),
                                        img + 3 * (size_t)(y - win.y0) * ww);
    if (w->timing)
        stats->stage_ms[SC_INTEGRATE] += (double)(sc_now_ns() - t0) * 1e-6;

    /* 2. the halo: column x1 and row y1 from their owners */
    for (int q = 0; q < size; q++)
        if (scount[q]) {
            sc_mpi_rect s = rect_meet(window_of(w->own[q], W, H), mine);
            copy_rect(s, img, ww, win.x0, win.y0, sbuf + sdisp[q], s.x1 - s.x0, s.x0, s.y0);
        }
    if (!solo)
        sc_mpi_runtime()->alltoallv(sbuf, scount, sdisp, rbuf, rcount, rdisp, sizeof(float));
    for (int q = 0; q < size; q++)
        if (rcount[q]) {
            sc_mpi_rect r = rect_meet(win, w->own[q]);
            copy_rect(r, rbuf + rdisp[q], r.x1 - r.x0, r.x0, r.y0, img, ww, win.x0, win.y0);
        }
    tr->sent += sizeof(float) * (uint64_t)hs;
    tr->recv += sizeof(float) * (uint64_t)hr;

    /* 3. this rank's final pixels: into the final image on rank 0 (zeroed
     * first: the other ranks send no black ends of their runs), packed
     * elsewhere */
    if (rank == 0)
        memset(w->out->px, 0, sizeof(float) * 3 * (size_t)w->out_w * (size_t)w->out_h);
    sc_image in = {ww, wh, img};
    struct rows_job j = {w, &in, win, ra, rb, at, rank == 0 ? w->out->px : pix,
                         rank == 0 ? w->out_w : 0, wns};
    if (mp)
        sc_pool_run(w->pool, rows_worker, &j);
    for (int k = 0; w->timing && k < nw; k++)
        for (int s = 0; s < SC_STAGE_COUNT; s++) {
            uint64_t ns = wns[(size_t)k * SC_STAGE_COUNT + s];
            stats->stage_ms[s] += (double)ns * 1e-6 / nw;
            if (ns)
                stats->stage_calls[s]++;
        }

    /* 4. to rank 0, per row of a run: y, the first pixel that is not black
     * (all bits 0) and how many up to the last one, those pixels.  Rank 0
     * gathers the lengths, then the rows, and copies each into place */
    int n = 0;
    for (int y = 0; rank != 0 && y < w->out_h; y++) {
        if (ra[y] >= rb[y])
            continue;
        static const float black[3];
        const float *p = pix + 3 * (size_t)at[y];
        int a = 0, b = rb[y] - ra[y];
        while (a < b && !memcmp(p + 3 * (size_t)a, black, sizeof black))
            a++;
        while (b > a && !memcmp(p + 3 * (size_t)(b - 1), black, sizeof black))
            b--;
        if (a == b)
            continue;
        const int32_t hdr[3] = {y, ra[y] + a, b - a};
        memcpy(msg + n, hdr, sizeof hdr);
        memcpy(msg + n + 3, p + 3 * (size_t)a, sizeof(float) * 3 * (size_t)(b - a));
        n += 3 + 3 * (b - a);
    }
    if (solo)
        goto done;
    sc_mpi_gather(&n, sizeof n, rank == 0 ? gcount : NULL, 0);
    for (int q = 1; rank == 0 && q < size; q++) {
        gdisp[q] = (int)gather;
        gather += gcount[q];
    }
    if (rank == 0)
        gcount[0] = 0;
    if (rank == 0 && gather > INT32_MAX)
        rc = sc_error(ctx, SC_ELIMIT, "%lld floats of final pixels for rank 0: more than "
                      "MPI's int counts", (long long)gather);
    if (!rc && rank == 0 && gather && !(all = sc_malloc(sizeof(float) * (size_t)gather)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory gathering the ranks' final pixels");
    if ((rc = sc_mpi_agree(ctx, rc)))
        goto done;
    sc_mpi_runtime()->gatherv(msg, rank == 0 ? 0 : n, sizeof(float), all, gcount, gdisp, 0);
    if (rank != 0) {
        tr->sent += sizeof(float) * (uint64_t)n;
    } else {
        tr->recv += sizeof(float) * (uint64_t)gather;
        for (const float *p = all, *end = all + gather; p + 3 <= end;) {
            int32_t hdr[3];
            memcpy(hdr, p, sizeof hdr);
            p += 3;
            if (hdr[0] < 0 || hdr[0] >= w->out_h || hdr[1] < 0 || hdr[2] < 0 ||
                hdr[1] + hdr[2] > w->out_w || p + 3 * (size_t)hdr[2] > end)
                break;             /* a bug: cannot happen */
            memcpy(w->out->px + 3 * ((size_t)hdr[0] * w->out_w + (size_t)hdr[1]), p,
                   sizeof(float) * 3 * (size_t)hdr[2]);
            p += 3 * (size_t)hdr[2];
        }
    }
done:
    free(img);
    free(sbuf);
    free(rbuf);
    free(pix);
    free(msg);
    free(all);
    free(cnt);
    free(ra);
    free(at);
    free(wns);
    return rc;
}

/* ---- mpi-columns' reduce-scatter of the retired rays ------------------ */

static int is_init(const float *p, const float init[4])
{
    return !memcmp(p, init, 4 * sizeof(float));
}

/* The rows of r ∩ mine and, per row, the first and last retired pixel:
 * the message to r's owner, [y0, y1, then per row x, n, n pixels] with
 * the ints stored in float slots; its length in floats (0: nothing).
 * dst NULL: only the length. */
static int64_t pack_retired(const float *acc, int W, const float init[4], sc_mpi_rect m,
                            float *dst)
{
    if (rect_empty(m))
        return 0;
    int64_t n = 2, any = 0;
    int32_t hdr[2] = {m.y0, m.y1};
    if (dst)
        memcpy(dst, hdr, sizeof hdr);
    for (int y = m.y0; y < m.y1; y++) {
        const float *row = acc + 4 * (size_t)y * W;
        int a = m.x0, b = m.x1;
        while (a < b && is_init(row + 4 * (size_t)a, init))
            a++;
        while (b > a && is_init(row + 4 * (size_t)(b - 1), init))
            b--;
        int32_t run[2] = {a, b - a};
        if (dst) {
            memcpy(dst + n, run, sizeof run);
            memcpy(dst + n + 2, row + 4 * (size_t)a, sizeof(float) * 4 * (size_t)(b - a));
        }
        n += 2 + 4 * (int64_t)(b - a);
        any += b - a;
    }
    return any ? n : 0;
}

int sc_mpi_scatter_retired(sc_context *ctx, float *acc, int W, int H, const float init[4],
                           sc_mpi_rect mine, const sc_mpi_rect *own, sc_mpi_traffic *tr)
{
    const int rank = sc_mpi_rank(), size = sc_mpi_size();
    int rc = SC_OK;
    int *cnt = sc_calloc((size_t)size * 5, sizeof *cnt);
    float *sbuf = NULL, *rbuf = NULL;
    int64_t ns = 0, nr = 0;
    (void)H;
    if (!cnt)
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for the reduce-scatter's counts");
    int *scount = cnt, *sdisp = cnt + size, *rcount = cnt + 2 * size, *rdisp = cnt + 3 * size;
    int *one = cnt + 4 * size;
    for (int q = 0; !rc && q < size; q++) {
        int64_t k = q == rank ? 0 : pack_retired(acc, W, init, rect_meet(mine, own[q]), NULL);
        if (k > INT32_MAX)
            rc = sc_error(ctx, SC_ELIMIT, "a reduce-scatter message of %lld floats, more "
                          "than MPI's int counts", (long long)k);
        scount[q] = (int)k;
        sdisp[q] = (int)ns;
        ns += k;
        one[q] = 1;
        rdisp[q] = q;
    }
    if (!rc && ns && !(sbuf = sc_malloc(sizeof(float) * (size_t)ns)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory (%lld bytes) for the retired rays this "
                      "rank sends", (long long)(ns * 4));
    if ((rc = sc_mpi_agree(ctx, rc)))
        goto done;
    /* the counts: one int from every rank to every rank */
    sc_mpi_runtime()->alltoallv(scount, one, rdisp, rcount, one, rdisp, sizeof(int));
    for (int q = 0; q < size; q++) {
        rdisp[q] = (int)nr;
        nr += rcount[q];
    }
    if (nr && !(rbuf = sc_malloc(sizeof(float) * (size_t)nr)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory (%lld bytes) for the retired rays this "
                      "rank receives", (long long)(nr * 4));
    for (int q = 0; !rc && q < size; q++)
        if (scount[q])
            pack_retired(acc, W, init, rect_meet(mine, own[q]), sbuf + sdisp[q]);
    if ((rc = sc_mpi_agree(ctx, rc)))
        goto done;
    sc_mpi_runtime()->alltoallv(sbuf, scount, sdisp, rbuf, rcount, rdisp, sizeof(float));
    tr->sent += sizeof(float) * (uint64_t)ns;
    tr->recv += sizeof(float) * (uint64_t)nr;
    /* keep, per pixel, the value that is not init */
    const sc_mpi_rect me = own[rank];
    for (int q = 0; q < size; q++) {
        const float *p = rbuf + rdisp[q], *end = p + rcount[q];
        if (!rcount[q])
            continue;
        int32_t hdr[2];
        memcpy(hdr, p, sizeof hdr);
        p += 2;
        for (int y = hdr[0]; y < hdr[1] && p < end; y++) {
            int32_t run[2];
            memcpy(run, p, sizeof run);
            p += 2;
            if (y < me.y0 || y >= me.y1 || run[0] < me.x0 || run[0] + run[1] > me.x1) {
                p += 4 * (size_t)run[1];    /* not ours: a bug; cannot happen */
                continue;
            }
            float *dst = acc + 4 * ((size_t)y * W + (size_t)run[0]);
            for (int32_t x = 0; x < run[1]; x++, p += 4, dst += 4)
                if (!is_init(p, init))
                    memcpy(dst, p, 4 * sizeof(float));
        }
    }
done:
    free(sbuf);
    free(rbuf);
    free(cnt);
    return rc;
}
