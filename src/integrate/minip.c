/* integrate/minip: minimum intensity projection over the samples inside the
 * domain; a ray that misses the volume is black. */
#include "core/internal.h"

static void minip_integrate(const sc_handler *h, int n, const float *t,
                            const float *rgba, float length, float *acc)
{
    for (int m = 0; m < n; m++) {
        if (t[m] < acc[4 * m])
            acc[4 * m] = t[m];
        acc[4 * m + 1] = 1.0f;   /* the ray met the volume */
    }
}

static void minip_finish(const sc_handler *h, int64_t n, const float *acc,
                         float *rgb)
{
    for (int64_t m = 0; m < n; m++) {
        float v = acc[4 * m + 1] > 0.0f ? acc[4 * m] : 0.0f;
        rgb[3 * m] = rgb[3 * m + 1] = rgb[3 * m + 2] = v;
    }
}

const sc_handler_class sc_integrate_minip = {
    .name = "minip",
    .stage = SC_INTEGRATE,
    .help = "minimum intensity projection (black where the ray misses)",
    .mode = SC_MODE_MINIP,
    .acc_init = {INFINITY, 0, 0, 0},
    .integrate = minip_integrate,
    .finish = minip_finish,
    .fused = SC_FUSED_MINIP,
};
