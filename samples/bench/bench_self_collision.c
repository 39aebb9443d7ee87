/* Self-collision cost: CPU ns per node-step with "self_collision" off and on, at 64x64 and
 * 100x100, for two sheets: a sheet hanging from a corner (bench_core's, no contact: the broad
 * phase and the fail-safe's tests of neighbouring cells) and a sheet folded in half lying on a
 * floor (a custom effect), its upper half resting on its lower one (contacts over half the
 * nodes every step). Medians of 5 alternating runs of about 2 million node-steps. */
#include <drape/drape.h>

#include "bench_timing.h"

#include <stdio.h>
#include <stdlib.h>

typedef struct bench_case {
    void* memory;
    drape_world* world;
    drape_surface_id id;
    int32_t size;
} bench_case;

/* The floor y >= 0: position back onto it, the velocity into it removed, sliding halved. */
static void floor_effect(drape_effect_state* state, void* user)
{
    (void)user;
    if (state->phase != DRAPE_EFFECT_PHASE_CONSTRAIN) return;
    for (int32_t i = 0; i < state->node_count; ++i) {
        if (state->y[i] >= 0) continue;
        state->y[i] = 0;
        if (state->vy[i] < 0) state->vy[i] = 0;
        state->vx[i] *= 0.5f;
        state->vz[i] *= 0.5f;
    }
}

static int bench_case_create(bench_case* c, int32_t size, int folded, int on)
{
    drape_world_def wdef = drape_default_world_def();
    wdef.node_capacity = (uint32_t)(size * size);
    wdef.surface_capacity = 1;
    c->size = size;
    c->world = NULL;
    const size_t bytes = drape_world_memory_size(&wdef);
    if (posix_memalign(&c->memory, DRAPE_MEMORY_ALIGNMENT, bytes) != 0) return 0;
    if (drape_world_create(&wdef, c->memory, bytes, &c->world) != DRAPE_OK) return 0;
    drape_surface_def def = drape_default_surface_def();
    const drape_real h = 0.05f;
    def.resolution[0] = def.resolution[1] = size;
    def.size[0] = def.size[1] = h * (drape_real)(size - 1);
    def.material.damping = 0.1f;
    def.material.metric[0] = def.material.metric[1] = def.material.metric[2] = 200;
    def.sleep_speed = 0;
    def.self_collision = on;
    if (folded) {
        def.axis1[0] = 1, def.axis1[1] = 0, def.axis1[2] = 0;
        def.axis2[0] = 0, def.axis2[1] = 0, def.axis2[2] = 1;
        def.effect = floor_effect;
    }
    if (drape_surface_create(c->world, &def, &c->id) != DRAPE_OK) return 0;
    if (!folded) {
        drape_pin_def pin = drape_default_pin_def();
        return drape_surface_add_pin(c->world, c->id, &pin) == DRAPE_OK;
    }
    /* Folded along the middle column: the half k > fold lies back over the half k < fold,
     * 1.2 thickness above it. */
    const int32_t count = size * size, fold = size / 2;
    drape_real* xyz = (drape_real*)malloc(sizeof(drape_real) * 3 * (size_t)count);
    if (!xyz) return 0;
    for (int32_t l = 0; l < size; ++l)
        for (int32_t k = 0; k < size; ++k) {
            drape_real* p = xyz + 3 * (k + size * l);
            const int32_t back = k > fold ? k - fold : 0;
            p[0] = h * (drape_real)(k - 2 * back) + (back ? 0.5f * h : 0);
            p[1] = back ? 0.012f : 0;
            p[2] = h * (drape_real)l;
        }
    const drape_result r = drape_surface_set_positions(c->world, c->id, xyz, 3 * (size_t)count);
    free(xyz);
    return r == DRAPE_OK;
}

static double bench_case_run(bench_case* c)
{
    const long nodes = (long)c->size * c->size;
    int steps = (int)(2000000L / nodes);
    if (steps < 10) steps = 10;
    const double start = drape_bench_cpu_seconds();
    for (int i = 0; i < steps; ++i) drape_world_step(c->world, 0.0002f);
    return (drape_bench_cpu_seconds() - start) * 1e9 / ((double)steps * (double)nodes);
}

static void bench_case_destroy(bench_case* c, const char* name)
{
    if (c->world) {
        drape_surface_info info;
        if (drape_surface_get_info(c->world, c->id, &info) == DRAPE_OK && (info.rejected_steps != 0 || info.failed_steps != 0))
            fprintf(stderr, "bench_self_collision: %s %dx%d needed %d guard retries\n", name, c->size, c->size,
                    info.rejected_steps);
        drape_world_destroy(c->world);
    }
    free(c->memory);
}

int main(void)
{
    const int32_t sizes[] = {64, 100};
    const char* names[2] = {"hanging", "folded"};
    printf("bench_self_collision: CPU ns per node-step, median of 5 alternating runs (drape_real = %u bytes)\n",
           drape_real_size());
    printf("%8s %-8s %8s %8s %8s %10s\n", "grid", "sheet", "off", "on", "ratio", "contacts");
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; ++i)
        for (int folded = 0; folded < 2; ++folded) {
            bench_case c[2];
            int made = 1;
            for (int on = 0; on < 2; ++on) made &= bench_case_create(&c[on], sizes[i], folded, on);
            double samples[2][5], ns[2] = {0, 0};
            for (int run = 0; made && run < 5; ++run)
                for (int on = 0; on < 2; ++on) samples[on][run] = bench_case_run(&c[on]);
            drape_surface_info info;
            info.self_contacts = 0;
            if (made) drape_surface_get_info(c[1].world, c[1].id, &info);
            for (int on = 0; on < 2; ++on) {
                if (made) ns[on] = drape_bench_median(samples[on], 5);
                bench_case_destroy(&c[on], names[folded]);
            }
            printf("%4dx%-4d %-8s %8.1f %8.1f %8.2f %10d\n", sizes[i], sizes[i], names[folded], ns[0], ns[1],
                   ns[0] > 0 ? ns[1] / ns[0] : 0, (int)info.self_contacts);
        }
    return 0;
}
