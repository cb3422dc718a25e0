/* Order statistics of a run's frame times: median, quartiles, extremes. */
#include <math.h>
#include <stdlib.h>
#include "suite.h"

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Quantile p of sorted v (linear interpolation between order statistics). */
static double quantile(const double *v, int n, double p)
{
    double h = (n - 1) * p;
    int lo = (int)floor(h);
    if (lo >= n - 1)
        return v[n - 1];
    return v[lo] + (h - lo) * (v[lo + 1] - v[lo]);
}

bstats stats_of(double *v, int n)
{
    bstats s = {0};
    s.n = n;
    if (n < 1) {
        s.med = s.min = s.max = s.q1 = s.q3 = NAN;
        return s;
    }
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    s.min = v[0];
    s.max = v[n - 1];
    s.med = quantile(v, n, 0.5);
    s.q1 = quantile(v, n, 0.25);
    s.q3 = quantile(v, n, 0.75);
    return s;
}

double median_of(double *v, int n)
{
    return n > 0 ? stats_of(v, n).med : NAN;
}
