/* Which vector instructions the running CPU offers beyond those the build targets, for the
 * run-time choice of the kernels' copy (src/vectorize.h). Asked once per world at creation;
 * nothing is cached in global state. */
#ifndef DRAPE_CPU_FEATURES_H
#define DRAPE_CPU_FEATURES_H

/// 1 if the CPU and the operating system support AVX2 (cpuid, and xgetbv for the saved ymm
/// state) and this build carries AVX2 kernels (DRAPE_AVX2_KERNELS); else 0.
int drape_cpu_offers_avx2(void);

#endif
