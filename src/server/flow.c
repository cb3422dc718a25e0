/* Flow control and the link's measure (docs/protocol.md, "Flow control").
 *
 * A client that acknowledges the frames it has decoded ({"type": "ack",
 * "seq": N}, cumulative) has at most max_in_flight frames sent, queued or
 * rendering and not acknowledged; while every slot is taken the session's
 * worker applies what comes (sets coalesce) and holds its frame back
 * (session->deferred), and the ack that frees a slot makes the session
 * ready again, so the frame rendered then is of the latest state.  Frames
 * no longer wait in socket buffers: at most max_in_flight are anywhere
 * between the renderer and the client's decoder.
 *
 * From the acks the session measures its link: a delivery-rate sample per
 * ack (bytes acknowledged over the time they took, as TCP BBR's: the
 * larger of the send and the ack intervals), the bandwidth the largest of
 * the last SC_LINK_SAMPLES, the base round trip the least of the last
 * SC_LINK_RTTS round trips less their frames' transfer time.  Interactive
 * frames then get the finest link level (image scale and JPEG quality)
 * whose predicted bytes keep SC_FLOW_TARGET_FPS frames a second.
 *
 * Flow control is the client's choice: it starts with its first ack, and a
 * frame that stays unacknowledged for ack_timeout_ms while another waits
 * for its slot turns it off again until the next ack, so a client that
 * never acks (or stops) is served as before, never stalled. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "server/internal.h"

/* Bytes per pixel relative to level 0 (JPEG at the session's quality, 85 by
 * default), measured on the lit brain (ch2, ea + Phong + mr-default,
 * 628x686 as the page asks for in a 1280x800 window, three views; the
 * spread was 0.05): a smaller image keeps its edges and so has more bytes
 * per pixel. */
const sc_link_level sc_srv_link_levels[SC_LINK_LEVELS] = {
    {1.0, 0, 1.0},
    {1.0, 60, 0.6},
    {0.5, 75, 0.95},
    {0.5, 50, 0.68},
    {0.25, 65, 1.2},
    {0.25, 50, 1.05},
};

/* Before anything was measured (the link is known but no interactive
 * frame was): level 0's bytes per pixel there (0.068-0.082) and a frame
 * header's bytes. */
#define SC_LINK_PRIOR_BPP 0.08
#define SC_LINK_PRIOR_OVERHEAD 800.0

int sc_srv_max_in_flight(const sc_server *srv)
{
    int n = srv->opt.max_in_flight;
    return n <= 0 ? SC_FLOW_IN_FLIGHT : n > SC_FLOW_IN_FLIGHT_MAX ? SC_FLOW_IN_FLIGHT_MAX : n;
}

int sc_srv_ack_timeout_ms(const sc_server *srv)
{
    return srv->opt.ack_timeout_ms > 0 ? srv->opt.ack_timeout_ms : SC_FLOW_ACK_TIMEOUT_MS;
}

json_t *sc_srv_flow_hello(const sc_server *srv)
{
    return json_pack("{s:b, s:i, s:i, s:f}", "ack", 1, "max_in_flight",
                     sc_srv_max_in_flight(srv), "ack_timeout_ms",
                     sc_srv_ack_timeout_ms(srv), "target_fps", SC_FLOW_TARGET_FPS);
}

void sc_srv_flow_init(session *s)
{
    s->link.last_level = -1;
}

int sc_srv_flow_blocked(const session *s)
{
    return s->acks && s->nflight + s->rendering >= sc_srv_max_in_flight(s->srv);
}

static void flight_remove(session *s, int i, int n)
{
    memmove(&s->flight[i], &s->flight[i + n],
            (size_t)(s->nflight - i - n) * sizeof s->flight[0]);
    s->nflight -= n;
}

void sc_srv_flow_queued(session *s, const sc_msg *old, const sc_msg *m)
{
    sc_flight *f;
    if (old)   /* never sent: its slot is free again */
        for (int i = 0; i < s->nflight; i++)
            if (s->flight[i].seq == old->seq) {
                flight_remove(s, i, 1);
                break;
            }
    if (s->nflight == SC_FLOW_TRACK) {   /* a client without acks: forget the oldest */
        if (s->flight[0].seq > s->flow_forgot)
            s->flow_forgot = s->flight[0].seq;
        flight_remove(s, 0, 1);
    }
    f = &s->flight[s->nflight++];
    memset(f, 0, sizeof *f);
    f->seq = m->seq;
    f->bytes = m->len;
    f->image = m->image;
    f->link = m->link;
    f->pixels = m->pixels;
}

void sc_srv_flow_sent(session *s, const sc_msg *m, uint64_t now)
{
    sc_link *l = &s->link;
    int others = 0;
    for (int i = 0; i < s->nflight; i++)
        others += s->flight[i].sent != 0;
    for (int i = s->nflight - 1; i >= 0; i--) {
        sc_flight *f = &s->flight[i];
        if (f->seq != m->seq)
            continue;
        f->sent = now;
        f->prior_delivered = l->delivered;
        f->app_limited = !others || !l->delivered_time;
        f->prior_time = f->app_limited ? now : l->delivered_time;
        f->first_sent = f->app_limited ? now : l->delivered_sent;
        break;
    }
}

/* The sent frames' seqs, for an error message. */
static void in_flight_list(const session *s, char *buf, size_t size)
{
    size_t n = 0;
    buf[0] = '\0';
    for (int i = 0; i < s->nflight && n + 24 < size; i++)
        if (s->flight[i].sent)
            n += (size_t)snprintf(buf + n, size - n, "%s%llu", n ? ", " : "",
                                  (unsigned long long)s->flight[i].seq);
    if (!n)
        snprintf(buf, size, "none");
}

int sc_srv_on_ack(session *s, json_t *msg, json_t *id)
{
    sc_server *srv = s->srv;
    json_t *v = json_object_get(msg, "seq");
    uint64_t now = sc_now_ns(), seq, bytes = 0;
    char list[200];
    int found = -1;
    if (!json_is_integer(v) || json_integer_value(v) < 1) {
        sc_srv_send_error(s, "bad_field", id, "ack: 'seq' must be the integer seq "
                          "of a frame received (>= 1)");
        return -1;
    }
    seq = (uint64_t)json_integer_value(v);
    pthread_mutex_lock(&srv->lock);
    for (int i = 0; i < s->nflight; i++)
        if (s->flight[i].seq == seq && s->flight[i].sent)
            found = i;
    if (found < 0 && seq <= s->flow_forgot) {
        /* a frame sent while acks were off (or late) and no longer
         * tracked: it was sent, so its ack is no error; it changes nothing */
        pthread_mutex_unlock(&srv->lock);
        return 0;
    }
    if (found < 0) {
        in_flight_list(s, list, sizeof list);
        pthread_mutex_unlock(&srv->lock);
        sc_srv_send_error(s, "bad_field", id, "ack: seq %llu is not a frame sent "
                          "and not yet acknowledged (those: %s)",
                          (unsigned long long)seq, list);
        return -1;
    }
    {
        sc_link *l = &s->link;
        sc_flight f = s->flight[found];
        double rtt = (double)(now - f.sent) / 1e9, rate = 0, interval;
        for (int i = 0; i <= found; i++)   /* cumulative: the earlier ones too */
            bytes += s->flight[i].bytes;
        l->delivered += bytes;
        interval = (double)(f.sent - f.first_sent) / 1e9;
        if ((double)(now - f.prior_time) / 1e9 > interval)
            interval = (double)(now - f.prior_time) / 1e9;
        if (interval > 0)
            rate = (double)(l->delivered - f.prior_delivered) / interval;
        /* a sample of an idle link says little (its round trip is in it):
         * taken only when it is more than the estimate */
        if (f.app_limited && rate <= sc_srv_link_rate(l))
            rate = 0;
        sc_srv_link_measure(l, &f, rtt, rate);
        l->delivered_time = now;
        l->delivered_sent = f.sent;
        flight_remove(s, 0, found + 1);
    }
    s->acks = 1;
    if (s->deferred && !sc_srv_flow_blocked(s))
        sc_srv_make_ready(s);
    pthread_mutex_unlock(&srv->lock);
    return 0;
}

uint64_t sc_srv_flow_deadline(const session *s)
{
    if (!s->acks || !s->deferred || !sc_srv_flow_blocked(s))
        return 0;
    for (int i = 0; i < s->nflight; i++)
        if (s->flight[i].sent)
            return s->flight[i].sent +
                   (uint64_t)sc_srv_ack_timeout_ms(s->srv) * 1000000u;
    return 0;   /* only queued frames: the connection is what waits */
}

void sc_srv_flow_expire(session *s)
{
    s->acks = 0;   /* until the client's next ack */
}

/* ---- the link's measure ------------------------------------------------ */

void sc_srv_link_measure(sc_link *l, const sc_flight *f, double rtt_s, double rate)
{
    if (rate > 0)
        l->rate[l->nrate++ % SC_LINK_SAMPLES] = rate;
    l->rtt[l->nrtt % SC_LINK_RTTS] = rtt_s;
    l->rtt_bytes[l->nrtt % SC_LINK_RTTS] = (double)f->bytes;
    l->nrtt++;
    if (f->link >= 0 && f->link < SC_LINK_LEVELS && f->pixels > 0 &&
        f->image <= f->bytes) {
        double bpp = (double)f->image / f->pixels;
        l->bpp[f->link] = bpp;
        l->last_bpp = bpp;
        l->overhead = (double)(f->bytes - f->image);
        l->last_level = f->link;
    }
}

double sc_srv_link_rate(const sc_link *l)
{
    double r = 0;
    int n = l->nrate < SC_LINK_SAMPLES ? l->nrate : SC_LINK_SAMPLES;
    for (int i = 0; i < n; i++)
        r = l->rate[i] > r ? l->rate[i] : r;
    return r;
}

double sc_srv_link_base_rtt(const sc_link *l)
{
    double rate = sc_srv_link_rate(l), base = INFINITY;
    int n = l->nrtt < SC_LINK_RTTS ? l->nrtt : SC_LINK_RTTS;
    for (int i = 0; i < n; i++) {
        double d = l->rtt[i] - (rate > 0 ? l->rtt_bytes[i] / rate : 0);
        base = d < base ? d : base;
    }
    return n && base > 0 ? base : 0;
}

static double level_pixels(int level, int w, int h)
{
    double s = sc_srv_link_levels[level].scale;
    long sw = lround(w * s), sh = lround(h * s);
    return (double)(sw < 1 ? 1 : sw) * (double)(sh < 1 ? 1 : sh);
}

int sc_srv_link_choose(const sc_link *l, int w, int h, int in_flight, double fps,
                       double render_s, int current)
{
    double rate = sc_srv_link_rate(l), budget, cycle;
    if (rate <= 0 || fps <= 0)
        return 0;   /* not measured: the session's own size and quality */
    if (render_s > 0 && 1.0 / render_s < fps)
        fps = 1.0 / render_s;   /* the renderer's own rate: fewer bytes would not help */
    /* a slot is held from the render to the ack: render, base round trip
     * and transfer; in_flight of them must take 1/fps each, and the link
     * must carry fps frames a second */
    budget = 1.0 / fps;
    cycle = in_flight / fps - sc_srv_link_base_rtt(l) - render_s;
    if (cycle < budget)
        budget = cycle;
    budget *= rate;   /* bytes a frame may have */
    for (int j = 0; j < SC_LINK_LEVELS; j++) {
        double bpp = l->bpp[j];
        if (bpp <= 0)
            bpp = l->last_level >= 0
                      ? l->last_bpp * sc_srv_link_levels[j].bpp /
                            sc_srv_link_levels[l->last_level].bpp
                      : SC_LINK_PRIOR_BPP * sc_srv_link_levels[j].bpp;
        double need = (l->last_level >= 0 ? l->overhead : SC_LINK_PRIOR_OVERHEAD) +
                      bpp * level_pixels(j, w, h);
        /* finer than now only with room to spare: no see-saw between two */
        if (need <= (j < current ? 0.8 : 1.0) * budget)
            return j;
    }
    return SC_LINK_LEVELS - 1;
}

void sc_srv_link_apply(int level, sc_render_options *ro, int *quality)
{
    const sc_link_level *L = &sc_srv_link_levels[level];
    if (L->quality && L->quality < *quality)
        *quality = L->quality;
    if (L->scale < 1) {
        long w = lround(ro->width * L->scale), h = lround(ro->height * L->scale);
        ro->width = w < 1 ? 1 : (int)w;
        ro->height = h < 1 ? 1 : (int)h;
        if (ro->zoom > 0)   /* pixels per unit: the same picture, smaller */
            ro->zoom *= L->scale;
    }
}

void sc_srv_link_forget(sc_link *l)
{
    memset(l->bpp, 0, sizeof l->bpp);
}
