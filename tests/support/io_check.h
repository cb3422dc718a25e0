/* The volume readers' tests (test_io.c, test_nrrd.c): a check counter that
 * prints to stdout (stderr is captured: the libraries must never print),
 * scratch files, voxel values of every type and the load/fail checks.
 *
 * Test support, not library code. */
#ifndef SHEARCAST_IO_CHECK_H
#define SHEARCAST_IO_CHECK_H

#include <stddef.h>
#include <stdio.h>
#include <shearcast/shearcast.h>

/* Checks made and failed so far (CHECK). */
extern int io_checks, io_failures;

/* Counts a check and, when cond is false, a failure printed on stdout
 * (printf-style message). */
#define CHECK(cond, ...)                                                     \
    do {                                                                     \
        io_checks++;                                                         \
        if (!(cond)) {                                                       \
            io_failures++;                                                   \
            printf("FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);           \
            printf(__VA_ARGS__);                                             \
            putchar('\n');                                                   \
            fflush(stdout);                                                  \
        }                                                                    \
    } while (0)

/* Creates the scratch folder $SC_TEST_TMP/SUB (/tmp/sc_test/SUB without
 * it) and sends fd 2 to a log in it while the readers run.  0, or 1 after
 * printing why. */
int io_begin(const char *sub);
/* Gives fd 2 back, counts a failure when anything was printed on it (and
 * shows the first lines), prints "N checks, M failures".  1 when any check
 * failed, else 0. */
int io_end(void);

/* The scratch folder. */
const char *io_tmpdir(void);
/* A path in the scratch folder; rotating buffers so a few can be live. */
const char *tp(const char *name);
void write_file(const char *path, const void *data, size_t n);
/* A gzip (tu_gzip) copy of the n bytes into path. */
void write_gz(const char *path, const void *data, size_t n);

/* Every voxel type the readers take, NTYPES of them. */
extern const sc_dtype all_types[];
#define NTYPES 7
/* Stored value of voxel i for type t, inside the type's range and with
 * both signs for signed types. */
double io_gen(sc_dtype t, size_t i);
/* Stores v as voxel i of type t in buf. */
void io_put(void *buf, sc_dtype t, size_t i, double v);
/* Reverses the bytes of each of n elements of es bytes. */
void io_swap(void *buf, size_t n, size_t es);
/* n voxels of type t from io_gen(), optionally offset by `base` per voxel
 * (4-D volumes), byte-swapped when `swap`; malloc'ed. */
void *make_data(sc_dtype t, size_t n, double base, int swap);

/* Checks a loaded volume's dims, type and every value against io_gen(). */
void check_values(const char *what, const sc_volume *v, const int64_t dim[3],
                  sc_dtype t, double slope, double inter, double base);
void check_spacing(const char *what, const sc_volume *v, double sx,
                   double sy, double sz);
/* Loads and expects failure with `code` and a message containing the file
 * name and `sub` (and sub2 when non-NULL), on one line. */
void expect_fail_opts(const char *path, const sc_load_options *o, int code,
                      const char *sub, const char *sub2);
void expect_fail(const char *path, int code, const char *sub);
/* Loads and checks it loaded: the volume, or NULL. */
sc_volume *load_ok(const char *path, const sc_load_options *o);

#endif
