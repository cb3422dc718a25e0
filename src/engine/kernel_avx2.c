/* Fused span kernels for avx2 (see kernel.h, kernel_body.h). */
#include <string.h>
#include "engine/kernel.h"

#if defined(__x86_64__)
#define VW 8
#include "engine/kernel_instances.h"

int sc_kernels_avx2(sc_kernel_table t)
{
    K_FILL(t);
    return 1;
}
#else
int sc_kernels_avx2(sc_kernel_table t)
{
    (void)t;
    return 0;   /* not this architecture */
}
#endif
