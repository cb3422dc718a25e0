/* fuzz: fuzz targets for every parser of untrusted bytes, corpora, replays.
 *
 * shearcast fuzz targets (fuzz/README.md): what every target shares.
 *
 * Each fuzz_*.c defines LLVMFuzzerTestOneInput.  Built with SC_FUZZ=ON
 * (clang) it is linked with libFuzzer; otherwise with replay.c, a main()
 * that runs every file of the corpus directories it is given through the
 * same function (the CTest replay tests, gcc, no clang runtime). */
#ifndef SC_FUZZ_H
#define SC_FUZZ_H

#include <stddef.h>
#include <stdint.h>

/* The entry point libFuzzer calls (and replay.c). */
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Volume readers get at most this many voxel bytes, so that a header that
 * claims a huge volume fails fast instead of running the fuzzer out of
 * memory. */
#define FUZZ_MAX_BYTES ((size_t)64 << 20)

/* This process's scratch directory (made on first use, removed at exit):
 * ${TMPDIR:-/tmp}/sc-fuzz-XXXXXX.  Readers take paths, so inputs are
 * written to files here. */
const char *fuzz_tmpdir(void);
/* "<tmpdir>/<name>" in a static buffer of its own per slot (0..3). */
const char *fuzz_path(int slot, const char *name);
/* Writes n bytes to path (replacing it); aborts on an I/O error (that is
 * the harness failing, not the code under test). */
void fuzz_write(const char *path, const void *data, size_t n);
/* gzip-compresses n bytes (zlib, gzip wrapper); malloc'ed, *outn set. */
unsigned char *fuzz_gzip(const void *data, size_t n, size_t *outn);
/* The input as a NUL-terminated malloc'ed string (bytes after an embedded
 * NUL are kept, the terminator is added). */
char *fuzz_strndup(const uint8_t *data, size_t n);
/* Reports a broken invariant (an oracle, not a crash) and aborts. */
void fuzz_fail(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2), noreturn))
#endif
    ;
/* Loads path with sc_volume_load (raw: the raw spec or NULL; offset and
 * volume index as in sc_load_options, max_bytes FUZZ_MAX_BYTES) and checks
 * what comes back: a failure has a code and a message; a volume passes
 * sc_volume_validate, every data byte is read (ASan sees a short buffer),
 * its info JSON and histogram are made, and a small one is rendered.
 * Returns the load's status. */
int fuzz_load(const char *path, const char *raw, int64_t raw_offset,
              int volume_index);
/* Non-zero when the input names a device or kernel file ("/dev/", "/proc/",
 * "/sys/"): a NRRD header may name any file as its data, and reading
 * /dev/tty or /proc/kmsg would block the fuzzer, not find a bug. */
int fuzz_names_special_file(const uint8_t *data, size_t size);
/* $SC_FUZZ_VERBOSE set and not "0": the targets print what happened to
 * each input (load errors, the server's messages) on stderr, to check
 * that seeds get where they should. */
int fuzz_verbose(void);
/* Once per process: stdin from /dev/null (nothing under test may wait on
 * it), the scratch directory. */
void fuzz_init(void);

#endif
