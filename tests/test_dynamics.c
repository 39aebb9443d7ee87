/* Dynamics: energy conservation of both integrators, pins and point forces over their
 * intervals, bit-identical repeat runs, and bit-identical runs of the two copies of the force
 * kernels (the build's baseline vectors and, where the CPU has them, AVX2). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "flag.h"
#include "support.h"

/* The flag on its mast, no damping, no fluid, pins fixed for the whole run: the paper's scene
 * from rest at dt = 0.001 (it sags in its plane), and released from a gentle out-of-plane wave
 * with the coupling on, so that every term of the energy takes part, at dt = 0.00025. */
static void check_energy_conservation(int32_t integrator, int wave, drape_real dt)
{
    drape_world_def wdef = drape_default_world_def();
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_def def = flag_def(0);
    def.integrator = integrator;
    if (wave) def.material.coupling[0] = def.material.coupling[2] = 0.2f;
    drape_surface_id id;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    assert_int_equal(flag_pin_mast(tw.world, id), DRAPE_OK);
    drape_real r[3 * 400];
    drape_surface_get_positions(tw.world, id, r, 3 * 400);
    for (int i = 0; i < 400; ++i) r[3 * i + 2] = wave ? 0.3f * (drape_real)sin(0.4 * (double)r[3 * i]) * (r[3 * i] / 15) : 0;
    assert_int_equal(drape_surface_set_positions(tw.world, id, r, 3 * 400), DRAPE_OK);
    drape_energy e0, e;
    drape_surface_get_energy(tw.world, id, &e0);
    const double total0 = e0.kinetic + e0.internal + e0.gravity;
    double worst_drift = 0, gravity_change = 0;
    for (int it = 1; it <= 20000; ++it) {
        assert_int_equal(drape_world_step(tw.world, dt), DRAPE_OK);
        if (it % 50) continue;
        drape_surface_get_energy(tw.world, id, &e);
        worst_drift = fmax(worst_drift, fabs(e.kinetic + e.internal + e.gravity - total0));
        gravity_change = fmax(gravity_change, fabs(e.gravity - e0.gravity));
    }
    printf("  %s, %s, dt %g: largest drift of the total energy %.4g = %.3f%% of the largest gravity change %.4g\n",
           integrator == DRAPE_INTEGRATOR_EULER ? "euler" : "verlet", wave ? "from a wave" : "from rest", (double)dt, worst_drift, 100 * worst_drift / gravity_change,
           gravity_change);
    assert_true(gravity_change > (wave ? 500 : 20));
    assert_true(worst_drift <= 0.005 * gravity_change);
    test_world_free(&tw);
}

static void euler_conserves_energy(void** state)
{
    (void)state;
    check_energy_conservation(DRAPE_INTEGRATOR_EULER, 0, 0.001f);
    check_energy_conservation(DRAPE_INTEGRATOR_EULER, 1, 0.00025f);
}

static void verlet_conserves_energy(void** state)
{
    (void)state;
    check_energy_conservation(DRAPE_INTEGRATOR_VERLET, 0, 0.001f);
    check_energy_conservation(DRAPE_INTEGRATOR_VERLET, 1, 0.00025f);
}

static void pins_hold_during_their_interval(void** state)
{
    (void)state;
    drape_world_def wdef = drape_default_world_def();
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_def def = flag_def(0.1f);
    drape_surface_id id;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    drape_pin_def pin = drape_default_pin_def();
    pin.until = 300; /* C1 held at rest for iterations [0, 300) */
    assert_int_equal(drape_surface_add_pin(tw.world, id, &pin), DRAPE_OK);
    pin.node[0] = 19;
    pin.until = DRAPE_FOREVER;
    pin.has_target = 1;
    pin.target[0] = 0.0f;
    pin.target[1] = 10.0f;
    pin.target[2] = -0.25f; /* C2 held at a target */
    assert_int_equal(drape_surface_add_pin(tw.world, id, &pin), DRAPE_OK);
    pin.node[0] = 10;
    pin.node[1] = 10;
    pin.from = 100;
    pin.until = 200;
    pin.has_target = 0; /* the middle node held at rest during [100, 200) */
    assert_int_equal(drape_surface_add_pin(tw.world, id, &pin), DRAPE_OK);
    drape_real rest[1200], r[1200];
    drape_surface_get_rest_positions(tw.world, id, rest, 1200);
    const int c1 = 0, c2 = 19, middle = 10 + 20 * 10;
    for (int it = 0; it < 400; ++it) {
        assert_int_equal(drape_world_step(tw.world, 0.001f), DRAPE_OK);
        drape_surface_get_positions(tw.world, id, r, 1200);
        /* After step it, the pins active during step it hold. */
        if (it < 300) assert_memory_equal(&r[3 * c1], &rest[3 * c1], 3 * sizeof(drape_real));
        assert_true(r[3 * c2] == 0.0f && r[3 * c2 + 1] == 10.0f && r[3 * c2 + 2] == -0.25f);
        if (it >= 100 && it < 200) assert_memory_equal(&r[3 * middle], &rest[3 * middle], 3 * sizeof(drape_real));
        if (it == 150) assert_true(r[3 * (middle + 1) + 1] != rest[3 * (middle + 1) + 1]);
    }
    /* Released: both have fallen away from rest. */
    assert_true(r[3 * c1 + 1] < rest[3 * c1 + 1] - 1e-3f);
    assert_true(r[3 * middle + 1] < rest[3 * middle + 1] - 1e-3f);
    test_world_free(&tw);
}

/* Runs the flag for 300 steps with an optional point force acting on [100, 200). */
static void run_with_force(int with_force, drape_real* trace)
{
    drape_world_def wdef = drape_default_world_def();
    wdef.gravity[1] = 0;
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_def def = flag_def(0.1f);
    drape_surface_id id;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    assert_int_equal(flag_pin_mast(tw.world, id), DRAPE_OK);
    if (with_force) {
        drape_force_def force = drape_default_force_def();
        force.node[0] = 10;
        force.node[1] = 19;
        force.from = 100;
        force.until = 200;
        force.force[2] = 5;
        assert_int_equal(drape_surface_add_force(tw.world, id, &force), DRAPE_OK);
    }
    drape_real r[1200];
    for (int it = 0; it < 300; ++it) {
        assert_int_equal(drape_world_step(tw.world, 0.001f), DRAPE_OK);
        drape_surface_get_positions(tw.world, id, r, 1200);
        trace[it] = r[3 * (10 + 20 * 19) + 2];
    }
    test_world_free(&tw);
}

static void point_forces_act_only_in_their_interval(void** state)
{
    (void)state;
    drape_real without[300], with[300];
    run_with_force(0, without);
    run_with_force(1, with);
    for (int it = 0; it < 100; ++it) assert_true(with[it] == without[it]);
    assert_true(without[299] == 0.0f); /* no gravity, no force: the flag stays in its plane */
    assert_true(with[100] > 0);
    assert_true(with[199] > with[150]);
    /* After the interval the node coasts and then falls back: the velocity is no longer pushed. */
    double rise_during = (double)(with[199] - with[189]), rise_after = (double)(with[299] - with[289]);
    assert_true(rise_after < rise_during);
}

static uint64_t run_digest(int32_t integrator, int32_t vectors)
{
    drape_world_def wdef = drape_default_world_def();
    wdef.vector_instructions = vectors;
    wdef.fluid_viscosity = 0.5f;
    wdef.fluid_velocity[2] = 3;
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_def def = flag_def(0.05f);
    def.integrator = integrator;
    def.substeps = 2;
    def.material.coupling[0] = 0.05f; /* every term of the kernel */
    drape_surface_id id;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    assert_int_equal(flag_pin_mast(tw.world, id), DRAPE_OK);
    for (int it = 0; it < 1000; ++it) assert_int_equal(drape_world_step(tw.world, 0.001f), DRAPE_OK);
    drape_real r[1200];
    drape_surface_get_positions(tw.world, id, r, 1200);
    uint64_t hash = 1469598103934665603ull;
    const unsigned char* bytes = (const unsigned char*)r;
    for (size_t i = 0; i < sizeof r; ++i) hash = (hash ^ bytes[i]) * 1099511628211ull;
    test_world_free(&tw);
    return hash;
}

static void repeat_runs_are_bit_identical(void** state)
{
    (void)state;
    const int32_t v = DRAPE_VECTORS_AUTO;
    assert_true(run_digest(DRAPE_INTEGRATOR_EULER, v) == run_digest(DRAPE_INTEGRATOR_EULER, v));
    assert_true(run_digest(DRAPE_INTEGRATOR_VERLET, v) == run_digest(DRAPE_INTEGRATOR_VERLET, v));
    assert_true(run_digest(DRAPE_INTEGRATOR_VERLET, v) != run_digest(DRAPE_INTEGRATOR_EULER, v));
}

static void remember_message(int32_t severity, int32_t message, const char* text, void* user)
{
    (void)severity;
    (void)text;
    *(int32_t*)user = message;
}

static void vector_copies_give_bit_identical_results(void** state)
{
    (void)state;
    drape_world_def wdef = drape_default_world_def();
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_world_counters counters;
    assert_int_equal(drape_world_get_counters(tw.world, &counters), DRAPE_OK);
    test_world_free(&tw);
    for (int32_t integrator = DRAPE_INTEGRATOR_EULER; integrator <= DRAPE_INTEGRATOR_SEMI_IMPLICIT; ++integrator) {
        const uint64_t automatic = run_digest(integrator, DRAPE_VECTORS_AUTO);
        const uint64_t baseline = run_digest(integrator, DRAPE_VECTORS_BASELINE);
        printf("  integrator %d: digest %016llx with %s kernels, %016llx with the baseline ones\n", (int)integrator,
               (unsigned long long)automatic, counters.avx2_kernels ? "AVX2" : "baseline (no AVX2 here)",
               (unsigned long long)baseline);
        assert_true(automatic == baseline);
    }
    wdef.vector_instructions = 2;
    assert_int_equal(drape_world_memory_size(&wdef), 0);
    int32_t logged = DRAPE_MESSAGE_NONE;
    wdef.log = remember_message;
    wdef.log_user = &logged;
    static union { long double align; unsigned char bytes[64]; } block; /* the def is refused before the size matters */
    drape_world* world = NULL;
    assert_int_equal(drape_world_create(&wdef, block.bytes, sizeof block.bytes, &world), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_null(world);
    assert_int_equal(logged, DRAPE_MESSAGE_WORLD_VECTOR_INSTRUCTIONS);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(euler_conserves_energy),
        cmocka_unit_test(verlet_conserves_energy),
        cmocka_unit_test(pins_hold_during_their_interval),
        cmocka_unit_test(point_forces_act_only_in_their_interval),
        cmocka_unit_test(repeat_runs_are_bit_identical),
        cmocka_unit_test(vector_copies_give_bit_identical_results),
    };
    return cmocka_run_group_tests_name("dynamics", tests, NULL, NULL);
}
