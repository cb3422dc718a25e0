/* Saved sessions: the one parser of the document (include/shearcast/state.h,
 * docs/sessions.md), its file reading and the atomic write.  Every error
 * names the file and the field. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <jansson.h>
#include <shearcast/state.h>
#include "core/alloc.h"

/* The document being read: its name for messages. */
typedef struct reader {
    sc_context *ctx;
    const char *name;
} reader;

static int bad(reader *r, const char *field, const char *what)
{
    return sc_error(r->ctx, SC_EFORMAT, "%s: %s: %s", r->name, field, what);
}

/* Refuses a member of o not in names (NULL-terminated). */
static int known_members(reader *r, json_t *o, const char *section,
                         const char *const *names)
{
    const char *key;
    json_t *v;
    json_object_foreach(o, key, v) {
        int ok = 0;
        char valid[256];
        size_t len = 0;
        valid[0] = '\0';
        for (const char *const *n = names; *n; n++) {
            ok |= !strcmp(key, *n);
            len += (size_t)snprintf(valid + len, len < sizeof valid ? sizeof valid - len : 0,
                                    "%s%s", n == names ? "" : ", ", *n);
        }
        if (!ok)
            return sc_error(r->ctx, SC_EFORMAT, "%s: %s%s'%.64s': unknown member "
                            "(valid: %s)", r->name, section, section[0] ? ": " : "",
                            key, valid);
    }
    return SC_OK;
}

/* A section object; absent: NULL and SC_OK. */
static int section(reader *r, json_t *doc, const char *name, json_t **out,
                   const char *const *names)
{
    *out = json_object_get(doc, name);
    if (!*out)
        return SC_OK;
    if (!json_is_object(*out))
        return bad(r, name, "expected an object");
    return known_members(r, *out, name, names);
}

/* An integer member in [lo, hi]; null allowed (then *out = 0) when
 * nullable; absent leaves *out. */
static int int_member(reader *r, json_t *o, const char *sec, const char *key, long long lo,
                      long long hi, int nullable, long long *out)
{
    json_t *v = json_object_get(o, key);
    char field[96], what[128];
    if (!v)
        return SC_OK;
    if (nullable && json_is_null(v)) {
        *out = 0;
        return SC_OK;
    }
    if (json_is_integer(v) && json_integer_value(v) >= lo && json_integer_value(v) <= hi) {
        *out = json_integer_value(v);
        return SC_OK;
    }
    snprintf(field, sizeof field, "%s.%s", sec, key);
    snprintf(what, sizeof what, "expected an integer %lld..%lld%s", lo, hi,
             nullable ? " or null" : "");
    return bad(r, field, what);
}

/* A number > 0 or null (0); absent leaves *out. */
static int positive_member(reader *r, json_t *o, const char *sec, const char *key,
                           double *out)
{
    json_t *v = json_object_get(o, key);
    char field[96];
    if (!v)
        return SC_OK;
    if (json_is_null(v)) {
        *out = 0;
        return SC_OK;
    }
    if (json_is_number(v) && isfinite(json_number_value(v)) && json_number_value(v) > 0) {
        *out = json_number_value(v);
        return SC_OK;
    }
    snprintf(field, sizeof field, "%s.%s", sec, key);
    return bad(r, field, "expected a number > 0 or null");
}

/* A string member (null: NULL when nullable); absent leaves *out. */
static int string_member(reader *r, json_t *o, const char *sec, const char *key,
                         int nullable, char **out)
{
    json_t *v = json_object_get(o, key);
    char field[96];
    if (!v)
        return SC_OK;
    if (nullable && json_is_null(v))
        return sc_state_set_string(r->ctx, out, NULL);
    if (json_is_string(v) && json_string_length(v) > 0)
        return sc_state_set_string(r->ctx, out, json_string_value(v));
    snprintf(field, sizeof field, "%s.%s", sec, key);
    return bad(r, field, nullable ? "expected a string or null" : "expected a string");
}

/* An array of min..max finite numbers into out. */
static int numbers_member(reader *r, json_t *o, const char *sec, const char *key, int min,
                          int max, double *out, const char *shape)
{
    json_t *v = json_object_get(o, key);
    char field[96];
    size_t n;
    if (!v)
        return SC_OK;
    snprintf(field, sizeof field, "%s.%s", sec, key);
    if (!json_is_array(v) || (n = json_array_size(v)) < (size_t)min || n > (size_t)max)
        return bad(r, field, shape);
    for (size_t i = 0; i < n; i++) {
        json_t *x = json_array_get(v, i);
        if (!json_is_number(x) || !isfinite(json_number_value(x)) ||
            fabs(json_number_value(x)) > 1e9)
            return bad(r, field, shape);
        out[i] = json_number_value(x);
    }
    return SC_OK;
}

static int parse_volume(reader *r, json_t *doc, const char *dir, sc_state *st)
{
    static const char *const names[] = {"path", "raw", "raw_offset", "index", "series",
                                        "space", NULL};
    json_t *o, *sp;
    long long v;
    int rc;
    if ((rc = section(r, doc, "volume", &o, names)))
        return rc;
    if (!o)
        return bad(r, "volume", "missing (the volume's path and load options)");
    if (!json_object_get(o, "path"))
        return bad(r, "volume.path", "missing");
    if ((rc = string_member(r, o, "volume", "path", 0, &st->volume)) ||
        (rc = string_member(r, o, "volume", "raw", 1, &st->raw)) ||
        (rc = string_member(r, o, "volume", "series", 1, &st->series)))
        return rc;
    v = st->raw_offset;
    if ((rc = int_member(r, o, "volume", "raw_offset", 0, INT64_MAX, 0, &v)))
        return rc;
    st->raw_offset = v;
    v = st->volume_index;
    if ((rc = int_member(r, o, "volume", "index", 0, INT_MAX, 0, &v)))
        return rc;
    st->volume_index = (int)v;
    if ((sp = json_object_get(o, "space"))) {
        const char *s = json_string_value(sp);
        if (!s || (strcmp(s, "patient") && strcmp(s, "voxel")))
            return bad(r, "volume.space", "expected \"patient\" or \"voxel\"");
        st->space = !strcmp(s, "voxel") ? SC_SPACE_VOXEL : SC_SPACE_PATIENT;
    }
    /* a relative file name is relative to the document's folder */
    if (dir && st->volume[0] != '/' && strcmp(st->volume, "demo") &&
        strncmp(st->volume, "demo:", 5)) {
        size_t n = strlen(dir) + strlen(st->volume) + 2;
        char *joined = sc_malloc(n);
        if (!joined)
            return sc_error(r->ctx, SC_ENOMEM, "%s: out of memory", r->name);
        snprintf(joined, n, "%s/%s", dir, st->volume);
        free(st->volume);
        st->volume = joined;
    }
    return SC_OK;
}

static int parse_camera_image(reader *r, json_t *doc, sc_state *st)
{
    static const char *const cam[] = {"view", "pan", "zoom", NULL};
    static const char *const img[] = {"size", "bit_depth", "quality", NULL};
    json_t *o;
    double view[3] = {0, 0, 0}, size[2];
    long long v;
    int rc;
    if ((rc = section(r, doc, "camera", &o, cam)))
        return rc;
    if (o && json_object_get(o, "view")) {
        if ((rc = numbers_member(r, o, "camera", "view", 1, 3, view,
                                 "expected [az, el, roll] in degrees (finite numbers)")))
            return rc;
        st->view.az = view[0];
        st->view.el = view[1];
        st->view.roll = view[2];
    }
    if (o && ((rc = numbers_member(r, o, "camera", "pan", 2, 2, st->view.pan,
                                   "expected [x, y] in object units (finite numbers)")) ||
              (rc = positive_member(r, o, "camera", "zoom", &st->zoom))))
        return rc;
    if ((rc = section(r, doc, "image", &o, img)) || !o)
        return rc;
    if (json_object_get(o, "size")) {
        if ((rc = numbers_member(r, o, "image", "size", 2, 2, size,
                                 "expected [w, h], integers 1..16384")))
            return rc;
        if (size[0] != floor(size[0]) || size[1] != floor(size[1]) || size[0] < 1 ||
            size[1] < 1 || size[0] > SC_MAX_IMAGE || size[1] > SC_MAX_IMAGE)
            return bad(r, "image.size", "expected [w, h], integers 1..16384");
        st->width = (int)size[0];
        st->height = (int)size[1];
    }
    v = st->bit_depth;
    if ((rc = int_member(r, o, "image", "bit_depth", 8, 16, 1, &v)))
        return rc;
    if (v && v != 8 && v != 16)
        return bad(r, "image.bit_depth", "expected 8, 16 or null");
    st->bit_depth = (int)v;
    v = st->quality;
    if ((rc = int_member(r, o, "image", "quality", 1, 100, 1, &v)))
        return rc;
    st->quality = (int)v;
    return SC_OK;
}

static int parse_engine(reader *r, json_t *doc, sc_state *st)
{
    static const char *const names[] = {"name", "threads", "ray_step", "generic", NULL};
    json_t *o, *v;
    long long n;
    int rc;
    if ((rc = section(r, doc, "engine", &o, names)) || !o)
        return rc;
    if ((v = json_object_get(o, "name"))) {
        if (!json_is_string(v))
            return bad(r, "engine.name", "expected a string");
        if (sc_engine_parse(r->ctx, json_string_value(v), &st->engine)) {
            char field[160];
            snprintf(field, sizeof field, "%s: engine.name", r->name);
            return sc_error_prefix(r->ctx, field);
        }
    }
    n = st->threads;
    if ((rc = int_member(r, o, "engine", "threads", 0, 1024, 1, &n)) ||
        (rc = positive_member(r, o, "engine", "ray_step", &st->ray_step)))
        return rc;
    st->threads = (int)n;
    if ((v = json_object_get(o, "generic"))) {
        if (!json_is_boolean(v))
            return bad(r, "engine.generic", "expected true or false");
        st->generic = json_is_true(v);
    }
    return SC_OK;
}

static int parse_handlers(reader *r, json_t *doc, sc_state *st)
{
    json_t *o = json_object_get(doc, "handlers"), *v;
    const char *key;
    if (!o)
        return SC_OK;
    if (!json_is_object(o))
        return bad(r, "handlers", "expected an object {stage: handler}");
    json_object_foreach(o, key, v) {
        int stage = -1, rc;
        char field[96], valid[256];
        size_t len = 0;
        for (int s = 0; s < SC_STAGE_COUNT; s++)
            if (!strcmp(key, sc_stage_name((sc_stage)s)))
                stage = s;
        snprintf(field, sizeof field, "handlers.%.64s", key);
        if (stage < 0)
            return bad(r, field, "unknown stage (valid: resample, classify, shade, "
                       "integrate, warp)");
        if (!json_is_string(v))
            return bad(r, field, "expected a handler's name (a string)");
        if (sc_handler_class_find((sc_stage)stage, json_string_value(v))) {
            if ((rc = sc_state_set_string(r->ctx, &st->select[stage], json_string_value(v))))
                return rc;
            continue;
        }
        valid[0] = '\0';
        for (const sc_handler_class *const *c = sc_handler_classes(); *c; c++)
            if ((int)(*c)->stage == stage && len < sizeof valid)
                len += (size_t)snprintf(valid + len, sizeof valid - len, "%s%s",
                                        len ? ", " : "", (*c)->name);
        return sc_error(r->ctx, SC_EFORMAT, "%s: %s: unknown handler '%.64s' (valid: %s)",
                        r->name, field, json_string_value(v), valid);
    }
    return SC_OK;
}

/* params: {key: scalar}, each kept as the text sc_pipeline_set takes; the
 * names are checked where they are staged (sc_state_apply). */
static int parse_params(reader *r, json_t *doc, sc_state *st)
{
    json_t *o = json_object_get(doc, "params"), *v;
    const char *key;
    if (!o)
        return SC_OK;
    if (!json_is_object(o))
        return bad(r, "params", "expected an object {\"STAGE.HANDLER.PARAM\": value}");
    json_object_foreach(o, key, v) {
        char buf[64], field[240];
        const char *text = buf;
        int rc;
        snprintf(field, sizeof field, "params.%.200s", key);
        if (json_is_string(v))
            text = json_string_value(v);
        else if (json_is_integer(v))
            snprintf(buf, sizeof buf, "%lld", (long long)json_integer_value(v));
        else if (json_is_real(v))
            snprintf(buf, sizeof buf, "%.17g", json_real_value(v));
        else if (json_is_boolean(v))
            text = json_is_true(v) ? "true" : "false";
        else if (json_is_null(v))
            text = "auto";
        else
            return bad(r, field, "expected a number, boolean, string or null");
        sc_state_param *p = sc_realloc(st->params, ((size_t)st->nparams + 1) * sizeof *p);
        if (!p)
            return sc_error(r->ctx, SC_ENOMEM, "%s: out of memory", r->name);
        st->params = p;
        p[st->nparams].key = sc_strdup(key);
        p[st->nparams].value = sc_strdup(text);
        rc = !p[st->nparams].key || !p[st->nparams].value;
        st->nparams++;   /* freed with the state either way */
        if (rc)
            return sc_error(r->ctx, SC_ENOMEM, "%s: out of memory", r->name);
    }
    return SC_OK;
}

static int parse_head(reader *r, json_t *doc)
{
    static const char *const names[] = {"format", "version", "volume", "camera", "image",
                                        "engine", "handlers", "params", NULL};
    json_t *f = json_object_get(doc, "format"), *v = json_object_get(doc, "version");
    if (!f || !json_is_string(f) || strcmp(json_string_value(f), SC_STATE_FORMAT))
        return bad(r, "format", "expected \"" SC_STATE_FORMAT "\" (not a shearcast "
                   "session document)");
    if (!v || !json_is_integer(v) || json_integer_value(v) < 1)
        return bad(r, "version", "expected an integer >= 1");
    if (json_integer_value(v) > SC_STATE_VERSION)
        return sc_error(r->ctx, SC_EUNSUPPORTED, "%s: version %lld: a later shearcast "
                        "wrote it; this one reads session documents of version %d",
                        r->name, (long long)json_integer_value(v), SC_STATE_VERSION);
    return known_members(r, doc, "", names);
}

int sc_state_parse(sc_context *ctx, const char *name, const char *text, size_t len,
                   const char *dir, sc_state **out)
{
    reader r = {ctx, name};
    json_error_t err;
    json_t *doc;
    sc_state *st = NULL;
    int rc;
    *out = NULL;
    if (len > SC_STATE_MAX_BYTES)
        return sc_error(ctx, SC_ELIMIT, "%s: %zu bytes, over the limit of %zu for a "
                        "session document", name, len, SC_STATE_MAX_BYTES);
    doc = json_loadb(text, len, JSON_REJECT_DUPLICATES, &err);
    if (!doc)
        return sc_error(ctx, SC_EFORMAT, "%s: not a session document: line %d, column "
                        "%d: %s", name, err.line, err.column, err.text);
    if (!json_is_object(doc))
        rc = sc_error(ctx, SC_EFORMAT, "%s: not a session document: expected a JSON "
                      "object", name);
    else if (!(rc = parse_head(&r, doc)) && !(rc = sc_state_create(ctx, &st)))
        if (!(rc = parse_volume(&r, doc, dir, st)) && !(rc = parse_camera_image(&r, doc, st)) &&
            !(rc = parse_engine(&r, doc, st)) && !(rc = parse_handlers(&r, doc, st)))
            rc = parse_params(&r, doc, st);
    json_decref(doc);
    if (rc)
        sc_state_destroy(&st);
    *out = st;
    return rc;
}

/* ---- files -------------------------------------------------------------- */

/* The resolved folder of path into dir. */
static int folder_of(sc_context *ctx, const char *path, char *dir)
{
    char tmp[PATH_MAX];
    const char *slash = strrchr(path, '/');
    if (slash == path)
        snprintf(tmp, sizeof tmp, "/");
    else if (slash)
        snprintf(tmp, sizeof tmp, "%.*s", (int)(slash - path), path);
    else
        snprintf(tmp, sizeof tmp, ".");
    if (!realpath(tmp, dir))
        return sc_error(ctx, SC_EIO, "%s: its folder '%s': %s", path, tmp, strerror(errno));
    return SC_OK;
}

int sc_state_read(sc_context *ctx, const char *path, sc_state **out)
{
    char dir[PATH_MAX], *text;
    FILE *f;
    size_t n;
    int rc;
    *out = NULL;
    if (!(f = fopen(path, "rb")))
        return sc_error(ctx, SC_EIO, "%s: %s", path, strerror(errno));
    if (!(text = sc_malloc(SC_STATE_MAX_BYTES + 1))) {
        fclose(f);
        return sc_error(ctx, SC_ENOMEM, "%s: out of memory", path);
    }
    n = fread(text, 1, SC_STATE_MAX_BYTES + 1, f);
    rc = ferror(f) ? sc_error(ctx, SC_EIO, "%s: %s", path, strerror(errno)) : SC_OK;
    fclose(f);
    if (!rc && !(rc = folder_of(ctx, path, dir)))
        rc = sc_state_parse(ctx, path, text, n, dir, out);
    free(text);
    return rc;
}

int sc_state_write(sc_context *ctx, const char *path, const sc_state *st)
{
    char dir[PATH_MAX], *text;
    int rc;
    if ((rc = folder_of(ctx, path, dir)) || (rc = sc_state_format(ctx, st, dir, &text)))
        return rc;
    if (strlen(text) > SC_STATE_MAX_BYTES)
        rc = sc_error(ctx, SC_ELIMIT, "%s: the document is %zu bytes, over the limit of "
                      "%zu", path, strlen(text), SC_STATE_MAX_BYTES);
    else
        rc = sc_file_write_atomic(ctx, path, text, strlen(text));
    free(text);
    return rc;
}

int sc_file_write_atomic(sc_context *ctx, const char *path, const void *data, size_t len)
{
    char tmp[PATH_MAX], dir[PATH_MAX];
    const char *slash = strrchr(path, '/');
    const char *p = data;
    int fd, dfd, e = 0;
    if (snprintf(tmp, sizeof tmp, "%s.tmp.XXXXXX", path) >= (int)sizeof tmp)
        return sc_error(ctx, SC_ELIMIT, "%s: path too long", path);
    snprintf(dir, sizeof dir, "%.*s", slash ? (int)(slash - path) + (slash == path) : 1,
             slash ? path : ".");
    if ((fd = mkostemp(tmp, O_CLOEXEC)) < 0)
        return sc_error(ctx, SC_EIO, "%s: cannot write: %s", path, strerror(errno));
    while (len > 0 && !e) {
        ssize_t n = write(fd, p, len);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            e = n < 0 ? errno : ENOSPC;
        else {
            p += n;
            len -= (size_t)n;
        }
    }
    if (!e && fchmod(fd, 0644) != 0)
        e = errno;
    if (!e && fsync(fd) != 0)
        e = errno;
    if (close(fd) != 0 && !e)
        e = errno;
    if (!e && rename(tmp, path) != 0)
        e = errno;
    if (e) {
        unlink(tmp);
        return sc_error(ctx, SC_EIO, "%s: cannot write: %s", path, strerror(e));
    }
    /* the rename itself on disk: the folder's entry */
    if ((dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC)) >= 0) {
        int rc = fsync(dfd);
        e = rc ? errno : 0;
        close(dfd);
        if (rc && e != EINVAL)   /* some file systems cannot sync a folder */
            return sc_error(ctx, SC_EIO, "%s: written, but its folder not synced: %s",
                            path, strerror(e));
    }
    return SC_OK;
}
