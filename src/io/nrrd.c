/* NRRD reader (.nrrd, .nhdr with detached data) on top of teem's nrrd.
 *
 * NRRD files come from strangers (the server's data directory, uploads), so
 * teem never sees their bytes directly:
 *  1. screen_header reads the header itself, bounded: lines of at most
 *     SC_NRRD_LINE_MAX bytes (teem formats its messages, which quote the
 *     line, into a fixed 1 KiB stack buffer), at most SC_NRRD_HEADER_MAX
 *     bytes in all, text only (no NUL or control bytes: voxels read as
 *     header lines when the blank line is missing).  It splits lines as
 *     teem does (\n, \r\n or \r) and sets aside the "data file" line,
 *     which it recognizes by teem's own rule and table
 *     (_nrrdReadNrrdParseField: the text before the first ": ", looked up
 *     with airEnumVal(nrrdField, ...), case-insensitive).  Per-axis fields
 *     must follow "dimension", and labels, units and space units (unused
 *     here) are left out (teem leaks on malformed ones).
 *  2. teem parses the other lines from memory (its NRRD format's header
 *     parser, as nrrdStringRead runs it, with skipData): it opens no file,
 *     as nothing it sees names one.
 *  3. teem's own "data file" parser (nrrdFieldInfoParse) reads the data
 *     file line; what it parsed decides where the data lives: attached, one
 *     file (opened here, inside opts->data_root when that is set, never for
 *     opts->attached_only), or several (LIST, SKIPLIST, "%d" formats:
 *     refused).
 *  4. The data is read here into the sc_volume: raw, gzip (zlib), bzip2
 *     (libbz2), ascii and hex, by our code (teem's ascii reader fscanf's
 *     each number into a fixed buffer, its bzip2 reader leaks libbz2's
 *     state on a corrupt stream).  The memory limit is checked before anything is
 *     allocated.
 */
#define _DEFAULT_SOURCE   /* realpath */
#include "io/io_internal.h"
#include <shearcast/io.h>
#include "core/alloc.h"

#include <teem/biff.h>
#include <teem/nrrd.h>

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <bzlib.h>
#include <zlib.h>

/* The first line of biff's (multi-line, nested) message, which names the
 * innermost problem last: keep the last non-empty line, trimmed. */
static void biff_line(char *out, size_t size)
{
    char *err = biffCheck(NRRD) ? biffGetDone(NRRD) : NULL;
    const char *best = "";
    size_t best_len = 0;
    if (err) {
        char *p = err;
        while (*p) {
            char *e = strchr(p, '\n');
            size_t len = e ? (size_t)(e - p) : strlen(p);
            /* biff indents nested messages with "[nrrd] " prefixes */
            while (len && (*p == ' ' || *p == '\t')) {
                p++;
                len--;
            }
            while (len && (p[len - 1] == ' ' || p[len - 1] == '\r'))
                len--;
            if (len) {
                best = p;
                best_len = len;
            }
            if (!e)
                break;
            p = e + 1;
        }
    }
    /* Drop teem's "[nrrd] _functionName: " prefix: users need the reason,
     * not teem's internals. */
    if (best_len > 1 && best[0] == '[') {
        const char *close = memchr(best, ']', best_len);
        if (close) {
            const char *q = close + 1;
            while (q < best + best_len && *q == ' ')
                q++;
            const char *id = q;
            while (q < best + best_len &&
                   (isalnum((unsigned char)*q) || *q == '_'))
                q++;
            if (q > id && q + 1 < best + best_len && q[0] == ':' &&
                q[1] == ' ')
                q += 2;
            else
                q = id;
            best_len -= (size_t)(q - best);
            best = q;
        }
    }
    if (best_len >= size)
        best_len = size - 1;
    memcpy(out, best, best_len);
    out[best_len] = '\0';
    for (char *q = out; *q; q++)
        if (*q == '\t')
            *q = ' ';
    free(err);
}

static int map_type(int t, sc_dtype *out)
{
    switch (t) {
    case nrrdTypeUChar: *out = SC_U8; return 1;
    case nrrdTypeChar: *out = SC_I8; return 1;
    case nrrdTypeUShort: *out = SC_U16; return 1;
    case nrrdTypeShort: *out = SC_I16; return 1;
    case nrrdTypeInt: *out = SC_I32; return 1;
    case nrrdTypeFloat: *out = SC_F32; return 1;
    case nrrdTypeDouble: *out = SC_F64; return 1;
    default: return 0;
    }
}

/* ---- the header screen ------------------------------------------------ */

typedef struct nrrd_header {
    char *text;           /* the header's lines for teem, '\n'-terminated,
                             without the data file line */
    char *data_file;      /* that line's value (after ": " and blanks), or NULL */
    int data_line;        /* its line number */
    long data_offset;     /* where attached data starts; -1: the header ends
                             at the end of the file (no blank line) */
} nrrd_header;

static void header_free(nrrd_header *h)
{
    free(h->text);
    free(h->data_file);
    memset(h, 0, sizeof *h);
}

/* teem's rule for the field a header line sets (_nrrdReadNrrdParseField):
 * comment lines start with '#'; otherwise the text before the first ": "
 * is looked up in teem's field table; a line naming no field is a
 * key/value pair or an error.  Returns the nrrdField value (unknown for
 * comments and the rest); *value is where teem's field parser starts. */
static int field_of(const char *line, const char **value)
{
    char name[SC_NRRD_LINE_MAX + 1];
    const char *colon;
    size_t n;
    if (line[0] == '#' || !(colon = strstr(line, ": ")))
        return nrrdField_unknown;
    n = (size_t)(colon - line);
    memcpy(name, line, n);
    name[n] = '\0';
    *value = colon + 2 + strspn(colon + 2, " \t");
    return airEnumVal(nrrdField, name);
}

static int header_append(sc_context *ctx, const char *path, nrrd_header *h,
                         size_t *len, size_t *cap, const char *line, size_t n)
{
    if (sc_reserve(&h->text, cap, *len + n + 2, 4096))
        return sc_error(ctx, SC_ENOMEM, "%s: out of memory for the header", path);
    memcpy(h->text + *len, line, n);
    *len += n;
    h->text[(*len)++] = '\n';
    h->text[*len] = '\0';
    return SC_OK;
}

/* Fields teem parses per axis, or per space axis, need "dimension", or
 * "space" / "space dimension", on an earlier line: teem's parsers for
 * several of them leak their memory when that is missing (centers, kinds,
 * labels, units), so the screen refuses the order first. */
static int check_order(sc_context *ctx, const char *path, int lineno, int fld,
                       int seen[NRRD_FIELD_MAX + 1])
{
    static const int per_axis[] = {
        nrrdField_sizes, nrrdField_spacings, nrrdField_thicknesses,
        nrrdField_axis_mins, nrrdField_axis_maxs, nrrdField_space_directions,
        nrrdField_centers, nrrdField_kinds, nrrdField_labels, nrrdField_units};
    static const int per_space[] = {
        nrrdField_space_directions, nrrdField_space_units,
        nrrdField_space_origin, nrrdField_measurement_frame};
    if (fld <= nrrdField_unknown || fld > NRRD_FIELD_MAX)
        return SC_OK;
    for (size_t i = 0; i < sizeof per_axis / sizeof per_axis[0]; i++)
        if (fld == per_axis[i] && !seen[nrrdField_dimension])
            return sc_error(ctx, SC_EFORMAT, "%s: bad NRRD header: line %d: "
                            "'%s' before 'dimension'", path, lineno,
                            airEnumStr(nrrdField, fld));
    for (size_t i = 0; i < sizeof per_space / sizeof per_space[0]; i++)
        if (fld == per_space[i] && !seen[nrrdField_space] &&
            !seen[nrrdField_space_dimension])
            return sc_error(ctx, SC_EFORMAT, "%s: bad NRRD header: line %d: "
                            "'%s' before 'space' or 'space dimension'", path,
                            lineno, airEnumStr(nrrdField, fld));
    seen[fld] = 1;
    return SC_OK;
}

/* Reads the header from f (at its start) into *h; see the top of the file. */
static int screen_header(sc_context *ctx, const char *path, FILE *f,
                         nrrd_header *h)
{
    char line[SC_NRRD_LINE_MAX + 1];
    size_t len = 0, cap = 0;
    long pos = 0;
    int lineno = 0, rc, fld, seen[NRRD_FIELD_MAX + 1] = {0};

    memset(h, 0, sizeof *h);
    for (;;) {
        size_t n = 0;
        int c = EOF, ended = 0;
        const char *value = NULL;
        lineno++;
        while ((c = getc(f)) != EOF) {
            pos++;
            if (c == '\n' || c == '\r') {
                if (c == '\r') {
                    int d = getc(f);
                    if (d == '\n')
                        pos++;
                    else if (d != EOF)
                        ungetc(d, f);
                }
                ended = 1;
                break;
            }
            if ((c < 0x20 && c != '\t') || c == 0x7f) {
                rc = sc_error(ctx, SC_EFORMAT, "%s: bad NRRD header: line %d "
                              "holds the byte 0x%02x: a NRRD header is text "
                              "(is the blank line before the data missing?)",
                              path, lineno, c);
                goto fail;
            }
            if (n == SC_NRRD_LINE_MAX) {
                rc = sc_error(ctx, SC_ELIMIT, "%s: bad NRRD header: line %d "
                              "is longer than %d bytes", path, lineno,
                              SC_NRRD_LINE_MAX);
                goto fail;
            }
            line[n++] = (char)c;
        }
        if (ferror(f)) {
            rc = sc_error(ctx, SC_EIO, "%s: cannot read: %s", path,
                          strerror(errno));
            goto fail;
        }
        line[n] = '\0';
        if (pos > SC_NRRD_HEADER_MAX) {
            rc = sc_error(ctx, SC_ELIMIT, "%s: bad NRRD header: longer than "
                          "%d bytes", path, SC_NRRD_HEADER_MAX);
            goto fail;
        }
        if (n == 0 && lineno > 1) {
            /* a blank line ends the header; the end of the file too */
            h->data_offset = ended ? pos : -1;
            break;
        }
        fld = field_of(line, &value);
        if ((rc = check_order(ctx, path, lineno, fld, seen)) != SC_OK)
            goto fail;
        if (fld == nrrdField_data_file) {
            if (h->data_file) {
                rc = sc_error(ctx, SC_EFORMAT, "%s: bad NRRD header: line %d: "
                              "a second data file field (the first is on "
                              "line %d)", path, lineno, h->data_line);
                goto fail;
            }
            if (!(h->data_file = sc_strdup(value))) {
                rc = sc_error(ctx, SC_ENOMEM, "%s: out of memory", path);
                goto fail;
            }
            h->data_line = lineno;
            /* after LIST or SKIPLIST come file names, not fields: they end
             * the header (the reader refuses several data files) */
            if (!strncmp(value, "LIST", 4) || !strncmp(value, "SKIPLIST", 8)) {
                h->data_offset = -1;
                break;
            }
        } else if (fld == nrrdField_labels || fld == nrrdField_units ||
                   fld == nrrdField_space_units) {
            /* not used here, and teem's quoted-string parser leaks when a
             * quote is not closed: teem does not see them */
        } else if ((rc = header_append(ctx, path, h, &len, &cap, line, n))) {
            goto fail;
        }
        if (!ended) {
            h->data_offset = -1;
            break;
        }
    }
    if (h->data_offset < 0 && !h->data_file) {
        rc = sc_error(ctx, SC_EFORMAT, "%s: bad NRRD header: it ends with the "
                      "file, without the blank line before the data, and "
                      "names no data file", path);
        goto fail;
    }
    return SC_OK;

fail:
    header_free(h);
    return rc;
}

/* teem's nrrdStringRead without its wrapper (_nrrdRead leaks its mop when
 * the final nrrdCheck fails): the magic line, the NRRD format's own header
 * parser from memory (no file: it opens nothing, skips no data), the
 * fields the format requires, and nrrdCheck. */
static int teem_parse(sc_context *ctx, const char *path, const char *text,
                      Nrrd *n, NrrdIoState *nio)
{
    static const int required[] = {nrrdField_type, nrrdField_dimension,
                                   nrrdField_sizes, nrrdField_encoding};
    char why[512];
    unsigned llen = 0;
    int bad;
    nio->headerStringRead = text;
    nio->headerStrpos = 0;
    if (_nrrdOneLine(&llen, nio, NULL) || !llen ||
        !nrrdFormatNRRD->contentStartsLike(nio)) {
        biff_line(why, sizeof why);
        return sc_error(ctx, SC_EFORMAT, "%s: bad NRRD header: the first line "
                        "is not a NRRD magic (NRRD0001..NRRD0005)%s%s", path,
                        why[0] ? ": " : "", why);
    }
    nio->format = nrrdFormatNRRD;
    if (nrrdFormatNRRD->read(NULL, n, nio)) {
        biff_line(why, sizeof why);
        return sc_error(ctx, SC_EFORMAT, "%s: bad NRRD header: %s", path,
                        why[0] ? why : "teem gave no reason");
    }
    for (size_t i = 0; i < sizeof required / sizeof required[0]; i++)
        if (!nio->seen[required[i]])
            return sc_error(ctx, SC_EFORMAT, "%s: bad NRRD header: no '%s' "
                            "field (required)", path,
                            airEnumStr(nrrdField, required[i]));
    /* nrrdCheck's field checks, as _nrrdRead makes them; it also wants a
     * data pointer, which skipData leaves NULL: lend it one (not read) */
    n->data = &llen;
    bad = nrrdCheck(n);
    n->data = NULL;
    if (bad) {
        biff_line(why, sizeof why);
        return sc_error(ctx, SC_EFORMAT, "%s: bad NRRD header: %s", path,
                        why[0] ? why : "teem gave no reason");
    }
    nio->headerStringRead = NULL;
    return SC_OK;
}

/* ---- where the data lives ---------------------------------------------- */

/* Parses the data file line with teem's own field parser and opens the one
 * data file it names: relative names are relative to the header's folder;
 * with opts->data_root the file must resolve (links followed) to a regular
 * file inside it; opts->attached_only refuses any. */
static int open_data_file(sc_context *ctx, const char *path,
                          const nrrd_header *h, const sc_load_options *opts,
                          Nrrd *n, NrrdIoState *nio, FILE **out)
{
    const char *root = opts ? opts->data_root : NULL;
    int code = root ? SC_EFORBIDDEN : SC_EUNSUPPORTED;   /* several files, '-' */
    char why[512], full[PATH_MAX], real[PATH_MAX];
    const char *name, *slash;
    struct stat st;
    int fd;

    *out = NULL;
    if (opts && opts->attached_only)
        return sc_error(ctx, SC_EFORBIDDEN, "%s: the header names a data file "
                        "('%s', line %d): an uploaded NRRD must hold its data",
                        path, h->data_file, h->data_line);
    /* teem's LIST and SKIPLIST read file names from the following lines */
    if (!strncmp(h->data_file, "LIST", 4) || !strncmp(h->data_file, "SKIPLIST", 8))
        return sc_error(ctx, code, "%s: data file '%s' (line %d): several "
                        "data files are not read (join them into one)", path,
                        h->data_file, h->data_line);
    free(nio->line);   /* teem's line buffer: teem's parser reads it */
    nio->headerStringRead = NULL;
    if (!(nio->line = sc_strdup(h->data_file))) {
        nio->lineLen = 0;
        return sc_error(ctx, SC_ENOMEM, "%s: out of memory", path);
    }
    nio->lineLen = (unsigned)strlen(nio->line) + 1;
    nio->pos = 0;
    if (nrrdFieldInfoParse[nrrdField_data_file](NULL, n, nio, AIR_TRUE)) {
        biff_line(why, sizeof why);
        return sc_error(ctx, SC_EFORMAT, "%s: bad NRRD header: line %d: %s",
                        path, h->data_line, why);
    }
    if (nio->dataFNFormat || !nio->dataFNArr || nio->dataFNArr->len != 1)
        return sc_error(ctx, code, "%s: data file '%s' (line %d): several "
                        "data files are not read (join them into one)", path,
                        h->data_file, h->data_line);
    name = nio->dataFN[0];
    if (!strcmp(name, "-"))
        return sc_error(ctx, code, "%s: data file '-' (line %d): standard "
                        "input is not read", path, h->data_line);
    if (root && name[0] == '/')
        return sc_error(ctx, SC_EFORBIDDEN, "%s: data file '%s' (line %d): "
                        "an absolute path, outside the data directory", path,
                        name, h->data_line);
    slash = strrchr(path, '/');
    if (name[0] == '/')
        snprintf(full, sizeof full, "%s", name);
    else if (snprintf(full, sizeof full, "%.*s%s%s", slash ? (int)(slash - path) : 0,
                      path, slash ? "/" : "", name) >= (int)sizeof full)
        return sc_error(ctx, SC_ELIMIT, "%s: data file '%s': path too long",
                        path, name);
    if (root) {
        if (!realpath(full, real))
            return sc_error(ctx, SC_EIO, "%s: cannot open data file '%s' "
                            "(line %d): %s", path, name, h->data_line,
                            strerror(errno));
        if (!sc_path_inside(root, real))
            return sc_error(ctx, SC_EFORBIDDEN, "%s: data file '%s' (line %d) "
                            "leads out of the data directory", path, name,
                            h->data_line);
        memcpy(full, real, strlen(real) + 1);
    }
    /* O_NONBLOCK: a FIFO does not hang the open; O_NOFOLLOW: the resolved
     * name's last part is not swapped for a link in between */
    fd = open(full, O_RDONLY | O_CLOEXEC | O_NONBLOCK | (root ? O_NOFOLLOW : 0));
    if (fd < 0)
        return sc_error(ctx, SC_EIO, "%s: cannot open data file '%s' (line "
                        "%d): %s", path, name, h->data_line, strerror(errno));
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        close(fd);
        return sc_error(ctx, SC_EIO, "%s: data file '%s' (line %d): not a "
                        "regular file", path, name, h->data_line);
    }
    fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) & ~O_NONBLOCK);
    if (!(*out = fdopen(fd, "rb"))) {
        close(fd);
        return sc_error(ctx, SC_ENOMEM, "%s: out of memory", path);
    }
    return SC_OK;
}

static int host_endian(void)
{
    const uint16_t one = 1;
    unsigned char b;
    memcpy(&b, &one, 1);
    return b ? airEndianLittle : airEndianBig;
}

#define IN_CHUNK ((size_t)1 << 16)

/* Inflates gzip (or zlib) data from f, concatenated members included,
 * discarding the first `skip` bytes, into dst[0..need).  Returns the bytes
 * stored; *err is 1 when zlib rejected the stream, 2 when out of memory. */
static size_t inflate_into(FILE *f, unsigned char *dst, size_t need,
                           long skip, int *err)
{
    unsigned char *in, sink[4096];
    z_stream z;
    size_t done = 0;

    *err = 0;
    memset(&z, 0, sizeof z);
    in = sc_malloc(IN_CHUNK);
    if (!in) {
        *err = 2;
        return 0;
    }
    if (inflateInit2(&z, 15 + 32) != Z_OK) {
        free(in);
        *err = 2;
        return 0;
    }
    while (done < need) {
        uInt before;
        int zr;
        if (z.avail_in == 0) {
            size_t got = fread(in, 1, IN_CHUNK, f);
            if (got == 0)
                break;   /* end of file before all the data */
            z.next_in = in;
            z.avail_in = (uInt)got;
        }
        if (skip > 0) {
            z.next_out = sink;
            z.avail_out = (uInt)((size_t)skip < sizeof sink ? (size_t)skip
                                                            : sizeof sink);
        } else {
            z.next_out = dst + done;
            z.avail_out = (uInt)(need - done < (1u << 30) ? need - done
                                                          : (1u << 30));
        }
        before = z.avail_out;
        zr = inflate(&z, Z_NO_FLUSH);
        if (skip > 0)
            skip -= (long)(before - z.avail_out);
        else
            done += before - z.avail_out;
        if (zr == Z_STREAM_END) {
            /* another gzip member may follow */
            if (done < need && inflateReset(&z) != Z_OK) {
                *err = 1;
                break;
            }
            continue;
        }
        if (zr == Z_BUF_ERROR && z.avail_in == 0)
            continue;   /* needs more input */
        if (zr != Z_OK) {
            *err = 1;
            break;
        }
    }
    inflateEnd(&z);
    free(in);
    return done;
}

/* ---- the data ---------------------------------------------------------- */

/* Stores value v as element i of vol's type; 0 when v does not fit. */
static int store_value(sc_volume *vol, size_t i, double v)
{
    void *d = vol->data;
    if (vol->type != SC_F32 && vol->type != SC_F64 && (v != floor(v)))
        return 0;
    switch (vol->type) {
    case SC_U8: if (!(v >= 0 && v <= UINT8_MAX)) return 0;
        ((uint8_t *)d)[i] = (uint8_t)v; return 1;
    case SC_I8: if (!(v >= INT8_MIN && v <= INT8_MAX)) return 0;
        ((int8_t *)d)[i] = (int8_t)v; return 1;
    case SC_U16: if (!(v >= 0 && v <= UINT16_MAX)) return 0;
        ((uint16_t *)d)[i] = (uint16_t)v; return 1;
    case SC_I16: if (!(v >= INT16_MIN && v <= INT16_MAX)) return 0;
        ((int16_t *)d)[i] = (int16_t)v; return 1;
    case SC_I32: if (!(v >= INT32_MIN && v <= INT32_MAX)) return 0;
        ((int32_t *)d)[i] = (int32_t)v; return 1;
    case SC_F32: if (fabs(v) > FLT_MAX && isfinite(v)) return 0;
        ((float *)d)[i] = (float)v; return 1;
    case SC_F64: ((double *)d)[i] = v; return 1;
    default: return 0;
    }
}

#define ASCII_TOKEN_MAX 64

/* encoding ascii: numbers separated by white space or commas. */
static int read_ascii(sc_context *ctx, const char *path, FILE *f,
                      sc_volume *vol)
{
    size_t need = (size_t)sc_volume_voxels(vol);
    char tok[ASCII_TOKEN_MAX + 1];
    for (size_t i = 0; i < need; i++) {
        size_t n = 0;
        int c;
        char *end;
        double v;
        while ((c = getc(f)) != EOF && (isspace(c) || c == ','))
            ;
        while (c != EOF && !isspace(c) && c != ',') {
            if (n == ASCII_TOKEN_MAX)
                return sc_error(ctx, SC_EFORMAT, "%s: cannot read NRRD data: "
                                "ascii value %zu is longer than %d characters",
                                path, i, ASCII_TOKEN_MAX);
            tok[n++] = (char)c;
            c = getc(f);
        }
        tok[n] = '\0';
        if (n == 0)
            return sc_error(ctx, SC_EFORMAT, "%s: cannot read NRRD data: %zu "
                            "of %zu ascii values: truncated", path, i, need);
        errno = 0;
        v = strtod(tok, &end);
        if (*end != '\0' || !store_value(vol, i, v))
            return sc_error(ctx, SC_EFORMAT, "%s: cannot read NRRD data: ascii "
                            "value %zu '%s' is not a %s", path, i, tok,
                            sc_dtype_name(vol->type));
    }
    return SC_OK;
}

static int hex_digit(int c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    if (c >= 'a' && c <= 'f')
        return c - 'a' + 10;
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    return -1;
}

/* encoding hex: two hex digits a byte, white space ignored. */
static int read_hex(sc_context *ctx, const char *path, FILE *f,
                    sc_volume *vol)
{
    size_t need = sc_volume_bytes(vol);
    unsigned char *d = vol->data;
    for (size_t i = 0; i < 2 * need; i++) {
        int c, x;
        while ((c = getc(f)) != EOF && isspace(c))
            ;
        if (c == EOF)
            return sc_error(ctx, SC_EFORMAT, "%s: cannot read NRRD data: %zu "
                            "of %zu bytes of hex data: truncated", path, i / 2,
                            need);
        if ((x = hex_digit(c)) < 0)
            return sc_error(ctx, SC_EFORMAT, "%s: cannot read NRRD data: byte "
                            "0x%02x in hex data", path, c);
        if (i % 2 == 0)
            d[i / 2] = (unsigned char)(x << 4);
        else
            d[i / 2] |= (unsigned char)x;
    }
    return SC_OK;
}

/* Decompresses bzip2 data from f (concatenated streams included),
 * discarding the first `skip` bytes, into dst[0..need).  Returns the bytes
 * stored; *err is 1 for a corrupt stream, 2 when out of memory.  (teem's
 * reader never closes libbz2's state when a stream is corrupt: 3.6 MB a
 * bad file.) */
static size_t bunzip_into(FILE *f, unsigned char *dst, size_t need, long skip,
                          int *err)
{
    unsigned char *in, sink[4096];
    bz_stream z;
    size_t done = 0;
    int open = 0;

    *err = 0;
    if (!(in = sc_malloc(IN_CHUNK))) {
        *err = 2;
        return 0;
    }
    memset(&z, 0, sizeof z);
    while (done < need) {
        unsigned before;
        int zr;
        if (!open) {
            if ((zr = BZ2_bzDecompressInit(&z, 0, 0)) != BZ_OK) {
                *err = zr == BZ_MEM_ERROR ? 2 : 1;
                break;
            }
            open = 1;
        }
        if (z.avail_in == 0) {
            size_t got = fread(in, 1, IN_CHUNK, f);
            if (got == 0)
                break;   /* end of file before all the data */
            z.next_in = (char *)in;
            z.avail_in = (unsigned)got;
        }
        if (skip > 0) {
            z.next_out = (char *)sink;
            z.avail_out = (unsigned)((size_t)skip < sizeof sink ? (size_t)skip
                                                                : sizeof sink);
        } else {
            z.next_out = (char *)dst + done;
            z.avail_out = (unsigned)(need - done < (1u << 30) ? need - done
                                                              : (1u << 30));
        }
        before = z.avail_out;
        zr = BZ2_bzDecompress(&z);
        if (skip > 0)
            skip -= (long)(before - z.avail_out);
        else
            done += before - z.avail_out;
        if (zr == BZ_STREAM_END) {
            /* another stream may follow */
            BZ2_bzDecompressEnd(&z);
            open = 0;
            continue;
        }
        if (zr != BZ_OK) {
            *err = zr == BZ_MEM_ERROR ? 2 : 1;
            break;
        }
    }
    if (open)
        BZ2_bzDecompressEnd(&z);
    free(in);
    return done;
}

/* Reads the data from f, positioned where it starts (the header's line and
 * byte skips are done here). */
static int read_data(sc_context *ctx, const char *path, Nrrd *n,
                     NrrdIoState *nio, FILE *f, sc_volume *vol)
{
    size_t bytes = sc_volume_bytes(vol), got;
    size_t esize = sc_dtype_size(vol->type);
    const NrrdEncoding *enc = nio->encoding;
    char why[512];
    int corrupt = 0, rc = SC_OK;

    if (nrrdLineSkip(f, nio) ||
        (!enc->isCompression && nrrdByteSkip(f, n, nio))) {
        biff_line(why, sizeof why);
        return sc_error(ctx, SC_EFORMAT, "%s: cannot read NRRD data: %s", path,
                        why[0] ? why : "cannot skip to the data");
    }
    if (enc == nrrdEncodingRaw) {
        got = fread(vol->data, 1, bytes, f);
        if (got != bytes)
            return sc_error(ctx, SC_EFORMAT,
                            "%s: cannot read NRRD data: %zu of %zu bytes of "
                            "raw data: truncated", path, got, bytes);
    } else if (enc == nrrdEncodingGzip || enc == nrrdEncodingBzip2) {
        const char *name = enc == nrrdEncodingGzip ? "gzip" : "bzip2";
        if (nio->byteSkip < 0)
            return sc_error(ctx, SC_EUNSUPPORTED, "%s: byte skip %ld with "
                            "%s data: not supported", path, nio->byteSkip, name);
        got = enc == nrrdEncodingGzip
                  ? inflate_into(f, vol->data, bytes, nio->byteSkip, &corrupt)
                  : bunzip_into(f, vol->data, bytes, nio->byteSkip, &corrupt);
        if (corrupt == 2)
            return sc_error(ctx, SC_ENOMEM, "%s: out of memory for %s", path,
                            enc == nrrdEncodingGzip ? "zlib" : "libbz2");
        if (got != bytes)
            return sc_error(ctx, SC_EFORMAT,
                            "%s: cannot read NRRD data: %zu of %zu bytes of "
                            "%s data%s", path, got, bytes, name,
                            corrupt ? ": corrupt stream" : ": truncated");
    } else if (enc == nrrdEncodingAscii) {
        rc = read_ascii(ctx, path, f, vol);
    } else if (enc == nrrdEncodingHex) {
        rc = read_hex(ctx, path, f, vol);
    } else {
        return sc_error(ctx, SC_EUNSUPPORTED, "%s: NRRD encoding %s is not "
                        "supported (raw, gzip, bzip2, ascii or hex)", path,
                        enc->name);
    }
    if (rc == SC_OK && esize > 1 && enc->endianMatters &&
        nio->endian != airEndianUnknown && nio->endian != host_endian())
        sc_swap_bytes(vol->data, (size_t)sc_volume_voxels(vol), esize);
    return rc;
}

/* Axis letter of the dominant component of a space direction, in the
 * NIfTI-style "RAS" code (the letter the index increases towards). */
static char dir_letter(int space, const double v[3])
{
    static const char *pos[] = {"RAS", "LAS", "LPS"};
    static const char *neg[] = {"LPI", "RPI", "RAI"};
    int s, c = 0;
    switch (space) {
    case nrrdSpaceRightAnteriorSuperior: s = 0; break;
    case nrrdSpaceLeftAnteriorSuperior: s = 1; break;
    case nrrdSpaceLeftPosteriorSuperior: s = 2; break;
    default: return 0;
    }
    for (int k = 1; k < 3; k++)
        if (fabs(v[k]) > fabs(v[c]))
            c = k;
    if (v[c] == 0.0)
        return 0;
    return v[c] > 0 ? pos[s][c] : neg[s][c];
}

/* The voxel-to-patient transform from the space directions and the space
 * origin (absent: 0), turned from the file's space to RAS (a named space
 * whose directions dir_letter has read). */
static void set_patient(const Nrrd *n, const unsigned ax[3], sc_volume *vol)
{
    /* RAS, LAS, LPS: the signs that take x and y to RAS */
    const double sx = n->space == nrrdSpaceRightAnteriorSuperior ? 1.0 : -1.0;
    const double sy = n->space == nrrdSpaceLeftPosteriorSuperior ? -1.0 : 1.0;
    const double sign[3] = {sx, sy, 1.0};
    for (int r = 0; r < 3; r++) {
        double t = n->spaceOrigin[r];
        for (int a = 0; a < 3; a++)
            vol->to_patient[4 * r + a] = sign[r] * n->axis[ax[a]].spaceDirection[r];
        vol->to_patient[4 * r + 3] = isfinite(t) ? sign[r] * t : 0.0;
    }
    vol->has_patient = 1;
    snprintf(vol->patient_from, sizeof vol->patient_from, "space");
}

/* Where an attached raw NRRD file's voxels start (probe mode of
 * nrrd_load) into *lay: after the header, its line and byte skips (a byte
 * skip of −1: the data ends the file), checked against the file's size. */
static int raw_offset(sc_context *ctx, const char *path, Nrrd *n, NrrdIoState *nio,
                      FILE *f, sc_volume *vol, sc_nrrd_layout *lay)
{
    char why[512];
    struct stat st;
    size_t bytes = (size_t)(vol->dim[0] * vol->dim[1] * vol->dim[2]) * sc_dtype_size(vol->type);
    if (nrrdLineSkip(f, nio) || nrrdByteSkip(f, n, nio)) {
        biff_line(why, sizeof why);
        return sc_error(ctx, SC_EFORMAT, "%s: cannot read NRRD data: %s", path,
                        why[0] ? why : "cannot skip to the data");
    }
    long at = ftell(f);
    if (at < 0 || fstat(fileno(f), &st) != 0)
        return sc_error(ctx, SC_EIO, "%s: cannot find the data: %s", path, strerror(errno));
    if ((uint64_t)st.st_size < (uint64_t)at + bytes)
        return sc_error(ctx, SC_EFORMAT, "%s: cannot read NRRD data: %zu of %zu bytes of "
                        "raw data: truncated", path,
                        (size_t)((uint64_t)st.st_size > (uint64_t)at ? st.st_size - at : 0),
                        bytes);
    snprintf(vol->format, sizeof vol->format, "nrrd");
    lay->offset = at;
    lay->by_offset = 1;
    lay->swapped = sc_dtype_size(vol->type) > 1 && nio->endian != airEndianUnknown &&
                   nio->endian != host_endian();
    return SC_OK;
}

/* sc_load_nrrd, or with probe set sc_nrrd_probe: the header into *probe
 * and where the voxels lie into *lay (nothing allocated for them). */
static int nrrd_load(sc_context *ctx, const char *path, const sc_load_options *opts,
                     sc_volume *probe, sc_nrrd_layout *lay, sc_volume **out)
{
    nrrd_header h = {0};
    Nrrd *n = NULL;
    NrrdIoState *nio = NULL;
    FILE *f, *data_file = NULL;
    sc_volume *vol = NULL;
    unsigned ax[3];
    int64_t dim[3];
    sc_dtype type;
    size_t max_bytes;
    char magic[5] = {0};
    int rc;

    if (out)
        *out = NULL;
    max_bytes = opts && opts->max_bytes ? opts->max_bytes
                                        : sc_default_max_bytes();
    /* teem reports progress on stderr when this is set; keep it quiet. */
    nrrdStateVerboseIO = 0;

    /* teem's readers also take PNG, VTK and plain-text tables; a file
     * named .nrrd/.nhdr must really be NRRD. */
    if ((rc = sc_io_open(ctx, path, &f)) != SC_OK)
        return rc;
    if (fread(magic, 1, 4, f) != 4 || memcmp(magic, "NRRD", 4) != 0) {
        fclose(f);
        return sc_error(ctx, SC_EFORMAT,
                        "%s: does not start with \"NRRD\": not a NRRD file",
                        path);
    }
    rewind(f);
    if ((rc = screen_header(ctx, path, f, &h)) != SC_OK)
        goto fail;

    /* teem parses the screened lines from memory: it opens nothing. */
    nio = nrrdIoStateNew();
    n = nrrdNew();
    if (!nio || !n) {
        rc = sc_error(ctx, SC_ENOMEM, "%s: out of memory", path);
        goto fail;
    }
    nrrdIoStateSet(nio, nrrdIoStateSkipData, 1);
    if ((rc = teem_parse(ctx, path, h.text, n, nio)) != SC_OK)
        goto fail;
    if (nio->dataFNFormat || (nio->dataFNArr && nio->dataFNArr->len)) {
        /* cannot happen: the screen took the data file line out */
        rc = sc_error(ctx, SC_EINTERNAL, "%s: teem saw a data file field the "
                      "header screen did not", path);
        goto fail;
    }
    if (probe && (h.data_file || nio->encoding != nrrdEncodingRaw)) {
        /* a detached or encoded file: not read by offset */
        lay->by_offset = 0;
        rc = SC_OK;
        goto fail;
    }
    if (h.data_file) {
        if ((rc = open_data_file(ctx, path, &h, opts, n, nio, &data_file)))
            goto fail;
    } else if (fseek(f, h.data_offset, SEEK_SET) != 0) {
        rc = sc_error(ctx, SC_EIO, "%s: cannot seek to the data: %s", path,
                      strerror(errno));
        goto fail;
    }

    if (!map_type(n->type, &type)) {
        rc = sc_error(ctx, SC_EUNSUPPORTED,
                      "%s: type %s is not supported (expected uchar, char, "
                      "ushort, short, int, float or double)", path,
                      airEnumStr(nrrdType, n->type));
        goto fail;
    }
    /* Which axes are x, y, z: 3-D as is; 2-D gets nz = 1; 4-D only with a
     * leading (component) or trailing axis of size 1. */
    if (n->dim == 3) {
        ax[0] = 0; ax[1] = 1; ax[2] = 2;
    } else if (n->dim == 2) {
        ax[0] = 0; ax[1] = 1; ax[2] = 99;
    } else if (n->dim == 4 && n->axis[0].size == 1) {
        ax[0] = 1; ax[1] = 2; ax[2] = 3;
    } else if (n->dim == 4 && n->axis[3].size == 1) {
        ax[0] = 0; ax[1] = 1; ax[2] = 2;
    } else if (n->dim == 4) {
        rc = sc_error(ctx, SC_EUNSUPPORTED,
                      "%s: dimension 4 with sizes %zu %zu %zu %zu: only a "
                      "leading or trailing axis of size 1 is supported",
                      path, n->axis[0].size, n->axis[1].size,
                      n->axis[2].size, n->axis[3].size);
        goto fail;
    } else {
        rc = sc_error(ctx, SC_EUNSUPPORTED,
                      "%s: dimension %u is not supported (expected 2, 3, or "
                      "4 with one axis of size 1)", path, n->dim);
        goto fail;
    }
    for (int a = 0; a < 3; a++) {
        size_t s = ax[a] == 99 ? 1 : n->axis[ax[a]].size;
        if (s < 1 || s > SC_MAX_DIM) {
            rc = sc_error(ctx, SC_EFORMAT,
                          "%s: sizes[%u]=%zu, expected 1..%d", path, ax[a],
                          s, SC_MAX_DIM);
            goto fail;
        }
        dim[a] = (int64_t)s;
    }
    /* The memory limit, before teem allocates the data (probe: a header,
     * nothing allocated for the voxels). */
    if (probe) {
        memset(probe, 0, sizeof *probe);
        memcpy(probe->dim, dim, sizeof probe->dim);
        probe->type = type;
        probe->slope = 1.0;
        vol = probe;
    } else if ((rc = sc_volume_create(ctx, dim, type, max_bytes, &vol)) != SC_OK) {
        sc_error_prefix(ctx, path);
        goto fail;
    }
    for (int a = 0; a < 3; a++) {
        double sp = NAN, vec[NRRD_SPACE_DIM_MAX];
        int status;
        if (ax[a] == 99)
            continue;
        status = nrrdSpacingCalculate(n, ax[a], &sp, vec);
        switch (status) {
        case nrrdSpacingStatusNone:
            sp = 1.0;   /* no spacing given */
            break;
        case nrrdSpacingStatusScalarNoSpace:
        case nrrdSpacingStatusScalarWithSpace:
            /* NaN is the format's own "unknown": treated like absent. */
            if (isnan(sp))
                sp = 1.0;
            break;
        case nrrdSpacingStatusDirection:
            break;
        default:
            rc = sc_error(ctx, SC_EFORMAT,
                          "%s: axis %u: spacing and space directions are "
                          "inconsistent", path, ax[a]);
            goto fail;
        }
        if (!isfinite(sp)) {
            rc = sc_error(ctx, SC_EFORMAT,
                          "%s: axis %u: spacing %g, expected a finite value",
                          path, ax[a], sp);
            goto fail;
        }
        sp = fabs(sp);
        vol->spacing[a] = sp > 0.0 ? sp : 1.0;
    }
    if (n->spaceDim == 3 && ax[2] != 99) {
        char o[4] = {0};
        for (int a = 0; a < 3; a++) {
            double v[3];
            for (int k = 0; k < 3; k++)
                v[k] = n->axis[ax[a]].spaceDirection[k];
            if (!isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2]) ||
                !(o[a] = dir_letter(n->space, v))) {
                o[0] = '\0';
                break;
            }
        }
        memcpy(vol->orientation, o, sizeof o);
        if (o[0])
            set_patient(n, ax, vol);
    }
    if (probe) {        /* the same clean-up, rc as it is; vol the caller's */
        rc = raw_offset(ctx, path, n, nio, f, probe, lay);
        vol = NULL;
        goto fail;
    }
    rc = read_data(ctx, path, n, nio, data_file ? data_file : f, vol);
    if (rc == SC_OK)
        rc = sc_volume_finish(ctx, vol, path, "nrrd");
    if (rc != SC_OK)
        goto fail;
    if (data_file)
        fclose(data_file);
    fclose(f);
    nrrdIoStateNix(nio);
    nrrdNuke(n);
    header_free(&h);
    *out = vol;
    return SC_OK;

fail:
    if (data_file)
        fclose(data_file);
    fclose(f);
    if (nio)
        nrrdIoStateNix(nio);
    if (n)
        nrrdNuke(n);
    header_free(&h);
    if (vol != probe)
        sc_volume_destroy(&vol);
    return rc;
}

int sc_load_nrrd(sc_context *ctx, const char *path,
                 const sc_load_options *opts, sc_volume **out)
{
    return nrrd_load(ctx, path, opts, NULL, NULL, out);
}

int sc_nrrd_probe(sc_context *ctx, const char *path, const sc_load_options *opts,
                  sc_volume *vol, sc_nrrd_layout *lay)
{
    memset(lay, 0, sizeof *lay);
    memset(vol, 0, sizeof *vol);
    return nrrd_load(ctx, path, opts, vol, lay, NULL);
}
