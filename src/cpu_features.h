/* Which vector instructions the running CPU offers beyond those the build targets, for the
 * force kernels' run-time choice of copy (src/model.c). Asked once per world at creation;
 * nothing is cached in global state. */
#ifndef DRAPE_CPU_FEATURES_H
#define DRAPE_CPU_FEATURES_H

/* DRAPE_AVX2_KERNELS: the build carries a second, AVX2 copy of the force kernels. Only for x86
 * with SSE arithmetic (an x87 build would then depend on the machine), under GCC or clang (the
 * target attribute), and only when the build's own target lacks AVX2. Both copies do the same
 * IEEE operations on each node, so their results are bit-identical. */
#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__)) && \
    defined(__SSE2_MATH__) && !defined(__AVX2__) && !defined(DRAPE_NO_DISPATCH)
#define DRAPE_AVX2_KERNELS 1
#define DRAPE_TARGET_AVX2 __attribute__((target("avx2")))
#else
#define DRAPE_AVX2_KERNELS 0
#endif

/// 1 if the CPU and the operating system support AVX2 (cpuid, and xgetbv for the saved ymm
/// state) and this build carries AVX2 kernels; else 0.
int drape_cpu_offers_avx2(void);

#endif
