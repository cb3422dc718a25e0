/* The render server's protocol (docs/protocol.md, src/server/session.c):
 * one session, without a network (src/server/offline.c), fed a sequence
 * of WebSocket messages.
 *
 * The input is split at every 0xFF byte (never part of UTF-8 JSON text)
 * into at most 64 messages:
 *   "B" + bytes   a binary message (an upload chunk)
 *   "W"           the render worker runs now (what arrived so far is
 *                 carried out: opens, sets, renders; without W all of it
 *                 is one batch at the end, as under a burst)
 *   anything else a text message
 * Every session starts with {"type":"set","size":[48,40]} (frames of the
 * default 512x512 would make the fuzzer a hundred times slower; an input
 * can set any size).
 * At the end the worker runs, the still frames are rendered at once, and
 * the session closes.  Everything the session would send is checked: text
 * messages are JSON objects with a string "type"; frames and slice
 * replies are "SCF1", a JSON header whose "bytes" (a frame's in its
 * "timings") is the image's length, then the image.
 *
 * The server: no MPI, a data directory with a few small volumes
 * (v.raw 8x8x8 uint8, v.den, v.nrrd, a detached d.nhdr + d.raw, a
 * subdirectory, a symbolic link out of it), uploads up to 1 MiB, volumes
 * up to 1 MiB of voxels (so "demo" at its default 128^3 is too large and
 * "demo:shepp-logan:24" is fine), the serial engine with 2 threads for
 * the threaded ones. */
#define _DEFAULT_SOURCE
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "fuzz.h"
#include "server/internal.h"

#define MAX_MESSAGES 64

static sc_server *srv;

static void put_file(const char *dir, const char *name, const void *d, size_t n)
{
    char p[4300];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    fuzz_write(p, d, n);
}

static void make_data_dir(char *dir, size_t size)
{
    unsigned char vox[512], den[62 + 512];
    char nrrd[1024], p[4300], q[4300];
    int hl;
    snprintf(dir, size, "%s/data", fuzz_tmpdir());
    if (mkdir(dir, 0700) != 0)
        fuzz_fail("%s: cannot make", dir);
    for (int i = 0; i < 512; i++)
        vox[i] = (unsigned char)((i * 7) % 200);
    put_file(dir, "v.raw", vox, sizeof vox);
    /* .den: little-endian version 1, map_len 8 8 8, map_length 512 */
    memset(den, 0, 62);
    den[0] = 1;
    for (int a = 0; a < 3; a++)
        den[2 * (25 + a)] = 8;
    den[58] = 0x00;
    den[59] = 0x02;
    memcpy(den + 62, vox, sizeof vox);
    put_file(dir, "v.den", den, sizeof den);
    hl = snprintf(nrrd, sizeof nrrd, "NRRD0004\ntype: uint8\ndimension: 3\n"
                  "sizes: 8 8 8\nencoding: raw\n\n");
    memcpy(nrrd + hl, vox, sizeof vox);
    put_file(dir, "v.nrrd", nrrd, (size_t)hl + sizeof vox);
    hl = snprintf(nrrd, sizeof nrrd, "NRRD0004\ntype: uint8\ndimension: 3\n"
                  "sizes: 8 8 8\nencoding: raw\ndata file: d.raw\n");
    put_file(dir, "d.nhdr", nrrd, (size_t)hl);
    put_file(dir, "d.raw", vox, sizeof vox);
    snprintf(p, sizeof p, "%s/sub", dir);
    mkdir(p, 0700);
    put_file(p, "w.raw", vox, 64);
    /* outside the jail: a link to it must be refused */
    snprintf(p, sizeof p, "%s/secret.raw", fuzz_tmpdir());
    fuzz_write(p, vox, sizeof vox);
    snprintf(q, sizeof q, "%s/link.raw", dir);
    if (symlink(p, q) != 0)
        fuzz_fail("%s: cannot link", q);
}

static void setup(void)
{
    static char dir[4200];
    sc_context ctx = {0};
    sc_server_options o = {0};
    if (srv)
        return;
    make_data_dir(dir, sizeof dir);
    o.data_dir = dir;
    o.max_upload = (size_t)1 << 20;
    o.max_volume = (size_t)1 << 20;
    o.max_message = (size_t)1 << 20;
    o.threads = 2;
    o.engine = SC_ENGINE_SERIAL;
    o.still_ms = 250;
    if (sc_srv_offline_create(&ctx, &o, &srv))
        fuzz_fail("sc_srv_offline_create: %s", ctx.msg);
}

static uint32_t get_u32le(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 |
           (uint32_t)p[3] << 24;
}

/* Takes and checks everything the session would send now. */
static void drain(session *s)
{
    sc_msg *m;
    while ((m = sc_srv_offline_next(s))) {
        const unsigned char *p = m->buf + LWS_PRE;
        json_error_t err;
        json_t *o;
        if (fuzz_verbose())
            fprintf(stderr, "fuzz: server sent %s%.*s\n", m->binary ? "a frame " : "",
                    (int)(m->len > 200 ? 200 : m->len), (const char *)p);
        if (!m->binary) {
            o = json_loadb((const char *)p, m->len, JSON_REJECT_DUPLICATES, &err);
            if (!o || !json_is_object(o) || !json_is_string(json_object_get(o, "type")))
                fuzz_fail("server sent a text message that is not a JSON object "
                          "with a type: %.*s (%s)", (int)(m->len > 300 ? 300 : m->len),
                          (const char *)p, o ? "" : err.text);
        } else {
            uint32_t hl;
            json_t *bytes;
            if (m->len < 8 || memcmp(p, "SCF1", 4))
                fuzz_fail("server sent a binary message that is not a frame");
            hl = get_u32le(p + 4);
            if (hl > m->len - 8)
                fuzz_fail("frame header of %u bytes in a message of %zu", hl, m->len);
            o = json_loadb((const char *)p + 8, hl, JSON_REJECT_DUPLICATES, &err);
            /* a frame says its image's bytes in timings, a slice reply
             * (docs/protocol.md, `slice`) at the top */
            bytes = !o ? NULL
                    : !strcmp(json_string_value(json_object_get(o, "type")) ?
                              json_string_value(json_object_get(o, "type")) : "", "slice")
                        ? json_object_get(o, "bytes")
                        : json_object_get(json_object_get(o, "timings"), "bytes");
            if (!o || !json_is_integer(bytes) ||
                (size_t)json_integer_value(bytes) != m->len - 8 - hl)
                fuzz_fail("frame header is not JSON naming the image's %zu bytes: %.*s",
                          m->len - 8 - hl, (int)(hl > 300 ? 300 : hl),
                          (const char *)p + 8);
        }
        json_decref(o);
        free(m);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    session *s;
    size_t at = 0;
    int n = 0;

    setup();
    if (!(s = sc_srv_offline_session(srv)))
        fuzz_fail("cannot make a session");
    drain(s);   /* hello */
    {
        static const char small[] = "{\"type\":\"set\",\"size\":[48,40]}";
        sc_srv_offline_text(s, small, sizeof small - 1);
    }
    while (at < size && n++ < MAX_MESSAGES) {
        const uint8_t *end = memchr(data + at, 0xff, size - at);
        size_t len = end ? (size_t)(end - (data + at)) : size - at;
        const uint8_t *m = data + at;
        if (len >= 1 && m[0] == 'B')
            sc_srv_offline_binary(s, m + 1, len - 1);
        else if (len == 1 && m[0] == 'W')
            sc_srv_offline_work(srv, 0);
        else
            sc_srv_offline_text(s, (const char *)m, len);
        drain(s);
        at += len + 1;
    }
    sc_srv_offline_work(srv, 1);
    drain(s);
    sc_srv_offline_close(s);
    return 0;
}
