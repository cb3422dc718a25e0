/* Fused span kernels for avx2 (see kernel.h, kernel_body.h). */
#include <string.h>
#include "engine/kernel.h"

#if defined(__x86_64__)
#include <immintrin.h>
#define VW 8
/* widening loads of 8 voxels to 8 floats */
#define K_LOAD_ISA(name, p) K_LOAD_ISA_(name, p)
#define K_LOAD_ISA_(name, p) K_LOAD_##name(p)
#define K_LOAD_u8(p) _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64((const __m128i *)(const void *)(p))))
#define K_LOAD_u16(p) _mm256_cvtepi32_ps(_mm256_cvtepu16_epi32(_mm_loadu_si128((const __m128i *)(const void *)(p))))
#define K_LOAD_i16(p) _mm256_cvtepi32_ps(_mm256_cvtepi16_epi32(_mm_loadu_si128((const __m128i *)(const void *)(p))))
#define K_LOAD_f32(p) _mm256_loadu_ps((const float *)(p))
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
