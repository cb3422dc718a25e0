/* The scalar fused span kernels: kernel_body.h without vectors, the
 * reference every instruction set is tested against (tests/support/
 * kernel_check.c), and the kernels of any CPU. */
#include <string.h>
#include "engine/kernel.h"

#define VW 0
#include "engine/kernel_body.h"

int sc_kernels_scalar(sc_kernel_table t)
{
    k_fill(t);
    return 1;
}
