/* The NRRD reader (teem behind our header screen): every type, byte order
 * and encoding, detached data, bad data and bad headers, and hostile
 * headers: the data-file jail of the server's data folder and uploads,
 * the screen's line and size limits, our ascii, hex and bzip2 readers.
 *
 * Every file is generated here.  All output goes to stdout: stderr is
 * captured while the reader runs, to check that no library prints (see
 * support/io_check.h).
 */
#define _DEFAULT_SOURCE   /* realpath, symlink, mkfifo */
#include <shearcast/shearcast.h>
#include "testutil.h"
#include "io_check.h"

#include <bzlib.h>

#include <errno.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---- NRRD ---------------------------------------------------------- */

/* Two 3x4 transforms equal element by element (-0 == 0). */
static int mat_eq(const double *a, const double *b)
{
    for (int i = 0; i < 12; i++)
        if (a[i] != b[i])
            return 0;
    return 1;
}

static const char *nrrd_type_name(sc_dtype t)
{
    static const char *names[] = {"uint8", "int8", "uint16", "int16",
                                  "int32", "float", "double"};
    return names[t];
}

/* Writes "header\n\n" + data (gzip'ed for encoding gzip) and returns the
 * path. */
static const char *write_nrrd(const char *name, const char *header,
                              const void *data, size_t n, int gz)
{
    const char *path = tp(name);
    size_t hl = strlen(header), gn = n;
    unsigned char *g = gz ? tu_gzip(data, n, &gn) : NULL;
    unsigned char *b = malloc(hl + gn + 1);
    memcpy(b, header, hl);
    if (gn)
        memcpy(b + hl, gz ? g : data, gn);
    write_file(path, b, hl + gn);
    free(b);
    free(g);
    return path;
}

/* Loads p and checks it holds make_data's 4x3x2 int16 voxels. */
static void expect_i16(const char *p, const sc_load_options *o,
                       const char *what)
{
    static const int64_t d[3] = {4, 3, 2};
    sc_volume *v = load_ok(p, o);
    if (v) {
        check_values(what, v, d, SC_I16, 1, 0, 0);
        sc_volume_destroy(&v);
    }
}

/* Every type, raw in both byte orders, gzip and a detached .nhdr. */
static void test_nrrd_types(void)
{
    static const int64_t d3[3] = {4, 3, 2};
    char hdr[1024], name[64];
    sc_volume *v;
    const char *p;

    for (int ti = 0; ti < NTYPES; ti++)
        for (int mode = 0; mode < 4; mode++) {
            /* mode 0: raw little, 1: raw big, 2: gzip, 3: detached .nhdr */
            sc_dtype t = all_types[ti];
            size_t es = sc_dtype_size(t);
            void *data = make_data(t, 24, 0, mode == 1 && es > 1);
            snprintf(hdr, sizeof hdr,
                     "NRRD0004\n# test\ntype: %s\ndimension: 3\n"
                     "sizes: 4 3 2\nspacings: 0.5 2 nan\nendian: %s\n"
                     "encoding: %s\n%s%s%s\n",
                     nrrd_type_name(t), mode == 1 ? "big" : "little",
                     mode == 2 ? "gzip" : "raw",
                     mode == 3 ? "data file: " : "",
                     mode == 3 ? sc_dtype_name(t) : "",
                     mode == 3 ? "_detached.raw\n" : "");
            if (mode == 3) {
                char dn[64];
                snprintf(dn, sizeof dn, "%s_detached.raw", sc_dtype_name(t));
                write_file(tp(dn), data, 24 * es);
                snprintf(name, sizeof name, "n_%s.nhdr", sc_dtype_name(t));
                /* detached header: no blank line + data */
                hdr[strlen(hdr) - 1] = '\0';
                p = write_nrrd(name, hdr, NULL, 0, 0);
            } else {
                snprintf(name, sizeof name, "n%d_%s.nrrd", mode,
                         sc_dtype_name(t));
                p = write_nrrd(name, hdr, data, 24 * es, mode == 2);
            }
            if ((v = load_ok(p, NULL))) {
                check_values(name, v, d3, t, 1.0, 0.0, 0.0);
                check_spacing(name, v, 0.5, 2.0, 1.0);
                CHECK(strcmp(v->format, "nrrd") == 0, "%s: format %s", name,
                      v->format);
                sc_volume_destroy(&v);
            }
            free(data);
        }
}

/* Space directions give the spacing (vector length) and orientation;
 * 2-D and 4-D volumes; encodings, skips and concatenated gzip members. */
static void test_nrrd_layouts(void)
{
    static const int64_t d3[3] = {4, 3, 2};
    void *data = make_data(SC_I16, 24, 0, 0);
    sc_volume *v;
    const char *p;

    /* space directions give the spacing (vector length) and orientation */
    p = write_nrrd("dirs.nrrd",
                   "NRRD0005\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
                   "space: right-anterior-superior\n"
                   "space directions: (0.5,0,0) (0,-2,0) (0,0.6,-0.8)\n"
                   "space origin: (0,0,0)\n"
                   "endian: little\nencoding: raw\n\n",
                   data, 48, 0);
    if ((v = load_ok(p, NULL))) {
        check_values("dirs", v, d3, SC_I16, 1, 0, 0);
        check_spacing("dirs", v, 0.5, 2.0, 1.0);
        CHECK(strcmp(v->orientation, "RPI") == 0, "dirs: orientation "
              "'%s', expected RPI", v->orientation);
        static const double ras[12] = {0.5, 0, 0, 0, 0, -2, 0.6, 0, 0, 0, -0.8, 0};
        CHECK(v->has_patient && mat_eq(v->to_patient, ras),
              "dirs: to_patient row 2 [%g %g %g %g], expected the directions as columns",
              v->to_patient[4], v->to_patient[5], v->to_patient[6], v->to_patient[7]);
        sc_volume_destroy(&v);
    }
    /* LPS directions and origin turn to RAS: x and y negated */
    p = write_nrrd("lps.nrrd",
                   "NRRD0005\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
                   "space: left-posterior-superior\n"
                   "space directions: (2,0,0) (0,3,0) (0,0,4)\n"
                   "space origin: (10,20,30)\n"
                   "endian: little\nencoding: raw\n\n",
                   data, 48, 0);
    if ((v = load_ok(p, NULL))) {
        static const double ras[12] = {-2, 0, 0, -10, 0, -3, 0, -20, 0, 0, 4, 30};
        CHECK(strcmp(v->orientation, "LPS") == 0, "lps: orientation '%s'", v->orientation);
        CHECK(v->has_patient && mat_eq(v->to_patient, ras),
              "lps: to_patient [%g %g %g %g / %g %g %g %g / %g %g %g %g], expected "
              "diag(-2,-3,4) origin (-10,-20,30)", v->to_patient[0], v->to_patient[1],
              v->to_patient[2], v->to_patient[3], v->to_patient[4], v->to_patient[5],
              v->to_patient[6], v->to_patient[7], v->to_patient[8], v->to_patient[9],
              v->to_patient[10], v->to_patient[11]);
        sc_volume_destroy(&v);
    }
    /* 2-D and 4-D with a leading axis of 1 */
    p = write_nrrd("flat.nrrd",
                   "NRRD0004\ntype: short\ndimension: 2\nsizes: 6 4\n"
                   "endian: little\nencoding: raw\n\n", data, 48, 0);
    if ((v = load_ok(p, NULL))) {
        static const int64_t d2[3] = {6, 4, 1};
        check_values("2-D nrrd", v, d2, SC_I16, 1, 0, 0);
        sc_volume_destroy(&v);
    }
    p = write_nrrd("comp.nrrd",
                   "NRRD0004\ntype: short\ndimension: 4\nsizes: 1 4 3 2\n"
                   "spacings: nan 1 1 3\nendian: little\nencoding: raw\n"
                   "\n", data, 48, 0);
    if ((v = load_ok(p, NULL))) {
        check_values("4-D nrrd", v, d3, SC_I16, 1, 0, 0);
        check_spacing("4-D nrrd", v, 1, 1, 3);
        sc_volume_destroy(&v);
    }

    /* encodings and skips: ascii (read by teem), line/byte skip of a
     * detached file, byte skip inside gzip, byte skip -1 */
    {
        char h[2048];
        size_t len = (size_t)snprintf(h, sizeof h,
            "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
            "encoding: ascii\n\n");
        for (int i = 0; i < 24; i++)
            len += (size_t)snprintf(h + len, sizeof h - len, "%d%c",
                                    (int)io_gen(SC_I16, (size_t)i),
                                    i % 4 == 3 ? '\n' : ' ');
        p = write_nrrd("ascii.nrrd", h, NULL, 0, 0);
        expect_i16(p, NULL, "ascii");
    }
    {
        unsigned char buf[16 + 48 + 8];
        memcpy(buf, "skip this line\nABCD", 19);
        memcpy(buf + 19, data, 48);
        write_file(tp("skip.raw"), buf, 19 + 48);
        p = write_nrrd("skip.nhdr",
                       "NRRD0004\ntype: short\ndimension: 3\n"
                       "sizes: 4 3 2\nendian: little\nencoding: raw\n"
                       "line skip: 1\nbyte skip: 4\n"
                       "data file: skip.raw\n", NULL, 0, 0);
        expect_i16(p, NULL, "line/byte skip");
        memcpy(buf, "0123456789", 10);
        memcpy(buf + 10, data, 48);
        write_file(tp("skipend.raw"), buf, 58);
        p = write_nrrd("skipend.nhdr",
                       "NRRD0004\ntype: short\ndimension: 3\n"
                       "sizes: 4 3 2\nendian: little\nencoding: raw\n"
                       "byte skip: -1\ndata file: skipend.raw\n", NULL,
                       0, 0);
        expect_i16(p, NULL, "byte skip -1");
        memcpy(buf, "xy", 2);
        memcpy(buf + 2, data, 48);
        p = write_nrrd("gzskip.nrrd",
                       "NRRD0004\ntype: short\ndimension: 3\n"
                       "sizes: 4 3 2\nendian: little\nencoding: gzip\n"
                       "byte skip: 2\n\n", buf, 50, 1);
        expect_i16(p, NULL, "gzip byte skip");
    }
    /* two concatenated gzip members */
    {
        size_t g1n, g2n;
        const char *h = "NRRD0004\ntype: short\ndimension: 3\n"
                        "sizes: 4 3 2\nendian: little\nencoding: gzip\n\n";
        unsigned char *g1 = tu_gzip(data, 20, &g1n);
        unsigned char *g2 = tu_gzip((unsigned char *)data + 20, 28, &g2n);
        unsigned char *b = malloc(strlen(h) + g1n + g2n);
        memcpy(b, h, strlen(h));
        memcpy(b + strlen(h), g1, g1n);
        memcpy(b + strlen(h) + g1n, g2, g2n);
        p = tp("members.nrrd");
        write_file(p, b, strlen(h) + g1n + g2n);
        expect_i16(p, NULL, "gzip members");
        free(b);
        free(g1);
        free(g2);
    }
    free(data);
}

/* Bad data: ascii teem cannot read, corrupt or truncated gzip, raw and
 * detached data. */
static void test_nrrd_bad_data(void)
{
    void *data = make_data(SC_I16, 24, 0, 0);
    const char *p;

    /* bad ascii data: teem's reader reports it */
    p = write_nrrd("badascii.nrrd",
                   "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
                   "encoding: ascii\n\n1 2 3 x\n", NULL, 0, 0);
    expect_fail(p, SC_EFORMAT, "cannot read NRRD data");
    /* corrupt gzip: a valid member header, then a deflate block of
     * the reserved type 3 */
    {
        static const unsigned char bad[] = {
            0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 3, 0x07, 'g', 'a', 'r',
            'b', 'a', 'g', 'e'};
        const char *h = "NRRD0004\ntype: short\ndimension: 3\n"
                        "sizes: 4 3 2\nendian: little\nencoding: gzip\n\n";
        p = write_nrrd("corruptgz.nrrd", h, bad, sizeof bad, 0);
        expect_fail(p, SC_EFORMAT, "gzip data: corrupt stream");
    }

    /* bad: truncated raw, gzip and detached data */
    p = write_nrrd("trunc.nrrd",
                   "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
                   "endian: little\nencoding: raw\n\n", data, 47, 0);
    expect_fail(p, SC_EFORMAT, "cannot read NRRD data");
    {
        size_t gn;
        unsigned char *g = tu_gzip(data, 48, &gn);
        const char *h = "NRRD0004\ntype: short\ndimension: 3\n"
                        "sizes: 4 3 2\nendian: little\nencoding: gzip\n\n";
        unsigned char *b = malloc(strlen(h) + gn);
        memcpy(b, h, strlen(h));
        memcpy(b + strlen(h), g, gn);
        p = tp("truncgz.nrrd");
        write_file(p, b, strlen(h) + gn / 2);
        expect_fail(p, SC_EFORMAT, "cannot read NRRD data");
        free(b);
        free(g);
        /* gzip of too little data */
        p = write_nrrd("shortgz.nrrd", h, data, 40, 1);
        expect_fail(p, SC_EFORMAT, "cannot read NRRD data");
    }
    write_file(tp("short_detached.raw"), data, 30);
    p = write_nrrd("truncdet.nhdr",
                   "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
                   "endian: little\nencoding: raw\n"
                   "data file: short_detached.raw\n", NULL, 0, 0);
    expect_fail(p, SC_EFORMAT, "cannot read NRRD data");
    p = write_nrrd("nodet.nhdr",
                   "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
                   "endian: little\nencoding: raw\n"
                   "data file: no_such_file.raw\n", NULL, 0, 0);
    expect_fail(p, SC_EIO, "cannot open data file 'no_such_file.raw'");
    free(data);
}

/* Headers teem or our checks refuse, with the message's key words. */
static const struct {
    const char *name, *header, *data;
    int code;
    const char *sub;   /* NULL: any message naming the file */
} bad_headers[] = {
    {"size0.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\n"
     "sizes: 0 3 2\nencoding: raw\n\n", "abc", SC_EFORMAT, "bad NRRD header"},
    {"sizeneg.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\n"
     "sizes: -4 3 2\nencoding: raw\n\n", "abc", SC_EFORMAT, "bad NRRD header"},
    {"sizebig.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\n"
     "sizes: 70000 1 1\nencoding: raw\n\n", "abc", SC_EFORMAT,
     "sizes[0]=70000, expected 1..65535"},
    {"overflow.nrrd", "NRRD0004\ntype: double\ndimension: 3\n"
     "sizes: 4294967296 4294967296 4294967296\nencoding: raw\n\n", "abc",
     SC_EFORMAT, NULL},
    {"uint.nrrd", "NRRD0004\ntype: uint32\ndimension: 3\n"
     "sizes: 1 1 1\nendian: little\nencoding: raw\n\n", "abcd",
     SC_EUNSUPPORTED, "unsigned int"},
    {"badtype.nrrd", "NRRD0004\ntype: quux\ndimension: 3\n"
     "sizes: 1 1 1\nencoding: raw\n\n", "a", SC_EFORMAT, "bad NRRD header"},
    {"d5.nrrd", "NRRD0004\ntype: uint8\ndimension: 5\n"
     "sizes: 1 1 1 1 1\nencoding: raw\n\n", "a", SC_EUNSUPPORTED,
     "dimension 5"},
    {"d4.nrrd", "NRRD0004\ntype: uint8\ndimension: 4\n"
     "sizes: 2 1 1 2\nencoding: raw\n\n", "abcd", SC_EUNSUPPORTED,
     "sizes 2 1 1 2"},
    {"d1.nrrd", "NRRD0004\ntype: uint8\ndimension: 1\n"
     "sizes: 4\nencoding: raw\n\n", "abcd", SC_EUNSUPPORTED, "dimension 1"},
    {"spinf.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\n"
     "sizes: 1 1 1\nspacings: 1 inf 1\nencoding: raw\n\n", "a", SC_EFORMAT,
     NULL},
    {"dirinf.nrrd", "NRRD0005\ntype: uint8\ndimension: 3\n"
     "sizes: 1 1 1\nspace: RAS\n"
     "space directions: (1,0,0) (0,inf,0) (0,0,1)\n"
     "encoding: raw\n\n", "a", SC_EFORMAT, NULL},
};

static void test_nrrd_bad_headers(void)
{
    const char *p;

    for (size_t i = 0; i < sizeof bad_headers / sizeof bad_headers[0]; i++) {
        p = write_nrrd(bad_headers[i].name, bad_headers[i].header,
                       bad_headers[i].data, strlen(bad_headers[i].data), 0);
        expect_fail(p, bad_headers[i].code, bad_headers[i].sub);
    }
    p = write_nrrd("big.nrrd", "NRRD0004\ntype: uint16\ndimension: 3\n"
                   "sizes: 64 64 64\nendian: little\nencoding: raw\n\n", "a",
                   1, 0);
    {
        sc_load_options o = {0};
        o.max_bytes = 100000;
        expect_fail_opts(p, &o, SC_ELIMIT, "memory limit", NULL);
    }
    p = write_nrrd("notnrrd.nrrd", "P5\n2 2\n255\n", "abcd", 4, 0);
    expect_fail(p, SC_EFORMAT, "not a NRRD file");
    expect_fail(tp("missing.nrrd"), SC_EIO, "cannot open");
    expect_fail(tp("missing.nhdr"), SC_EIO, "cannot open");
}

/* ---- hostile NRRD: the header screen and the data-file jail ------------ */

/* A header + data under the jail folder tmpdir/jail (or anywhere). */
static const char *jail_file(const char *name, const char *text, size_t n)
{
    const char *p = tp(name);
    write_file(p, text, n);
    return p;
}

/* The jail's options: data_root (tmpdir/jail resolved) and uploads'. */
static char jail_root[PATH_MAX];
static sc_load_options jo, up;
static const char *const h16 =
    "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\n"
    "endian: little\nencoding: raw\n";

/* Inside the jail a detached header and its data load; every way out is
 * refused, also after 4100 comment lines, and a FIFO is not read. */
static void test_nrrd_jail(void *data)
{
    const char *p;
    sc_volume *v;
    size_t n;
    char *big;

    jo.data_root = jail_root;
    up.attached_only = 1;
    write_file(tp("jail/in.raw"), data, 48);
    write_file(tp("outside.raw"), data, 48);
    write_file(tp("secret.txt"), "0123456789abcdefghijklmnopqrstuvwxyz0123456789ab", 48);

    /* inside the jail: a detached header and its data load */
    {
        char h[512];
        snprintf(h, sizeof h, "%sdata file: in.raw\n", h16);
        p = jail_file("jail/ok.nhdr", h, strlen(h));
        expect_i16(p, &jo, "jailed detached");
        /* ... but not as an upload */
        expect_fail_opts(p, &up, SC_EFORBIDDEN, "an uploaded NRRD must hold "
                         "its data", NULL);
        /* a subfolder's file, named relatively, is inside */
        tu_mkdir_p(tp("jail/sub"));
        snprintf(h, sizeof h, "%sdata file: ../in.raw\n", h16);
        p = jail_file("jail/sub/up.nhdr", h, strlen(h));
        if ((v = load_ok(p, &jo)))
            sc_volume_destroy(&v);
    }
    /* every way out: teem's field names are case-insensitive, so is the
     * suffix; absolute names, '..', a link out, '-' */
    {
        static const char *const outs[][2] = {
            {"DATA FILE: /etc/passwd\nbyte skip: 3\n", "an absolute path"},
            {"Data File: ../outside.raw\n", "leads out of the data directory"},
            {"datafile: ../outside.raw\n", "leads out of the data directory"},
            {"data file: link.raw\n", "leads out of the data directory"},
            {"data file: -\n", "standard input"},
            {"data file: LIST\nin.raw\n", "several data files"},
            {"data file: SKIPLIST 1\n0 in.raw\n", "several data files"},
            {"data file: in%03d.raw 1 2 1\n", "several data files"},
            {"data file: /%s%s%s%n %d 1 1 1\n", NULL},
        };
        char h[1024], name[64];
        if (symlink(tp("outside.raw"), tp("jail/link.raw")) != 0 && errno != EEXIST)
            CHECK(0, "symlink: %s", strerror(errno));
        for (size_t i = 0; i < sizeof outs / sizeof outs[0]; i++) {
            snprintf(h, sizeof h, "NRRD0004\ntype: uchar\ndimension: 3\n"
                     "sizes: 4 3 2\nencoding: raw\n%s", outs[i][0]);
            snprintf(name, sizeof name, "jail/out%zu.%s", i, i % 2 ? "NHDR" : "nrrd");
            p = jail_file(name, h, strlen(h));
            expect_fail_opts(p, &jo, SC_EFORBIDDEN, outs[i][1], "line 6");
            expect_fail_opts(p, &up, SC_EFORBIDDEN, "must hold its data", NULL);
        }
        /* without a jail (the command line) the user's own files are read,
         * but never several files, nor standard input */
        p = tp("jail/out0.nrrd");
        if ((v = load_ok(p, NULL)))
            sc_volume_destroy(&v);
        expect_fail(tp("jail/out4.nrrd"), SC_EUNSUPPORTED, "standard input");
        expect_fail(tp("jail/out5.NHDR"), SC_EUNSUPPORTED, "several data files");
        expect_fail(tp("jail/out7.NHDR"), SC_EUNSUPPORTED, "several data files");
        /* teem takes this for one file name: no printf format is used */
        expect_fail(tp("jail/out8.nrrd"), SC_EIO, "cannot open data file");
    }
    /* 4100 comment lines before the data file field: still seen */
    {
        size_t cap = 4200 * 16 + 512;
        big = malloc(cap);
        n = (size_t)snprintf(big, cap, "%s", "NRRD0004\n");
        for (int i = 0; i < 4100; i++)
            n += (size_t)snprintf(big + n, cap - n, "# comment %d\n", i);
        n += (size_t)snprintf(big + n, cap - n, "type: uchar\ndimension: 3\n"
                              "sizes: 4 1 1\nencoding: raw\nbyte skip: 3\n"
                              "data file: /etc/passwd\n");
        p = jail_file("jail/long.nrrd", big, n);
        expect_fail_opts(p, &jo, SC_EFORBIDDEN, "an absolute path", "line 4107");
        free(big);
    }
    /* a FIFO as the data file: refused at once, no hang */
    {
        char h[512];
        unlink(tp("jail/fifo.raw"));
        if (mkfifo(tp("jail/fifo.raw"), 0600) == 0) {
            snprintf(h, sizeof h, "%sdata file: fifo.raw\n", h16);
            p = jail_file("jail/fifo.nhdr", h, strlen(h));
            expect_fail_opts(p, &jo, SC_EIO, "not a regular file", NULL);
            expect_fail(p, SC_EIO, "not a regular file");
        }
    }
}

/* The screen: long lines (teem's message buffer), binary bytes where the
 * blank line is missing, a header without end, oversized headers. */
static void test_nrrd_screen(void *data)
{
    const char *p;
    sc_volume *v;
    size_t n;
    char *big;

    static const char *const fields[] = {
        "type: ", "dimension: ", "sizes: ", "spacings: ", "encoding: ",
        "space: ", "space directions: ", "endian: ", "kinds: ", "# ",
        "key:=", "data file: ", "content: ", "line skip: ", "byte skip: ",
        "space origin: ", "measurement frame: ", "centers: ", "labels: ",
        "units: ", "thicknesses: ", "axis mins: ", "old min: ", "bogus: "};
    char name[64];
    size_t cap = 8192;
    big = malloc(cap);
    for (size_t f = 0; f < sizeof fields / sizeof fields[0]; f++)
        for (int len = 400; len <= 1200; len += 400) {
            /* a value of len letters: the line is over the limit from 448 */
            size_t fl = strlen(fields[f]);
            n = (size_t)snprintf(big, cap, "NRRD0005\ndimension: 3\n%s", fields[f]);
            memset(big + n, len % 800 ? 'a' : '(', (size_t)len);
            n += (size_t)len;
            n += (size_t)snprintf(big + n, cap - n, "\ntype: uchar\n"
                                  "sizes: 1 1 1\nencoding: raw\n\nx");
            snprintf(name, sizeof name, "long%zu_%d.nrrd", f, len);
            p = jail_file(name, big, n);
            if (fl + (size_t)len > SC_NRRD_LINE_MAX)
                expect_fail(p, SC_ELIMIT, "line 3 is longer than 448 bytes");
            else {
                /* teem may reject it, but with a message, not a crash */
                sc_context c = {0};
                v = NULL;
                if (sc_volume_load(&c, p, NULL, &v) == SC_OK)
                    sc_volume_destroy(&v);
                CHECK(strchr(c.msg, '\n') == NULL, "%s: '%s'", name, c.msg);
            }
        }
    /* exactly the limit is fine */
    n = (size_t)snprintf(big, cap, "NRRD0004\n#");
    memset(big + n, 'c', SC_NRRD_LINE_MAX - 1);
    n += SC_NRRD_LINE_MAX - 1;
    n += (size_t)snprintf(big + n, cap - n, "\n%s\n", h16 + 9);
    memcpy(big + n, data, 48);
    p = jail_file("limit.nrrd", big, n + 48);
    expect_i16(p, NULL, "448-byte line");
    /* no blank line: the voxel bytes become "header lines" */
    n = (size_t)snprintf(big, cap, "%s", h16);
    memcpy(big + n, data, 48);
    p = jail_file("noblank.nrrd", big, n + 48);
    expect_fail(p, SC_EFORMAT, "is the blank line before the data missing");
    /* the header ends with the file and names no data file */
    p = jail_file("noend.nrrd", h16, strlen(h16));
    expect_fail(p, SC_EFORMAT, "names no data file");
    /* a NUL inside a line */
    p = jail_file("nul.nrrd", "NRRD0004\ntype: uch\0ar\n\n", 23);
    expect_fail(p, SC_EFORMAT, "holds the byte 0x00");
    /* CR line ends, as teem takes them */
    n = (size_t)snprintf(big, cap, "NRRD0004\r\ntype: short\rdimension: 3\r\n"
                         "sizes: 4 3 2\nendian: little\r\nencoding: raw\r\n\r\n");
    memcpy(big + n, data, 48);
    p = jail_file("crlf.nrrd", big, n + 48);
    expect_i16(p, NULL, "CR line ends");
    /* two data file fields */
    n = (size_t)snprintf(big, cap, "%sdata file: in.raw\nDATAFILE: in.raw\n", h16);
    p = jail_file("jail/two.nhdr", big, n);
    expect_fail_opts(p, &jo, SC_EFORMAT, "a second data file field", NULL);
    free(big);
    /* over a megabyte of header */
    cap = SC_NRRD_HEADER_MAX + 4096;
    big = malloc(cap);
    n = (size_t)snprintf(big, cap, "NRRD0004\n");
    while (n < (size_t)SC_NRRD_HEADER_MAX + 100)
        n += (size_t)snprintf(big + n, cap - n, "# %60d\n", 0);
    p = jail_file("huge.nrrd", big, n);
    expect_fail(p, SC_ELIMIT, "longer than 1048576 bytes");
    free(big);
}

/* ascii and hex data are read by our code: a long ascii token (teem's
 * reader fscanf's it into a 1 KiB buffer) is an error; per-axis fields
 * before "dimension"; bzip2 through libbz2. */
static void test_nrrd_encoded(void *data)
{
    const char *p;
    size_t n;

    {
        char h[4096];
        n = (size_t)snprintf(h, sizeof h, "NRRD0004\ntype: short\ndimension: 3\n"
                             "sizes: 4 3 2\nencoding: ascii\n\n1 2 ");
        memset(h + n, '7', 2000);
        n += 2000;
        p = jail_file("asciilong.nrrd", h, n);
        expect_fail(p, SC_EFORMAT, "longer than 64 characters");
        n = (size_t)snprintf(h, sizeof h, "NRRD0004\ntype: uchar\ndimension: 3\n"
                             "sizes: 4 3 2\nencoding: ascii\n\n1,2,3 4\n%s",
                             "5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 300");
        p = jail_file("asciirange.nrrd", h, n);
        expect_fail(p, SC_EFORMAT, "value 23 '300' is not a uint8");
        n = (size_t)snprintf(h, sizeof h, "NRRD0004\ntype: short\ndimension: 3\n"
                             "sizes: 4 3 2\nendian: big\nencoding: hex\n\n");
        for (int i = 0; i < 24; i++) {
            uint16_t x = (uint16_t)((int16_t *)data)[i];
            n += (size_t)snprintf(h + n, sizeof h - n, "%02X%02x%s", x >> 8,
                                  x & 255, i % 5 == 4 ? "\n" : " ");
        }
        p = jail_file("hex.nrrd", h, n);
        expect_i16(p, NULL, "hex");
        h[n - 3] = 'g';
        p = jail_file("badhex.nrrd", h, n);
        expect_fail(p, SC_EFORMAT, "byte 0x67 in hex data");
        p = jail_file("shorthex.nrrd", h, n - 10);
        expect_fail(p, SC_EFORMAT, "of 48 bytes of hex data: truncated");
    }
    /* per-axis fields before "dimension" (teem's parsers leak then) */
    p = jail_file("order.nrrd", "NRRD0004\ncenterings: cell\ndimension: 3\n\n", 40);
    expect_fail(p, SC_EFORMAT, "line 2: 'centerings' before 'dimension'");
    p = jail_file("order2.nrrd", "NRRD0005\ndimension: 3\nspace origin: (0,0,0)\n"
                  "space: RAS\n\n", 56);
    expect_fail(p, SC_EFORMAT, "line 3: 'space origin' before 'space'");
    /* bzip2, read with libbz2: two streams, a byte skip, then corrupt and
     * truncated streams (teem's reader leaked 3.6 MB on a corrupt one) */
    {
        char src[64], h[1024];
        unsigned int bl1 = 600, bl2 = 600;
        char b1[600], b2[600];
        memcpy(src, "zz", 2);
        memcpy(src + 2, data, 48);
        CHECK(BZ2_bzBuffToBuffCompress(b1, &bl1, src, 20, 9, 0, 0) == BZ_OK &&
              BZ2_bzBuffToBuffCompress(b2, &bl2, src + 20, 30, 9, 0, 0) == BZ_OK,
              "bzip2 compress");
        n = (size_t)snprintf(h, sizeof h, "NRRD0004\ntype: short\ndimension: 3\n"
                             "sizes: 4 3 2\nendian: little\nencoding: bzip2\n"
                             "byte skip: 2\n\n");
        memcpy(h + n, b1, bl1);
        memcpy(h + n + bl1, b2, bl2);
        p = jail_file("bz.nrrd", h, n + bl1 + bl2);
        expect_i16(p, NULL, "bzip2");
        h[n + bl1 / 2] ^= 0x55;
        p = jail_file("badbz.nrrd", h, n + bl1 + bl2);
        expect_fail(p, SC_EFORMAT, "bzip2 data: corrupt stream");
        h[n + bl1 / 2] ^= 0x55;
        p = jail_file("shortbz.nrrd", h, n + bl1);
        expect_fail(p, SC_EFORMAT, "bzip2 data: truncated");
    }
}

static void test_nrrd_hostile(void)
{
    char jail[1200];
    void *data = make_data(SC_I16, 24, 0, 0);
    const char *p;

    snprintf(jail, sizeof jail, "%s/jail", io_tmpdir());
    tu_mkdir_p(jail);
    if (!realpath(jail, jail_root)) {
        CHECK(0, "realpath %s: %s", jail, strerror(errno));
        free(data);
        return;
    }
    test_nrrd_jail(data);
    test_nrrd_screen(data);
    test_nrrd_encoded(data);
    /* a header error after the data file field leaks nothing (ASan) */
    {
        const char *late = "NRRD0004\ndata file: in.raw\ntype: short\n"
                           "dimension: 3\nsizes: 4 x 2\nencoding: raw\n";
        p = jail_file("jail/late.nhdr", late, strlen(late));
    }
    expect_fail_opts(p, &jo, SC_EFORMAT, "bad NRRD header", NULL);
    free(data);
}

int main(void)
{
    if (io_begin("nrrd") != 0)
        return 1;
    test_nrrd_types();
    test_nrrd_layouts();
    test_nrrd_bad_data();
    test_nrrd_bad_headers();
    printf("nrrd done (%d checks, %d failures)\n", io_checks, io_failures);
    test_nrrd_hostile();
    printf("hostile nrrd done (%d checks, %d failures)\n", io_checks,
           io_failures);
    return io_end();
}
