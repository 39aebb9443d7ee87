/* Collider cost: CPU ns per node-step of a 100 x 100 sheet without colliders, with colliders far
 * from it (the broad phase rejects them per band) and with colliders it touches, and from those
 * the cost per collider. The runs of all cases alternate, so a busy machine disturbs them alike;
 * medians of 5 (3 with DRAPE_BENCH_QUICK). */
#include <drape/drape.h>

#include "bench_timing.h"

#include <stdio.h>
#include <stdlib.h>

#define SIDE 100

typedef struct bench_case {
    const char* name;
    int32_t colliders; /* how many */
    int32_t kind;      /* 0 none, 1 far spheres, 2 a sphere under the middle, 3 a plane every node touches */
    void* memory;
    drape_world* world;
    drape_surface_id id;
} bench_case;

static int bench_case_create(bench_case* c)
{
    drape_world_def wdef = drape_default_world_def();
    wdef.node_capacity = SIDE * SIDE;
    wdef.surface_capacity = 1;
    wdef.collider_capacity = 16;
    const size_t bytes = drape_world_memory_size(&wdef);
    c->world = NULL;
    if (posix_memalign(&c->memory, DRAPE_MEMORY_ALIGNMENT, bytes) != 0) return 0;
    if (drape_world_create(&wdef, c->memory, bytes, &c->world) != DRAPE_OK) return 0;
    drape_surface_def def = drape_default_surface_def();
    def.resolution[0] = def.resolution[1] = SIDE;
    def.size[0] = def.size[1] = 0.05f * (SIDE - 1);
    def.origin[0] = def.origin[2] = -0.025f * (SIDE - 1);
    def.axis1[0] = 0;
    def.axis1[2] = 1;
    def.axis2[0] = 1;
    def.axis2[1] = 0;
    def.material.damping = 0.1f;
    def.material.metric[0] = def.material.metric[1] = def.material.metric[2] = 200;
    def.material.thickness = 0.01f;
    def.sleep_speed = 0;
    if (drape_surface_create(c->world, &def, &c->id) != DRAPE_OK) return 0;
    for (int32_t i = 0; i < c->colliders; ++i) {
        drape_collider_def col = drape_default_collider_def();
        drape_collider_id id;
        if (c->kind == 1) {
            col.center[0] = 100 + 3 * (drape_real)i; /* far away */
        } else if (c->kind == 2) {
            col.center[1] = -0.5f;
            col.radius = 0.5f; /* its top touches the middle of the sheet */
        } else {
            col.shape = DRAPE_COLLIDER_PLANE;
            col.point[1] = -0.005f; /* within thickness of every node */
        }
        if (drape_collider_create(c->world, &col, &id) != DRAPE_OK) return 0;
    }
    return 1;
}

static double bench_case_run(bench_case* c, long node_steps)
{
    const int steps = (int)(node_steps / (SIDE * SIDE));
    const double start = drape_bench_cpu_seconds();
    for (int i = 0; i < steps; ++i) drape_world_step(c->world, 0.0002f);
    return (drape_bench_cpu_seconds() - start) * 1e9 / ((double)steps * SIDE * SIDE);
}

int main(void)
{
    const char* quick_env = getenv("DRAPE_BENCH_QUICK");
    const int quick = quick_env != NULL && quick_env[0] == '1';
    const int runs = quick ? 3 : 5;
    const long node_steps = quick ? 2000000L : 4000000L;
    bench_case cases[] = {
        {"no colliders", 0, 0, NULL, NULL, {0, 0, 0}},
        {"1 far sphere", 1, 1, NULL, NULL, {0, 0, 0}},
        {"16 far spheres", 16, 1, NULL, NULL, {0, 0, 0}},
        {"1 sphere under the middle", 1, 2, NULL, NULL, {0, 0, 0}},
        {"1 plane every node touches", 1, 3, NULL, NULL, {0, 0, 0}},
    };
    enum { CASES = sizeof cases / sizeof cases[0] };
    int made = 1;
    for (int c = 0; c < CASES; ++c) made &= bench_case_create(&cases[c]);
    if (!made) {
        fprintf(stderr, "bench_colliders: cannot make the worlds\n");
        return 1;
    }
    double samples[CASES][5], ratio[CASES][5];
    for (int run = 0; run < runs; ++run)
        for (int c = 0; c < CASES; ++c) samples[c][run] = bench_case_run(&cases[c], node_steps);
    for (int run = 0; run < runs; ++run)
        for (int c = 0; c < CASES; ++c) ratio[c][run] = samples[c][run] / samples[0][run];
    printf("bench_colliders: %dx%d sheet, CPU ns per node-step, median of %d alternating runs\n", SIDE, SIDE, runs);
    printf("%-28s %10s %16s %20s\n", "case", "ns", "ratio to none", "ns per collider");
    double none = 0;
    for (int c = 0; c < CASES; ++c) {
        const double ns = drape_bench_median(samples[c], runs);
        const double r = drape_bench_median(ratio[c], runs);
        if (c == 0) {
            none = ns;
            printf("%-28s %10.2f %16.3f %20s\n", cases[c].name, ns, r, "-");
        } else {
            printf("%-28s %10.2f %16.3f %20.3f\n", cases[c].name, ns, r, (ns - none) / cases[c].colliders);
        }
    }
    for (int c = 0; c < CASES; ++c) {
        drape_world_destroy(cases[c].world);
        free(cases[c].memory);
    }
    return 0;
}
