/* Flow control and link levels (docs/protocol.md, "Flow control"), on a
 * server without a network (src/server/offline.c): the same session code
 * and queues as a served connection, the frames "sent" when taken from the
 * session's queue, the acks fed as the client's messages.
 *
 * - hello announces acks, the in-flight limit and the ack timeout;
 * - a client that never acks gets every frame, as before (no limit);
 * - acks are untrusted: no seq, a seq of the wrong type, 0, a frame never
 *   rendered, one rendered but not sent, one already acknowledged: one
 *   bad_field error each, and the session goes on;
 * - with acks, at most max_in_flight frames are unacknowledged; what comes
 *   meanwhile renders nothing, and the ack that frees a slot renders one
 *   frame, of the latest state; acks are cumulative;
 * - a frame unacknowledged for ack_timeout_ms while another waits turns
 *   flow control off: the waiting frame comes; the next ack turns it on;
 * - a link measured slow gets interactive frames smaller and coarser
 *   (scale, size and jpeg_quality in the header), the still at full size;
 * - the rule that picks the link level, case by case. */
#define _DEFAULT_SOURCE
#include <jansson.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "server/internal.h"
#include "testutil.h"

/* What the session sends now, in order: text messages (errors counted)
 * and frames (their headers). */
typedef struct sent {
    int errors, frames, texts;
    json_t *hdr[32];       /* the frames' headers */
    char error[512];       /* the last error's message */
} sent;

static void sent_free(sent *t)
{
    for (int i = 0; i < t->frames && i < 32; i++)
        json_decref(t->hdr[i]);
    memset(t, 0, sizeof *t);
}

static sent drain(session *s)
{
    sent t;
    sc_msg *m;
    memset(&t, 0, sizeof t);
    while ((m = sc_srv_offline_next(s))) {
        const unsigned char *p = m->buf + LWS_PRE;
        if (m->binary && m->len >= 8 && !memcmp(p, "SCF1", 4)) {
            uint32_t hl = (uint32_t)p[4] | (uint32_t)p[5] << 8 |
                          (uint32_t)p[6] << 16 | (uint32_t)p[7] << 24;
            if (t.frames < 32)
                t.hdr[t.frames] = json_loadb((const char *)p + 8, hl, 0, NULL);
            t.frames++;
        } else if (!m->binary) {
            json_t *o = json_loadb((const char *)p, m->len, 0, NULL);
            const char *type = json_string_value(json_object_get(o, "type"));
            t.texts++;
            if (type && !strcmp(type, "error")) {
                t.errors++;
                snprintf(t.error, sizeof t.error, "%s: %s",
                         json_string_value(json_object_get(o, "code")),
                         json_string_value(json_object_get(o, "message")));
            }
            json_decref(o);
        }
        free(m);
    }
    return t;
}

static void say(session *s, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void say(session *s, const char *fmt, ...)
{
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    sc_srv_offline_text(s, buf, strlen(buf));
}

static json_int_t hdr_int(json_t *h, const char *key)
{
    return json_integer_value(json_object_get(h, key));
}

/* A session with a small phantom open and its first frames taken (not
 * acknowledged). */
static session *open_session(sc_server *srv, json_t **hello)
{
    session *s = sc_srv_offline_session(srv);
    sc_msg *m;
    if (!s)
        return NULL;
    m = sc_srv_offline_next(s);   /* hello */
    if (hello)
        *hello = m ? json_loadb((const char *)m->buf + LWS_PRE, m->len, 0, NULL) : NULL;
    free(m);
    say(s, "{\"type\":\"set\",\"size\":[48,40],\"interactive\":true}");
    say(s, "{\"type\":\"open\",\"id\":1,\"name\":\"demo:shepp-logan:24\"}");
    sc_srv_offline_work(srv, 0);
    return s;
}

static sc_server *offline(int ack_timeout_ms)
{
    sc_context ctx = {0};
    sc_server_options o = {0};
    sc_server *srv = NULL;
    o.still_ms = 60000;   /* stills only when asked (sc_srv_offline_work) */
    o.ack_timeout_ms = ack_timeout_ms;
    TU_OK(&ctx, sc_srv_offline_create(&ctx, &o, &srv));
    return srv;
}

static void check_hello_and_no_acks(void)
{
    sc_server *srv = offline(0);
    json_t *hello = NULL, *flow;
    session *s = srv ? open_session(srv, &hello) : NULL;
    sent t;
    int frames = 0;
    if (!s) {
        sc_server_destroy(&srv);
        return;
    }
    flow = json_object_get(hello, "flow");
    TU_CHECK(json_is_true(json_object_get(flow, "ack")) &&
             json_integer_value(json_object_get(flow, "max_in_flight")) == SC_FLOW_IN_FLIGHT &&
             json_integer_value(json_object_get(flow, "ack_timeout_ms")) == SC_FLOW_ACK_TIMEOUT_MS,
             "hello.flow: ack, max_in_flight %d, ack_timeout_ms %d", SC_FLOW_IN_FLIGHT,
             SC_FLOW_ACK_TIMEOUT_MS);
    json_decref(hello);
    t = drain(s);
    frames += t.frames;
    sent_free(&t);
    /* a client that never acks: every change still gets its frame */
    for (int i = 0; i < 8; i++) {
        say(s, "{\"type\":\"set\",\"id\":%d,\"view\":[%d,10,0]}", 10 + i, 10 * i);
        sc_srv_offline_work(srv, 0);
        t = drain(s);
        frames += t.frames;
        TU_CHECK(t.frames == 1 && hdr_int(t.hdr[0], "id") == 10 + i &&
                 json_real_value(json_object_get(t.hdr[0], "scale")) == 1.0,
                 "no acks: set %d got %d frames", i, t.frames);
        sent_free(&t);
    }
    TU_CHECK(frames == 9, "no acks: %d frames for open + 8 sets", frames);
    /* past SC_FLOW_TRACK frames without an ack, the server forgets the
     * oldest: their late acks (a client whose acks were delayed) are no
     * error, an ack of a frame never sent still is */
    json_int_t first = 0, last = 0;
    for (int i = 0; i < SC_FLOW_TRACK; i++) {
        say(s, "{\"type\":\"set\",\"id\":%d,\"view\":[%d,20,0]}", 30 + i, 10 * i);
        sc_srv_offline_work(srv, 0);
        t = drain(s);
        if (t.frames) {
            last = hdr_int(t.hdr[t.frames - 1], "seq");
            first = first ? first : hdr_int(t.hdr[0], "seq");
        }
        sent_free(&t);
    }
    say(s, "{\"type\":\"ack\",\"seq\":%lld}", (long long)first - 9);
    t = drain(s);
    TU_CHECK(t.texts == 0 && t.errors == 0, "the late ack of a forgotten frame: %d "
             "messages, '%s' (expected none)", t.texts, t.errors ? t.error : "");
    sent_free(&t);
    say(s, "{\"type\":\"ack\",\"seq\":%lld}", (long long)last);
    t = drain(s);
    TU_CHECK(t.texts == 0 && t.errors == 0, "the ack of the newest frame: %d messages",
             t.texts);
    sent_free(&t);
    sc_srv_offline_close(s);
    sc_server_destroy(&srv);
}

/* One bad ack: exactly one bad_field error naming what is wrong. */
static void bad_ack(session *s, const char *text, const char *part)
{
    sent t;
    sc_srv_offline_text(s, text, strlen(text));
    t = drain(s);
    TU_CHECK(t.errors == 1 && t.texts == 1 && !strncmp(t.error, "bad_field: ", 11) &&
             strstr(t.error, part),
             "%s: %d errors, %d messages, '%s' (expected one bad_field with '%s')",
             text, t.errors, t.texts, t.error, part);
    sent_free(&t);
}

static void check_bad_acks(void)
{
    sc_server *srv = offline(0);
    session *s = srv ? open_session(srv, NULL) : NULL;
    sent t;
    json_int_t seq;
    char text[128];
    if (!s) {
        sc_server_destroy(&srv);
        return;
    }
    t = drain(s);
    seq = t.frames ? hdr_int(t.hdr[t.frames - 1], "seq") : 0;
    TU_CHECK(t.frames == 1 && seq >= 1, "open: %d frames", t.frames);
    sent_free(&t);
    bad_ack(s, "{\"type\":\"ack\"}", "'seq' must be the integer seq");
    bad_ack(s, "{\"type\":\"ack\",\"seq\":\"1\"}", "'seq' must be the integer seq");
    bad_ack(s, "{\"type\":\"ack\",\"seq\":1.5}", "'seq' must be the integer seq");
    bad_ack(s, "{\"type\":\"ack\",\"seq\":0}", "(>= 1)");
    bad_ack(s, "{\"type\":\"ack\",\"seq\":-3}", "(>= 1)");
    bad_ack(s, "{\"type\":\"ack\",\"seq\":9999999999999}", "is not a frame sent");
    /* rendered, not sent yet: the client cannot have decoded it */
    say(s, "{\"type\":\"set\",\"id\":2,\"view\":[5,5,0]}");
    sc_srv_offline_work(srv, 0);
    snprintf(text, sizeof text, "{\"type\":\"ack\",\"seq\":%lld}", (long long)seq + 1);
    bad_ack(s, text, "is not a frame sent and not yet acknowledged");
    /* that drained it: now sent; acked once, then not again */
    snprintf(text, sizeof text, "{\"type\":\"ack\",\"seq\":%lld}", (long long)seq + 1);
    sc_srv_offline_text(s, text, strlen(text));
    t = drain(s);
    TU_CHECK(t.texts == 0 && t.frames == 0, "a good ack is not answered (%d messages)",
             t.texts);
    sent_free(&t);
    bad_ack(s, text, "not yet acknowledged");
    /* cumulative: the ack of seq + 1 covered seq */
    snprintf(text, sizeof text, "{\"type\":\"ack\",\"seq\":%lld}", (long long)seq);
    bad_ack(s, text, "(those: none)");
    say(s, "{\"type\":\"ping\",\"id\":7}");
    t = drain(s);
    TU_CHECK(t.texts == 1 && !t.errors, "the session answers after bad acks");
    sent_free(&t);
    sc_srv_offline_close(s);
    sc_server_destroy(&srv);
}

/* With acks on: W frames unacknowledged; then sets render nothing until an
 * ack, which renders the latest state only. */
/* A session with acks on (its open's frame acknowledged) and every slot
 * taken by a set's frame (ids from *id on): their seqs in seqs.  NULL
 * (with *srv destroyed) when the session cannot be had. */
static session *fill_window(sc_server **srv, json_int_t seqs[SC_FLOW_IN_FLIGHT], int *id)
{
    session *s;
    sent t;
    json_int_t first;
    *srv = offline(0);
    s = *srv ? open_session(*srv, NULL) : NULL;
    if (!s) {
        sc_server_destroy(srv);
        return NULL;
    }
    t = drain(s);
    first = t.frames ? hdr_int(t.hdr[0], "seq") : 0;
    sent_free(&t);
    say(s, "{\"type\":\"ack\",\"seq\":%lld}", (long long)first);   /* acks on */
    for (int i = 0; i < SC_FLOW_IN_FLIGHT; i++) {
        say(s, "{\"type\":\"set\",\"id\":%d,\"view\":[%d,0,0]}", ++*id, 20 * i);
        sc_srv_offline_work(*srv, 0);
        t = drain(s);
        TU_CHECK(t.frames == 1, "slot %d: %d frames", i, t.frames);
        seqs[i] = t.frames ? hdr_int(t.hdr[0], "seq") : 0;
        sent_free(&t);
    }
    return s;
}

/* A still held back for a slot yields to a change that comes before the
 * slot frees: the freed slot carries an interactive frame of the new
 * state (small, cheap on a slow link), and the still follows it. */
static void check_still_yields(void)
{
    sc_server *srv;
    sent t;
    json_int_t seqs[SC_FLOW_IN_FLIGHT];
    int id = 200;
    session *s = fill_window(&srv, seqs, &id);
    if (!s)
        return;
    sc_srv_offline_work(srv, 1);   /* the still is due: held back, no slot */
    t = drain(s);
    TU_CHECK(t.frames == 0, "the still waits for a slot (%d frames)", t.frames);
    sent_free(&t);
    say(s, "{\"type\":\"set\",\"id\":%d,\"view\":[77,0,0]}", ++id);
    sc_srv_offline_work(srv, 0);
    say(s, "{\"type\":\"ack\",\"seq\":%lld}", (long long)seqs[0]);
    sc_srv_offline_work(srv, 0);
    t = drain(s);
    TU_CHECK(t.frames == 1 && hdr_int(t.hdr[0], "id") == id &&
             !strcmp(json_string_value(json_object_get(t.hdr[0], "quality")), "interactive"),
             "a change after a held-back still: the freed slot renders it interactive "
             "(%d frames, %s)", t.frames,
             t.frames ? json_string_value(json_object_get(t.hdr[0], "quality")) : "-");
    json_int_t last = t.frames ? hdr_int(t.hdr[0], "seq") : 0;
    sent_free(&t);
    say(s, "{\"type\":\"ack\",\"seq\":%lld}", (long long)last);
    sc_srv_offline_work(srv, 1);
    t = drain(s);
    TU_CHECK(t.frames == 1 && hdr_int(t.hdr[0], "id") == id &&
             !strcmp(json_string_value(json_object_get(t.hdr[0], "quality")), "still"),
             "then the still of that state (%d frames)", t.frames);
    sent_free(&t);
    sc_srv_offline_close(s);
    sc_server_destroy(&srv);
}

static void check_window(void)
{
    sc_server *srv;
    sent t;
    json_int_t seqs[SC_FLOW_IN_FLIGHT];
    int id = 100;
    session *s = fill_window(&srv, seqs, &id);
    if (!s)
        return;
    /* every slot taken: changes are applied, nothing rendered */
    for (int i = 0; i < 5; i++) {
        say(s, "{\"type\":\"set\",\"id\":%d,\"view\":[%d,33,0]}", ++id, 100 + i);
        sc_srv_offline_work(srv, 0);
        t = drain(s);
        TU_CHECK(t.frames == 0 && t.texts == 0, "window full: set %d got %d frames",
                 i, t.frames);
        sent_free(&t);
    }
    TU_CHECK(sc_srv_offline_work(srv, 0) == 0, "window full: no work left");
    /* one ack frees one slot: one frame, of the last set, whose wait_ms
     * counts the wait for the slot */
    usleep(60 * 1000);
    say(s, "{\"type\":\"ack\",\"seq\":%lld}", (long long)seqs[0]);
    sc_srv_offline_work(srv, 0);
    t = drain(s);
    TU_CHECK(t.frames == 1 && json_real_value(json_object_get(json_object_get(
                                  t.hdr[0], "timings"), "wait_ms")) >= 60,
             "wait_ms counts the wait for a slot");
    TU_CHECK(t.frames == 1 && hdr_int(t.hdr[0], "id") == id &&
             json_real_value(json_array_get(json_object_get(t.hdr[0], "view"), 0)) == 104 &&
             !strcmp(json_string_value(json_object_get(t.hdr[0], "quality")), "interactive"),
             "the freed slot renders the latest state (%d frames)", t.frames);
    seqs[0] = t.frames ? hdr_int(t.hdr[0], "seq") : 0;
    sent_free(&t);
    /* the still waits for its slot too, then comes */
    sc_srv_offline_work(srv, 1);
    t = drain(s);
    TU_CHECK(t.frames == 0, "the still waits for a slot (%d frames)", t.frames);
    sent_free(&t);
    say(s, "{\"type\":\"ack\",\"seq\":%lld}", (long long)seqs[0]);   /* all, cumulative */
    sc_srv_offline_work(srv, 0);
    t = drain(s);
    TU_CHECK(t.frames == 1 && hdr_int(t.hdr[0], "id") == id &&
             !strcmp(json_string_value(json_object_get(t.hdr[0], "quality")), "still") &&
             hdr_int(t.hdr[0], "width") == 48,
             "then the still of the latest state, full size (%d frames)", t.frames);
    sent_free(&t);
    say(s, "{\"type\":\"ack\",\"seq\":%lld}", (long long)seqs[1]);
    t = drain(s);
    TU_CHECK(t.errors == 1, "a cumulative ack covered the earlier frames");
    sent_free(&t);
    sc_srv_offline_close(s);
    sc_server_destroy(&srv);
}

/* A client that stops acking: after ack_timeout_ms the waiting frame comes
 * and frames flow as without acks, until its next ack. */
static void check_timeout(void)
{
    sc_server *srv = offline(150);
    session *s = srv ? open_session(srv, NULL) : NULL;
    sent t;
    json_int_t seq = 0;
    int id = 200;
    if (!s) {
        sc_server_destroy(&srv);
        return;
    }
    t = drain(s);
    say(s, "{\"type\":\"ack\",\"seq\":%lld}", (long long)hdr_int(t.hdr[0], "seq"));
    sent_free(&t);
    for (int i = 0; i < SC_FLOW_IN_FLIGHT + 1; i++) {
        say(s, "{\"type\":\"set\",\"id\":%d,\"view\":[%d,0,0]}", ++id, 7 * i);
        sc_srv_offline_work(srv, 0);
        t = drain(s);
        TU_CHECK(t.frames == (i < SC_FLOW_IN_FLIGHT), "before the timeout: set %d, "
                 "%d frames", i, t.frames);
        sent_free(&t);
    }
    usleep(250 * 1000);
    sc_srv_offline_work(srv, 0);
    t = drain(s);
    TU_CHECK(t.frames == 1 && hdr_int(t.hdr[0], "id") == id,
             "after the ack timeout the waiting frame comes (%d frames)", t.frames);
    sent_free(&t);
    for (int i = 0; i < SC_FLOW_IN_FLIGHT + 2; i++) {
        say(s, "{\"type\":\"set\",\"id\":%d,\"view\":[%d,9,0]}", ++id, 7 * i);
        sc_srv_offline_work(srv, 0);
        t = drain(s);
        TU_CHECK(t.frames == 1, "flow control off: set %d got %d frames", i, t.frames);
        seq = t.frames ? hdr_int(t.hdr[0], "seq") : seq;
        sent_free(&t);
    }
    say(s, "{\"type\":\"ack\",\"seq\":%lld}", (long long)seq);   /* on again */
    for (int i = 0; i < SC_FLOW_IN_FLIGHT + 1; i++) {
        say(s, "{\"type\":\"set\",\"id\":%d,\"view\":[%d,0,9]}", ++id, 7 * i);
        sc_srv_offline_work(srv, 0);
        t = drain(s);
        TU_CHECK(t.frames == (i < SC_FLOW_IN_FLIGHT), "acks again: set %d, %d frames",
                 i, t.frames);
        sent_free(&t);
    }
    sc_srv_offline_close(s);
    sc_server_destroy(&srv);
}

/* Acks that come slowly (a slow link): the interactive frames get smaller
 * and coarser; the still stays at full size. */
static void check_slow_link(void)
{
    sc_server *srv = offline(0);
    session *s = srv ? open_session(srv, NULL) : NULL;
    sent t;
    json_t *h;
    int id = 300, scaled = 0;
    if (!s) {
        sc_server_destroy(&srv);
        return;
    }
    t = drain(s);
    sent_free(&t);
    say(s, "{\"type\":\"set\",\"id\":%d,\"size\":[320,256],\"mode\":\"ea\","
           "\"interactive\":true}", ++id);
    sc_srv_offline_work(srv, 0);
    for (int i = 0; i < 6; i++) {
        t = drain(s);
        TU_CHECK(t.frames == 1, "slow link %d: %d frames", i, t.frames);
        if (!t.frames)
            break;
        h = t.hdr[0];
        if (i == 0)
            TU_CHECK(json_real_value(json_object_get(h, "scale")) == 1.0 &&
                     hdr_int(h, "jpeg_quality") == 85 && hdr_int(h, "width") == 320,
                     "before the link is measured: the session's size and quality");
        if (json_real_value(json_object_get(h, "scale")) < 1.0) {
            double sc = json_real_value(json_object_get(h, "scale"));
            scaled++;
            TU_CHECK(hdr_int(h, "width") == (json_int_t)(320 * sc + 0.5) &&
                     hdr_int(h, "height") == (json_int_t)(256 * sc + 0.5) &&
                     json_integer_value(json_array_get(json_object_get(h, "size"), 0)) == 320 &&
                     hdr_int(h, "jpeg_quality") <= 80 && hdr_int(h, "link") > 0,
                     "a smaller frame: %lldx%lld at scale %g, quality %lld",
                     (long long)hdr_int(h, "width"), (long long)hdr_int(h, "height"),
                     sc, (long long)hdr_int(h, "jpeg_quality"));
        }
        /* a slow link: the ack comes 300 ms after the frame, so a frame
         * may have about 0.125 / 0.3 of these bytes */
        usleep(300 * 1000);
        say(s, "{\"type\":\"ack\",\"seq\":%lld}", (long long)hdr_int(h, "seq"));
        sent_free(&t);
        say(s, "{\"type\":\"set\",\"id\":%d,\"view\":[%d,20,0]}", ++id, 15 * i);
        sc_srv_offline_work(srv, 0);
    }
    TU_CHECK(scaled >= 3, "a slow link: %d of 6 interactive frames smaller", scaled);
    t = drain(s);
    sent_free(&t);
    sc_srv_offline_work(srv, 1);   /* the still */
    t = drain(s);
    h = t.frames ? t.hdr[t.frames - 1] : NULL;
    TU_CHECK(h && !strcmp(json_string_value(json_object_get(h, "quality")), "still") &&
             hdr_int(h, "width") == 320 && json_real_value(json_object_get(h, "scale")) == 1.0 &&
             json_is_null(json_object_get(h, "jpeg_quality")),
             "the still is full size and PNG");
    sent_free(&t);
    sc_srv_offline_close(s);
    sc_server_destroy(&srv);
}

/* The rule (sc_srv_link_choose), case by case. */
static void check_rule(void)
{
    sc_link l;
    sc_flight f = {0};
    memset(&l, 0, sizeof l);
    l.last_level = -1;
    TU_CHECK(sc_srv_link_choose(&l, 628, 686, 3, 8, 0.03, 0) == 0,
             "not measured: level 0");
    /* loopback: 50 MB/s, 5 ms */
    f.bytes = 22000;
    f.image = 21300;   /* and a header of 700 bytes */
    f.link = 0;
    f.pixels = 628 * 686;
    sc_srv_link_measure(&l, &f, 0.005, 50e6);
    TU_CHECK(sc_srv_link_rate(&l) == 50e6, "the rate is the largest sample");
    TU_CHECK(sc_srv_link_choose(&l, 628, 686, 3, 8, 0.03, 0) == 0, "loopback: level 0");
    /* the slow link: 180 kB/s, 290 ms; the budget is 180k x (3/8 - 0.29 -
     * 0.03) = 9.9 kB; level 0 (22 kB) and 1 (0.7 + 0.0494 x 0.6 x 628 x
     * 686 = 13.5 kB) do not fit, level 2 (0.7 + 0.0494 x 0.95 x 314 x 343
     * = 5.8 kB) does */
    memset(&l, 0, sizeof l);
    l.last_level = -1;
    for (int i = 0; i < 4; i++)
        sc_srv_link_measure(&l, &f, 0.29 + 22000 / 180e3, 180e3);
    TU_CHECK(sc_srv_link_base_rtt(&l) > 0.289 && sc_srv_link_base_rtt(&l) < 0.291,
             "base round trip %g: the round trip less the transfer",
             sc_srv_link_base_rtt(&l));
    TU_CHECK(sc_srv_link_choose(&l, 628, 686, 3, 8, 0.03, 0) == 2, "slow link: level 2, "
             "got %d", sc_srv_link_choose(&l, 628, 686, 3, 8, 0.03, 0));
    /* coming from a coarser level, finer only with a fifth to spare: with
     * 50 ms of render the budget is 6.3 kB, and 5.8 kB > 0.8 x 6.3 kB */
    TU_CHECK(sc_srv_link_choose(&l, 628, 686, 3, 8, 0.05, 3) == 3, "no see-saw: stay at 3");
    TU_CHECK(sc_srv_link_choose(&l, 628, 686, 3, 8, 0.05, 2) == 2, "at 2: stay at 2");
    TU_CHECK(sc_srv_link_choose(&l, 628, 686, 3, 8, 0.04, 3) == 2, "at 3 with room "
             "(5.8 kB <= 0.8 x 8.1 kB): finer");
    /* a measured level counts, not the prediction: level 2 was 12 kB */
    f.bytes = 12000;
    f.image = 11300;
    f.link = 2;
    f.pixels = 314 * 343;
    sc_srv_link_measure(&l, &f, 0.29 + 12000 / 180e3, 0);
    TU_CHECK(sc_srv_link_choose(&l, 628, 686, 3, 8, 0.03, 2) == 3, "measured over: "
             "level 3, got %d", sc_srv_link_choose(&l, 628, 686, 3, 8, 0.03, 2));
    /* no time left in the cycle: the coarsest */
    TU_CHECK(sc_srv_link_choose(&l, 628, 686, 3, 8, 0.1, 0) == SC_LINK_LEVELS - 1,
             "render + round trip over 3/8 s: the coarsest level");
    /* a renderer slower than the target (5 frames a second) is the aim:
     * 180k x min(1/5, 3/5 - 0.29 - 0.2) = 19.8 kB fits level 2 (12 kB) */
    TU_CHECK(sc_srv_link_choose(&l, 628, 686, 3, 8, 0.2, 0) == 2,
             "a 200 ms render: level 2, got %d", sc_srv_link_choose(&l, 628, 686, 3, 8, 0.2, 0));
    /* and on loopback a slow render never shrinks the frame */
    memset(&l, 0, sizeof l);
    l.last_level = -1;
    f.bytes = 22000;
    f.image = 21300;
    f.link = 0;
    f.pixels = 628 * 686;
    sc_srv_link_measure(&l, &f, 0.02, 22000 / 0.02);   /* decoded in 20 ms */
    TU_CHECK(sc_srv_link_choose(&l, 628, 686, 3, 8, 0.5, 0) == 0,
             "loopback, a 500 ms render: level 0");
    sc_srv_link_forget(&l);
    TU_CHECK(l.bpp[0] == 0 && l.last_level == 0, "a still forgets the levels measured");
}

int main(void)
{
    check_rule();
    check_hello_and_no_acks();
    check_bad_acks();
    check_window();
    check_still_yields();
    check_timeout();
    check_slow_link();
    return tu_exit_status();
}
