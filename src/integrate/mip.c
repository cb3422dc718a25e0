/* src/integrate: the ray integrations (mip, xray, ea, minip, average).
 *
 * integrate/mip: maximum intensity projection, pixel = max of t. */
#include "core/internal.h"

static void mip_integrate(const sc_handler *h, int n, const float *t,
                          const float *rgba, float length, float *acc)
{
    for (int m = 0; m < n; m++)
        if (t[m] > acc[4 * m])
            acc[4 * m] = t[m];
}

static void mip_finish(const sc_handler *h, int64_t n, const float *acc,
                       float *rgb)
{
    for (int64_t m = 0; m < n; m++)
        rgb[3 * m] = rgb[3 * m + 1] = rgb[3 * m + 2] = acc[4 * m];
}

const sc_handler_class sc_integrate_mip = {
    .name = "mip",
    .stage = SC_INTEGRATE,
    .help = "maximum intensity projection",
    .mode = SC_MODE_MIP,
    .acc_init = {0, 0, 0, 0},
    .integrate = mip_integrate,
    .finish = mip_finish,
};
