/* Saved sessions (include/shearcast/state.h, docs/sessions.md): the state
 * of a picture, captured from a pipeline and render options, as one JSON
 * document; the one serializer and the one parser of it. */
#define _DEFAULT_SOURCE
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <jansson.h>
#include <shearcast/labels.h>
#include <shearcast/state.h>
#include "core/alloc.h"
#include "io/io_internal.h"

/* ---- the state ---------------------------------------------------------- */

int sc_state_create(sc_context *ctx, sc_state **out)
{
    sc_state *st = sc_calloc(1, sizeof *st);
    *out = NULL;
    if (!st)
        return sc_error(ctx, SC_ENOMEM, "session: out of memory");
    st->space = SC_SPACE_PATIENT;
    st->width = st->height = 512;
    st->engine = SC_ENGINE_THREADS;
    *out = st;
    return SC_OK;
}

static void free_params(sc_state *st)
{
    for (int i = 0; i < st->nparams; i++) {
        free(st->params[i].key);
        free(st->params[i].value);
    }
    free(st->params);
    st->params = NULL;
    st->nparams = 0;
}

void sc_state_destroy(sc_state **stp)
{
    sc_state *st = stp ? *stp : NULL;
    if (!st)
        return;
    free(st->volume);
    free(st->raw);
    free(st->series);
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        free(st->select[s]);
    free_params(st);
    free(st);
    *stp = NULL;
}

int sc_state_set_string(sc_context *ctx, char **field, const char *value)
{
    char *copy = NULL;
    if (value && !(copy = sc_strdup(value)))
        return sc_error(ctx, SC_ENOMEM, "session: out of memory");
    free(*field);
    *field = copy;
    return SC_OK;
}

/* Appends key = value (both copied). */
static int add_param(sc_context *ctx, sc_state *st, const char *key, const char *value)
{
    sc_state_param *v = sc_realloc(st->params, ((size_t)st->nparams + 1) * sizeof *v);
    if (!v)
        return sc_error(ctx, SC_ENOMEM, "session: out of memory");
    st->params = v;
    v[st->nparams].key = sc_strdup(key);
    v[st->nparams].value = sc_strdup(value);
    if (!v[st->nparams].key || !v[st->nparams].value) {
        free(v[st->nparams].key);
        free(v[st->nparams].value);
        return sc_error(ctx, SC_ENOMEM, "session: out of memory");
    }
    st->nparams++;
    return SC_OK;
}

/* ---- capture ------------------------------------------------------------ */

/* The text of a file a parameter names, at most SC_PARAM_STRING_MAX bytes:
 * *binary when it holds bytes no text table has. */
static int read_param_file(sc_context *ctx, const char *key, const char *path, char **out,
                           int *binary)
{
    FILE *f = fopen(path, "rb");
    char *buf = sc_malloc(SC_PARAM_STRING_MAX + 2);
    size_t n = 0;
    *out = NULL;
    *binary = 0;
    if (!f || !buf) {
        int e = errno;
        if (f)
            fclose(f);
        free(buf);
        return f ? sc_error(ctx, SC_ENOMEM, "session: out of memory")
                 : sc_error(ctx, SC_EIO, "%s: '%s': %s", key, path, strerror(e));
    }
    n = fread(buf, 1, SC_PARAM_STRING_MAX + 1, f);
    fclose(f);
    if (n > SC_PARAM_STRING_MAX - 2) {
        free(buf);
        return sc_error(ctx, SC_ELIMIT, "%s: '%s' is over %d bytes, the longest "
                        "value a parameter holds", key, path, SC_PARAM_STRING_MAX - 2);
    }
    buf[n] = '\0';
    for (size_t i = 0; i < n && !*binary; i++) {
        unsigned char c = (unsigned char)buf[i];
        *binary = c < 0x20 && c != '\n' && c != '\r' && c != '\t';
    }
    *out = buf;
    return SC_OK;
}

/* The value a document keeps for parameter q of value text: the text of
 * the file it names, in the form the handler reads as text (a colour map
 * starting with '{' or '[', a table with a newline), or for a binary file
 * its absolute path. */
static int inline_file(sc_context *ctx, const char *key, const sc_param *q,
                       const char *text, char **out)
{
    size_t n = strlen(text);
    int names_file = (q->flags & SC_PARAM_FILE)
                         ? text[0] != '{' && text[0] != '[' && n >= 5 &&
                               !strcmp(text + n - 5, ".json")
                         : (q->flags & SC_PARAM_PATH) && text[0] && !strchr(text, '\n');
    char *data, real[PATH_MAX];
    int binary, rc;
    *out = NULL;
    if (!names_file)
        return SC_OK;
    if ((rc = read_param_file(ctx, key, text, &data, &binary)))
        return rc;
    if (binary && (q->flags & SC_PARAM_PATH)) {
        /* a PATH parameter is a label table (labels.table): a binary one
         * (ImageJ's .lut, with names from the .txt beside it) as the text
         * sc_labels_parse reads back the same, as the server hands it on */
        sc_labels *t = NULL;
        free(data);
        data = NULL;
        if (!sc_labels_load(NULL, text, &t) && !sc_labels_format(ctx, t, &data) &&
            strchr(data, '\n')) {
            sc_labels_destroy(&t);
            *out = data;
            return SC_OK;
        }
        sc_labels_destroy(&t);
        free(data);
        data = NULL;
    }
    if (binary) {   /* nothing the handler reads as text: the file, by its full path */
        free(data);
        if (!realpath(text, real))
            return sc_error(ctx, SC_EIO, "%s: '%s': %s", key, text, strerror(errno));
        return (*out = sc_strdup(real)) ? SC_OK
                                        : sc_error(ctx, SC_ENOMEM, "session: out of memory");
    }
    if (q->flags & SC_PARAM_FILE) {   /* the JSON text starts at its bracket */
        size_t skip = strspn(data, " \t\r\n");
        memmove(data, data + skip, strlen(data + skip) + 1);
        if (data[0] != '{' && data[0] != '[') {
            free(data);
            return sc_error(ctx, SC_EFORMAT, "%s: '%s' is not a JSON object or array",
                            key, text);
        }
    } else if (!strchr(data, '\n')) {
        strcat(data, "\n");   /* one line of table: still text, not a path */
    }
    *out = data;
    return SC_OK;
}

static int capture_handler(sc_context *ctx, sc_state *st, const sc_handler_class *c,
                           const sc_handler *h)
{
    for (const sc_param *q = c->params; q && q->name; q++) {
        char key[200], small[64], *big = NULL, *file = NULL;
        const char *text = small;
        int n = sc_param_format(q, h->priv, small, sizeof small), rc;
        if (c->stage < SC_STAGE_COUNT)
            snprintf(key, sizeof key, "%s.%s.%s", sc_stage_name(c->stage), c->name, q->name);
        else
            snprintf(key, sizeof key, "%s.%s", c->name, q->name);
        if (n >= (int)sizeof small) {
            if (!(big = sc_malloc((size_t)n + 1)))
                return sc_error(ctx, SC_ENOMEM, "session: out of memory");
            sc_param_format(q, h->priv, big, (size_t)n + 1);
            text = big;
        }
        rc = inline_file(ctx, key, q, text, &file);
        if (!rc)
            rc = add_param(ctx, st, key, file ? file : text);
        free(big);
        free(file);
        if (rc)
            return rc;
    }
    return SC_OK;
}

int sc_state_capture(sc_context *ctx, sc_state *st, sc_pipeline *p)
{
    const sc_handler_class *rc = sc_pipeline_region_class();
    sc_handler *h;
    int err;
    for (int s = 0; s < SC_STAGE_COUNT; s++) {
        h = sc_pipeline_active(p, (sc_stage)s);
        if (h && (err = sc_state_set_string(ctx, &st->select[s], h->cls->name)))
            return err;
    }
    free_params(st);
    for (const sc_handler_class *const *c = sc_handler_classes(); *c; c++)
        if ((h = sc_pipeline_handler(p, (*c)->stage, (*c)->name)) &&
            (err = capture_handler(ctx, st, *c, h)))
            return err;
    if ((h = sc_pipeline_handler(p, SC_STAGE_COUNT, rc->name)) &&
        (err = capture_handler(ctx, st, rc, h)))
        return err;
    return SC_OK;
}

int sc_state_apply(sc_context *ctx, const sc_state *st, sc_pipeline *p, const char *name)
{
    char field[240];
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        if (st->select[s] && sc_pipeline_select(ctx, p, (sc_stage)s, st->select[s])) {
            snprintf(field, sizeof field, "%s: handlers.%s", name, sc_stage_name((sc_stage)s));
            return sc_error_prefix(ctx, field);
        }
    for (int i = 0; i < st->nparams; i++)
        if (sc_pipeline_set(ctx, p, st->params[i].key, st->params[i].value)) {
            snprintf(field, sizeof field, "%s: params.%.200s", name, st->params[i].key);
            return sc_error_prefix(ctx, field);
        }
    return SC_OK;
}

/* ---- the serializer ----------------------------------------------------- */

/* The parameter a document key names ("STAGE.HANDLER.PARAM",
 * "region.PARAM"); NULL if none. */
static const sc_param *param_of_key(const char *key)
{
    char parts[3][96];
    int n = 0;
    for (const char *s = key; n < 3; n++) {
        size_t len = strcspn(s, ".");
        if (len >= sizeof parts[0])
            return NULL;
        memcpy(parts[n], s, len);
        parts[n][len] = '\0';
        s += len;
        if (!*s) {
            n++;
            break;
        }
        s++;
    }
    if (n == 2 && !strcmp(parts[0], sc_pipeline_region_class()->name))
        return sc_param_find(sc_pipeline_region_class()->params, parts[1]);
    if (n != 3)
        return NULL;
    for (int s = 0; s < SC_STAGE_COUNT; s++)
        if (!strcmp(parts[0], sc_stage_name((sc_stage)s))) {
            const sc_handler_class *c = sc_handler_class_find((sc_stage)s, parts[1]);
            return c ? sc_param_find(c->params, parts[2]) : NULL;
        }
    return NULL;
}

/* A parameter's text as the JSON value of its type: true/false, an
 * integer, a number (null: auto), else a string. */
static json_t *param_value(const char *key, const char *text)
{
    const sc_param *q = param_of_key(key);
    char *end;
    if (q && q->type == SC_PARAM_BOOL && (!strcmp(text, "true") || !strcmp(text, "false")))
        return json_boolean(!strcmp(text, "true"));
    if (q && q->type == SC_PARAM_INT) {
        long long v = strtoll(text, &end, 10);
        if (end != text && !*end)
            return json_integer(v);
    }
    if (q && q->type == SC_PARAM_FLOAT) {
        double v;
        if (!strcmp(text, "auto"))
            return json_null();
        v = strtod(text, &end);
        if (end != text && !*end && isfinite(v))
            return json_real(v);
    }
    return json_string(text);
}

/* The volume's name in a document in folder dir: below dir, relative to
 * it; else absolute; a phantom as it is. */
static int volume_name(sc_context *ctx, const char *volume, const char *dir, char *out,
                       size_t size)
{
    char abs[PATH_MAX + 2], cwd[PATH_MAX];
    if (!dir || !strcmp(volume, "demo") || !strncmp(volume, "demo:", 5)) {
        snprintf(out, size, "%s", volume);
        return SC_OK;
    }
    if (!realpath(volume, abs)) {   /* not there (yet): as given, made absolute */
        if (volume[0] == '/')
            snprintf(abs, sizeof abs, "%s", volume);
        else if (getcwd(cwd, sizeof cwd))
            snprintf(abs, sizeof abs, "%s/%s", cwd, volume);
        else
            return sc_error(ctx, SC_EIO, "session: the current folder: %s", strerror(errno));
    }
    if (sc_path_inside(dir, abs) && abs[strlen(dir)] == '/')
        snprintf(out, size, "%s", abs + strlen(dir) + 1);
    else
        snprintf(out, size, "%s", abs);
    return SC_OK;
}

static json_t *opt_string(const char *s)
{
    return s ? json_string(s) : json_null();
}

static json_t *opt_int(int v)
{
    return v ? json_integer(v) : json_null();
}

int sc_state_format(sc_context *ctx, const sc_state *st, const char *dir, char **text)
{
    char vol[PATH_MAX + 2], *body = NULL;
    json_t *doc, *handlers = json_object(), *params = json_object();
    int rc;
    *text = NULL;
    if (!st->volume)
        return sc_error(ctx, SC_EINVAL, "session: no volume to save");
    if ((rc = volume_name(ctx, st->volume, dir, vol, sizeof vol)))
        return rc;
    for (int s = 0; handlers && s < SC_STAGE_COUNT; s++)
        if (st->select[s])
            json_object_set_new(handlers, sc_stage_name((sc_stage)s),
                                json_string(st->select[s]));
    for (int i = 0; params && i < st->nparams; i++)
        json_object_set_new(params, st->params[i].key,
                            param_value(st->params[i].key, st->params[i].value));
    doc = json_pack("{s:s, s:i, s:{s:s, s:o, s:I, s:i, s:o, s:s}, "
                    "s:{s:[f,f,f], s:[f,f], s:o}, s:{s:[i,i], s:o, s:o}, "
                    "s:{s:s, s:o, s:o, s:b}, s:o, s:o}",
                    "format", SC_STATE_FORMAT, "version", SC_STATE_VERSION,
                    "volume", "path", vol, "raw", opt_string(st->raw),
                    "raw_offset", (json_int_t)st->raw_offset, "index", st->volume_index,
                    "series", opt_string(st->series),
                    "space", st->space == SC_SPACE_VOXEL ? "voxel" : "patient",
                    "camera", "view", st->view.az, st->view.el, st->view.roll,
                    "pan", st->view.pan[0], st->view.pan[1],
                    "zoom", st->zoom > 0 ? json_real(st->zoom) : json_null(),
                    "image", "size", st->width, st->height,
                    "bit_depth", opt_int(st->bit_depth), "quality", opt_int(st->quality),
                    "engine", "name", sc_engine_name(st->engine),
                    "threads", opt_int(st->threads),
                    "ray_step", st->ray_step > 0 ? json_real(st->ray_step) : json_null(),
                    "generic", st->generic, "handlers", handlers, "params", params);
    if (doc && (body = json_dumps(doc, JSON_INDENT(2) | JSON_PRESERVE_ORDER)) &&
        (*text = sc_malloc(strlen(body) + 2)))
        snprintf(*text, strlen(body) + 2, "%s\n", body);   /* a text file's last newline */
    free(body);
    json_decref(doc);
    if (!*text)
        return sc_error(ctx, SC_ENOMEM, "session: cannot build the document");
    return SC_OK;
}
