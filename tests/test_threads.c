/* Threads through the task callbacks: a world of one large surface (shared out by row bands)
 * and several small ones (shared out whole) gives bit-identical results with 0, 1 and 3 extra
 * threads; and the sample pool runs every item of a job exactly once, whatever the job's size,
 * the number of threads and the stealing between them. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "support.h"
#include "task_pool.h"

static uint64_t digest_run(int32_t threads, int32_t integrator)
{
    drape_task_pool* pool = NULL;
    drape_world_def wdef = drape_default_world_def();
    wdef.node_capacity = 20000;
    wdef.fluid_viscosity = 0.3f;
    wdef.fluid_velocity[0] = 2;
    wdef.fluid_velocity[2] = 1;
    if (threads >= 0) {
        pool = drape_task_pool_create(threads);
        assert_non_null(pool);
        drape_task_pool_attach(pool, &wdef);
    }
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_id ids[4];
    for (int s = 0; s < 4; ++s) {
        drape_surface_def def = drape_default_surface_def();
        def.resolution[0] = s == 0 ? 90 : 12 + s;
        def.resolution[1] = s == 0 ? 100 : 10;
        def.size[0] = 0.05f * (drape_real)(def.resolution[0] - 1);
        def.size[1] = 0.05f * (drape_real)(def.resolution[1] - 1);
        def.integrator = integrator;
        def.substeps = s == 1 ? DRAPE_SUBSTEPS_AUTO : 2;
        def.material.damping = 0.05f;
        def.material.coupling[0] = 0.02f;
        for (int a = 0; a < 3; ++a) def.material.metric[a] = 200;
        assert_int_equal(drape_surface_create(tw.world, &def, &ids[s]), DRAPE_OK);
        drape_pin_def pin = drape_default_pin_def();
        assert_int_equal(drape_surface_add_pin(tw.world, ids[s], &pin), DRAPE_OK);
        pin.node[0] = def.resolution[0] - 1;
        assert_int_equal(drape_surface_add_pin(tw.world, ids[s], &pin), DRAPE_OK);
        drape_force_def force = drape_default_force_def();
        force.node[0] = def.resolution[0] / 2;
        force.node[1] = def.resolution[1] - 1;
        force.force[2] = 0.05f;
        assert_int_equal(drape_surface_add_force(tw.world, ids[s], &force), DRAPE_OK);
    }
    for (int it = 0; it < 150; ++it) assert_int_equal(drape_world_step(tw.world, 0.0005f), DRAPE_OK);
    uint64_t hash = 1469598103934665603ull;
    for (int s = 0; s < 4; ++s) {
        drape_surface_info info;
        drape_surface_get_info(tw.world, ids[s], &info);
        const size_t count = 3 * (size_t)info.node_count;
        drape_real* r = malloc(sizeof(drape_real) * count);
        drape_surface_get_positions(tw.world, ids[s], r, count);
        const unsigned char* bytes = (const unsigned char*)r;
        for (size_t i = 0; i < sizeof(drape_real) * count; ++i) hash = (hash ^ bytes[i]) * 1099511628211ull;
        free(r);
        drape_surface_get_velocities(tw.world, ids[s], NULL, 0); /* refused, not a crash */
    }
    test_world_free(&tw);
    drape_task_pool_destroy(pool);
    return hash;
}

static void threads_give_bit_identical_results(void** state)
{
    (void)state;
    for (int32_t integrator = DRAPE_INTEGRATOR_EULER; integrator <= DRAPE_INTEGRATOR_VERLET; ++integrator) {
        const uint64_t serial = digest_run(-1, integrator);
        assert_true(digest_run(0, integrator) == serial);
        assert_true(digest_run(1, integrator) == serial);
        assert_true(digest_run(3, integrator) == serial);
        printf("  %s: digest %016llx with no callbacks and with 0, 1, 3 extra threads\n",
               integrator == DRAPE_INTEGRATOR_EULER ? "euler" : "verlet", (unsigned long long)serial);
    }
}

typedef struct item_tally {
    int32_t runs[200];
    int32_t workers_seen;
} item_tally;

static void tally_items(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    item_tally* tally = (item_tally*)context;
    for (int32_t i = begin; i < end; ++i) __atomic_fetch_add(&tally->runs[i], 1, __ATOMIC_RELAXED);
    __atomic_fetch_or(&tally->workers_seen, 1 << worker, __ATOMIC_RELAXED);
}

static void pool_runs_every_item_once(void** state)
{
    (void)state;
    const int32_t threads[] = {0, 1, 3, 7};
    for (size_t t = 0; t < sizeof threads / sizeof threads[0]; ++t) {
        drape_task_pool* pool = drape_task_pool_create(threads[t]);
        assert_non_null(pool);
        drape_world_def def = drape_default_world_def();
        drape_task_pool_attach(pool, &def);
        assert_int_equal(def.worker_count, threads[t] + 1);
        for (int32_t count = 1; count <= 200; count += count < 20 ? 1 : 37) {
            for (int32_t min_range = 1; min_range <= 8; min_range *= 8) {
                item_tally tally;
                memset(&tally, 0, sizeof tally);
                void* token = def.enqueue_task(tally_items, count, min_range, &tally, def.task_user);
                assert_non_null(token);
                def.finish_task(token, def.task_user);
                for (int32_t i = 0; i < 200; ++i) assert_int_equal(tally.runs[i], i < count ? 1 : 0);
                assert_true(tally.workers_seen != 0 && tally.workers_seen < (1 << (threads[t] + 1)));
            }
        }
        drape_task_pool_destroy(pool);
    }
    assert_null(drape_task_pool_create(-1));
    assert_null(drape_task_pool_create(64));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(threads_give_bit_identical_results),
        cmocka_unit_test(pool_runs_every_item_once),
    };
    return cmocka_run_group_tests_name("threads", tests, NULL, NULL);
}
