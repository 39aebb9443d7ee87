/* Golden digests, the body shared by tests/test_golden.c (float) and tests/test_golden_f64.c
 * (double): each of the seven sample scenes, and the fixture rows of every other integrator
 * (tests/fixtures/scenes/golden: Verlet, semi-implicit, implicit at its default and with the game
 * preset, and Euler, each with a moving pin, tethers, a moving fluid, a moving sphere
 * and a custom effect, one also with self-collision), is loaded through the public scene loader,
 * stepped a fixed number of iterations and the bytes of its final positions and velocities (the drape_real
 * arrays of drape_surface_get_positions and _get_velocities, x, y, z per node in node order) are
 * hashed with 64-bit FNV-1a. The digests must equal the ones recorded in the suite's table, and
 * every way of running the same build must give them: without task callbacks and with the sample
 * pool at 2 and 4 threads, each with the AVX2 (DRAPE_VECTORS_AUTO) and the baseline kernels.
 *
 * The recorded digests are of exact bytes, so they are compared only where floating-point
 * expressions are evaluated in their own type (FLT_EVAL_METHOD == 0: x86-64, i386 with SSE2,
 * aarch64); on x87 the comparison is skipped with a message, the run-against-run checks stay.
 * DRAPE_GOLDEN_PRINT=1 prints the actual digests as the C table to paste into the suite.
 * DRAPE_TEST_THREADS=0 leaves out the runs with the pool (test_threads_wanted in tests/support.h);
 * the recorded digests and the two kernel copies are still checked there. */
#ifndef DRAPE_TEST_GOLDEN_H
#define DRAPE_TEST_GOLDEN_H

#include <float.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include <drape/drape_scene.h>

#include "support.h"
#include "task_pool.h"

#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
#define GOLDEN_EXACT 1
#else
#define GOLDEN_EXACT 0
#endif

/// One row of a recorded table: a scene, its iterations and the digests after them.
typedef struct golden_digest {
    const char* scene;   ///< samples/scenes/<scene>.json; a name with a slash, tests/fixtures/scenes/<scene>.json
    int32_t iterations;  ///< drape_world_step calls with the scene's time step
    uint64_t positions;  ///< FNV-1a of the final positions' bytes
    uint64_t velocities; ///< FNV-1a of the final velocities' bytes
} golden_digest;

#define GOLDEN_SCENE_COUNT 13

/// The scenes and their iterations (the first seven are those of tests/dist/check_targets.sh);
/// the recorded tables must list them in this order.
static const golden_digest golden_scenes[GOLDEN_SCENE_COUNT] = {
    {"flag8", 2000, 0, 0},     {"flag", 500, 0, 0},     {"flag_wind", 300, 0, 0}, {"photo40", 200, 0, 0},
    {"armchair", 100, 0, 0}, {"crumpled", 40, 0, 0}, {"curtain", 10, 0, 0},
    {"golden/euler_effects", 150, 0, 0}, {"golden/verlet", 150, 0, 0}, {"golden/semi_implicit", 72, 0, 0},
    {"golden/implicit", 36, 0, 0}, {"golden/implicit_game", 36, 0, 0}, {"golden/implicit_self", 36, 0, 0},
};

/// The custom effect of the fixture rows: a swirl of 0.02 N per kg about the vertical in the
/// forces phase, and a floor at y = -0.2 m in the constrain phase (no libm: the same bytes on every
/// target).
static void golden_custom_effect(drape_effect_state* state, void* user)
{
    (void)user;
    for (int32_t i = 0; i < state->node_count; ++i) {
        if (state->phase == DRAPE_EFFECT_PHASE_FORCES) {
            if (!(state->inverse_mass[i] > 0)) continue;
            const drape_real weight = (drape_real)0.02 / state->inverse_mass[i];
            state->fx[i] -= weight * (state->z[i] + (drape_real)state->origin[2]);
            state->fz[i] += weight * (state->x[i] + (drape_real)state->origin[0]);
        } else if (state->y[i] + (drape_real)state->origin[1] < (drape_real)-0.2) {
            state->y[i] = (drape_real)-0.2 - (drape_real)state->origin[1];
            if (state->vy[i] < 0) state->vy[i] = 0;
        }
    }
}

/// What a suite hands to golden_run_suite: its recorded table and its name for messages.
typedef struct golden_suite {
    const golden_digest* recorded; ///< GOLDEN_SCENE_COUNT rows
    const char* build;             ///< "float" or "double"
    golden_digest actual[GOLDEN_SCENE_COUNT]; ///< filled by the tests, printed on request
} golden_suite;

static uint64_t golden_fnv1a(uint64_t hash, const void* data, size_t count)
{
    const unsigned char* bytes = (const unsigned char*)data;
    for (size_t i = 0; i < count; ++i) hash = (hash ^ bytes[i]) * UINT64_C(0x100000001b3);
    return hash;
}

/// The pool's callbacks behind a tally, so that a threaded run shows it used them.
typedef struct golden_tasks {
    drape_world_def pool;  ///< the pool's fields, as drape_task_pool_attach set them
    int64_t enqueued;      ///< enqueue_task calls
    int32_t most_items;    ///< the largest count passed
} golden_tasks;

static void* golden_enqueue(drape_task_fn* task, int32_t count, int32_t min_range, void* task_context, void* user)
{
    golden_tasks* tasks = (golden_tasks*)user;
    tasks->enqueued += 1;
    if (count > tasks->most_items) tasks->most_items = count;
    return tasks->pool.enqueue_task(task, count, min_range, task_context, tasks->pool.task_user);
}

static void golden_finish(void* token, void* user)
{
    golden_tasks* tasks = (golden_tasks*)user;
    tasks->pool.finish_task(token, tasks->pool.task_user);
}

/// Runs a scene: threads < 0 without task callbacks, else with a pool of that many extra
/// threads; vectors is the world def's vector_instructions. Returns the two digests in out.
static void golden_run(const golden_digest* entry, int32_t threads, int32_t vectors, golden_digest* out,
                       golden_tasks* tasks, uint32_t* avx2_kernels)
{
    char path[256];
    const int fixture = strchr(entry->scene, '/') != NULL;
    snprintf(path, sizeof path, "%s/%s.json", fixture ? "tests/fixtures/scenes" : "samples/scenes", entry->scene);
    size_t length = 0;
    char* text = test_read_file(path, &length, 0);
    if (text == NULL) fail_msg("%s: cannot read (run the suite from the repository's root)", path);
    drape_scene_error error;
    size_t workspace_bytes = 0;
    assert_int_equal(drape_scene_workspace_size(text, length, &workspace_bytes, &error), DRAPE_SCENE_OK);
    void* workspace = malloc(workspace_bytes > 0 ? workspace_bytes : 1);
    assert_non_null(workspace);
    drape_scene scene;
    if (drape_scene_parse(text, length, workspace, workspace_bytes, &scene, &error) != DRAPE_SCENE_OK) {
        fail_msg("%s:%d:%d: %s: %s", path, (int)error.line, (int)error.column, error.path, error.message);
    }
    free(text);
    if (fixture) scene.surface_def.effect = golden_custom_effect;

    drape_task_pool* pool = NULL;
    scene.world_def.vector_instructions = vectors;
    if (threads >= 0) {
        pool = drape_task_pool_create(threads);
        assert_non_null(pool);
        memset(tasks, 0, sizeof *tasks);
        tasks->pool = scene.world_def;
        drape_task_pool_attach(pool, &tasks->pool);
        scene.world_def.enqueue_task = golden_enqueue;
        scene.world_def.finish_task = golden_finish;
        scene.world_def.task_user = tasks;
        scene.world_def.worker_count = tasks->pool.worker_count;
    }
    const size_t bytes = drape_world_memory_size(&scene.world_def);
    assert_true(bytes > 0);
    void* memory = NULL;
    assert_int_equal(posix_memalign(&memory, DRAPE_MEMORY_ALIGNMENT, bytes), 0);
    drape_world* world = NULL;
    drape_surface_id surface;
    assert_int_equal(drape_scene_build(&scene, memory, bytes, &world, &surface, &error), DRAPE_SCENE_OK);
    drape_world_counters counters;
    assert_int_equal(drape_world_get_counters(world, &counters), DRAPE_OK);
    *avx2_kernels = counters.avx2_kernels;
    for (int32_t i = 0; i < entry->iterations; ++i) {
        const drape_result result = drape_world_step(world, scene.time_step);
        if (result != DRAPE_OK) {
            fail_msg("%s: iteration %d of %d failed: %s", entry->scene, (int)i + 1, (int)entry->iterations,
                     drape_result_string(result));
        }
    }
    drape_surface_info info;
    assert_int_equal(drape_surface_get_info(world, surface, &info), DRAPE_OK);
    const size_t count = 3u * (size_t)info.node_count;
    drape_real* values = (drape_real*)malloc(count * sizeof(drape_real));
    assert_non_null(values);
    *out = *entry;
    assert_int_equal(drape_surface_get_positions(world, surface, values, count), DRAPE_OK);
    out->positions = golden_fnv1a(UINT64_C(0xcbf29ce484222325), values, count * sizeof(drape_real));
    assert_int_equal(drape_surface_get_velocities(world, surface, values, count), DRAPE_OK);
    out->velocities = golden_fnv1a(UINT64_C(0xcbf29ce484222325), values, count * sizeof(drape_real));
    free(values);
    drape_world_destroy(world);
    free(memory);
    drape_task_pool_destroy(pool);
    free(workspace);
}

static const char* golden_vectors_name(int32_t vectors)
{
    return vectors == DRAPE_VECTORS_AUTO ? "AUTO" : "BASELINE";
}

/// The test of the scene golden_scenes[index] against the suite's recorded row.
static void golden_scene_test(golden_suite* suite, int index)
{
    const golden_digest* entry = &golden_scenes[index];
    const golden_digest* recorded = &suite->recorded[index];
    assert_string_equal(recorded->scene, entry->scene);
    assert_int_equal(recorded->iterations, entry->iterations);

    golden_digest reference;
    golden_tasks tasks;
    uint32_t avx2_auto = 0, avx2 = 0;
    int64_t enqueued[2] = {0, 0};
    int32_t most_items = 0;
    golden_run(entry, -1, DRAPE_VECTORS_AUTO, &reference, NULL, &avx2_auto);
    suite->actual[index] = reference;
    /* The same build, every way of running it: 1 (no callbacks), 2 and 4 threads, both kernel copies. */
    const int32_t threads[] = {-1, 1, 3};
    const int32_t vectors[] = {DRAPE_VECTORS_AUTO, DRAPE_VECTORS_BASELINE};
    /* The sanitizer build checks the recorded digests only: the other ways of running run the same
     * code over the same bands (test_threads and make tsan check the pool), and at ten to thirty
     * times the cost they made this suite most of CI's time. */
    const int sanitized = test_sanitized();
    const size_t thread_cases = test_threads_wanted() && !sanitized ? 3 : 1;
    for (size_t t = 0; t < thread_cases; ++t) {
        for (size_t v = 0; v < (sanitized ? 1 : sizeof vectors / sizeof vectors[0]); ++v) {
            if (t == 0 && v == 0) continue;
            if (v > 0 && !avx2_auto) continue; /* AUTO ran the baseline kernels already: nothing else to compare */
            golden_digest run;
            golden_run(entry, threads[t], vectors[v], &run, &tasks, &avx2);
            if (vectors[v] == DRAPE_VECTORS_BASELINE) assert_int_equal(avx2, 0);
            if (t > 0) {
                /* Every step hands its passes to the callbacks, whatever it then splits. */
                assert_true(tasks.enqueued >= entry->iterations);
                enqueued[t - 1] = tasks.enqueued;
                if (tasks.most_items > most_items) most_items = tasks.most_items;
            }
            if (run.positions != reference.positions || run.velocities != reference.velocities) {
                fail_msg("%s (%s): %d thread(s), %s kernels give positions %016llx velocities %016llx, "
                         "without callbacks and AUTO %016llx %016llx",
                         entry->scene, suite->build, (int)threads[t] + 1, golden_vectors_name(vectors[v]),
                         (unsigned long long)run.positions, (unsigned long long)run.velocities,
                         (unsigned long long)reference.positions, (unsigned long long)reference.velocities);
            }
        }
    }
    if (thread_cases > 1) {
        printf("  %s (%s): no callbacks, 2 and 4 threads (%lld and %lld tasks, up to %d items), %s and baseline "
               "kernels agree\n",
               entry->scene, suite->build, (long long)enqueued[0], (long long)enqueued[1], (int)most_items,
               avx2_auto ? "AVX2" : "AUTO (the baseline: no AVX2 here)");
    } else if (sanitized) {
        printf("  %s (%s): sanitizer build: the recorded digests only\n", entry->scene, suite->build);
    } else {
        printf("  %s (%s): %s; DRAPE_TEST_THREADS=0: the runs with threads left out\n", entry->scene,
               suite->build, avx2_auto ? "AVX2 and baseline kernels agree" : "no AVX2 here: one kernel copy");
    }
#if GOLDEN_EXACT
    printf("  %s (%s), %d iterations: positions %016llx, velocities %016llx\n", entry->scene, suite->build,
           (int)entry->iterations, (unsigned long long)reference.positions, (unsigned long long)reference.velocities);
    fflush(stdout); /* before cmocka's message on stderr */
    if (reference.positions != recorded->positions || reference.velocities != recorded->velocities) {
        fail_msg("%s (%s), %d iterations: positions %016llx, velocities %016llx; recorded %016llx, %016llx. "
                 "The arithmetic changed: if on purpose, record the new digests (DRAPE_GOLDEN_PRINT=1) in a "
                 "commit of their own that says why",
                 entry->scene, suite->build, (int)entry->iterations, (unsigned long long)reference.positions,
                 (unsigned long long)reference.velocities, (unsigned long long)recorded->positions,
                 (unsigned long long)recorded->velocities);
    }
#else
    printf("  %s (%s): the recorded digests are not compared: FLT_EVAL_METHOD is %d, not 0 (x87 excess "
           "precision gives other bytes)\n",
           entry->scene, suite->build, (int)FLT_EVAL_METHOD);
#endif
}

#define GOLDEN_TEST(i, name)                                                                                         \
    static void name(void** state) { golden_scene_test((golden_suite*)*state, i); }
GOLDEN_TEST(0, golden_flag8)
GOLDEN_TEST(1, golden_flag)
GOLDEN_TEST(2, golden_flag_wind)
GOLDEN_TEST(3, golden_photo40)
GOLDEN_TEST(4, golden_armchair)
GOLDEN_TEST(5, golden_crumpled)
GOLDEN_TEST(6, golden_curtain)
GOLDEN_TEST(7, golden_euler_effects)
GOLDEN_TEST(8, golden_verlet)
GOLDEN_TEST(9, golden_semi_implicit)
GOLDEN_TEST(10, golden_implicit)
GOLDEN_TEST(11, golden_implicit_game)
GOLDEN_TEST(12, golden_implicit_self)
#undef GOLDEN_TEST

/// With DRAPE_GOLDEN_PRINT=1, prints the digests the tests found as the suite's recorded table.
static const golden_suite* golden_printed_suite;
static int golden_print_table(void** state)
{
    (void)state; /* the group's state, not a test's */
    const golden_suite* suite = golden_printed_suite;
    const char* print = getenv("DRAPE_GOLDEN_PRINT");
    if (print == NULL || strcmp(print, "1") != 0) return 0;
    printf("/* %s build: the digests found (a scene whose test failed before its first run prints zeros) */\n",
           suite->build);
    printf("static const golden_digest golden_recorded[GOLDEN_SCENE_COUNT] = {\n");
    for (int i = 0; i < GOLDEN_SCENE_COUNT; ++i) {
        const golden_digest* d = &suite->actual[i];
        printf("    {\"%s\", %d, UINT64_C(0x%016llx), UINT64_C(0x%016llx)},\n", golden_scenes[i].scene,
               (int)golden_scenes[i].iterations, (unsigned long long)d->positions, (unsigned long long)d->velocities);
    }
    printf("};\n");
    return 0;
}

/// Runs the rows' tests against the suite's recorded table.
static int golden_run_suite(const char* group, golden_suite* suite)
{
    memset(suite->actual, 0, sizeof suite->actual);
    struct CMUnitTest tests[] = {
        cmocka_unit_test(golden_flag8),    cmocka_unit_test(golden_flag),     cmocka_unit_test(golden_flag_wind),
        cmocka_unit_test(golden_photo40),  cmocka_unit_test(golden_armchair), cmocka_unit_test(golden_crumpled),
        cmocka_unit_test(golden_curtain),  cmocka_unit_test(golden_euler_effects), cmocka_unit_test(golden_verlet),
        cmocka_unit_test(golden_semi_implicit), cmocka_unit_test(golden_implicit), cmocka_unit_test(golden_implicit_game),
        cmocka_unit_test(golden_implicit_self),
    };
    for (size_t i = 0; i < sizeof tests / sizeof tests[0]; ++i) tests[i].initial_state = suite;
    golden_printed_suite = suite;
    return cmocka_run_group_tests_name(group, tests, NULL, golden_print_table);
}

#endif
