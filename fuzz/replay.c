/* The replay driver: runs every file named on the command line, and every
 * regular file of every directory named (recursively, in name order),
 * through LLVMFuzzerTestOneInput once, the way libFuzzer would replay a
 * corpus.  Built with the normal compiler (gcc), so the corpus and the
 * committed regressions (fuzz/regressions/TARGET/) run in every CTest
 * build, Release and Asan, without clang's fuzzer runtime.
 *
 *   fuzz_replay_TARGET [-v] PATH...   (-v: also say which paths are empty)
 *
 * A directory that does not exist counts as empty (a target without
 * regressions); at least one input must be found.  A crash or sanitizer
 * report ends the process (the test fails) with the input named on stderr. */
#define _DEFAULT_SOURCE
#include "fuzz.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static int verbose;
static long count;

static void run_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    unsigned char *buf = NULL;
    size_t len = 0, cap = 0;
    if (!f) {
        fprintf(stderr, "replay: %s: %s\n", path, strerror(errno));
        exit(2);
    }
    for (;;) {
        size_t got;
        if (len == cap) {
            cap = cap ? cap * 2 : 65536;
            buf = realloc(buf, cap);
            if (!buf) {
                fprintf(stderr, "replay: %s: out of memory\n", path);
                exit(2);
            }
        }
        got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0)
            break;
    }
    fclose(f);
    /* named before it runs: after a crash the last such line names it */
    fprintf(stderr, "replay: %s (%zu bytes)\n", path, len);
    {
        /* an exact-size copy, as libFuzzer gives: ASan sees reads past it */
        unsigned char *in = malloc(len ? len : 1);
        if (!in)
            exit(2);
        memcpy(in, buf, len);
        free(buf);
        LLVMFuzzerTestOneInput(in, len);
        free(in);
    }
    count++;
}

static int by_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static void run_path(const char *path, int top)
{
    struct stat st;
    if (stat(path, &st) != 0) {
        if (top && errno == ENOENT) {
            if (verbose)
                fprintf(stderr, "replay: %s: none\n", path);
            return;
        }
        fprintf(stderr, "replay: %s: %s\n", path, strerror(errno));
        exit(2);
    }
    if (S_ISDIR(st.st_mode)) {
        DIR *d = opendir(path);
        struct dirent *e;
        char **names = NULL;
        size_t n = 0, cap = 0;
        if (!d) {
            fprintf(stderr, "replay: %s: %s\n", path, strerror(errno));
            exit(2);
        }
        while ((e = readdir(d))) {
            size_t l;
            if (e->d_name[0] == '.')
                continue;   /* ., .., and hidden files (.gitattributes) */
            if (n == cap) {
                cap = cap ? cap * 2 : 64;
                names = realloc(names, cap * sizeof *names);
            }
            l = strlen(path) + strlen(e->d_name) + 2;
            names[n] = malloc(l);
            if (!names || !names[n])
                exit(2);
            snprintf(names[n], l, "%s/%s", path, e->d_name);
            n++;
        }
        closedir(d);
        if (n)
            qsort(names, n, sizeof *names, by_name);
        for (size_t i = 0; i < n; i++) {
            run_path(names[i], 0);
            free(names[i]);
        }
        free(names);
    } else if (S_ISREG(st.st_mode)) {
        run_file(path);
    }
}

int main(int argc, char **argv)
{
    int first = 1;
    if (argc > 1 && !strcmp(argv[1], "-v")) {
        verbose = 1;
        first = 2;
    }
    if (first >= argc) {
        fprintf(stderr, "usage: %s [-v] FILE-OR-DIR...\n", argv[0]);
        return 2;
    }
    fuzz_init();
    for (int i = first; i < argc; i++)
        run_path(argv[i], 1);
    if (count == 0) {
        fprintf(stderr, "replay: no inputs found (was the corpus generated?)\n");
        return 1;
    }
    printf("replay: %ld inputs, no crash\n", count);
    return 0;
}
