/* classify: label tables (include/shearcast/labels.h): the text formats
 * of ITK-SNAP, FreeSurfer, FSL and mricron, ImageJ's binary .lut, the
 * fixed palette. */
#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <shearcast/labels.h>
#include "core/alloc.h"

/* Kelly's 22 colours of maximum contrast without white and black. */
static const unsigned char kelly[20][3] = {
    {0xF3, 0xC3, 0x00}, {0x87, 0x56, 0x92}, {0xF3, 0x84, 0x00}, {0xA1, 0xCA, 0xF1},
    {0xBE, 0x00, 0x32}, {0xC2, 0xB2, 0x80}, {0x84, 0x84, 0x82}, {0x00, 0x88, 0x56},
    {0xE6, 0x8F, 0xAC}, {0x00, 0x67, 0xA5}, {0xF9, 0x93, 0x79}, {0x60, 0x4E, 0x97},
    {0xF6, 0xA6, 0x00}, {0xB3, 0x44, 0x6C}, {0xDC, 0xD3, 0x00}, {0x88, 0x2D, 0x17},
    {0x8D, 0xB6, 0x00}, {0x65, 0x45, 0x22}, {0xE2, 0x58, 0x22}, {0x2B, 0x3D, 0x26},
};

void sc_label_palette(int64_t value, float rgb[3])
{
    if (value == 0) {
        rgb[0] = rgb[1] = rgb[2] = 0.25f;
        return;
    }
    int64_t k = (value > 0 ? value - 1 : -value) % 20;
    for (int c = 0; c < 3; c++)
        rgb[c] = kelly[k][c] / 255.0f;
}

void sc_labels_destroy(sc_labels **labels)
{
    if (!labels || !*labels)
        return;
    free((*labels)->label);
    free(*labels);
    *labels = NULL;
}

const sc_label *sc_labels_find(const sc_labels *labels, int64_t value)
{
    int a = 0, b = labels ? labels->count - 1 : -1;
    while (a <= b) {
        int m = a + (b - a) / 2;
        if (labels->label[m].value == value)
            return &labels->label[m];
        if (labels->label[m].value < value)
            a = m + 1;
        else
            b = m - 1;
    }
    return NULL;
}

static int by_value(const void *a, const void *b)
{
    int64_t x = ((const sc_label *)a)->value, y = ((const sc_label *)b)->value;
    return x < y ? -1 : x > y;
}

/* A number token (strtod takes all of it). */
static int number(const char *tok, double *v)
{
    char *end;
    if (!tok || !*tok)
        return 0;
    errno = 0;
    *v = strtod(tok, &end);
    return *end == '\0' && errno == 0;
}

static int add(sc_context *ctx, sc_labels *t, int *cap, const sc_label *l,
               const char *what, int line)
{
    if (t->count >= SC_LABELS_MAX)
        return sc_error(ctx, SC_ELIMIT, "%s line %d: more than %d labels", what, line,
                        SC_LABELS_MAX);
    if (t->count == *cap) {
        int nc = *cap ? 2 * *cap : 64;
        sc_label *n = realloc(t->label, sizeof *n * (size_t)nc);
        if (!n)
            return sc_error(ctx, SC_ENOMEM, "%s: out of memory for %d labels", what, nc);
        t->label = n;
        *cap = nc;
    }
    t->label[t->count++] = *l;
    return SC_OK;
}

static void set_name(sc_label *l, const char *s, size_t n)
{
    while (n && isspace((unsigned char)s[n - 1]))
        n--;
    if (n >= SC_LABEL_NAME_MAX)
        n = SC_LABEL_NAME_MAX - 1;
    memcpy(l->name, s, n);
    l->name[n] = '\0';
}

/* One line (NUL-terminated, modified) into *l, *got 0 for a blank line or
 * a comment. */
static int parse_line(sc_context *ctx, char *s, const char *what, int line, sc_label *l,
                      int *got)
{
    char *tok[16];
    int nt = 0;
    double v[16];
    *got = 0;
    while (isspace((unsigned char)*s))
        s++;
    if (!*s || *s == '#')
        return SC_OK;
    memset(l, 0, sizeof *l);
    l->alpha = 1.0f;
    char *quote = strchr(s, '"');
    if (quote) {
        /* ITK-SNAP: IDX R G B A VIS MSH "NAME" */
        char *close = strchr(quote + 1, '"');
        if (!close)
            return sc_error(ctx, SC_EFORMAT, "%s line %d: the label name's closing "
                            "quote is missing", what, line);
        set_name(l, quote + 1, (size_t)(close - quote - 1));
        *quote = '\0';
        for (char *sv = NULL, *p = strtok_r(s, " \t\r", &sv); p && nt < 16;
             p = strtok_r(NULL, " \t\r", &sv))
            tok[nt++] = p;
        for (int i = 0; i < nt; i++)
            if (!number(tok[i], &v[i]))
                return sc_error(ctx, SC_EFORMAT, "%s line %d: '%s' is not a number "
                                "(ITK-SNAP: IDX R G B A VIS MSH \"NAME\")", what, line, tok[i]);
        if (nt != 7)
            return sc_error(ctx, SC_EFORMAT, "%s line %d: %d numbers before the name, "
                            "expected 7 (ITK-SNAP: IDX R G B A VIS MSH \"NAME\")", what,
                            line, nt);
        for (int c = 0; c < 3; c++) {
            if (!(v[1 + c] >= 0 && v[1 + c] <= 255))
                return sc_error(ctx, SC_EFORMAT, "%s line %d: %s %g is outside 0..255", what,
                                line, (const char *[]){"R", "G", "B"}[c], v[1 + c]);
            l->rgb[c] = (float)(v[1 + c] / 255.0);
        }
        if (!(v[4] >= 0 && v[4] <= 1))
            return sc_error(ctx, SC_EFORMAT, "%s line %d: A %g is outside 0..1", what, line,
                            v[4]);
        l->alpha = v[5] == 0 ? 0.0f : (float)v[4];
        l->has_rgb = 1;
    } else {
        for (char *sv = NULL, *p = strtok_r(s, " \t\r", &sv); p && nt < 16;
             p = strtok_r(NULL, " \t\r", &sv))
            tok[nt++] = p;
        int isnum[16] = {0};
        for (int i = 0; i < nt; i++)
            isnum[i] = number(tok[i], &v[i]);
        if (!isnum[0])
            return sc_error(ctx, SC_EFORMAT, "%s line %d: '%s' is not a label value "
                            "(expected 'IDX NAME', 'IDX NAME R G B', 'IDX R G B NAME' or "
                            "ITK-SNAP's 'IDX R G B A VIS MSH \"NAME\"')", what, line, tok[0]);
        if (nt >= 5 && isnum[1] && isnum[2] && isnum[3] && !isnum[4]) {
            /* FSL: IDX R G B NAME... (the name runs to the line's end) */
            int unit = v[1] <= 1 && v[2] <= 1 && v[3] <= 1 &&
                       (strchr(tok[1], '.') || strchr(tok[2], '.') || strchr(tok[3], '.'));
            for (int c = 0; c < 3; c++) {
                double x = unit ? v[1 + c] : v[1 + c] / 255.0;
                if (!(x >= 0 && x <= 1))
                    return sc_error(ctx, SC_EFORMAT, "%s line %d: %s %g is outside %s",
                                    what, line, (const char *[]){"R", "G", "B"}[c],
                                    v[1 + c], unit ? "0..1" : "0..255");
                l->rgb[c] = (float)x;
            }
            l->has_rgb = 1;
            char name[SC_LABEL_NAME_MAX] = "";
            size_t len = 0;
            for (int i = 4; i < nt; i++)
                len += (size_t)snprintf(name + len, len < sizeof name ? sizeof name - len : 0,
                                        "%s%s", i > 4 ? " " : "", tok[i]);
            set_name(l, name, strlen(name));
        } else if (nt >= 2 && !isnum[1]) {
            set_name(l, tok[1], strlen(tok[1]));
            if (nt >= 5 && isnum[2] && isnum[3] && isnum[4]) {
                /* FreeSurfer: IDX NAME R G B [A] */
                for (int c = 0; c < 3; c++) {
                    if (!(v[2 + c] >= 0 && v[2 + c] <= 255))
                        return sc_error(ctx, SC_EFORMAT, "%s line %d: %s %g is outside "
                                        "0..255", what, line,
                                        (const char *[]){"R", "G", "B"}[c], v[2 + c]);
                    l->rgb[c] = (float)(v[2 + c] / 255.0);
                }
                l->has_rgb = 1;
            }
            /* else mricron: IDX NAME [anything] */
        } else {
            return sc_error(ctx, SC_EFORMAT, "%s line %d: expected 'IDX NAME', 'IDX NAME "
                            "R G B', 'IDX R G B NAME' or ITK-SNAP's 'IDX R G B A VIS MSH "
                            "\"NAME\"'", what, line);
        }
    }
    if (!(v[0] == (double)(int64_t)v[0]) || v[0] < -2147483648.0 || v[0] > 2147483647.0)
        return sc_error(ctx, SC_EFORMAT, "%s line %d: label value %g is not an integer "
                        "of 32 bits", what, line, v[0]);
    l->value = (int64_t)v[0];
    *got = 1;
    return SC_OK;
}

static int finish(sc_context *ctx, sc_labels *t, const char *what)
{
    qsort(t->label, (size_t)t->count, sizeof *t->label, by_value);
    for (int i = 1; i < t->count; i++)
        if (t->label[i].value == t->label[i - 1].value)
            return sc_error(ctx, SC_EFORMAT, "%s: label %lld is listed twice", what,
                            (long long)t->label[i].value);
    for (int i = 0; i < t->count; i++)
        if (!t->label[i].has_rgb)
            sc_label_palette(t->label[i].value, t->label[i].rgb);
    return SC_OK;
}

int sc_labels_parse(sc_context *ctx, const char *text, const char *what, sc_labels **out)
{
    *out = NULL;
    sc_labels *t = sc_calloc(1, sizeof *t);
    char *copy = t ? strdup(text) : NULL;
    int cap = 0, rc = SC_OK, line = 0;
    if (!copy) {
        free(t);
        return sc_error(ctx, SC_ENOMEM, "%s: out of memory", what);
    }
    for (char *s = copy, *next; s && !rc; s = next) {
        next = strchr(s, '\n');
        if (next)
            *next++ = '\0';
        line++;
        sc_label l;
        int got = 0;
        rc = parse_line(ctx, s, what, line, &l, &got);
        if (!rc && got)
            rc = add(ctx, t, &cap, &l, what, line);
    }
    free(copy);
    if (!rc && t->count == 0)
        rc = sc_error(ctx, SC_EFORMAT, "%s: no labels in the table", what);
    if (!rc)
        rc = finish(ctx, t, what);
    if (rc) {
        sc_labels_destroy(&t);
        return rc;
    }
    *out = t;
    return SC_OK;
}

static int read_file(sc_context *ctx, const char *path, char **data, size_t *len)
{
    FILE *f = fopen(path, "rb");
    *data = NULL;
    if (!f)
        return sc_error(ctx, SC_EIO, "%s: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fileno(f), &st) || !S_ISREG(st.st_mode) || st.st_size > (16 << 20)) {
        fclose(f);
        return sc_error(ctx, SC_ELIMIT, "%s: not a regular file of at most 16 MiB", path);
    }
    *data = sc_malloc((size_t)st.st_size + 1);
    if (!*data) {
        fclose(f);
        return sc_error(ctx, SC_ENOMEM, "%s: out of memory", path);
    }
    *len = fread(*data, 1, (size_t)st.st_size, f);
    (*data)[*len] = '\0';
    int bad = ferror(f);
    fclose(f);
    if (bad || *len != (size_t)st.st_size) {
        free(*data);
        *data = NULL;
        return sc_error(ctx, SC_EIO, "%s: read error", path);
    }
    return SC_OK;
}

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcmp(s + n - m, suffix) == 0;
}

int sc_labels_load(sc_context *ctx, const char *path, sc_labels **out)
{
    char *data;
    size_t len = 0;
    int rc;
    *out = NULL;
    if ((rc = read_file(ctx, path, &data, &len)))
        return rc;
    int binary = memchr(data, '\0', len) != NULL;
    for (size_t i = 0; i < len && !binary; i++)
        binary = data[i] != '\n' && data[i] != '\r' && data[i] != '\t' &&
                 (unsigned char)data[i] < 32;
    if (!binary) {
        rc = sc_labels_parse(ctx, data, path, out);
        free(data);
        return rc;
    }
    if (len != 768) {
        free(data);
        return sc_error(ctx, SC_EFORMAT, "%s: a binary colour table of %zu bytes, expected "
                        "768 (ImageJ/mricron .lut: 256 reds, greens, blues)", path, len);
    }
    /* names from the .txt beside it, colours from the .lut */
    sc_labels *names = NULL, *t = sc_calloc(1, sizeof *t);
    char txt[4096];
    if (!t || !(t->label = sc_calloc(256, sizeof *t->label))) {
        free(t);
        free(data);
        return sc_error(ctx, SC_ENOMEM, "%s: out of memory", path);
    }
    if (ends_with(path, ".lut") && strlen(path) < sizeof txt) {
        snprintf(txt, sizeof txt, "%.*s.txt", (int)(strlen(path) - 4), path);
        FILE *f = fopen(txt, "rb");
        if (f) {
            fclose(f);
            if ((rc = sc_labels_load(ctx, txt, &names))) {
                free(data);
                sc_labels_destroy(&t);
                return rc;
            }
        }
    }
    t->count = 256;
    for (int i = 0; i < 256; i++) {
        sc_label *l = &t->label[i];
        const sc_label *n = sc_labels_find(names, i);
        l->value = i;
        l->alpha = 1.0f;
        l->has_rgb = 1;
        for (int c = 0; c < 3; c++)
            l->rgb[c] = (unsigned char)data[256 * c + i] / 255.0f;
        if (n)
            memcpy(l->name, n->name, sizeof l->name);
    }
    sc_labels_destroy(&names);
    free(data);
    *out = t;
    return SC_OK;
}

int sc_labels_beside(const char *volume_path, char *out, size_t size)
{
    char base[4096];
    size_t n = strlen(volume_path);
    if (n >= sizeof base)
        return 0;
    memcpy(base, volume_path, n + 1);
    if (ends_with(base, ".gz"))
        base[n -= 3] = '\0';
    const char *exts[] = {".lut", ".txt"};
    for (int pass = 0; pass < 2; pass++) {
        for (int e = 0; e < 2; e++) {
            struct stat st;
            if (snprintf(out, size, "%s%s", base, exts[e]) < (int)size &&
                stat(out, &st) == 0 && S_ISREG(st.st_mode))
                return 1;
        }
        /* then without the volume's own extension: aal.nii -> aal */
        char *dot = strrchr(base, '.'), *slash = strrchr(base, '/');
        if (!dot || (slash && dot < slash))
            break;
        *dot = '\0';
    }
    return 0;
}

int sc_labels_format(sc_context *ctx, const sc_labels *labels, char **out)
{
    size_t cap = 64 + (size_t)labels->count * (SC_LABEL_NAME_MAX + 64), len = 0;
    char *s = sc_malloc(cap);
    *out = NULL;
    if (!s)
        return sc_error(ctx, SC_ENOMEM, "out of memory for a label table");
    len += (size_t)snprintf(s, cap, "# IDX R G B A VIS MSH \"NAME\" (ITK-SNAP)\n");
    for (int i = 0; i < labels->count; i++) {
        const sc_label *l = &labels->label[i];
        char name[SC_LABEL_NAME_MAX];
        size_t k = 0;
        for (const char *c = l->name; *c && k + 1 < sizeof name; c++)
            name[k++] = *c == '"' || *c == '\n' ? '\'' : *c;
        name[k] = '\0';
        len += (size_t)snprintf(s + len, cap - len, "%lld %d %d %d %.6g %d 1 \"%s\"\n",
                                (long long)l->value, (int)(l->rgb[0] * 255.0f + 0.5f),
                                (int)(l->rgb[1] * 255.0f + 0.5f),
                                (int)(l->rgb[2] * 255.0f + 0.5f), l->alpha > 0 ? l->alpha : 1.0,
                                l->alpha > 0, name);
    }
    *out = s;
    return SC_OK;
}
