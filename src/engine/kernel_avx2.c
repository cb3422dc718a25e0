/* The AVX2 fused span kernels: kernel_body.h with 8-float vectors and
 * AVX2's widening loads (built with -mavx2; x86-64 only, installed when
 * the CPU has AVX2). */
#include <string.h>
#include "engine/kernel.h"

#if defined(__x86_64__)
#include <immintrin.h>
#define VW 8
/* widening loads of 8 voxels to 8 floats */
#define K_LOAD_U8(p) _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64((const __m128i *)(const void *)(p))))
#define K_LOAD_U16(p) _mm256_cvtepi32_ps(_mm256_cvtepu16_epi32(_mm_loadu_si128((const __m128i *)(const void *)(p))))
#define K_LOAD_I16(p) _mm256_cvtepi32_ps(_mm256_cvtepi16_epi32(_mm_loadu_si128((const __m128i *)(const void *)(p))))
#define K_LOAD_F32(p) _mm256_loadu_ps((const float *)(p))
#define K_SQRT(v) ((k_vf)_mm256_sqrt_ps((__m256)(v)))
#define K_ANY(m) (_mm256_movemask_ps((__m256)(m)) != 0)
#define SC_KERNELS_FN sc_kernels_avx2
#include "engine/kernel_body.h"
#else
SC_KERNELS_ABSENT(sc_kernels_avx2)   /* not this architecture */
#endif
