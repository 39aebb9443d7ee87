/* drape vertex adapter: how its loops ask for vector code, and its AVX2 copies (private). */
#ifndef DRAPE_VERTEX_SIMD_H
#define DRAPE_VERTEX_SIMD_H

#include <drape/drape.h>

/// VERTEX_INLINE: the layers of a kernel that must be inlined into each copy of it.
#if defined(__GNUC__) || defined(__clang__)
#define VERTEX_INLINE __attribute__((always_inline)) inline
#else
#define VERTEX_INLINE inline
#endif

/// VERTEX_SIMD(clauses): the loop's iterations are independent (OpenMP's simd pragma, which needs
/// no OpenMP runtime; the build passes -fopenmp-simd and defines DRAPE_SIMD_PRAGMAS, as for the
/// core). The loops read and write more arrays than GCC checks for overlap at run time, so without
/// it they stay scalar; the results are the same either way.
#if defined(DRAPE_SIMD_PRAGMAS)
#define VERTEX_SIMD(clauses) _Pragma(clauses)
#else
#define VERTEX_SIMD(clauses)
#endif

/// VERTEX_AVX2: the build carries AVX2 copies of the hot loops, taken when the CPU has AVX2. Only
/// for x86 with SSE arithmetic (an x87 build would then depend on the machine), under GCC or clang
/// (the target attribute), and only when the build's own target lacks AVX2; the CPU is asked
/// through the core's drape_cpu_has_avx2 (cpuid, no compiler runtime). Both copies do
/// the same IEEE operations on each value in the same order (no FMA: -ffp-contract=off holds in
/// both), so their bytes are identical. -DDRAPE_NO_DISPATCH leaves the copies out.
#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__)) && \
    defined(__SSE2_MATH__) && !defined(__AVX2__) && !defined(DRAPE_NO_DISPATCH)
#define VERTEX_AVX2 1
/* A macro, so that no line starts with "static __attribute__" (the amalgamation takes the name
 * before the first parenthesis of a static line for the function's). */
#define VERTEX_TARGET_AVX2 __attribute__((target("avx2")))
#else
#define VERTEX_AVX2 0
#endif

/// 1 when the AVX2 copies exist and the CPU runs them.
static inline int drape_vx_wide(void)
{
#if VERTEX_AVX2
    return drape_cpu_has_avx2() != 0;
#else
    return 0;
#endif
}

#endif
