/* Support for the benchmark programs: clocks, the median of repeated runs, and which copy of
 * the force kernels a default world runs. */
#ifndef DRAPE_BENCH_TIMING_H
#define DRAPE_BENCH_TIMING_H

/// Seconds of CPU time this process has used (what a shared, busy machine still measures fairly).
double drape_bench_cpu_seconds(void);

/// Seconds on the monotonic wall clock.
double drape_bench_wall_seconds(void);

/// The median of count values (count >= 1); v is sorted in place.
double drape_bench_median(double* v, int count);

/// 1 if a world made from drape_default_world_def() runs the AVX2 copy of the force kernels
/// (on rows of 16 nodes or more), 0 if the build's baseline copy; -1 if no world can be made.
int drape_bench_avx2_kernels(void);

#endif
