/* tests/support/server_check.h: a server in this process and a client. */
#include "server_check.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "testutil.h"

static void *serve_thread(void *arg)
{
    sc_context ctx = {0};
    sc_server_run(&ctx, arg);
    return NULL;
}

int sv_start(sv_running *r, sc_server_options *o)
{
    sc_context ctx = {0};
    static char web[4096];
    snprintf(web, sizeof web, "%s/web", getenv("SC_SOURCE_DIR") ? getenv("SC_SOURCE_DIR") : ".");
    o->port = 0;
    o->engine = SC_ENGINE_THREADS;
    o->threads = 2;
    if (!o->web_dir)
        o->web_dir = web;
    if (sc_server_create(&ctx, o, &r->srv)) {
        fprintf(stderr, "server: %s\n", ctx.msg);
        return -1;
    }
    snprintf(r->url, sizeof r->url, "%s", sc_server_url(r->srv));
    pthread_create(&r->thread, NULL, serve_thread, r->srv);
    return 0;
}

void sv_stop(sv_running *r)
{
    sc_server_stop(r->srv);
    pthread_join(r->thread, NULL);
    sc_server_destroy(&r->srv);
}

sc_client *sv_connect(const char *url)
{
    sc_context ctx = {0};
    sc_client *c = NULL;
    TU_OK(&ctx, sc_client_connect(&ctx, url, SV_TIMEOUT, &c));
    return c;
}

int sv_send(sc_client *c, const char *text)
{
    sc_context ctx = {0};
    TU_OK(&ctx, sc_client_send(&ctx, c, text, strlen(text), 0));
    return ctx.code;
}

/* The next message: a text one parsed, or a frame (*frame set, the
 * header returned) when frame is non-NULL, else frames are skipped. */
static json_t *next_any(sc_client *c, int *frame)
{
    for (;;) {
        sc_context ctx = {0};
        sc_client_msg m;
        json_t *o = NULL;
        if (sc_client_recv(&ctx, c, SV_TIMEOUT, &m)) {
            fprintf(stderr, "recv: %s\n", ctx.msg);
            return NULL;
        }
        if (m.binary) {
            const char *h;
            size_t hl, il;
            const unsigned char *img;
            if (frame && !sc_client_frame(&ctx, &m, &h, &hl, &img, &il)) {
                o = json_loadb(h, hl, 0, NULL);
                *frame = 1;
            }
            sc_client_msg_free(&m);
            if (o)
                return o;
            continue;
        }
        o = json_loadb((const char *)m.data, m.len, 0, NULL);
        sc_client_msg_free(&m);
        if (frame)
            *frame = 0;
        return o;
    }
}

json_t *sv_next(sc_client *c)
{
    return next_any(c, NULL);
}

const char *sv_type(json_t *o)
{
    const char *t = o ? json_string_value(json_object_get(o, "type")) : NULL;
    return t ? t : "(none)";
}

json_t *sv_expect(sc_client *c, const char *type)
{
    for (;;) {
        json_t *o = sv_next(c);
        if (!o)
            return NULL;
        if (!strcmp(sv_type(o), type))
            return o;
        if (!strcmp(sv_type(o), "error")) {
            fprintf(stderr, "unexpected error: %s: %s\n",
                    json_string_value(json_object_get(o, "code")),
                    json_string_value(json_object_get(o, "message")));
            json_decref(o);
            return NULL;
        }
        json_decref(o);
    }
}

int sv_expect_still(sc_client *c, json_int_t id)
{
    for (;;) {
        int frame = 0;
        json_t *o = next_any(c, &frame);
        int hit;
        if (!o)
            return -1;
        if (!frame && !strcmp(sv_type(o), "error")) {
            fprintf(stderr, "error while waiting for a frame: %s\n",
                    json_string_value(json_object_get(o, "message")));
            json_decref(o);
            return -1;
        }
        hit = frame && json_integer_value(json_object_get(o, "id")) == id &&
              !strcmp(json_string_value(json_object_get(o, "quality")), "still");
        json_decref(o);
        if (hit)
            return 0;
    }
}
