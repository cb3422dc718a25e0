/* Compositing the mpi-bricks engine's partial images (mpi_composite.h).
 *
 * Direct-send: every rank sends the bounding rectangle of the pixels it
 * touched; rank 0 receives them one brick at a time in depth order and
 * folds them into one accumulator image: `over` (premultiplied, front to
 * back) for ea, max for mip, min (and the "ray met the volume" flag: max)
 * for minip, sum for xray and average (both channels).
 *
 * Binary swap over nb bricks in depth order with footprints foot[brick]:
 * P = the largest power of two <= nb; the first e = nb − P pairs of depth
 * neighbours (positions 2i, 2i+1) are folded first (2i+1 sends its
 * footprint to 2i), so the P participants v = 0..P−1 hold contiguous runs
 * of the depth order.  In round r, v and v ^ 2^r hold the same region (the
 * whole image halved r times, across its longer side each time); the one
 * with bit r clear keeps the first half and is in front.  t[r·P + v]: the
 * pixels participant v holds that are not acc_init (a bounding rectangle)
 * before round r; t[rounds·P + v] is what it sends rank 0 at the end.
 * Every rank computes the same plan. */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "engine/engine.h"
#include "engine/mpi_composite.h"
#include "engine/mpi_runtime.h"
#include "core/alloc.h"

void sc_mpi_fold(sc_mode mode, float stop, int64_t n, float *r, const float *p)
{
    for (int64_t i = 0; i < n; i++, r += 4, p += 4) {
        switch (mode) {
        case SC_MODE_EA: {
            if (r[3] >= stop)
                break;               /* the serial ray terminated here */
            float t = 1.0f - r[3];
            r[0] += t * p[0];
            r[1] += t * p[1];
            r[2] += t * p[2];
            r[3] += t * p[3];
            break;
        }
        case SC_MODE_MIP:
            if (p[0] > r[0])
                r[0] = p[0];
            break;
        case SC_MODE_MINIP:
            if (p[0] < r[0])
                r[0] = p[0];
            if (p[1] > r[1])
                r[1] = p[1];
            break;
        default:                     /* xray, average: sums */
            r[0] += p[0];
            r[1] += p[1];
            r[2] += p[2];
            r[3] += p[3];
        }
    }
}

static sc_mpi_composite g_composite = SC_MPI_COMPOSITE_AUTO;

void sc_mpi_set_composite(sc_mpi_composite how)
{
    g_composite = how;
}

/* Collective, once per process: whether any node runs more ranks than it
 * has cores (MPI_COMM_TYPE_SHARED groups the ranks of one node). */
static int oversubscribed(void)
{
    static int known = -1;
    if (known < 0) {
        long cores = sysconf(_SC_NPROCESSORS_ONLN);
        int over = cores > 0 && sc_mpi_runtime()->node_ranks() > cores;
        sc_mpi_allreduce(&over, 1, SC_MPI_INT, SC_MPI_MAX);
        known = over;
    }
    return known;
}

static int rempty(sc_mpi_rect r)
{
    return r.x1 <= r.x0 || r.y1 <= r.y0;
}

static int64_t rarea(sc_mpi_rect r)
{
    return rempty(r) ? 0 : (int64_t)(r.x1 - r.x0) * (r.y1 - r.y0);
}

static sc_mpi_rect rmeet(sc_mpi_rect a, sc_mpi_rect b)
{
    sc_mpi_rect r = {a.x0 > b.x0 ? a.x0 : b.x0, a.y0 > b.y0 ? a.y0 : b.y0,
               a.x1 < b.x1 ? a.x1 : b.x1, a.y1 < b.y1 ? a.y1 : b.y1};
    if (rempty(r))
        r.x0 = r.y0 = r.x1 = r.y1 = 0;
    return r;
}

static sc_mpi_rect rjoin(sc_mpi_rect a, sc_mpi_rect b)
{
    if (rempty(a))
        return b;
    if (rempty(b))
        return a;
    sc_mpi_rect r = {a.x0 < b.x0 ? a.x0 : b.x0, a.y0 < b.y0 ? a.y0 : b.y0,
               a.x1 > b.x1 ? a.x1 : b.x1, a.y1 > b.y1 ? a.y1 : b.y1};
    return r;
}

static void plan_free(sc_mpi_swap_plan *s)
{
    free(s->vb);
    free(s->t);
    memset(s, 0, sizeof *s);
}

/* The region participant v holds after `r` rounds, and the halves it
 * splits into in round r (keep: v's, give: its partner's). */
static sc_mpi_rect swap_region(const sc_mpi_swap_plan *s, int W, int H, int v, int r,
                               sc_mpi_rect *keep, sc_mpi_rect *give)
{
    sc_mpi_rect R = {0, 0, W, H};
    for (int q = 0; q <= r && q < s->rounds; q++) {
        sc_mpi_rect a = R, b = R;
        if (R.x1 - R.x0 >= R.y1 - R.y0)
            a.x1 = b.x0 = R.x0 + (R.x1 - R.x0) / 2;
        else
            a.y1 = b.y0 = R.y0 + (R.y1 - R.y0) / 2;
        int low = !((v >> q) & 1);
        if (q == r) {
            if (keep)
                *keep = low ? a : b;
            if (give)
                *give = low ? b : a;
            return R;
        }
        R = low ? a : b;
    }
    return R;
}

static int plan_make(sc_mpi_swap_plan *s, int nb, const sc_mpi_depth *ord,
                     const sc_mpi_rect *foot, int W, int H)
{
    memset(s, 0, sizeof *s);
    int P = 1, rounds = 0;
    while (P * 2 <= nb) {
        P *= 2;
        rounds++;
    }
    s->P = P;
    s->e = nb - P;
    s->rounds = rounds;
    if (!(s->vb = sc_malloc(sizeof *s->vb * (size_t)P)) ||
        !(s->t = sc_malloc(sizeof *s->t * (size_t)P * (size_t)(rounds + 1)))) {
        plan_free(s);
        return -1;
    }
    for (int v = 0; v < P; v++) {
        if (v < s->e) {
            s->vb[v] = ord[2 * v].b;
            s->t[v] = rjoin(foot[ord[2 * v].b], foot[ord[2 * v + 1].b]);
        } else {
            s->vb[v] = ord[v + s->e].b;
            s->t[v] = foot[ord[v + s->e].b];
        }
    }
    for (int r = 0; r < rounds; r++)
        for (int v = 0; v < P; v++) {
            sc_mpi_rect keep;
            swap_region(s, W, H, v, r, &keep, NULL);
            const sc_mpi_rect *t = s->t + (size_t)r * P;
            s->t[(size_t)(r + 1) * P + v] = rjoin(rmeet(t[v], keep),
                                                  rmeet(t[v ^ (1 << r)], keep));
        }
    return 0;
}

/* Per-rank pixels sent and received by both schemes, and their
 * critical paths (the AUTO rule): direct-send, everything rank 0
 * receives (and folds, one brick after another); binary swap, the
 * largest fold of the first step, plus each round's largest receive,
 * plus the final pixels rank 0 gathers at the end. */
static void plan_cost(const sc_mpi_swap_plan *s, int nb, const sc_mpi_depth *ord,
                      const sc_mpi_rect *foot, int W, int H, int out_w, int out_h, int swap,
                      int64_t *sent,
                      int64_t *recv, int64_t *cost_direct, int64_t *cost_swap)
{
    int64_t cd = 0, cs = 0, m;
    for (int b = 1; b < nb; b++)
        cd += rarea(foot[b]);
    *cost_direct = cd;
    for (int b = 0; b < nb; b++)
        sent[b] = recv[b] = 0;
    if (!swap)
        for (int b = 1; b < nb; b++) {
            sent[b] = rarea(foot[b]);
            recv[0] += sent[b];
        }
    m = 0;
    for (int i = 0; i < s->e; i++) {
        int64_t a = rarea(foot[ord[2 * i + 1].b]);
        if (swap) {
            sent[ord[2 * i + 1].b] += a;
            recv[ord[2 * i].b] += a;
        }
        m = a > m ? a : m;
    }
    cs = m;
    for (int r = 0; r < s->rounds; r++) {
        m = 0;
        for (int v = 0; v < s->P; v++) {
            sc_mpi_rect give;
            swap_region(s, W, H, v, r, NULL, &give);
            int64_t a = rarea(rmeet(s->t[(size_t)r * s->P + v], give));
            if (swap) {
                sent[s->vb[v]] += a;
                recv[s->vb[v ^ (1 << r)]] += a;
            }
            m = a > m ? a : m;
        }
        cs += m;
    }
    /* then no intermediate pixel goes to rank 0: each participant warps
     * its region (mpi_warp.c) and rank 0 gathers final pixels, 12 bytes a
     * pixel against the 16 here, about (P − 1)/P of the final image */
    cs += (int64_t)out_w * out_h * 3 / 4 * (s->P - 1) / s->P;
    *cost_swap = cs;
}

/* How a received chunk of rows meets this rank's pixels. */
enum { X_BEHIND, X_FRONT, X_COPY };

/* One step between this rank and its peers: sends the rows of `out` (a
 * rectangle of acc, row length W) to peer_out and receives the rows of
 * `in` from peer_in (−1: none), in chunks of whole rows of at most cap
 * pixels (the k-th chunk of each side in one MPI_Sendrecv; both sides
 * know both rectangles, so they agree on the number of messages).  Each
 * received chunk is folded behind acc's pixels (X_BEHIND: this rank is in
 * front), in front of them (X_FRONT), or copied into dst (X_COPY). */
static void xfer(int tag, int peer_out, sc_mpi_rect out, int peer_in, sc_mpi_rect in,
                 float *acc, float *dst, int W, float *sbuf, float *rbuf, int64_t cap,
                 int how, sc_mode mode, float stop, unsigned long long *sent)
{
    const int wo = out.x1 - out.x0, wi = in.x1 - in.x0;
    const int ho = peer_out >= 0 && !rempty(out) ? out.y1 - out.y0 : 0;
    const int hi = peer_in >= 0 && !rempty(in) ? in.y1 - in.y0 : 0;
    const int ro = ho ? (int)(cap / wo > 0 ? cap / wo : 1) : 1;
    const int ri = hi ? (int)(cap / wi > 0 ? cap / wi : 1) : 1;
    const int no = (ho + ro - 1) / ro, ni = (hi + ri - 1) / ri, n = no > ni ? no : ni;
    for (int k = 0; k < n; k++) {
        int so = 0, si = 0;
        if (k < no) {
            int r0 = k * ro, nr = ho - r0 < ro ? ho - r0 : ro;
            for (int r = 0; r < nr; r++)   /* memmove: direct-send packs in acc */
                memmove(sbuf + 4 * (size_t)r * wo,
                       acc + 4 * ((size_t)(out.y0 + r0 + r) * W + (size_t)out.x0),
                       sizeof(float) * 4 * (size_t)wo);
            so = nr * wo * 4;
            *sent += (unsigned long long)so * sizeof(float);
        }
        if (k < ni) {
            int r0 = k * ri, nr = hi - r0 < ri ? hi - r0 : ri;
            si = nr * wi * 4;
        }
        if (so && si)
            sc_mpi_runtime()->sendrecv(sbuf, so, peer_out, rbuf, si, peer_in, tag,
                                       sizeof(float));
        else if (so)
            sc_mpi_send(sbuf, so, sizeof(float), peer_out, tag);
        else if (si)
            sc_mpi_recv(rbuf, si, sizeof(float), peer_in, tag);
        if (!si)
            continue;
        const int r0 = k * ri, nr = si / (wi * 4);
        for (int r = 0; r < nr; r++) {
            float *got = rbuf + 4 * (size_t)r * wi;
            size_t at = 4 * ((size_t)(in.y0 + r0 + r) * W + (size_t)in.x0);
            if (how == X_COPY) {
                memcpy(dst + at, got, sizeof(float) * 4 * (size_t)wi);
            } else if (how == X_BEHIND) {
                sc_mpi_fold(mode, stop, wi, acc + at, got);
            } else {
                sc_mpi_fold(mode, stop, wi, got, acc + at);
                memcpy(acc + at, got, sizeof(float) * 4 * (size_t)wi);
            }
        }
    }
}

int sc_mpi_composite_begin(sc_context *ctx, sc_mpi_compositor *c)
{
    const int nb = c->nb, W = c->W, H = c->H, rank = sc_mpi_rank(), worker = rank < nb;
    const int64_t npix = (int64_t)W * H;
    int rc = SC_OK;

    c->swap = 0;
    if (!(c->bsent = sc_calloc((size_t)nb, sizeof *c->bsent)) ||
        !(c->brecv = sc_calloc((size_t)nb, sizeof *c->brecv)) ||
        plan_make(&c->plan, nb, c->order, c->foot, W, H))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for the compositing plan");
    if (!rc) {
        plan_cost(&c->plan, nb, c->order, c->foot, W, H, c->out_w, c->out_h, 0, c->bsent, c->brecv, &c->cost_d,
                  &c->cost_s);
        /* AUTO: with a core per rank, the scheme with fewer bytes on its
         * critical path; on a node with more ranks than cores the ranks'
         * work is serialised anyway and the total counts, which is always
         * direct-send's (every footprint pixel moves once) */
        int64_t ts = 0;
        if (g_composite == SC_MPI_COMPOSITE_AUTO && oversubscribed()) {
            plan_cost(&c->plan, nb, c->order, c->foot, W, H, c->out_w, c->out_h, 1, c->bsent, c->brecv,
                      &c->cost_d, &c->cost_s);
            for (int b = 0; b < nb; b++)
                ts += c->bsent[b];
            c->cost_s = ts;     /* direct: its total is its critical path */
            plan_cost(&c->plan, nb, c->order, c->foot, W, H, c->out_w, c->out_h, 0, c->bsent, c->brecv,
                      &c->cost_d, &ts);
        }
        c->swap = nb > 1 && (g_composite == SC_MPI_COMPOSITE_SWAP ||
                             (g_composite == SC_MPI_COMPOSITE_AUTO && c->cost_s < c->cost_d));
        if (c->swap)
            plan_cost(&c->plan, nb, c->order, c->foot, W, H, c->out_w, c->out_h, 1, c->bsent, c->brecv,
                      &c->cost_d, &c->cost_s);
    }
    /* buffers: direct-send, rank 0 folds into res what it receives in tmp
     * (the whole image); binary swap, every brick's rank a send and a
     * receive buffer of at most half the image (the first round's
     * region) */
    c->cap = c->swap ? ((int64_t)(W > H ? (W + 1) / 2 : W) * (W > H ? H : (H + 1) / 2)) +
                           W + H : npix;
    if (c->cap > (1 << 24))
        c->cap = 1 << 24;
    if (!rc && rank == 0 && !c->swap && !(c->res = sc_malloc(sizeof(float) * 4 * (size_t)npix)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory compositing a %dx%d intermediate "
                      "image", W, H);
    if (!rc && (c->swap ? worker : rank == 0) &&
        !(c->tmp = sc_malloc(sizeof(float) * 4 * (size_t)c->cap)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory compositing a %dx%d intermediate "
                      "image", W, H);
    if (!rc && c->swap && worker && !(c->sbuf = sc_malloc(sizeof(float) * 4 * (size_t)c->cap)))
        rc = sc_error(ctx, SC_ENOMEM, "out of memory for the binary-swap buffers of a "
                      "%dx%d intermediate image", W, H);
    return rc;
}

/* Direct-send: each brick's footprint to rank 0, folded there in depth
 * order. */
static void run_direct(sc_mpi_compositor *c, float *acc, sc_mpi_rect mine,
                       unsigned long long *sent)
{
    const int rank = sc_mpi_rank(), W = c->W;
    if (rank != 0 && rank < c->nb) {
        xfer(202, 0, mine, -1, mine, acc, NULL, W, acc, NULL, c->cap, X_COPY, c->mode,
             c->stop, sent);
        return;
    }
    if (rank != 0)
        return;
    for (int i = 0; i < c->nb; i++) {
        const int b = c->order[i].b;
        if (b == 0) {
            for (int r = mine.y0; r < mine.y1; r++) {
                size_t at = 4 * ((size_t)r * W + (size_t)mine.x0);
                sc_mpi_fold(c->mode, c->stop, mine.x1 - mine.x0, c->res + at, acc + at);
            }
            continue;
        }
        xfer(202, -1, c->foot[b], b, c->foot[b], c->res, NULL, W, NULL, c->tmp, c->cap,
             X_BEHIND, c->mode, c->stop, sent);
    }
}

/* Binary swap (the plan): fold the extra ranks into their depth
 * neighbours, swap halves log2 P times; each participant's region stays
 * in its acc (the distributed warp takes it from there). */
static void run_swap(sc_mpi_compositor *c, float *acc, sc_mpi_rect mine,
                     unsigned long long *sent)
{
    const int rank = sc_mpi_rank(), W = c->W, H = c->H;
    const sc_mpi_depth *order = c->order;
    const sc_mpi_swap_plan *plan = &c->plan;
    const sc_mode mode = c->mode;
    const float stop = c->stop;
    float *sbuf = c->sbuf, *tmp = c->tmp;
    int pos = 0;
    while (order[pos].b != rank)
        pos++;
    int v = -1;
    if (pos < 2 * plan->e) {
        if (pos % 2)
            xfer(210, order[pos - 1].b, mine, -1, mine, acc, NULL, W, sbuf, tmp, c->cap,
                 X_BEHIND, mode, stop, sent);
        else {
            v = pos / 2;
            const int from = order[pos + 1].b;
            xfer(210, -1, mine, from, c->foot[from], acc, NULL, W, sbuf, tmp, c->cap,
                 X_BEHIND, mode, stop, sent);
        }
    } else {
        v = pos - plan->e;
    }
    for (int r = 0; v >= 0 && r < plan->rounds; r++) {
        const int u = v ^ (1 << r), peer = plan->vb[u];
        sc_mpi_rect keep, give;
        swap_region(plan, W, H, v, r, &keep, &give);
        const sc_mpi_rect *t = plan->t + (size_t)r * plan->P;
        xfer(211 + r, peer, rmeet(t[v], give), peer, rmeet(t[u], keep), acc, NULL, W, sbuf,
             tmp, c->cap, (v >> r) & 1 ? X_FRONT : X_BEHIND, mode, stop, sent);
    }
}

void sc_mpi_composite_run(sc_mpi_compositor *c, const float *init, float *acc,
                          sc_mpi_rect mine, uint64_t *sent)
{
    unsigned long long s = 0;
    if (sc_mpi_rank() == 0 && !c->swap)
        sc_acc_clear(NULL, c->res, (int64_t)c->W * c->H, init);
    if (!c->swap)
        run_direct(c, acc, mine, &s);
    else if (sc_mpi_rank() < c->nb)
        run_swap(c, acc, mine, &s);
    *sent += s;
}

void sc_mpi_composite_owned(const sc_mpi_compositor *c, int size, sc_mpi_rect *own)
{
    for (int q = 0; q < size; q++)
        own[q] = (sc_mpi_rect){0, 0, 0, 0};
    if (!c->swap) {
        own[0] = (sc_mpi_rect){0, 0, c->W, c->H};
        return;
    }
    for (int v = 0; v < c->plan.P; v++) {
        sc_mpi_rect keep = {0, 0, c->W, c->H};
        if (c->plan.rounds)
            swap_region(&c->plan, c->W, c->H, v, c->plan.rounds - 1, &keep, NULL);
        own[c->plan.vb[v]] = keep;
    }
}

void sc_mpi_composite_record(const sc_mpi_compositor *c, double ms,
                             sc_mpi_composite_report *out)
{
    sc_mpi_composite_report r;
    memset(&r, 0, sizeof r);
    r.scheme = c->swap ? SC_MPI_COMPOSITE_SWAP : SC_MPI_COMPOSITE_DIRECT;
    r.bricks = c->nb;
    r.rounds = c->swap ? c->plan.rounds : 0;
    for (int b = 0; b < c->nb; b++) {
        uint64_t sb = 16 * (uint64_t)c->bsent[b], rb = 16 * (uint64_t)c->brecv[b];
        r.sent_bytes += sb;
        if (sb > r.max_sent_bytes)
            r.max_sent_bytes = sb;
        if (rb > r.max_recv_bytes)
            r.max_recv_bytes = rb;
    }
    r.cost_direct = 16 * (uint64_t)c->cost_d;
    r.cost_swap = 16 * (uint64_t)c->cost_s;
    r.ms = ms;
    *out = r;
}

void sc_mpi_composite_end(sc_mpi_compositor *c)
{
    free(c->res);
    free(c->tmp);
    free(c->sbuf);
    free(c->bsent);
    free(c->brecv);
    plan_free(&c->plan);
    c->res = c->tmp = c->sbuf = NULL;
    c->bsent = c->brecv = NULL;
}
