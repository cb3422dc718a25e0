/* The scalar fused span kernels: kernel_body.h without vectors, the
 * reference every instruction set is tested against (tests/support/
 * kernel_check.c), and the kernels of any CPU. */
#include <string.h>
#include "engine/kernel.h"

#define VW 0
#define SC_KERNELS_FN sc_kernels_scalar
#include "engine/kernel_body.h"
