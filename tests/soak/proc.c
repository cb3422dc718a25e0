/* The server process's figures from /proc, and latency statistics. */
#define _DEFAULT_SOURCE
#include "soak.h"

/* ---- the server process -------------------------------------------------- */

long proc_kib(const char *key)
{
    char path[64], line[256];
    long v = -1;
    size_t n = strlen(key);
    FILE *f;
    snprintf(path, sizeof path, "/proc/%d/status", (int)g_pid);
    if (!(f = fopen(path, "r")))
        return -1;
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, key, n) && line[n] == ':') {
            v = strtol(line + n + 1, NULL, 10);
            break;
        }
    fclose(f);
    return v;
}

int proc_fds(void)
{
    char path[64];
    DIR *d;
    struct dirent *e;
    int n = 0;
    snprintf(path, sizeof path, "/proc/%d/fd", (int)g_pid);
    if (!(d = opendir(path)))
        return -1;
    while ((e = readdir(d)))
        n += e->d_name[0] != '.';
    closedir(d);
    return n;
}

void *sampler_main(void *arg)
{
    (void)arg;
    while (!atomic_load(&g_stop)) {
        long r = proc_kib("VmRSS");
        if (r > atomic_load(&g_rss_peak_kib))
            atomic_store(&g_rss_peak_kib, r);
        sleep_ms(50);
    }
    return NULL;
}

/* ---- statistics ----------------------------------------------------------- */

void add_sample(samples *s, double x)
{
    if (s->n == s->cap) {
        size_t cap = s->cap ? 2 * s->cap : 256;
        double *v = realloc(s->v, cap * sizeof *v);
        if (!v)
            return;
        s->v = v;
        s->cap = cap;
    }
    s->v[s->n++] = x;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Nearest-rank percentile (q in (0, 1]); sorts s. */
double pct(samples *s, double q)
{
    size_t k;
    if (!s->n)
        return NAN;
    qsort(s->v, s->n, sizeof *s->v, cmp_double);
    k = (size_t)ceil(q * (double)s->n);
    return s->v[k ? k - 1 : 0];
}

