/* integrate/average: the mean of t along the ray inside the domain, each
 * sample weighted by the ray length it stands for. */
#include "core/internal.h"

static void average_integrate(const sc_handler *h, int n, const float *t,
                              const float *rgba, float length, float *acc)
{
    for (int m = 0; m < n; m++) {
        acc[4 * m] += t[m] * length;
        acc[4 * m + 1] += length;
    }
}

static void average_finish(const sc_handler *h, int64_t n, const float *acc,
                           float *rgb)
{
    for (int64_t m = 0; m < n; m++) {
        float v = acc[4 * m + 1] > 0.0f ? acc[4 * m] / acc[4 * m + 1] : 0.0f;
        rgb[3 * m] = rgb[3 * m + 1] = rgb[3 * m + 2] = v;
    }
}

const sc_handler_class sc_integrate_average = {
    .name = "average",
    .stage = SC_INTEGRATE,
    .help = "mean of t along the ray (black where the ray misses)",
    .mode = SC_MODE_AVERAGE,
    .acc_init = {0, 0, 0, 0},
    .integrate = average_integrate,
    .finish = average_finish,
    .fused = SC_FUSED_AVERAGE,
};
