/* Fused span kernels for scalar (see kernel.h, kernel_body.h). */
#include <string.h>
#include "engine/kernel.h"

#if 1
#define VW 0
#include "engine/kernel_instances.h"

int sc_kernels_scalar(sc_kernel_table t)
{
    K_FILL(t);
    return 1;
}
#else
int sc_kernels_scalar(sc_kernel_table t)
{
    (void)t;
    return 0;   /* not this architecture */
}
#endif
