/* Fused span kernels for neon (see kernel.h, kernel_body.h). */
#include <string.h>
#include "engine/kernel.h"

#if defined(__aarch64__)
#define VW 4
#include "engine/kernel_instances.h"

int sc_kernels_neon(sc_kernel_table t)
{
    K_FILL(t);
    return 1;
}
#else
int sc_kernels_neon(sc_kernel_table t)
{
    (void)t;
    return 0;   /* not this architecture */
}
#endif
