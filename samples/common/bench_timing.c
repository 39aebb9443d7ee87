/* Support for the benchmark programs. */
#include "bench_timing.h"

#include <drape/drape.h>

#include <stdlib.h>
#include <time.h>

static double clock_seconds(clockid_t id)
{
    struct timespec t;
    clock_gettime(id, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

double drape_bench_cpu_seconds(void) { return clock_seconds(CLOCK_PROCESS_CPUTIME_ID); }

double drape_bench_wall_seconds(void) { return clock_seconds(CLOCK_MONOTONIC); }

static int compare_doubles(const void* a, const void* b)
{
    const double x = *(const double*)a, y = *(const double*)b;
    return (x > y) - (x < y);
}

double drape_bench_median(double* v, int count)
{
    qsort(v, (size_t)count, sizeof v[0], compare_doubles);
    return count % 2 ? v[count / 2] : 0.5 * (v[count / 2 - 1] + v[count / 2]);
}

int drape_bench_avx2_kernels(void)
{
    drape_world_def def = drape_default_world_def();
    def.surface_capacity = 1;
    def.node_capacity = 9;
    def.constraint_capacity = 0;
    const size_t bytes = drape_world_memory_size(&def);
    void* memory = NULL;
    if (bytes == 0 || posix_memalign(&memory, DRAPE_MEMORY_ALIGNMENT, bytes) != 0) return -1;
    drape_world* world = NULL;
    drape_world_counters counters;
    int avx2 = -1;
    if (drape_world_create(&def, memory, bytes, &world) == DRAPE_OK && drape_world_get_counters(world, &counters) == DRAPE_OK)
        avx2 = counters.avx2_kernels != 0;
    if (world) drape_world_destroy(world);
    free(memory);
    return avx2;
}
