/* Output: the console (copied to DIR/bench.txt), error lines, JSON values
 * and documents, the host's description, and the files the bench writes. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>
#include "suite.h"

void say(bench *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
    fflush(stdout);
    if (b->txt) {
        va_start(ap, fmt);
        vfprintf(b->txt, fmt, ap);
        va_end(ap);
        fflush(b->txt);
    }
}

/* One line on stderr, whatever newlines the message holds. */
static void error_line(const char *msg)
{
    char line[SC_MSG_MAX + 16];
    snprintf(line, sizeof line, "shearcast: %s", msg);
    for (char *p = line; *p; p++)
        if (*p == '\n' || *p == '\r')
            *p = ' ';
    fprintf(stderr, "%s\n", line);
}

int bench_fail(const char *fmt, ...)
{
    char msg[SC_MSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    error_line(msg);
    return BENCH_BAD;
}

int bench_report(const sc_context *ctx)
{
    int code = ctx->code;
    error_line(ctx->msg[0] ? ctx->msg : sc_strerror(code));
    return code == SC_EINTERNAL || code == SC_ENOMEM ? BENCH_FAIL : BENCH_BAD;
}

json_t *jnum(double x)
{
    return isfinite(x) ? json_real(x) : json_null();
}

json_t *jstats(const bstats *s)
{
    json_t *o = json_object();
    json_object_set_new(o, "median", jnum(s->med));
    json_object_set_new(o, "min", jnum(s->min));
    json_object_set_new(o, "max", jnum(s->max));
    json_object_set_new(o, "q1", jnum(s->q1));
    json_object_set_new(o, "q3", jnum(s->q3));
    json_object_set_new(o, "iqr", jnum(s->q3 - s->q1));
    json_object_set_new(o, "n", json_integer(s->n));
    return o;
}

json_t *jview(const sc_view *v)
{
    return json_pack("[f,f,f]", v->az, v->el, v->roll);
}

void fmt_num(char *buf, size_t n, double x)
{
    if (isfinite(x))
        snprintf(buf, n, "%.2f", x);
    else
        snprintf(buf, n, "-");
}

void read_first_line(const char *path, const char *key, char *out, size_t n)
{
    FILE *f = fopen(path, "r");
    char line[1024];
    out[0] = 0;
    if (!f)
        return;
    while (fgets(line, sizeof line, f)) {
        if (key && strncmp(line, key, strlen(key)))
            continue;
        char *s = key ? strchr(line, ':') : line;
        if (!s)
            continue;
        s += key ? 1 : 0;
        while (*s == ' ' || *s == '\t')
            s++;
        s[strcspn(s, "\n")] = 0;
        snprintf(out, n, "%s", s);
        break;
    }
    fclose(f);
}

static json_t *jhost(void)
{
    char model[256], flags[8192], load[128];
    struct utsname u;
    json_t *o = json_object();
    read_first_line("/proc/cpuinfo", "model name", model, sizeof model);
    read_first_line("/proc/cpuinfo", "flags", flags, sizeof flags);
    read_first_line("/proc/loadavg", NULL, load, sizeof load);
    json_object_set_new(o, "cpus", json_integer(sysconf(_SC_NPROCESSORS_ONLN)));
    json_object_set_new(o, "cpu_model", json_string(model));
    json_t *simd = json_array();
    const char *names[] = {"sse2", "avx", "avx2", "fma", "avx512f", "neon", "asimd"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        char pat[32];
        snprintf(pat, sizeof pat, " %s ", names[i]);
        char padded[8200];
        snprintf(padded, sizeof padded, " %s ", flags);
        if (strstr(padded, pat))
            json_array_append_new(simd, json_string(names[i]));
    }
    json_object_set_new(o, "cpu_flags", simd);
    if (uname(&u) == 0) {
        json_object_set_new(o, "hostname", json_string(u.nodename));
        json_object_set_new(o, "kernel", json_string(u.release));
        json_object_set_new(o, "machine", json_string(u.machine));
    }
    json_object_set_new(o, "loadavg_start", json_string(load));
    return o;
}

json_t *jdocument(const char *schema, const char *prefix, char **argv)
{
    json_t *root = json_object();
    char *cmd = join_argv(argv);
    char when[64];
    time_t now = time(NULL);
    struct tm tmv;
    strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", gmtime_r(&now, &tmv));
    json_object_set_new(root, "schema", json_string(schema));
    json_object_set_new(root, "version", json_string(SC_VERSION));
    json_object_set_new(root, "command",
                        cmd ? json_sprintf("%sshearcast %s", prefix, cmd) : json_null());
    free(cmd);
    json_object_set_new(root, "date", json_string(when));
    json_object_set_new(root, "host", jhost());
    return root;
}

int write_json(bench *b, const char *path)
{
    if (json_dump_file(b->root, path, JSON_INDENT(1) | JSON_PRESERVE_ORDER |
                                          JSON_REAL_PRECISION(7))) {
        fprintf(stderr, "shearcast: bench: %s: cannot write\n", path);
        return BENCH_BAD;
    }
    return BENCH_OK;
}

int mkdir_p(const char *path)
{
    char tmp[PATH_MAX];
    size_t n = strlen(path);
    if (n == 0 || n >= sizeof tmp)
        return -1;
    memcpy(tmp, path, n + 1);
    for (char *p = tmp + 1; *p; p++) {
        if (*p != '/')
            continue;
        *p = 0;
        if (mkdir(tmp, 0777) && errno != EEXIST)
            return -1;
        *p = '/';
    }
    if (mkdir(tmp, 0777) && errno != EEXIST)
        return -1;
    struct stat st;
    return stat(tmp, &st) == 0 && S_ISDIR(st.st_mode) ? 0 : -1;
}

int write_raw(bench *b, const sc_volume *v, const char *path)
{
    FILE *f = fopen(path, "wb");
    size_t n = sc_volume_bytes(v);
    if (!f)
        return sc_error(&b->ctx, SC_EIO, "%s: cannot create: %s", path, strerror(errno));
    if (fwrite(v->data, 1, n, f) != n) {
        fclose(f);
        return sc_error(&b->ctx, SC_EIO, "%s: write failed: %s", path, strerror(errno));
    }
    if (fclose(f))
        return sc_error(&b->ctx, SC_EIO, "%s: write failed: %s", path, strerror(errno));
    return SC_OK;
}
