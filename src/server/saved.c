/* Saved sessions in the data folder (docs/protocol.md, "Saved sessions"):
 * the save and load messages and the listing.  A session is the
 * document of include/shearcast/state.h (the CLI's --save-state and
 * --state read and write the same), kept as NAME.scs.json at the top of
 * the data folder, so the volume it names is a name of the data folder;
 * load opens that volume and applies the document's camera, handlers and
 * parameters through the set message's own path. */
#define _DEFAULT_SOURCE
#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include "server/internal.h"
#include "core/alloc.h"

/* A session's name: 1..SC_SESSION_NAME_MAX of [A-Za-z0-9._-], not
 * starting with '.' (no hidden files, no "..", no folders). */
static int name_ok(const char *n)
{
    size_t len = n ? strlen(n) : 0;
    if (len < 1 || len > SC_SESSION_NAME_MAX || n[0] == '.')
        return 0;
    for (const char *c = n; *c; c++)
        if (!((*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z') ||
              (*c >= '0' && *c <= '9') || *c == '.' || *c == '_' || *c == '-'))
            return 0;
    return 1;
}

/* The name member of save and load, checked; NULL after the error. */
static const char *session_name(session *s, json_t *msg, json_t *id, const char *type)
{
    json_t *v = json_object_get(msg, "name");
    const char *n = json_string_value(v);
    if (!s->srv->data_real[0]) {
        sc_srv_send_error(s, "forbidden", id, "%s: this server has no data directory "
                          "(start it with --data DIR) to keep sessions in", type);
        return NULL;
    }
    if (!name_ok(n)) {
        sc_srv_send_error(s, "bad_field", id, "%s: 'name' must be 1..%d characters of "
                          "A-Z a-z 0-9 . _ - not starting with '.' (the file is "
                          "NAME" SC_SESSION_EXT " in the data directory)", type,
                          SC_SESSION_NAME_MAX);
        return NULL;
    }
    return n;
}

static int queue(session *s, json_t *msg, json_t *id, job_kind kind, const char *name,
                 const char *path)
{
    job *j = sc_calloc(1, sizeof *j);
    if (!j || !(j->path = sc_strdup(path)) || !(j->name = sc_strdup(name))) {
        job_free(j);
        sc_srv_send_error(s, "internal", id, "out of memory");
        return -1;
    }
    j->kind = kind;
    j->msg = json_incref(msg);
    sc_srv_add_job(s, j);
    return 0;
}

int sc_srv_on_save(session *s, json_t *msg, json_t *id)
{
    const char *name = session_name(s, msg, id, "save");
    char path[PATH_MAX + SC_SESSION_NAME_MAX + 16];
    if (!name)
        return -1;
    snprintf(path, sizeof path, "%s/%s" SC_SESSION_EXT, s->srv->data_real, name);
    return queue(s, msg, id, JOB_SAVE, name, path);
}

int sc_srv_on_load(session *s, json_t *msg, json_t *id)
{
    sc_context ctx = {0};
    const char *name = session_name(s, msg, id, "load");
    char file[SC_SESSION_NAME_MAX + 16], path[PATH_MAX];
    if (!name)
        return -1;
    snprintf(file, sizeof file, "%s" SC_SESSION_EXT, name);
    if (sc_jail_resolve(&ctx, s->srv->data_real, file, path, sizeof path)) {
        sc_srv_send_error(s, ctx.code == SC_EFORBIDDEN ? "forbidden" : "not_found", id,
                          "load: %s", ctx.msg);
        return -1;
    }
    return queue(s, msg, id, JOB_LOAD, name, path);
}

/* ---- the worker --------------------------------------------------------- */

void sc_srv_save(session *s, job *j)
{
    sc_context ctx = {0};
    json_t *id = json_object_get(j->msg, "id");
    sc_state *st = NULL;
    char *text = NULL;
    if (!s->vol) {
        sc_srv_send_error(s, "no_volume", id, "save: no volume is open");
        return;
    }
    if (!s->vol->key) {   /* private: an upload, gone once it was read */
        sc_srv_send_error(s, "forbidden", id, "save: %s was uploaded, and a saved "
                          "session names a volume of the data directory", s->vol_name);
        return;
    }
    if (sc_state_create(&ctx, &st) || sc_state_set_string(&ctx, &st->volume, s->vol_name) ||
        sc_state_set_string(&ctx, &st->raw, s->vol->raw) ||
        (st->view = s->ro.view, st->zoom = s->ro.zoom, st->width = s->ro.width,
         st->height = s->ro.height, st->engine = s->ro.engine,
         sc_state_capture(&ctx, st, s->pipe)) ||
        sc_state_format(&ctx, st, NULL, &text)) {
        sc_srv_send_error(s, "internal", id, "save: %s", ctx.msg);
    } else if (strlen(text) > SC_STATE_MAX_BYTES) {
        sc_srv_send_error(s, "too_large", id, "save: the session is %zu bytes, over the "
                          "limit of %zu", strlen(text), SC_STATE_MAX_BYTES);
    } else if (sc_file_write_atomic(&ctx, j->path, text, strlen(text))) {
        /* the message names the server's file: show the client's name */
        const char *m = strstr(ctx.msg, ": ");
        sc_srv_send_error(s, "io", id, "save: %s" SC_SESSION_EXT "%s", j->name,
                          m ? m : "");
    } else {
        sc_srv_send_json(s, json_pack("{s:s, s:s, s:s, s:I, s:o, s:O?}", "type", "saved",
                                      "name", j->name, "volume", s->vol_name,
                                      "bytes", (json_int_t)strlen(text), "sessions",
                                      sc_srv_sessions_list(s->srv->data_real), "id", id));
    }
    free(text);
    sc_state_destroy(&st);
}

/* The document's volume as a name of the data folder: relative, inside
 * it (sc_jail_resolve) or a phantom; path the file to read.  0, or -1
 * after the error went out. */
static int load_volume_name(session *s, json_t *id, const char *name, const sc_state *st,
                            char *path, size_t size)
{
    sc_context ctx = {0};
    if (!strcmp(st->volume, "demo") || !strncmp(st->volume, "demo:", 5)) {
        snprintf(path, size, "%s", st->volume);
        return 0;
    }
    if (st->raw_offset || st->volume_index || st->series || st->space != SC_SPACE_PATIENT) {
        sc_srv_send_error(s, "bad_param", id, "load: %s" SC_SESSION_EXT ": volume: "
                          "raw_offset, index, series and space voxel are the command "
                          "line's (shearcast render --state); the server opens volumes "
                          "without them", name);
        return -1;
    }
    if (sc_jail_resolve(&ctx, s->srv->data_real, st->volume, path, size)) {
        sc_srv_send_error(s, ctx.code == SC_EFORBIDDEN ? "forbidden"
                             : ctx.code == SC_EINVAL ? "bad_field" : "not_found",
                          id, "load: %s" SC_SESSION_EXT ": volume.path: %s", name, ctx.msg);
        return -1;
    }
    return 0;
}

/* The set message of a document: its camera, size, engine (when this
 * server has it), handlers and every parameter. */
static json_t *set_of_state(session *s, const sc_state *st, json_t *id)
{
    json_t *h = json_object(), *p = json_object(), *m;
    for (int i = 0; i < SC_STAGE_COUNT; i++)
        if (st->select[i])
            json_object_set_new(h, sc_stage_name((sc_stage)i), json_string(st->select[i]));
    for (int i = 0; i < st->nparams; i++)
        json_object_set_new(p, st->params[i].key, json_string(st->params[i].value));
    m = json_pack("{s:s, s:[f,f,f], s:[f,f], s:o, s:[i,i], s:o, s:o, s:O?}", "type", "set",
                  "view", st->view.az, st->view.el, st->view.roll, "pan", st->view.pan[0],
                  st->view.pan[1], "zoom", st->zoom > 0 ? json_real(st->zoom) : json_null(),
                  "size", st->width, st->height, "handlers", h, "params", p, "id", id);
    if (m && sc_srv_engine_allowed(s->srv, st->engine))
        json_object_set_new(m, "engine", json_string(sc_engine_name(st->engine)));
    return m;
}

/* Reads, parses and checks the document (its pipeline staged on a scratch
 * pipeline that reads no files, as the session's), before the session is
 * touched; NULL after the error went out. */
static sc_state *read_checked(session *s, job *j, json_t *id)
{
    sc_context ctx = {0};
    char label[SC_SESSION_NAME_MAX + 16];
    sc_pipeline *scratch = NULL;
    sc_state *st = NULL;
    struct stat sb;
    snprintf(label, sizeof label, "%s" SC_SESSION_EXT, j->name);
    if (stat(j->path, &sb) == 0 && (uint64_t)sb.st_size > SC_STATE_MAX_BYTES) {
        sc_srv_send_error(s, "too_large", id, "load: %s: %lld bytes, over the limit of "
                          "%zu for a session", label, (long long)sb.st_size,
                          SC_STATE_MAX_BYTES);
        return NULL;
    }
    FILE *f = fopen(j->path, "rb");
    char *text = sc_malloc(SC_STATE_MAX_BYTES + 1);
    size_t n = f && text ? fread(text, 1, SC_STATE_MAX_BYTES + 1, f) : 0;
    int rc = !f ? sc_error(&ctx, SC_EIO, "%s: %s", label, strerror(errno))
             : !text ? sc_error(&ctx, SC_ENOMEM, "%s: out of memory", label)
                     : sc_state_parse(&ctx, label, text, n, NULL, &st);
    if (f)
        fclose(f);
    free(text);
    if (!rc && !(rc = sc_pipeline_create(&ctx, &scratch))) {
        sc_pipeline_forbid_files(scratch, 1);
        if (!(rc = sc_state_apply(&ctx, st, scratch, label)))
            rc = sc_pipeline_commit(&ctx, scratch);
        sc_pipeline_destroy(&scratch);
    }
    if (rc) {
        sc_srv_send_error(s, rc == SC_ENOMEM ? "internal" : rc == SC_EIO ? "not_found"
                                                                          : "bad_param",
                          id, "load: %s", ctx.msg);
        sc_state_destroy(&st);
    }
    return st;
}

int sc_srv_load(session *s, job *j)
{
    json_t *id = json_object_get(j->msg, "id"), *set = NULL, *o;
    char path[PATH_MAX];
    sc_state *st = read_checked(s, j, id);
    job open = {0};
    int ok = 0;
    if (!st || load_volume_name(s, id, j->name, st, path, sizeof path))
        goto out;
    if (st->width > SC_SERVER_MAX_IMAGE || st->height > SC_SERVER_MAX_IMAGE ||
        st->zoom > 1e6) {   /* set's limits, before the volume changes */
        sc_srv_send_error(s, "too_large", id, "load: %s" SC_SESSION_EXT ": image.size "
                          "%dx%d or camera.zoom %g: over the limits of %d per side and "
                          "1e6", j->name, st->width, st->height, st->zoom,
                          SC_SERVER_MAX_IMAGE);
        goto out;
    }
    /* the volume with every handler at its defaults, then the document */
    open.kind = JOB_LOAD;
    open.path = path;
    open.name = st->volume;
    open.raw = st->raw;
    open.msg = json_pack("{s:s, s:s, s:O?}", "type", "load", "preset", "defaults", "id", id);
    set = set_of_state(s, st, id);
    if (!open.msg || !set) {
        sc_srv_send_error(s, "internal", id, "load: out of memory");
        goto out;
    }
    if (!sc_srv_open_volume(s, &open))
        goto out;
    ok = 1;   /* a new volume: a frame either way */
    if (!sc_session_apply_set(s, set))
        goto out;
    s->state_seq++;
    if ((o = sc_srv_state_json(s))) {
        json_object_set_new(o, "session", json_string(j->name));
        if (id)
            json_object_set(o, "id", id);
        sc_srv_send_json(s, o);
    }
out:
    json_decref(open.msg);
    json_decref(set);
    sc_state_destroy(&st);
    return ok;
}

/* ---- the listing -------------------------------------------------------- */

static int by_name(const void *a, const void *b)
{
    return strcmp(json_string_value(json_object_get(*(json_t *const *)a, "name")),
                  json_string_value(json_object_get(*(json_t *const *)b, "name")));
}

json_t *sc_srv_sessions_list(const char *root)
{
    json_t *list = json_array(), **v, *sorted;
    const size_t ext = strlen(SC_SESSION_EXT);
    struct dirent *e;
    size_t n;
    DIR *d;
    if (!list || !root[0] || !(d = opendir(root)))
        return list;
    while ((e = readdir(d)) && json_array_size(list) < 10000) {
        char name[SC_SESSION_NAME_MAX + 1], full[PATH_MAX + 300];
        size_t len = strlen(e->d_name);
        struct stat sb;
        if (len <= ext || strcmp(e->d_name + len - ext, SC_SESSION_EXT) ||
            len - ext > SC_SESSION_NAME_MAX)
            continue;
        snprintf(name, sizeof name, "%.*s", (int)(len - ext), e->d_name);
        snprintf(full, sizeof full, "%s/%s", root, e->d_name);
        /* lstat: a link is not followed out of the folder; load refuses one
         * that leads out (sc_jail_resolve) */
        if (!name_ok(name) || lstat(full, &sb) != 0 || !S_ISREG(sb.st_mode))
            continue;
        json_array_append_new(list, json_pack("{s:s, s:I}", "name", name, "bytes",
                                              (json_int_t)sb.st_size));
    }
    closedir(d);
    n = json_array_size(list);
    if (n < 2)
        return list;
    v = sc_malloc(n * sizeof *v);
    sorted = json_array();
    if (!v || !sorted) {
        free(v);
        json_decref(sorted);
        return list;
    }
    for (size_t i = 0; i < n; i++)
        v[i] = json_array_get(list, i);
    qsort(v, n, sizeof *v, by_name);
    for (size_t i = 0; i < n; i++)
        json_array_append(sorted, v[i]);
    free(v);
    json_decref(list);
    return sorted;
}
