/* Core step cost: ns per node-step of the full model ("euler", every effect on) with the
 * default vector instructions and with the baseline ones, and of the metric-only model with
 * gravity, by grid size; then one thread against two. Prints medians of several runs. */
#include <drape/drape.h>

#include "bench_timing.h"
#include "task_pool.h"

#include <stdio.h>
#include <stdlib.h>
#include <time.h>



/* A size x size flag-like sheet in its own world, stepped by bench_sheet_run. */
typedef struct bench_sheet {
    void* memory;
    drape_world* world;
    drape_surface_id id;
    int32_t size;
} bench_sheet;

static int bench_sheet_create(bench_sheet* sheet, int32_t size, int full, int32_t vectors, drape_task_pool* pool)
{
    drape_world_def wdef = drape_default_world_def();
    if (pool) drape_task_pool_attach(pool, &wdef);
    wdef.vector_instructions = vectors;
    wdef.node_capacity = (uint32_t)(size * size);
    wdef.surface_capacity = 1;
    if (full) {
        wdef.fluid_viscosity = 0.2f;
        wdef.fluid_velocity[2] = 2;
    }
    sheet->size = size;
    sheet->world = NULL;
    const size_t bytes = drape_world_memory_size(&wdef);
    if (posix_memalign(&sheet->memory, DRAPE_MEMORY_ALIGNMENT, bytes) != 0) return 0;
    if (drape_world_create(&wdef, sheet->memory, bytes, &sheet->world) != DRAPE_OK) return 0;
    drape_surface_def def = drape_default_surface_def();
    def.resolution[0] = def.resolution[1] = size;
    def.size[0] = def.size[1] = 0.05f * (drape_real)(size - 1);
    def.material.damping = full ? 0.1f : 0;
    def.sleep_speed = 0; /* measure the steps, not the sleep */
    /* Stable at the bench's dt with a margin: no step may need the guard's retries. */
    def.material.metric[0] = def.material.metric[1] = def.material.metric[2] = 200;
    if (!full) def.material.curvature[0] = def.material.curvature[1] = def.material.curvature[2] = 0;
    if (full) def.material.coupling[0] = def.material.coupling[2] = 0.05f;
    if (drape_surface_create(sheet->world, &def, &sheet->id) != DRAPE_OK) return 0;
    drape_pin_def pin = drape_default_pin_def();
    drape_surface_add_pin(sheet->world, sheet->id, &pin);
    if (full) {
        drape_force_def force = drape_default_force_def();
        force.node[0] = size / 2;
        force.node[1] = size / 2;
        force.force[2] = 0.01f;
        drape_surface_add_force(sheet->world, sheet->id, &force);
    }
    return 1;
}

/* ns per node-step of one run of about 4 million node-steps: of the process's CPU time (one
 * thread: what a shared machine disturbs least) or, for the threads, of the wall clock. */
static double bench_sheet_run(bench_sheet* sheet, int wall)
{
    const long node_steps_per_run = 4000000L;
    const long nodes = (long)sheet->size * sheet->size;
    int steps = (int)(node_steps_per_run / nodes);
    if (steps < 10) steps = 10;
    double (*clock)(void) = wall ? drape_bench_wall_seconds : drape_bench_cpu_seconds;
    const double start = clock();
    for (int i = 0; i < steps; ++i) drape_world_step(sheet->world, 0.0002f);
    return (clock() - start) * 1e9 / ((double)steps * (double)nodes);
}

static void bench_sheet_destroy(bench_sheet* sheet)
{
    if (sheet->world) {
        drape_surface_info info;
        if (drape_surface_get_info(sheet->world, sheet->id, &info) == DRAPE_OK && info.rejected_steps != 0)
            fprintf(stderr, "bench_core: %dx%d needed %d guard retries\n", sheet->size, sheet->size, info.rejected_steps);
        drape_world_destroy(sheet->world);
    }
    free(sheet->memory);
}

/* Median CPU ns per node-step over runs of a size x size sheet, of the full model with the
 * default vector instructions, of the full model with the baseline ones, and of gravity and
 * the metric alone; the runs of the three alternate. 0 if a sheet cannot be made. */
static void measure(int32_t size, int runs, double ns[3])
{
    bench_sheet sheet[3];
    const int full[3] = {1, 1, 0};
    const int32_t vectors[3] = {DRAPE_VECTORS_AUTO, DRAPE_VECTORS_BASELINE, DRAPE_VECTORS_AUTO};
    int made = 1;
    for (int c = 0; c < 3; ++c) made &= bench_sheet_create(&sheet[c], size, full[c], vectors[c], NULL);
    double samples[3][15];
    for (int run = 0; made && run < runs; ++run)
        for (int c = 0; c < 3; ++c) samples[c][run] = bench_sheet_run(&sheet[c], 0);
    for (int c = 0; c < 3; ++c) {
        ns[c] = made ? drape_bench_median(samples[c], runs) : 0;
        bench_sheet_destroy(&sheet[c]);
    }
}

/* One thread against the calling thread plus the pool's, on two identical 200x200 sheets whose
 * runs alternate, so that the machine's load changes both alike. Prints the medians and the
 * median of the runs' ratios. */
static void measure_threads(drape_task_pool* pool, int32_t workers, int runs)
{
    bench_sheet one, many;
    const int made = bench_sheet_create(&one, 200, 1, DRAPE_VECTORS_AUTO, NULL) &
                     bench_sheet_create(&many, 200, 1, DRAPE_VECTORS_AUTO, pool);
    if (made) {
        double t1[15], tn[15], ratio[15];
        for (int run = 0; run < runs; ++run) {
            t1[run] = bench_sheet_run(&one, 1);
            tn[run] = bench_sheet_run(&many, 1);
            ratio[run] = t1[run] / tn[run];
        }
        const double speedup = drape_bench_median(ratio, runs);
        printf("threads at 200x200, full model: 1 thread %.1f ns, %d threads %.1f ns per node-step (wall clock): "
               "speed-up %.2fx (median of %d alternating pairs)\n",
               drape_bench_median(t1, runs), (int)workers, drape_bench_median(tn, runs), speedup, runs);
    }
    bench_sheet_destroy(&one);
    bench_sheet_destroy(&many);
}

int main(void)
{
    const int32_t sizes[] = {8, 20, 50, 100, 200};
    printf("bench_core: CPU ns per node-step, median of 5 alternating runs (drape_real = %u bytes; "
           "the default vector instructions run the %s kernels)\n",
           drape_real_size(), drape_bench_avx2_kernels() == 1 ? "AVX2" : "baseline");
    printf("%8s %12s %16s %8s %14s %8s\n", "grid", "full model", "full, baseline", "ratio", "metric+gravity", "ratio");
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; ++i) {
        double ns[3];
        measure(sizes[i], 5, ns);
        printf("%4dx%-4d %12.1f %16.1f %8.2f %14.1f %8.2f\n", sizes[i], sizes[i], ns[0], ns[1], ns[1] / ns[0], ns[2],
               ns[2] / ns[0]);
    }
    drape_task_pool* pool = drape_task_pool_create(1);
    if (pool) {
        measure_threads(pool, 2, 9);
        drape_task_pool_destroy(pool);
    }
    return 0;
}
