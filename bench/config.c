/* bench/goals.json, the program's data: where it is found, the paths it
 * names (expanded and resolved) and its goals (checked at once). */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "suite.h"

#ifndef SC_BENCH_SOURCE_DIR
#define SC_BENCH_SOURCE_DIR ""
#endif

/* The folder of the running binary ("" when /proc/self/exe is unreadable). */
static void exe_dir(char *out, size_t n)
{
    char exe[PATH_MAX];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    out[0] = 0;
    if (len <= 0)
        return;
    exe[len] = 0;
    char *slash = strrchr(exe, '/');
    if (slash) {
        *slash = 0;
        snprintf(out, n, "%s", exe);
    }
}

/* text with ${EXE_DIR} and ${NAME} (environment) replaced; 0 when a
 * variable is unset or empty, or the result too long. */
static int expand(const char *text, char *out, size_t n)
{
    size_t k = 0;
    for (const char *s = text; *s;) {
        const char *end = !strncmp(s, "${", 2) ? strchr(s, '}') : NULL;
        if (!end) {
            if (k + 1 >= n)
                return 0;
            out[k++] = *s++;
            continue;
        }
        char name[128], dir[PATH_MAX];
        const char *value;
        snprintf(name, sizeof name, "%.*s", (int)(end - s - 2), s + 2);
        if (!strcmp(name, "EXE_DIR")) {
            exe_dir(dir, sizeof dir);
            value = dir;
        } else if (!(value = getenv(name)) || !*value)
            return 0;
        if (k + strlen(value) >= n)
            return 0;
        memcpy(out + k, value, strlen(value));
        k += strlen(value);
        s = end + 1;
    }
    out[k] = 0;
    return 1;
}

/* paths.KEY: a string or a list of candidates; the first that exists,
 * else the last that expands. */
static int resolve(const bench *b, const char *key, char *out, size_t n)
{
    json_t *p = json_object_get(json_object_get(b->cfg, "paths"), key);
    json_t *one = json_is_string(p) ? p : NULL;
    size_t count = one ? 1 : json_array_size(p);
    int found = 0;
    for (size_t i = 0; i < count; i++) {
        const char *text = json_string_value(one ? one : json_array_get(p, i));
        char cand[PATH_MAX + 64];
        if (!text)
            return bench_fail("bench: %s: paths.%s: expected a string or a list of strings",
                              b->cfg_path, key);
        if (!expand(text, cand, sizeof cand) || strlen(cand) >= n)
            continue;
        snprintf(out, n, "%s", cand);
        found = 1;
        if (access(cand, F_OK) == 0)
            break;
    }
    if (!found)
        return bench_fail("bench: %s: paths.%s: no path (missing, or every candidate names "
                          "an unset variable)", b->cfg_path, key);
    return BENCH_OK;
}

/* $SC_SOURCE_DIR/bench, the source tree built from, DIR_OF_BINARY/bench
 * (CMake copies the file there). */
static int find_config(bench *b)
{
    char dir[PATH_MAX];
    const char *src = getenv("SC_SOURCE_DIR");
    const char *where[3];
    exe_dir(dir, sizeof dir);
    where[0] = src && *src ? src : NULL;
    where[1] = *SC_BENCH_SOURCE_DIR ? SC_BENCH_SOURCE_DIR : NULL;
    where[2] = dir;
    for (int i = 0; i < 3; i++) {
        if (!where[i])
            continue;
        snprintf(b->cfg_path, sizeof b->cfg_path, "%s/bench/goals.json", where[i]);
        if (access(b->cfg_path, R_OK) == 0)
            return BENCH_OK;
    }
    return bench_fail("bench: goals.json not found in $SC_SOURCE_DIR/bench, %s/bench or "
                      "%s/bench", SC_BENCH_SOURCE_DIR, dir);
}

int bench_config(bench *b)
{
    json_error_t err;
    int rc;
    if ((rc = find_config(b)))
        return rc;
    if (!(b->cfg = json_load_file(b->cfg_path, 0, &err)))
        return bench_fail("bench: %s:%d: %s", b->cfg_path, err.line, err.text);
    if ((rc = resolve(b, "ch2", b->ch2, sizeof b->ch2)) ||
        (rc = resolve(b, "python", b->python, sizeof b->python)) ||
        (rc = resolve(b, "volpack_anchor", b->volpack, sizeof b->volpack)) ||
        (rc = resolve(b, "vtk_anchor", b->vtk, sizeof b->vtk)) ||
        (rc = resolve(b, "plot", b->plot_py, sizeof b->plot_py)))
        return rc;
    return goals_check(b, json_object_get(b->cfg, "goals"));
}
