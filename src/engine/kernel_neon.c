/* The NEON fused span kernels: kernel_body.h with 4-float vectors and
 * the compiler's vector conversions (arm64 only; scripts/check-neon runs
 * their check under qemu). */
#include <string.h>
#include "engine/kernel.h"

#if defined(__aarch64__)
#define VW 4
#include "engine/kernel_body.h"

int sc_kernels_neon(sc_kernel_table t)
{
    k_fill(t);
    return 1;
}
#else
int sc_kernels_neon(sc_kernel_table t)
{
    (void)t;
    return 0;   /* not this architecture */
}
#endif
