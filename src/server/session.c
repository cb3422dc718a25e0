/* The protocol of docs/protocol.md: a session's messages, checked in the
 * service thread (shape and types) and carried out by a render worker
 * (pipeline changes, volumes, frames). */
#define _DEFAULT_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>
#include "server/internal.h"
#include <shearcast/mpi.h>
#include "core/alloc.h"

#define MAX_PENDING_JOBS 1024

/* ---- session state ------------------------------------------------------ */

int sc_session_init(session *s)
{
    sc_context ctx = {0};
    if (sc_pipeline_create(&ctx, &s->pipe))
        return -1;
    sc_pipeline_forbid_files(s->pipe, 1);
    s->ro.engine = s->srv->opt.engine;
    s->ro.width = s->ro.height = 512;
    s->ro.threads = s->srv->opt.threads;
    s->interactive = 1;
    s->still_ms = s->srv->opt.still_ms;
    s->jpeg_quality = 85;
    s->frame_budget_ms = s->srv->opt.frame_budget_ms;
    sc_srv_flow_init(s);
    return 0;
}

/* Under srv->lock. */
static void vol_release(sc_server *srv, vol_ref *v)
{
    if (!v || --v->refs > 0)
        return;
    for (vol_ref **p = &srv->vols; *p; p = &(*p)->next)
        if (*p == v) {
            *p = v->next;
            break;
        }
    sc_srv_vol_free(v);
}

void sc_srv_vol_free(vol_ref *v)
{
    sc_volume_destroy(&v->vol);
    for (int l = 1; l <= SC_LOD_MAX; l++)
        sc_volume_destroy(&v->lod[l]);
    if (v->upload && v->path)
        unlink(v->path);
    free(v->key);
    free(v->path);
    free(v->raw);
    free(v);
}

/* Under srv->lock (from sc_srv_session_unref). */
void sc_session_fini(session *s)
{
    sc_pipeline_destroy(&s->pipe);
    for (int l = 1; l <= SC_LOD_MAX; l++)
        sc_pipeline_destroy(&s->lod_pipe[l]);
    vol_release(s->srv, s->vol);
    s->vol = NULL;
    free(s->vol_name);
    json_decref(s->last_id);
    sc_image_destroy(&s->img);
    free(s->up_path);
    free(s->up_name);
    free(s->up_raw);
    json_decref(s->up_msg);
    free(s->rx);
}

json_t *sc_srv_handlers_json(sc_pipeline *p)
{
    json_t *o = json_object();
    for (int st = 0; st < SC_STAGE_COUNT; st++) {
        sc_handler *h = sc_pipeline_active(p, (sc_stage)st);
        json_object_set_new(o, sc_stage_name((sc_stage)st),
                            json_string(h ? h->cls->name : ""));
    }
    return o;
}

/* One parameter's value as JSON: bool, integer, real (null: auto), the
 * enum's name, the string. */
static json_t *param_json(const sc_param *p, const void *priv)
{
    const char *field = (const char *)priv + p->offset;
    char buf[256];
    switch (p->type) {
    case SC_PARAM_BOOL:
        return json_boolean(*(const int *)field);
    case SC_PARAM_INT:
        return json_integer(*(const int *)field);
    case SC_PARAM_FLOAT:
        return isnan(*(const double *)field) ? json_null() : json_real(*(const double *)field);
    case SC_PARAM_STRING:   /* as it is: it can be long */
        return json_string(*(char *const *)field ? *(char *const *)field : "");
    case SC_PARAM_ENUM:
        break;
    }
    sc_param_format(p, priv, buf, sizeof buf);
    return json_string(buf);
}

json_t *sc_srv_params_json(sc_pipeline *pipe, int stage_keys)
{
    json_t *o = json_object();
    for (const sc_handler_class *const *c = sc_handler_classes(); *c; c++) {
        sc_handler *h = sc_pipeline_handler(pipe, (*c)->stage, (*c)->name);
        for (const sc_param *p = (*c)->params; h && p && p->name; p++) {
            char key[200];
            json_t *v = param_json(p, h->priv);
            if (stage_keys)
                snprintf(key, sizeof key, "%s.%s.%s", sc_stage_name((*c)->stage),
                         (*c)->name, p->name);
            else
                snprintf(key, sizeof key, "%s.%s", (*c)->name, p->name);
            json_object_set_new(o, key, v ? v : json_null());
        }
    }
    /* the region's (no stage: "region.PARAM" either way) */
    const sc_handler_class *rc = sc_pipeline_region_class();
    sc_handler *h = sc_pipeline_handler(pipe, SC_STAGE_COUNT, rc->name);
    for (const sc_param *p = rc->params; h && p->name; p++) {
        char key[200];
        json_t *v = param_json(p, h->priv);
        snprintf(key, sizeof key, "%s.%s", rc->name, p->name);
        json_object_set_new(o, key, v ? v : json_null());
    }
    return o;
}

json_t *sc_srv_state_json(session *s)
{
    json_t *handlers = sc_srv_handlers_json(s->pipe);
    json_t *params = sc_srv_params_json(s->pipe, 0);
    return json_pack("{s:s, s:o?, s:o?, s:[f,f,f], s:[f,f], s:o, s:[i,i], s:s, s:o, s:o, "
                     "s:b, s:i, s:i, s:i}",
                     "type", "state",
                     "volume", s->vol_name ? json_string(s->vol_name) : json_null(),
                     "preset", s->preset ? json_string(s->preset) : json_null(),
                     "view", s->ro.view.az, s->ro.view.el, s->ro.view.roll,
                     "pan", s->ro.view.pan[0], s->ro.view.pan[1],
                     "zoom", s->ro.zoom > 0 ? json_real(s->ro.zoom) : json_null(),
                     "size", s->ro.width, s->ro.height,
                     "engine", sc_engine_name(s->ro.engine),
                     "handlers", handlers, "params", params,
                     "interactive", s->interactive, "still_ms", s->still_ms,
                     "jpeg_quality", s->jpeg_quality,
                     "frame_budget_ms", s->frame_budget_ms);
}

static int engine_allowed(const sc_server *srv, sc_engine e)
{
    if (srv->opt.mpi)   /* the ranks load volumes for this one engine */
        return e == srv->opt.engine;
    const sc_engine_class *c = sc_engine_class_get(e);
    return c && !(c->flags & SC_ENGINE_DISTRIBUTED);
}

json_t *sc_srv_hello_fixed(sc_context *ctx, sc_server *srv)
{
    json_t *engines = json_array(), *presets = json_array(), *demos = json_array();
    json_t *looks = json_array();   /* the rendering presets */
    json_t *handlers = NULL, *o;
    char *text = NULL;
    if (!sc_handlers_json(ctx, &text))
        handlers = json_loads(text, 0, NULL);
    free(text);
    for (int e = 0; e < SC_ENGINE_COUNT; e++)
        if (engine_allowed(srv, (sc_engine)e))
            json_array_append_new(engines, json_string(sc_engine_name((sc_engine)e)));
    for (const char *const *p = sc_colormap_presets(); *p; p++) {
        json_t *pv = NULL;
        text = NULL;
        if (!sc_colormap_preset_paraview(NULL, *p, &text))
            pv = json_loads(text, 0, NULL);
        free(text);
        json_array_append_new(presets, pv ? pv : json_string(*p));
    }
    for (const sc_preset *p = sc_presets(); p->name; p++)
        json_array_append_new(looks, json_pack("{s:s, s:s, s:s, s:s, s:s, s:s}",
                                               "name", p->name, "label", p->label,
                                               "help", p->help, "modality", p->modality,
                                               "mode", p->mode, "shade", p->shade));
    /* the named views (sc_view_parse's table) and the slice planes'
     * screen axes (sc_slice_axes), so a client keeps no copy of either */
    json_t *views = json_array(), *planes = json_array();
    for (int i = 0; sc_view_name(i); i++) {
        sc_view v = {0};
        if (!sc_view_parse(NULL, sc_view_name(i), &v))
            json_array_append_new(views, json_pack("{s:s, s:[f,f,f]}", "name", sc_view_name(i),
                                                   "view", v.az, v.el, v.roll));
    }
    for (int i = 0; i < SC_PLANE_COUNT; i++) {
        double col[3], row[3];
        sc_slice_axes((sc_plane)i, 0, col, row);
        json_array_append_new(planes, json_pack("{s:s, s:[f,f,f], s:[f,f,f]}", "name",
                                                sc_plane_name((sc_plane)i), "col", col[0],
                                                col[1], col[2], "row", row[0], row[1], row[2]));
    }
    for (const char *const *p = sc_phantom_names(); *p; p++) {
        char d[128];
        snprintf(d, sizeof d, "demo:%s", *p);
        json_array_append_new(demos, json_string(d));
    }
    o = handlers ? json_pack("{s:o, s:o, s:o, s:o, s:o, s:o, s:o}", "engines", engines,
                             "handlers", handlers, "presets", presets,
                             "render_presets", looks, "demos", demos, "views", views,
                             "planes", planes)
                 : NULL;
    if (!o) {
        json_decref(views);
        json_decref(planes);
        json_decref(looks);
        json_decref(engines);
        json_decref(presets);
        json_decref(demos);
        json_decref(handlers);
        sc_error(ctx, SC_ENOMEM, "server: cannot build the handler list");
    }
    return o;
}

json_t *sc_session_hello(session *s)
{
    sc_server *srv = s->srv;
    json_t *state = sc_srv_state_json(s), *o;
    json_object_del(state, "type");
    o = json_pack("{s:s, s:i, s:s, s:i, s:s, s:o, s:o, "
                  "s:{s:I, s:I, s:I, s:I, s:i, s:i}, s:o, s:o}",
                  "type", "hello", "protocol", SC_PROTOCOL_VERSION,
                  "server", "shearcast " SC_VERSION, "session", s->id,
                  "engine", sc_engine_name(s->ro.engine),
                  "volumes", sc_jail_list(srv->data_real),
                  "sessions", sc_srv_sessions_list(srv->data_real),
                  "limits", "max_message", (json_int_t)srv->opt.max_message,
                  "chunk", (json_int_t)SC_UPLOAD_CHUNK,
                  "max_upload", (json_int_t)srv->opt.max_upload,
                  "max_volume", (json_int_t)srv->opt.max_volume,
                  "max_image", SC_SERVER_MAX_IMAGE, "still_ms", srv->opt.still_ms,
                  "flow", sc_srv_flow_hello(srv), "state", state);
    /* the parts that never change: shared, read only */
    if (o)
        json_object_update(o, srv->hello_fixed);
    return o;
}

/* ---- the service thread: checking messages ----------------------------- */

static job *job_new(job_kind k, json_t *msg)
{
    job *j = sc_calloc(1, sizeof *j);
    if (!j)
        return NULL;
    j->kind = k;
    j->msg = json_incref(msg);
    return j;
}

static int pending_jobs(session *s)
{
    int n = 0;
    pthread_mutex_lock(&s->srv->lock);
    for (job *j = s->jobs; j; j = j->next)
        n++;
    pthread_mutex_unlock(&s->srv->lock);
    return n;
}

/* The extension the stored upload gets, so the loader picks the reader. */
static const char *volume_ext(const char *name, const char *raw)
{
    const sc_volume_ext *e = sc_volume_ext_match(name, SC_EXT_DETACHED);
    return e ? e->ext : raw ? ".raw" : NULL;
}

/* Optional string member: 0 ok (*out may be NULL), -1 after an error. */
static int opt_string(session *s, json_t *msg, json_t *id, const char *key,
                      const char **out)
{
    json_t *v = json_object_get(msg, key);
    *out = NULL;
    if (!v)
        return 0;
    if (!json_is_string(v)) {
        sc_srv_send_error(s, "bad_field", id, "%s: '%s' must be a string",
                          json_string_value(json_object_get(msg, "type")), key);
        return -1;
    }
    *out = json_string_value(v);
    return 0;
}

void sc_session_cancel_upload(session *s)
{
    if (s->up_fp)
        fclose(s->up_fp);
    if (s->up_path)
        unlink(s->up_path);
    s->up_fp = NULL;
    free(s->up_path);
    free(s->up_name);
    free(s->up_raw);
    s->up_path = s->up_name = s->up_raw = NULL;
    s->up_bytes = s->up_received = 0;
    json_decref(s->up_msg);
    s->up_msg = NULL;
}

/* The member preset of open and upload: absent or "auto" (the preset
 * suited to the data), a preset's name, "defaults" (every handler and
 * parameter at its default: shearcast render's pipeline) or null (keep
 * the session's pipeline).  0 ok, -1 after the error. */
static int check_open_preset(session *s, json_t *msg, json_t *id)
{
    json_t *v = json_object_get(msg, "preset");
    const char *type = json_string_value(json_object_get(msg, "type"));
    sc_context ctx = {0};
    const sc_preset *pr;
    if (!v || json_is_null(v))
        return 0;
    if (!json_is_string(v)) {
        sc_srv_send_error(s, "bad_field", id, "%s: 'preset' must be a preset's "
                          "name, \"auto\", \"defaults\" or null", type);
        return -1;
    }
    if (strcmp(json_string_value(v), "auto") && strcmp(json_string_value(v), "defaults") &&
        sc_preset_lookup(&ctx, json_string_value(v), &pr)) {
        sc_srv_send_error(s, "bad_param", id, "%s: preset: %s", type, ctx.msg);
        return -1;
    }
    return 0;
}

static void on_open(session *s, json_t *msg, json_t *id)
{
    sc_context ctx = {0};
    char path[4096];
    const char *name, *raw;
    job *j;
    if (opt_string(s, msg, id, "name", &name) || opt_string(s, msg, id, "raw", &raw) ||
        check_open_preset(s, msg, id))
        return;
    if (!name) {
        sc_srv_send_error(s, "bad_field", id, "open: 'name' is required");
        return;
    }
    if (!strcmp(name, "demo") || !strncmp(name, "demo:", 5)) {
        snprintf(path, sizeof path, "%s", name);
    } else if (sc_jail_resolve(&ctx, s->srv->data_real, name, path, sizeof path)) {
        sc_srv_send_error(s, ctx.code == SC_EFORBIDDEN ? "forbidden"
                             : ctx.code == SC_EINVAL ? "bad_field" : "not_found",
                          id, "%s", ctx.msg);
        return;
    }
    if (!(j = job_new(JOB_OPEN, msg)) || !(j->path = sc_strdup(path)) ||
        !(j->name = sc_strdup(name)) || (raw && !(j->raw = sc_strdup(raw)))) {
        job_free(j);
        sc_srv_send_error(s, "internal", id, "out of memory");
        return;
    }
    sc_srv_add_job(s, j);
}

static void on_upload(session *s, json_t *msg, json_t *id)
{
    sc_server *srv = s->srv;
    const char *name, *raw, *ext;
    json_t *bytes = json_object_get(msg, "bytes");
    char path[4200];
    int fd;
    if (opt_string(s, msg, id, "name", &name) || opt_string(s, msg, id, "raw", &raw) ||
        check_open_preset(s, msg, id))
        return;
    if (s->up_fp) {
        sc_srv_send_error(s, "upload", id, "an upload is already in progress "
                          "(send cancel first)");
        return;
    }
    if (!name || strlen(name) > SC_NAME_MAX) {
        sc_srv_send_error(s, "bad_field", id, "upload: 'name' (1..%d characters) "
                          "is required", SC_NAME_MAX);
        return;
    }
    if (!json_is_integer(bytes) || json_integer_value(bytes) < 1) {
        sc_srv_send_error(s, "bad_field", id, "upload: 'bytes' must be an "
                          "integer >= 1");
        return;
    }
    if ((uint64_t)json_integer_value(bytes) > srv->opt.max_upload) {
        sc_srv_send_error(s, "too_large", id, "upload of %lld bytes: over the "
                          "limit of %zu bytes", (long long)json_integer_value(bytes),
                          srv->opt.max_upload);
        return;
    }
    if (!(ext = volume_ext(name, raw))) {
        char list[128];
        sc_srv_send_error(s, "bad_field", id, "upload '%s': unknown format: name "
                          "it %s (with 'raw')", name,
                          sc_volume_ext_list(list, sizeof list, SC_EXT_DETACHED));
        return;
    }
    pthread_mutex_lock(&srv->lock);
    unsigned long long seq = ++srv->upload_seq;
    pthread_mutex_unlock(&srv->lock);
    snprintf(path, sizeof path, "%s/upload-%d-%llu%s", srv->tmpdir, s->id, seq, ext);
    fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd < 0 || !(s->up_fp = fdopen(fd, "wb"))) {
        if (fd >= 0)
            close(fd);
        sc_srv_send_error(s, "upload", id, "cannot store the upload: %s",
                          strerror(errno));
        return;
    }
    s->up_path = sc_strdup(path);
    s->up_name = sc_strdup(name);
    json_decref(s->up_msg);
    s->up_msg = json_incref(msg);   /* its id answers the upload */
    s->up_raw = raw ? sc_strdup(raw) : NULL;
    s->up_bytes = (uint64_t)json_integer_value(bytes);
    s->up_received = 0;
    if (!s->up_path || !s->up_name || (raw && !s->up_raw)) {
        sc_session_cancel_upload(s);
        sc_srv_send_error(s, "internal", id, "out of memory");
        return;
    }
    sc_srv_send_json(s, json_pack("{s:s, s:I, s:O?}", "type", "upload_ready",
                                  "chunk", (json_int_t)SC_UPLOAD_CHUNK, "id", id));
}

void sc_session_binary(session *s, const unsigned char *data, size_t len)
{
    job *j;
    if (!s->up_fp) {
        sc_srv_send_error(s, "upload", NULL, "binary message of %zu bytes "
                          "without an upload in progress", len);
        return;
    }
    if (s->up_received + len > s->up_bytes) {
        sc_srv_send_error(s, "upload", NULL, "more bytes than announced "
                          "(%llu + %zu > %llu): the upload is cancelled",
                          (unsigned long long)s->up_received, len,
                          (unsigned long long)s->up_bytes);
        sc_session_cancel_upload(s);
        return;
    }
    if (fwrite(data, 1, len, s->up_fp) != len) {
        sc_srv_send_error(s, "upload", NULL, "cannot store the upload: %s",
                          strerror(errno));
        sc_session_cancel_upload(s);
        return;
    }
    s->up_received += len;
    sc_srv_send_json(s, json_pack("{s:s, s:I, s:I}", "type", "progress",
                                  "received", (json_int_t)s->up_received,
                                  "bytes", (json_int_t)s->up_bytes));
    if (s->up_received < s->up_bytes)
        return;
    if (fclose(s->up_fp) != 0) {
        s->up_fp = NULL;
        sc_srv_send_error(s, "upload", NULL, "cannot store the upload: %s",
                          strerror(errno));
        sc_session_cancel_upload(s);
        return;
    }
    s->up_fp = NULL;
    if (!(j = job_new(JOB_UPLOADED, s->up_msg))) {
        sc_session_cancel_upload(s);
        return;
    }
    j->path = s->up_path;
    j->name = s->up_name;
    j->raw = s->up_raw;
    s->up_path = s->up_name = s->up_raw = NULL;
    s->up_bytes = s->up_received = 0;
    json_decref(s->up_msg);
    s->up_msg = NULL;
    sc_srv_add_job(s, j);
}


void sc_session_text(session *s, const char *text, size_t len)
{
    json_error_t err;
    json_t *msg = json_loadb(text, len, JSON_REJECT_DUPLICATES, &err), *id, *t;
    const char *type;
    job *j;

    if (!msg) {
        sc_srv_send_error(s, "bad_json", NULL, "line %d, column %d: %s",
                          err.line, err.column, err.text);
        return;
    }
    if (!json_is_object(msg)) {
        sc_srv_send_error(s, "bad_message", NULL, "expected a JSON object with "
                          "a \"type\"");
        goto out;
    }
    id = json_object_get(msg, "id");
    if (id && !json_is_string(id) && !json_is_number(id)) {
        sc_srv_send_error(s, "bad_field", NULL, "'id' must be a number or a string");
        goto out;
    }
    t = json_object_get(msg, "type");
    if (!json_is_string(t)) {
        sc_srv_send_error(s, "bad_message", id, "expected a string member \"type\"");
        goto out;
    }
    type = json_string_value(t);
    if (!strcmp(type, "ack")) {   /* no job: never refused for a backlog */
        sc_srv_on_ack(s, msg, id);
        goto out;
    }
    if (pending_jobs(s) >= MAX_PENDING_JOBS) {
        sc_srv_send_error(s, "too_large", id, "more than %d requests pending: "
                          "%s dropped", MAX_PENDING_JOBS, type);
        goto out;
    }
    if (!strcmp(type, "ping")) {
        sc_srv_send_json(s, json_pack("{s:s, s:O?}", "type", "pong", "id", id));
    } else if (!strcmp(type, "list")) {
        sc_srv_send_json(s, json_pack("{s:s, s:o, s:o, s:O?}", "type", "volumes",
                                      "volumes", sc_jail_list(s->srv->data_real),
                                      "sessions", sc_srv_sessions_list(s->srv->data_real),
                                      "id", id));
    } else if (!strcmp(type, "save")) {
        sc_srv_on_save(s, msg, id);
    } else if (!strcmp(type, "load")) {
        sc_srv_on_load(s, msg, id);
    } else if (!strcmp(type, "open")) {
        on_open(s, msg, id);
    } else if (!strcmp(type, "upload")) {
        on_upload(s, msg, id);
    } else if (!strcmp(type, "cancel")) {
        int had = s->up_fp != NULL;
        sc_session_cancel_upload(s);
        if (!had)
            sc_srv_send_error(s, "upload", id, "cancel: no upload in progress");
    } else if (!strcmp(type, "set")) {
        if (!sc_srv_check_set(s, msg, id) && (j = job_new(JOB_SET, msg)))
            sc_srv_add_job(s, j);
    } else if (!strcmp(type, "render")) {
        const char *q;
        if (opt_string(s, msg, id, "quality", &q))
            goto out;
        if (q && strcmp(q, "still") && strcmp(q, "interactive")) {
            sc_srv_send_error(s, "bad_field", id, "render: 'quality' must be "
                              "\"still\" or \"interactive\"");
            goto out;
        }
        if ((j = job_new(JOB_RENDER, msg))) {
            j->quality = q && !strcmp(q, "interactive") ? FRAME_INTERACTIVE
                                                         : FRAME_STILL;
            sc_srv_add_job(s, j);
        }
    } else if (!strcmp(type, "histogram")) {
        json_t *b = json_object_get(msg, "bins");
        long long bins = b ? (json_is_integer(b) ? json_integer_value(b) : -1) : 256;
        if (bins < 1 || bins > SC_HISTOGRAM_MAX_BINS) {
            sc_srv_send_error(s, "bad_field", id, "histogram: 'bins' must be an "
                              "integer 1..%d", SC_HISTOGRAM_MAX_BINS);
            goto out;
        }
        if ((j = job_new(JOB_HISTOGRAM, msg))) {
            j->bins = (int)bins;
            sc_srv_add_job(s, j);
        }
    } else if (!strcmp(type, "get")) {
        if ((j = job_new(JOB_GET, msg)))
            sc_srv_add_job(s, j);
    } else if (!strcmp(type, "slice")) {
        if (!sc_srv_check_slice(s, msg, id) && (j = job_new(JOB_SLICE, msg)))
            sc_srv_add_job(s, j);
    } else if (!strcmp(type, "probe")) {
        if (!sc_srv_check_probe(s, msg, id) && (j = job_new(JOB_PROBE, msg)))
            sc_srv_add_job(s, j);
    } else {
        sc_srv_send_error(s, "unknown_type", id, "unknown message type '%.64s' "
                          "(valid: open, upload, cancel, set, render, "
                          "histogram, slice, probe, list, get, save, load, ping, ack)", type);
    }
out:
    json_decref(msg);
}

/* ---- the worker: carrying messages out --------------------------------- */

int sc_srv_param_text(json_t *v, char *buf, size_t size, const char **out)
{
    if (json_is_string(v)) {
        *out = json_string_value(v);
    } else if (json_is_integer(v)) {
        snprintf(buf, size, "%lld", (long long)json_integer_value(v));
        *out = buf;
    } else if (json_is_real(v)) {
        snprintf(buf, size, "%.17g", json_real_value(v));
        *out = buf;
    } else if (json_is_boolean(v)) {
        *out = json_is_true(v) ? "true" : "false";
    } else if (json_is_null(v)) {
        *out = "auto";
    } else {
        return -1;
    }
    return 0;
}

const sc_volume *sc_srv_whole_volume(session *s, json_t *id, const char *what)
{
    const sc_volume *vol = s->vol ? s->vol->vol : NULL;
    if (!vol) {
        sc_srv_send_error(s, "no_volume", id, "%s: no volume is open", what);
        return NULL;
    }
    if (!vol->data) {
        /* MPI: raw and uncompressed NIfTI files are read by offset, tile by
         * tile, and no rank holds the whole volume */
        sc_srv_send_error(s, "unavailable", id, "%s: not available for %s: under "
                          "MPI no rank holds this volume's voxels", what,
                          s->vol_name ? s->vol_name : "this volume");
        return NULL;
    }
    return vol;
}

static void send_histogram(session *s, json_t *id, int bins)
{
    sc_context ctx = {0};
    const sc_volume *vol = sc_srv_whole_volume(s, id, "histogram");
    uint64_t *counts, total = 0;
    json_t *arr;
    if (!vol)
        return;
    counts = sc_malloc((size_t)bins * sizeof *counts);
    arr = json_array();
    if (!counts || !arr || sc_volume_histogram(&ctx, vol, bins, counts)) {
        free(counts);
        json_decref(arr);
        sc_srv_send_error(s, "internal", id, "histogram: %s",
                          ctx.code ? ctx.msg : "out of memory");
        return;
    }
    for (int i = 0; i < bins; i++) {
        json_array_append_new(arr, json_integer((json_int_t)counts[i]));
        total += counts[i];
    }
    free(counts);
    sc_srv_send_json(s, json_pack("{s:s, s:i, s:f, s:f, s:o, s:I, s:O?}",
                                  "type", "histogram", "bins", bins,
                                  "min", vol->vmin, "max", vol->vmax,
                                  "counts", arr, "total", (json_int_t)total,
                                  "id", id));
}



/* The preset an opened volume gets (check_open_preset's member), applied
 * and committed; the volume message then carries the state. */
static void open_preset(session *s, job *j, json_t *id)
{
    sc_context ctx = {0};
    json_t *v = j->msg ? json_object_get(j->msg, "preset") : NULL;
    const char *name = v ? json_string_value(v) : "auto";
    if (!name)   /* null: the session's pipeline as it is */
        return;
    if (!strcmp(name, "defaults")) {
        sc_pipeline *fresh = NULL;
        if (sc_pipeline_create(&ctx, &fresh) || sc_pipeline_copy(&ctx, s->pipe, fresh))
            sc_srv_send_error(s, "internal", id, "preset defaults: %s", ctx.msg);
        else
            s->preset = NULL;
        sc_pipeline_destroy(&fresh);
        return;
    }
    if (!strcmp(name, "auto"))
        name = sc_preset_for_volume(s->vol->vol);
    if (sc_pipeline_apply_preset(&ctx, s->pipe, name, s->vol->vol) ||
        sc_pipeline_commit(&ctx, s->pipe)) {
        sc_pipeline_discard(s->pipe);
        sc_srv_send_error(s, "bad_param", id, "preset %s: %s", name, ctx.msg);
        return;
    }
    s->preset = sc_preset_find(name)->name;
    s->state_seq++;
}

/* Opens (or shares) the volume of an OPEN or UPLOADED job. */
int sc_srv_open_volume(session *s, job *j)
{
    sc_server *srv = s->srv;
    sc_context ctx = {0};
    sc_load_options lo = {0};
    json_t *id = j->msg ? json_object_get(j->msg, "id") : NULL, *info;
    char key[4400], *text;
    vol_ref *v = NULL;
    struct stat st;
    int shared = j->kind != JOB_UPLOADED;

    key[0] = '\0';
    if (shared) {
        if (!strncmp(j->path, "demo", 4) || stat(j->path, &st) != 0)
            snprintf(key, sizeof key, "%s", j->path);
        else
            snprintf(key, sizeof key, "%s|%lld|%lld|%s", j->path,
                     (long long)st.st_size, (long long)st.st_mtime,
                     j->raw ? j->raw : "");
        pthread_mutex_lock(&srv->lock);
        for (v = srv->vols; v; v = v->next)
            if (v->key && !strcmp(v->key, key))
                break;
        if (v)
            v->refs++;
        pthread_mutex_unlock(&srv->lock);
    }
    if (!v) {
        sc_volume *vol = NULL;
        lo.max_bytes = srv->opt.max_volume;
        lo.raw = j->raw;
        /* a NRRD's data: inside the data directory; an upload's: attached */
        lo.data_root = srv->data_real[0] ? srv->data_real : NULL;
        lo.attached_only = j->kind == JOB_UPLOADED;
        int rc = srv->opt.mpi ? sc_srv_mpi_load(&ctx, srv, j->path, j->raw,
                                                lo.attached_only, &vol)
                              : sc_volume_load(&ctx, j->path, &lo, &vol);
        /* read: the upload is not kept (MPI: kept while the volume lives,
         * the ranks read it by offset or reload it) */
        if (j->kind == JOB_UPLOADED && (rc || !srv->opt.mpi))
            unlink(j->path);
        if (rc) {
            /* the message names the server's file; show the client's name */
            const char *m = ctx.msg;
            size_t n = strlen(j->path);
            if (!strncmp(m, j->path, n))
                m += n;
            sc_srv_send_error(s, ctx.code == SC_ELIMIT ? "too_large"
                                 : ctx.code == SC_EFORBIDDEN ? "forbidden" : "bad_volume",
                              id, "%s%s", j->name, m);
            return 0;
        }
        v = sc_calloc(1, sizeof *v);
        if (!v || (shared && !(v->key = sc_strdup(key))) ||
            !(v->path = sc_strdup(j->path)) || (j->raw && !(v->raw = sc_strdup(j->raw)))) {
            if (v) {
                free(v->key);
                free(v->path);
            }
            free(v);
            sc_volume_destroy(&vol);
            sc_srv_send_error(s, "internal", id, "out of memory");
            return 0;
        }
        v->vol = vol;
        v->refs = 1;
        v->upload = j->kind == JOB_UPLOADED && srv->opt.mpi;
        pthread_mutex_lock(&srv->lock);
        v->next = srv->vols;
        srv->vols = v;
        pthread_mutex_unlock(&srv->lock);
    }
    pthread_mutex_lock(&srv->lock);
    vol_release(srv, s->vol);
    pthread_mutex_unlock(&srv->lock);
    s->vol = v;
    sc_pipeline_drop_cache(s->pipe);   /* the old volume's copies */
    for (int l = 1; l <= SC_LOD_MAX; l++)
        if (s->lod_pipe[l])
            sc_pipeline_drop_cache(s->lod_pipe[l]);
    s->lod = 0;   /* a new volume: measure again from full resolution */
    s->lod_warm = 0;
    memset(s->lod_ms, 0, sizeof s->lod_ms);
    free(s->vol_name);
    s->vol_name = sc_strdup(j->name);
    /* the old volume's crop (voxel indices) and clip planes (its patient
     * mm) need not fit this one: a new volume opens uncut, for every
     * client, not only for the page that clears them itself */
    sc_context rctx = {0};
    if (sc_pipeline_set(&rctx, s->pipe, "region.crop", "") ||
        sc_pipeline_set(&rctx, s->pipe, "region.clip", "") || sc_pipeline_commit(&rctx, s->pipe))
        sc_pipeline_discard(s->pipe);
    open_preset(s, j, id);
    json_t *labels = j->kind == JOB_UPLOADED ? json_null() : sc_srv_open_labels(s->pipe, j->path);
    if (sc_volume_info_json(&ctx, v->vol, j->name, &text) ||
        !(info = json_loads(text, 0, NULL))) {
        if (!ctx.code)
            free(text);
        info = json_null();
    } else {
        free(text);
    }
    {
        json_t *state = sc_srv_state_json(s);
        json_object_del(state, "type");
        /* space: what the frames' object space and the slices are in */
        sc_srv_send_json(s, json_pack("{s:s, s:s, s:o, s:s, s:o?, s:o, s:O?}", "type",
                                      "volume", "name", j->name, "info", info, "space",
                                      v->vol->has_patient ? "patient" : "voxel",
                                      "state", state, "labels", labels, "id", id));
    }
    if (v->vol->data)   /* MPI, read by offset: only when asked (an error) */
        send_histogram(s, NULL, 256);
    return 1;
}

/* ---- level of detail (docs/protocol.md) -------------------------------- */

int sc_srv_lod_next(int level, int warm, double ms, double budget_ms,
                    double last[SC_LOD_MAX + 1])
{
    double finer;
    if (level < 0 || level > SC_LOD_MAX)
        return 0;
    if (!warm)   /* it paid for building the level: not its cost */
        return level;
    last[level] = ms;
    if (ms > budget_ms)
        return level < SC_LOD_MAX ? level + 1 : level;
    if (level == 0)
        return 0;
    /* a level finer has 8 times the samples but costs less than 8 times
     * as much: the warp, the encoding and the per-row work do not shrink
     * with the volume (ch2, ea + Phong, 748x788: 5.3x from level 1 to 0,
     * 2.8x from 2 to 1), so 4x; what it took when last measured in this
     * drag is the better guess when it is less */
    finer = SC_LOD_STEP * ms;
    if (last[level - 1] > 0 && last[level - 1] < finer)
        finer = last[level - 1];
    return finer < budget_ms ? level - 1 : level;
}

/* The volume of level `level` of the session's volume: made on first need
 * (from the level above) and kept with the volume, shared by every session
 * that has it open; NULL with ctx's message when it cannot be made. */
static const sc_volume *level_volume(sc_context *ctx, session *s, int level)
{
    sc_server *srv = s->srv;
    vol_ref *v = s->vol;
    const sc_volume *have;
    for (int l = 1; l <= level; l++) {
        const sc_volume *from;
        sc_volume *made = NULL;
        pthread_mutex_lock(&srv->lock);
        have = v->lod[l];
        from = l == 1 ? v->vol : v->lod[l - 1];
        pthread_mutex_unlock(&srv->lock);
        if (have)
            continue;
        /* outside the lock (milliseconds); a worker that made it meanwhile
         * wins and this copy goes */
        if (sc_volume_downsample(ctx, from, srv->opt.max_volume, &made))
            return NULL;
        pthread_mutex_lock(&srv->lock);
        if (!v->lod[l]) {
            v->lod[l] = made;
            made = NULL;
        }
        pthread_mutex_unlock(&srv->lock);
        sc_volume_destroy(&made);
    }
    pthread_mutex_lock(&srv->lock);
    have = v->lod[level];
    pthread_mutex_unlock(&srv->lock);
    return have;
}

static void render_frame(session *s, int quality, double wait_ms)
{
    sc_context ctx = {0};
    sc_render_options ro = s->ro;
    sc_frame_stats st;
    const char *keep[SC_STAGE_COUNT] = {0};
    uint8_t *img = NULL;
    size_t len = 0;
    uint64_t t0;
    json_t *hdr, *handlers, *times = json_object();
    const sc_volume *coarse = NULL;
    char *htext;
    int rc, level = 0, warm, link = 0, jpeg_q = s->jpeg_quality;
    double frame_ms;

    ro.timings = 1;
    if (quality == FRAME_INTERACTIVE) {
        /* the link's level: image scale and JPEG quality (flow.c) */
        pthread_mutex_lock(&s->srv->lock);
        link = s->link.level = sc_srv_link_choose(&s->link, ro.width, ro.height,
                                                  sc_srv_max_in_flight(s->srv),
                                                  SC_FLOW_TARGET_FPS, s->render_s,
                                                  s->link.level);
        pthread_mutex_unlock(&s->srv->lock);
        sc_srv_link_apply(link, &ro, &jpeg_q);
    }
    /* interactive frames under a budget choose their level; under MPI the
     * ranks hold the volume, not its copies: no levels */
    const int adaptive = quality == FRAME_INTERACTIVE && s->frame_budget_ms > 0 &&
                         !s->srv->opt.mpi;
    if (adaptive)
        level = s->lod;
    if (level > 0) {
        if (!s->lod_pipe[level] && !sc_pipeline_create(&ctx, &s->lod_pipe[level]))
            sc_pipeline_forbid_files(s->lod_pipe[level], 1);
        if (!s->lod_pipe[level] || !(coarse = level_volume(&ctx, s, level))) {
            level = 0;   /* out of memory for the copy: full resolution */
            ctx.code = SC_OK;
        }
    }
    warm = (s->lod_warm >> level) & 1u;
    if (quality == FRAME_INTERACTIVE) {
        /* the paper's section 6: nearest while interacting; from level 1
         * the session's warp, since a coarse intermediate pixel covers
         * 2^level voxels and nearest would show them as blocks */
        keep[SC_RESAMPLE] = sc_pipeline_active(s->pipe, SC_RESAMPLE)->cls->name;
        keep[SC_WARP] = sc_pipeline_active(s->pipe, SC_WARP)->cls->name;
        sc_pipeline_select(NULL, s->pipe, SC_RESAMPLE, "nearest");
        if (level == 0)
            sc_pipeline_select(NULL, s->pipe, SC_WARP, "nearest");
        sc_pipeline_commit(NULL, s->pipe);
    }
    handlers = sc_srv_handlers_json(s->pipe);   /* what this frame uses */
    rc = s->srv->opt.mpi ? sc_srv_mpi_render(&ctx, s, &ro, &st)
         : level > 0 ? sc_render_coarse(&ctx, s->vol->vol, coarse, s->pipe,
                                        s->lod_pipe[level], &ro, &s->img, &st)
                     : sc_render(&ctx, s->vol->vol, s->pipe, &ro, &s->img, &st);
    if (!rc)
        s->lod_warm |= 1u << level;
    if (quality == FRAME_STILL) {   /* a drag ended: the next one measures afresh */
        memset(s->lod_ms, 0, sizeof s->lod_ms);
        pthread_mutex_lock(&s->srv->lock);
        sc_srv_link_forget(&s->link);
        pthread_mutex_unlock(&s->srv->lock);
    }
    if (quality == FRAME_INTERACTIVE) {
        sc_pipeline_select(NULL, s->pipe, SC_RESAMPLE, keep[SC_RESAMPLE]);
        sc_pipeline_select(NULL, s->pipe, SC_WARP, keep[SC_WARP]);
        sc_pipeline_commit(NULL, s->pipe);
    }
    if (rc) {
        json_decref(handlers);
        json_decref(times);
        sc_srv_send_error(s, "render", s->last_id, "%s", ctx.msg);
        return;
    }
    t0 = sc_now_ns();
    rc = quality == FRAME_STILL ? sc_png_encode(&ctx, s->img, &img, &len)
                                : sc_jpeg_encode(&ctx, s->img, jpeg_q, &img, &len);
    if (rc) {
        json_decref(handlers);
        json_decref(times);
        sc_srv_send_error(s, "render", s->last_id, "%s", ctx.msg);
        return;
    }
    frame_ms = st.frame_ms + (double)(sc_now_ns() - t0) / 1e6;
    if (quality == FRAME_INTERACTIVE)
        s->render_s = frame_ms / 1e3;
    if (adaptive)
        s->lod = sc_srv_lod_next(level, warm, frame_ms, s->frame_budget_ms, s->lod_ms);
    for (int i = 0; i < SC_STAGE_COUNT; i++) {
        char k[96];
        snprintf(k, sizeof k, "%s.%s", sc_stage_name((sc_stage)i),
                 json_string_value(json_object_get(handlers, sc_stage_name((sc_stage)i))));
        json_object_set_new(times, k, json_real(st.stage_ms[i]));
    }
    s->seq++;
    hdr = json_pack("{s:s, s:I, s:s, s:s, s:i, s:i, s:f, s:o, s:[i,i], s:i, s:i, s:O?, "
                    "s:I, s:[f,f,f], s:[f,f], "
                    "s:f, s:f, s:s, s:o, s:{s:f, s:f, s:f, s:o, s:f, s:f, s:I}}",
                    "type", "frame", "seq", (json_int_t)s->seq,
                    "format", quality == FRAME_STILL ? "png" : "jpeg",
                    "quality", quality == FRAME_STILL ? "still" : "interactive",
                    "lod", level, "link", link,
                    "scale", sc_srv_link_levels[link].scale,
                    "jpeg_quality", quality == FRAME_STILL ? json_null() : json_integer(jpeg_q),
                    "size", s->ro.width, s->ro.height,
                    "width", ro.width, "height", ro.height, "id", s->last_id,
                    "state", (json_int_t)s->state_seq,
                    "view", ro.view.az, ro.view.el, ro.view.roll,
                    "pan", ro.view.pan[0], ro.view.pan[1],
                    "zoom", ro.zoom > 0 ? ro.zoom
                                        : sc_fit_zoom(s->vol->vol->dim, s->vol->vol->spacing,
                                                      ro.width, ro.height),
                    "fit_zoom", sc_fit_zoom(s->vol->vol->dim, s->vol->vol->spacing,
                                            ro.width, ro.height),
                    "engine", sc_engine_name(ro.engine), "handlers", handlers,
                    "timings", "frame_ms", st.frame_ms, "setup_ms", st.setup_ms,
                    "overhead_ms", st.overhead_ms, "handlers", times,
                    "encode_ms", (double)(sc_now_ns() - t0) / 1e6,
                    "wait_ms", wait_ms, "bytes", (json_int_t)len);
    htext = hdr ? json_dumps(hdr, JSON_COMPACT) : NULL;
    json_decref(hdr);
    if (htext) {
        size_t hl = strlen(htext);
        sc_msg *m = sc_srv_msg_new(NULL, 8 + hl + len, 1);
        if (m) {
            unsigned char *p = m->buf + LWS_PRE;
            memcpy(p, "SCF1", 4);
            sc_srv_put_u32le(p + 4, (uint32_t)hl);
            memcpy(p + 8, htext, hl);
            memcpy(p + 8 + hl, img, len);
            m->seq = s->seq;
            m->link = quality == FRAME_STILL ? -1 : link;
            m->pixels = ro.width * ro.height;
            m->image = len;
            sc_srv_queue_frame(s, m);
        }
    }
    free(htext);
    free(img);
}

/* A session's jobs, then its frame (the workers, sc_server_work and
 * offline.c's sc_srv_offline_work call it with the session dequeued). */
void sc_session_process(session *s)
{
    sc_server *srv = s->srv;
    job *jobs, *j;
    uint64_t now = sc_now_ns(), first = 0;
    int still_due, need = FRAME_NONE, explicit_render = 0;

    pthread_mutex_lock(&srv->lock);
    jobs = s->jobs;
    s->jobs = NULL;
    s->jobs_tail = &s->jobs;
    still_due = s->still_at && s->still_at <= now;
    if (!s->wsi) {
        /* the client left while this was queued: render nothing for it */
        s->still_at = 0;
        pthread_mutex_unlock(&srv->lock);
        while ((j = jobs)) {
            jobs = j->next;
            job_discard(j);
        }
        return;
    }
    pthread_mutex_unlock(&srv->lock);

    while ((j = jobs)) {
        json_t *id = j->msg ? json_object_get(j->msg, "id") : NULL;
        jobs = j->next;
        if (!first || j->t < first)
            first = j->t;
        switch (j->kind) {
        case JOB_SET:
            if (sc_session_apply_set(s, j->msg)) {
                int q = s->interactive ? FRAME_INTERACTIVE : FRAME_STILL;
                need = q > need ? q : need;
                s->state_seq++;
                json_decref(s->last_id);
                s->last_id = json_incref(id);
                if (json_object_get(j->msg, "preset")) {
                    /* a preset changes much at once: tell the client what */
                    json_t *o = sc_srv_state_json(s);
                    if (o && id)
                        json_object_set(o, "id", id);
                    sc_srv_send_json(s, o);
                }
            }
            break;
        case JOB_OPEN:
        case JOB_UPLOADED:
            if (sc_srv_open_volume(s, j)) {
                need = FRAME_STILL;
                json_decref(s->last_id);
                s->last_id = json_incref(id);
            }
            break;
        case JOB_RENDER:
            need = j->quality > need ? j->quality : need;
            explicit_render = 1;
            json_decref(s->last_id);
            s->last_id = json_incref(id);
            break;
        case JOB_HISTOGRAM:
            send_histogram(s, id, j->bins);
            break;
        case JOB_SLICE:
            sc_srv_send_slice(s, j->msg, id);
            break;
        case JOB_PROBE:
            sc_srv_send_probe(s, j->msg, id);
            break;
        case JOB_SAVE:
            sc_srv_save(s, j);
            break;
        case JOB_LOAD:
            if (sc_srv_load(s, j)) {
                need = FRAME_STILL;
                json_decref(s->last_id);
                s->last_id = json_incref(id);
            }
            break;
        case JOB_GET: {
            json_t *o = sc_srv_state_json(s);
            if (o && id)
                json_object_set(o, "id", id);
            sc_srv_send_json(s, o);
            break;
        }
        }
        job_free(j);
    }
    pthread_mutex_lock(&srv->lock);
    if (need == FRAME_NONE && still_due)
        need = FRAME_STILL;   /* of the latest state: also for one held back */
    else if (s->deferred > need && need != FRAME_INTERACTIVE)
        need = s->deferred;   /* a change since (interactive) wins over a
                                 still held back: the still follows it */
    if (s->deferred && s->deferred_t && (!first || s->deferred_t < first))
        first = s->deferred_t;   /* its wait_ms counts the wait for a slot */
    s->deferred = FRAME_NONE;
    s->deferred_t = 0;
    if (need != FRAME_NONE && s->vol && sc_srv_flow_blocked(s)) {
        /* every slot waits for an ack (flow.c): the ack that frees one
         * brings the session back, and its frame is of the state then */
        s->deferred = need;
        s->deferred_t = first;
        s->still_at = need == FRAME_INTERACTIVE
                          ? sc_now_ns() + (uint64_t)s->still_ms * 1000000u : 0;
        pthread_mutex_unlock(&srv->lock);
        return;
    }
    s->rendering = need != FRAME_NONE && s->vol;
    pthread_mutex_unlock(&srv->lock);
    if (need == FRAME_NONE)
        return;
    if (!s->vol) {
        if (explicit_render)
            sc_srv_send_error(s, "no_volume", s->last_id, "render: no volume is "
                              "open (send open or upload first)");
        return;
    }
    render_frame(s, need, first ? (double)(sc_now_ns() - first) / 1e6 : 0.0);
    pthread_mutex_lock(&srv->lock);
    s->rendering = 0;
    s->still_at = need == FRAME_INTERACTIVE
                      ? sc_now_ns() + (uint64_t)s->still_ms * 1000000u : 0;
    pthread_mutex_unlock(&srv->lock);
}

int sc_server_work(sc_context *ctx, sc_server *srv)
{
    session *s;
    if (!srv->opt.mpi)
        return sc_error(ctx, SC_EINVAL, "sc_server_work: only for a server "
                        "with opt.mpi (the others have their workers)");
    while ((s = sc_srv_next_ready(srv))) {
        sc_session_process(s);
        sc_srv_done(s);
        if (sc_mpi_failure(NULL))
            break;   /* a rank was lost: no frame can be made any more */
    }
    return sc_srv_mpi_end(ctx, srv);
}

void *sc_worker_main(void *arg)
{
    sc_server *srv = arg;
    session *s;
    while ((s = sc_srv_next_ready(srv))) {
        sc_session_process(s);
        sc_srv_done(s);
    }
    return NULL;
}

/* For set.c: the engines a session may pick. */
int sc_srv_engine_allowed(const sc_server *srv, sc_engine e)
{
    return engine_allowed(srv, e);
}
