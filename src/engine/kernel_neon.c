/* The NEON fused span kernels: kernel_body.h with 4-float vectors and
 * the compiler's vector conversions (arm64 only; scripts/check-neon runs
 * their check under qemu). */
#include <string.h>
#include "engine/kernel.h"

#if defined(__aarch64__)
#define VW 4
#define SC_KERNELS_FN sc_kernels_neon
#include "engine/kernel_body.h"
#else
SC_KERNELS_ABSENT(sc_kernels_neon)   /* not this architecture */
#endif
