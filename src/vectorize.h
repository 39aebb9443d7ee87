/* How the core asks the compiler for vector code: the independent-iterations pragma, forced
 * inlining, and the AVX2 copies of the hot kernels that the world selects at run time when the
 * CPU has AVX2 (drape_cpu_has_avx2, src/cpu_features.c). Both copies do the same IEEE operations on each node, in
 * the same order, so their results are bit-identical; only the width of the vectors differs.
 * (No FMA: the build's -ffp-contract=off holds in both copies.) */
#ifndef DRAPE_VECTORIZE_H
#define DRAPE_VECTORIZE_H

/* DRAPE_SIMD_LOOP asks for the vectorisation of a loop whose iterations are independent
 * (OpenMP's simd pragma, which needs no OpenMP runtime: the build passes -fopenmp-simd and
 * defines DRAPE_SIMD_PRAGMAS). Without it the loop is plain C and gives the same results. */
#if defined(DRAPE_SIMD_PRAGMAS)
#define DRAPE_SIMD_LOOP(clauses) _Pragma(clauses)
#else
#define DRAPE_SIMD_LOOP(clauses)
#endif

/* DRAPE_ALWAYS_INLINE: the kernels' own layers, which must be inlined into each copy of a
 * kernel. DRAPE_HELPER_INLINE: the small vector helpers of geometry.h, which must be inlined too
 * (a call inside the node loop stops its vectorisation): GCC's inlining budget gives up on them
 * in the AVX2 copy unless told; clang inlines them anyway, and fails to vectorise if told. */
#if defined(__GNUC__) || defined(__clang__)
#define DRAPE_ALWAYS_INLINE __attribute__((always_inline)) inline
#else
#define DRAPE_ALWAYS_INLINE inline
#endif
#if defined(__GNUC__) && !defined(__clang__)
#define DRAPE_HELPER_INLINE __attribute__((always_inline)) inline
#else
#define DRAPE_HELPER_INLINE inline
#endif

/* DRAPE_AVX2_KERNELS: the build carries AVX2 copies. Only for x86 with SSE arithmetic (an x87
 * build would then depend on the machine), under GCC or clang (the target attribute), and only
 * when the build's own target lacks AVX2. -DDRAPE_NO_DISPATCH leaves them out. */
#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__)) && \
    defined(__SSE2_MATH__) && !defined(__AVX2__) && !defined(DRAPE_NO_DISPATCH)
#define DRAPE_AVX2_KERNELS 1
#else
#define DRAPE_AVX2_KERNELS 0
#endif

/* DRAPE_KERNEL_COPIES(name, params, args) turns the always-inline void function name##_body
 * into name##_baseline, compiled for the build's target, and with DRAPE_AVX2_KERNELS into
 * name##_avx2, compiled for AVX2; DRAPE_KERNEL_RUN(wide, name, args) calls the AVX2 copy when
 * wide is non-zero and it exists, else the baseline one. params is the parenthesised parameter
 * list and args the parenthesised arguments that pass them on. */
#if DRAPE_AVX2_KERNELS
#define DRAPE_KERNEL_COPIES(name, params, args)                                              \
    static void name##_baseline params { name##_body args; }                                 \
    static __attribute__((target("avx2"))) void name##_avx2 params { name##_body args; }
#define DRAPE_KERNEL_RUN(wide, name, args) ((wide) ? name##_avx2 args : name##_baseline args)
#else
#define DRAPE_KERNEL_COPIES(name, params, args) static void name##_baseline params { name##_body args; }
#define DRAPE_KERNEL_RUN(wide, name, args) ((void)(wide), name##_baseline args)
#endif

#endif
