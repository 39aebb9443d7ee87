/* The implicit integrator at game rates (float build, public API): one step a frame (1/60 s)
 * on stiff material stays finite and stable at 32 x 32 and 100 x 100; the undamped hanging sheet
 * never gains energy, converged or at a game's budget of Newton and CG steps; the budget keeps up
 * with moving pins; an unconverged step is counted and logged; the multigrid levels leave the
 * memory bound honest. (Accuracy against a fine-step Euler run and the Hessian check are in
 * test_implicit_f64.c.) */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "support.h"

#include <drape/drape_scene.h>

#include "cape_walk.h"
#include "task_pool.h"

/* A square of side 1.5 m hung from two corners, starting horizontal (it swings down). */
static drape_surface_def hanging_def(int32_t side, drape_real metric)
{
    drape_surface_def def = drape_default_surface_def();
    def.resolution[0] = def.resolution[1] = side;
    def.size[0] = def.size[1] = (drape_real)1.5;
    def.axis1[0] = 1;
    def.axis1[1] = 0;
    def.axis1[2] = 0;
    def.axis2[0] = 0;
    def.axis2[1] = 0;
    def.axis2[2] = 1;
    def.material.density = (drape_real)0.2;
    for (int a = 0; a < 3; ++a) {
        def.material.metric[a] = metric;
        def.material.curvature[a] = (drape_real)0.001;
    }
    def.integrator = DRAPE_INTEGRATOR_IMPLICIT;
    def.sleep_speed = 0;
    def.solver_tolerance = (drape_real)0.05;
    return def;
}

static void pin_corners(drape_world* world, drape_surface_id id, int32_t side)
{
    drape_pin_def pin = drape_default_pin_def();
    assert_int_equal(drape_surface_add_pin(world, id, &pin), DRAPE_OK);
    pin.node[0] = side - 1;
    assert_int_equal(drape_surface_add_pin(world, id, &pin), DRAPE_OK);
}

static void check_stiff(int32_t side, drape_real metric, int steps)
{
    drape_world_def wdef = drape_default_world_def();
    wdef.node_capacity = (uint32_t)(side * side);
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_def def = hanging_def(side, metric);
    drape_surface_id id;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    pin_corners(tw.world, id, side);
    const size_t count = 3 * (size_t)side * (size_t)side;
    drape_real* r = (drape_real*)malloc(sizeof(drape_real) * count);
    assert_non_null(r);
    for (int step = 0; step < steps; ++step) {
        assert_int_equal(drape_world_step(tw.world, (drape_real)(1.0 / 60)), DRAPE_OK);
        drape_surface_info info;
        assert_int_equal(drape_surface_get_info(tw.world, id, &info), DRAPE_OK);
        assert_int_equal(info.failed_steps, 0);
        assert_int_equal(info.last_substeps, 1);
    }
    assert_int_equal(drape_surface_get_positions(tw.world, id, r, count), DRAPE_OK);
    /* Finite and where a hanging 1.5 m sheet can be: within 3 m of its pins. */
    assert_true(test_max_abs(r, count) < 3.0);
    drape_energy e;
    assert_int_equal(drape_surface_get_energy(tw.world, id, &e), DRAPE_OK);
    /* It fell (gravity energy went down) and is not flying apart (kinetic below the fall's). */
    assert_true(e.gravity < 0);
    assert_true(e.kinetic < -e.gravity + 1e-9);
    free(r);
    test_world_free(&tw);
}

static void stiff_32_is_stable_at_frame_rate(void** state)
{
    (void)state;
    check_stiff(32, 1000, 30);
    check_stiff(32, 10000, 20);
    check_stiff(32, 100000, 20);
}

static void stiff_100_is_stable_at_frame_rate(void** state)
{
    (void)state;
    check_stiff(100, 1000, 4);
    check_stiff(100, 100000, 3);
}

/* Also with tethers, whose one-sided term is part of the potential Newton lowers (a loose Newton
 * tolerance once let a step take nodes past tethers unchecked, and the sheet gained energy). */
static void undamped_sheet_never_gains_energy(void** state)
{
    (void)state;
    static const struct { int tethers; double newton_tolerance; } cases[3] = {{0, 1e-2}, {1, 1e-2}, {1, 0.1}};
    for (int c = 0; c < 3; ++c) {
        drape_world_def wdef = drape_default_world_def();
        test_world tw;
        assert_int_equal(test_world_make(&tw, &wdef), 0);
        drape_surface_def def = hanging_def(24, 1000);
        def.tethers = cases[c].tethers;
        def.newton_tolerance = (drape_real)cases[c].newton_tolerance;
        drape_surface_id id;
        assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
        pin_corners(tw.world, id, 24);
        /* The swing: the drop of the centre of mass of a sheet hung from one edge, M g (side / 2). */
        const double swing = 0.2 * 1.5 * 1.5 * 9.8 * 0.75;
        drape_energy e;
        assert_int_equal(drape_surface_get_energy(tw.world, id, &e), DRAPE_OK);
        double previous = e.kinetic + e.internal + e.gravity;
        for (int step = 0; step < 90; ++step) {
            assert_int_equal(drape_world_step(tw.world, (drape_real)(1.0 / 60)), DRAPE_OK);
            assert_int_equal(drape_surface_get_energy(tw.world, id, &e), DRAPE_OK);
            const double total = e.kinetic + e.internal + e.gravity;
            if (!(total <= previous + 1e-3 * swing)) printf("  case %d step %d: rose %.3g swings\n", c, step, (total - previous) / swing);
            assert_true(total <= previous + 1e-3 * swing);
            previous = total;
        }
        test_world_free(&tw);
    }
}

/* A game's budget, every step unconverged: one to three Newton steps a frame, CG to 5 % or to
 * 50 %, and two with tethers. The undamped sheet's total energy never rises above its start. Each solve once started
 * from the path extrapolated at constant acceleration, which doubled the previous step's error (at
 * one Newton step the 32 x 32 square gained 1e19 J in 2 s, every step inside the guard's bound);
 * and before each unconverged step was held to its start energy, two Newton steps gained 0.88 of
 * the swing in 4 s and one Newton step with CG to 50 % gained 6 swings in 2 s. */
static void few_newton_steps_never_gain_energy(void** state)
{
    (void)state;
    const double swing = 0.2 * 1.5 * 1.5 * 9.8 * 0.75;
    const struct {
        int32_t newton;
        double cg;
        int32_t tethers;
    } budgets[] = {{1, 0.05, 0}, {2, 0.05, 0}, {1, 0.5, 0}, {3, 0.3, 0}, {2, 0.05, 1}, {2, 0.5, 1}};
    int32_t limited = 0;
    for (size_t b = 0; b < sizeof budgets / sizeof budgets[0]; ++b) {
        drape_world_def wdef = drape_default_world_def();
        test_world tw;
        assert_int_equal(test_world_make(&tw, &wdef), 0);
        drape_surface_def def = hanging_def(32, 1000);
        def.newton_iterations = budgets[b].newton;
        def.solver_tolerance = (drape_real)budgets[b].cg;
        def.tethers = budgets[b].tethers;
        def.material.damping = 0;
        for (int a = 0; a < 3; ++a) def.material.coupling[a] = 0;
        drape_surface_id id;
        assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
        pin_corners(tw.world, id, 32);
        drape_energy e;
        assert_int_equal(drape_surface_get_energy(tw.world, id, &e), DRAPE_OK);
        const double start = e.kinetic + e.internal + e.gravity;
        double most = start, least = start;
        for (int step = 0; step < 240; ++step) {
            assert_int_equal(drape_world_step(tw.world, (drape_real)(1.0 / 60)), DRAPE_OK);
            assert_int_equal(drape_surface_get_energy(tw.world, id, &e), DRAPE_OK);
            const double total = e.kinetic + e.internal + e.gravity;
            most = total > most ? total : most;
            least = total < least ? total : least;
        }
        drape_surface_info info;
        assert_int_equal(drape_surface_get_info(tw.world, id, &info), DRAPE_OK);
        printf("  %d Newton step(s), CG to %.2f%s: total energy from %.4g to %.4g J over 4 s (start %.4g, swing %.4g), %d of "
               "%d steps unconverged, %d gave energy back\n",
               budgets[b].newton, budgets[b].cg, budgets[b].tethers ? ", tethers" : "", least, most, start, swing, info.unconverged_steps, 240,
               info.energy_limited_steps);
        assert_true(isfinite(most));
        assert_true(most <= start + 1e-3 * swing);
        /* It swings: the sheet falls through most of its swing rather than being stopped. */
        assert_true(least < start - 0.3 * swing);
        limited += info.energy_limited_steps;
        test_world_free(&tw);
    }
    assert_true(limited > 0); /* the check acted: without it these budgets gain energy */
}

/* The walking cape (samples/scenes/cape_walk.json's shoulder, at 24 x 24) at a game's budget, one
 * Newton step a frame and CG to 50 %, against the converged solve: its hem's middle node keeps to
 * the converged path. When the energy check gave back gains from velocities scaled as one, in the
 * world's frame, it braked the whole cape against its shoulder; it runs in the held nodes' frame. */
static double cape_hem_track(int32_t newton, double cg, double* track, int32_t frames)
{
    const int32_t side = 24;
    drape_world_def wdef = drape_default_world_def();
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_def def = hanging_def(side, 1000);
    def.size[0] = 1;
    def.size[1] = (drape_real)1.2;
    def.origin[0] = (drape_real)-0.5;
    def.origin[1] = (drape_real)1.2;
    def.axis2[1] = -1;
    def.axis2[2] = 0;
    def.material.damping = 0;
    for (int a = 0; a < 3; ++a) def.material.coupling[a] = 0;
    def.newton_iterations = newton;
    def.solver_tolerance = (drape_real)cg;
    drape_surface_id id;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    drape_pin_def pin = drape_default_pin_def();
    for (int32_t k = 0; k < side; ++k) {
        pin.node[0] = k;
        assert_int_equal(drape_surface_add_pin(tw.world, id, &pin), DRAPE_OK);
    }
    drape_real rest[3 * 24 * 24], r[3 * 24 * 24], targets[3 * 24];
    assert_int_equal(drape_surface_get_rest_positions(tw.world, id, rest, 3 * side * side), DRAPE_OK);
    const int32_t hem = side / 2 + side * (side - 1);
    double worst = 0;
    for (int32_t frame = 1; frame <= frames; ++frame) {
        double offset[3];
        cape_walk_offset(frame / 60.0, offset);
        for (int32_t k = 0; k < side; ++k)
            for (int a = 0; a < 3; ++a) targets[3 * k + a] = (drape_real)((double)rest[3 * k + a] + offset[a]);
        assert_int_equal(drape_surface_set_pin_targets(tw.world, id, 0, side, targets), DRAPE_OK);
        assert_int_equal(drape_world_step(tw.world, (drape_real)(1.0 / 60)), DRAPE_OK);
        assert_int_equal(drape_surface_get_positions(tw.world, id, r, 3 * side * side), DRAPE_OK);
        for (int a = 0; a < 3; ++a) track[3 * (frame - 1) + a] = (double)r[3 * hem + a];
        for (int32_t i = 0; i < 3 * side * side; ++i) worst = fabs((double)r[i]) > worst ? fabs((double)r[i]) : worst;
    }
    test_world_free(&tw);
    return worst;
}

static void a_budget_step_keeps_up_with_moving_pins(void** state)
{
    (void)state;
    enum { frames = 120 };
    double converged[3 * frames], budget[3 * frames];
    cape_hem_track(10, 0.05, converged, frames);
    assert_true(isfinite(cape_hem_track(1, 0.5, budget, frames)));
    double sum = 0;
    for (int32_t f = 0; f < frames; ++f) {
        double d2 = 0;
        for (int a = 0; a < 3; ++a) d2 += (budget[3 * f + a] - converged[3 * f + a]) * (budget[3 * f + a] - converged[3 * f + a]);
        sum += d2;
    }
    const double rms = sqrt(sum / frames);
    printf("  hem off the converged path by %.1f mm (rms over 2 s)\n", 1000 * rms);
    assert_true(rms < 0.1);
}


/* [lively] The energy-momentum projection (DRAPE_IMPLICIT_PROJECTED, _BDF2_PROJECTED) never lets
 * the undamped hanging sheet's energy rise above its start (checked every step, 4 s), converged or
 * at one Newton step with CG to 10 %, and keeps what backward Euler loses: after 2 s it is within
 * 0.05 of the gravity swing of its start, where backward Euler alone has lost more than 0.3 (the
 * check fails if the projection only limits). BDF2 alone keeps its energy under the start too. */
static void projection_keeps_the_swing_and_never_raises_it(void** state)
{
    (void)state;
    static const struct { int32_t scheme, newton; double cg, lost_at_most; } cases[] = {
        {DRAPE_IMPLICIT_PROJECTED, 10, 0.05, 0.05}, {DRAPE_IMPLICIT_PROJECTED, 2, 0.1, 0.05},
        {DRAPE_IMPLICIT_BDF2_PROJECTED, 10, 0.05, 0.05}, {DRAPE_IMPLICIT_BDF2, 10, 0.05, 0.45},
        {DRAPE_IMPLICIT_BACKWARD_EULER, 10, 0.05, 1}};
    double lost_euler = 0;
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        drape_world_def wdef = drape_default_world_def();
        test_world tw;
        assert_int_equal(test_world_make(&tw, &wdef), 0);
        drape_surface_def def = hanging_def(24, 1000);
        def.implicit_scheme = cases[c].scheme;
        def.newton_iterations = cases[c].newton;
        def.solver_tolerance = (drape_real)cases[c].cg;
        drape_surface_id id;
        assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
        pin_corners(tw.world, id, 24);
        const double swing = 0.2 * 1.5 * 1.5 * 9.8 * 0.75;
        drape_energy e;
        assert_int_equal(drape_surface_get_energy(tw.world, id, &e), DRAPE_OK);
        const double start = e.kinetic + e.internal + e.gravity;
        double at_2s = 0;
        for (int step = 0; step < 240; ++step) {
            assert_int_equal(drape_world_step(tw.world, (drape_real)(1.0 / 60)), DRAPE_OK);
            assert_int_equal(drape_surface_get_energy(tw.world, id, &e), DRAPE_OK);
            const double total = e.kinetic + e.internal + e.gravity;
            if (!(total <= start + 1e-3 * swing)) printf("  case %d step %d: %.4g swings above the start\n", (int)c, step, (total - start) / swing);
            assert_true(total <= start + 1e-3 * swing);
            if (step == 119) at_2s = total;
        }
        const double lost = (start - at_2s) / swing;
        print_message("scheme %d, %d Newton steps, CG %.2f: lost %.3f of the swing in 2 s\n", cases[c].scheme, cases[c].newton,
                      cases[c].cg, lost);
        assert_true(lost <= cases[c].lost_at_most);
        if (cases[c].scheme == DRAPE_IMPLICIT_BACKWARD_EULER) lost_euler = lost;
        test_world_free(&tw);
    }
    assert_true(lost_euler > 0.3);
}

/* Free nodes' linear and angular momentum and kinetic energy. */
static void momentum_of(drape_world* world, drape_surface_id id, size_t nodes, double p[3], double L[3], double* kinetic)
{
    drape_real* r = (drape_real*)malloc(sizeof(drape_real) * 3 * nodes);
    drape_real* v = (drape_real*)malloc(sizeof(drape_real) * 3 * nodes);
    assert_non_null(r);
    assert_non_null(v);
    assert_int_equal(drape_surface_get_positions(world, id, r, 3 * nodes), DRAPE_OK);
    assert_int_equal(drape_surface_get_velocities(world, id, v, 3 * nodes), DRAPE_OK);
    for (int a = 0; a < 3; ++a) p[a] = L[a] = 0;
    *kinetic = 0;
    /* Uniform masses but for the border's (half and quarter areas): the grid's lumped masses. */
    const int32_t side = (int32_t)(sqrt((double)nodes) + 0.5);
    for (size_t i = 0; i < nodes; ++i) {
        const int32_t k = (int32_t)i % side, l = (int32_t)i / side;
        const double m = (k == 0 || k == side - 1 ? 0.5 : 1) * (l == 0 || l == side - 1 ? 0.5 : 1);
        const double x[3] = {(double)r[3 * i], (double)r[3 * i + 1], (double)r[3 * i + 2]};
        const double u[3] = {(double)v[3 * i], (double)v[3 * i + 1], (double)v[3 * i + 2]};
        for (int a = 0; a < 3; ++a) p[a] += m * u[a];
        L[0] += m * (x[1] * u[2] - x[2] * u[1]);
        L[1] += m * (x[2] * u[0] - x[0] * u[2]);
        L[2] += m * (x[0] * u[1] - x[1] * u[0]);
        *kinetic += 0.5 * m * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    }
    free(r);
    free(v);
}

/* With no pins and no gravity the projection keeps the step's linear and angular momentum: a
 * stretched, spinning, drifting free sheet, one loose Newton step (which loses energy), stepped
 * once without and once with the projection from the same state. The solve is the same, so the
 * two ends differ only by the projection: more kinetic energy with it, the same momenta. */
static void projection_keeps_momentum(void** state)
{
    (void)state;
    const int32_t side = 16;
    const size_t nodes = (size_t)side * (size_t)side;
    double p[2][3], L[2][3], kinetic[2];
    for (int projected = 0; projected < 2; ++projected) {
        drape_world_def wdef = drape_default_world_def();
        test_world tw;
        assert_int_equal(test_world_make(&tw, &wdef), 0);
        const drape_real none[3] = {0, 0, 0};
        assert_int_equal(drape_world_set_gravity(tw.world, none), DRAPE_OK);
        drape_surface_def def = hanging_def(side, 1000);
        def.newton_iterations = 1;
        def.solver_tolerance = (drape_real)0.5;
        def.implicit_scheme = projected ? DRAPE_IMPLICIT_PROJECTED : DRAPE_IMPLICIT_BACKWARD_EULER;
        drape_surface_id id;
        assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
        drape_real* r = (drape_real*)malloc(sizeof(drape_real) * 3 * nodes);
        drape_real* v = (drape_real*)malloc(sizeof(drape_real) * 3 * nodes);
        assert_non_null(r);
        assert_non_null(v);
        assert_int_equal(drape_surface_get_positions(tw.world, id, r, 3 * nodes), DRAPE_OK);
        uint64_t seed = 7;
        for (size_t i = 0; i < nodes; ++i) {
            /* Stretched by 3 %, rumpled, spinning about z at 2 rad/s and drifting at (0.3, 0.1, -0.2) m/s. */
            const double x = 1.03 * (double)r[3 * i], y = 0.01 * (test_random(&seed) - 0.5), z = 1.03 * (double)r[3 * i + 2];
            r[3 * i] = (drape_real)x;
            r[3 * i + 1] = (drape_real)y;
            r[3 * i + 2] = (drape_real)z;
            v[3 * i] = (drape_real)(0.3 - 2 * (z - 0.75));
            v[3 * i + 1] = (drape_real)(0.1 + 0.2 * (test_random(&seed) - 0.5));
            v[3 * i + 2] = (drape_real)(-0.2 + 2 * (x - 0.75));
        }
        assert_int_equal(drape_surface_set_positions(tw.world, id, r, 3 * nodes), DRAPE_OK);
        assert_int_equal(drape_surface_set_velocities(tw.world, id, v, 3 * nodes), DRAPE_OK);
        assert_int_equal(drape_world_step(tw.world, (drape_real)(1.0 / 60)), DRAPE_OK);
        momentum_of(tw.world, id, nodes, p[projected], L[projected], &kinetic[projected]);
        free(r);
        free(v);
        test_world_free(&tw);
    }
    print_message("kinetic %.6g without the projection, %.6g with it\n", kinetic[0], kinetic[1]);
    assert_true(kinetic[1] > kinetic[0] * 1.001);
    for (int a = 0; a < 3; ++a) {
        assert_true(fabs(p[1][a] - p[0][a]) <= 1e-4 * (fabs(p[0][a]) + 1e-3));
        assert_true(fabs(L[1][a] - L[0][a]) <= 1e-4 * (fabs(L[0][a]) + 1e-3));
    }
}

static int32_t last_warning, last_error;
static void remember_warning(int32_t severity, int32_t message, const char* text, void* user)
{
    (void)text;
    (void)user;
    if (severity == DRAPE_LOG_WARNING) last_warning = message;
    if (severity == DRAPE_LOG_ERROR) last_error = message;
}

static void unconverged_steps_are_counted_and_logged(void** state)
{
    (void)state;
    drape_world_def wdef = drape_default_world_def();
    wdef.log = remember_warning;
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_def def = hanging_def(16, 10000);
    def.newton_iterations = 1;
    def.newton_tolerance = (drape_real)1e-6;
    drape_surface_id id;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    pin_corners(tw.world, id, 16);
    last_warning = 0;
    for (int step = 0; step < 3; ++step) assert_int_equal(drape_world_step(tw.world, (drape_real)(1.0 / 60)), DRAPE_OK);
    drape_surface_info info;
    assert_int_equal(drape_surface_get_info(tw.world, id, &info), DRAPE_OK);
    assert_int_equal(info.unconverged_steps, 3);
    assert_int_equal(info.newton_iterations, 1);
    assert_true(info.solver_iterations >= 1);
    assert_int_equal(last_warning, DRAPE_MESSAGE_IMPLICIT_UNCONVERGED);
    test_world_free(&tw);
}

/* "semi-implicit" says when its CG stopped short: counted and logged. */
static void semi_implicit_reports_unconverged_substeps(void** state)
{
    (void)state;
    drape_world_def wdef = drape_default_world_def();
    wdef.log = remember_warning;
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_def def = hanging_def(16, 10000);
    def.integrator = DRAPE_INTEGRATOR_SEMI_IMPLICIT;
    def.solver_iterations = 3;
    def.solver_tolerance = (drape_real)1e-6;
    drape_surface_id id;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    pin_corners(tw.world, id, 16);
    last_warning = 0;
    for (int step = 0; step < 2; ++step) drape_world_step(tw.world, (drape_real)(1.0 / 60));
    drape_surface_info info;
    assert_int_equal(drape_surface_get_info(tw.world, id, &info), DRAPE_OK);
    assert_true(info.unconverged_steps >= 1);
    assert_int_equal(last_warning, DRAPE_MESSAGE_SEMI_IMPLICIT_UNCONVERGED);
    test_world_free(&tw);
}

static void implicit_surfaces_fit_the_memory_bound(void** state)
{
    (void)state;
    /* A world sized for N nodes holds implicit surfaces of every shape that totals N nodes. */
    const int32_t shapes[][2] = {{3, 3}, {5, 5}, {6, 9}, {9, 17}, {33, 3}, {64, 64}, {100, 100}, {3, 300}, {257, 5}};
    for (size_t t = 0; t < sizeof shapes / sizeof shapes[0]; ++t) {
        drape_world_def wdef = drape_default_world_def();
        wdef.surface_capacity = 1;
        wdef.node_capacity = (uint32_t)(shapes[t][0] * shapes[t][1]);
        test_world tw;
        assert_int_equal(test_world_make(&tw, &wdef), 0);
        drape_surface_def def = drape_default_surface_def();
        def.resolution[0] = shapes[t][0];
        def.resolution[1] = shapes[t][1];
        def.integrator = DRAPE_INTEGRATOR_IMPLICIT;
        drape_surface_id id;
        assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
        assert_int_equal(drape_world_step(tw.world, (drape_real)(1.0 / 60)), DRAPE_OK);
        test_world_free(&tw);
    }
}

/* Two substeps of dt / 2 are two steps of dt / 2: each substep starts from its own state. */
static void substeps_are_steps(void** state)
{
    (void)state;
    drape_real a[3 * 144], b[3 * 144];
    for (int variant = 0; variant < 2; ++variant) {
        drape_world_def wdef = drape_default_world_def();
        test_world tw;
        assert_int_equal(test_world_make(&tw, &wdef), 0);
        drape_surface_def def = hanging_def(12, 1000);
        def.substeps = variant == 0 ? 2 : 1;
        drape_surface_id id;
        assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
        pin_corners(tw.world, id, 12);
        const int steps = variant == 0 ? 5 : 10;
        const drape_real dt = variant == 0 ? (drape_real)(1.0 / 60) : (drape_real)(1.0 / 120);
        for (int step = 0; step < steps; ++step) assert_int_equal(drape_world_step(tw.world, dt), DRAPE_OK);
        assert_int_equal(drape_surface_get_positions(tw.world, id, variant == 0 ? a : b, 3 * 144), DRAPE_OK);
        test_world_free(&tw);
    }
    assert_memory_equal(a, b, sizeof a);
}

static void scene_defaults_and_checks(void** state)
{
    (void)state;
    drape_surface_def def = drape_default_surface_def();
    assert_true(def.newton_tolerance > 0 && def.newton_tolerance < 1);
    assert_true(def.newton_iterations >= 1);
    drape_world_def wdef = drape_default_world_def();
    wdef.log = remember_warning;
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_id id;
    def.integrator = DRAPE_INTEGRATOR_IMPLICIT;
    def.newton_tolerance = 0;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_ERROR_INVALID_ARGUMENT);
    def.newton_tolerance = (drape_real)0.01;
    def.newton_iterations = 0;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_ERROR_INVALID_ARGUMENT);
    def.newton_iterations = 5;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    /* Tethers need two Newton steps: one leaves them to the projection, which adds energy. */
    def.tethers = 1;
    def.newton_iterations = 1;
    drape_world_counters before, after;
    drape_world_get_counters(tw.world, &before);
    last_error = 0;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(last_error, DRAPE_MESSAGE_TETHERS_NEWTON);
    drape_world_get_counters(tw.world, &after);
    assert_int_equal(after.surface_count, before.surface_count);
    def.newton_iterations = 2;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    def.integrator = DRAPE_INTEGRATOR_EULER;
    def.newton_iterations = 1; /* only the implicit integrator's Newton steps count */
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    test_world_free(&tw);
}

/* Bit-identical at any thread count: a 40 x 70 sheet (5 row bands, so its force passes go
 * through the task callbacks) and a small one, with damping, fluid and a point force. */
static uint64_t implicit_digest(int32_t threads)
{
    drape_task_pool* pool = NULL;
    drape_world_def wdef = drape_default_world_def();
    wdef.fluid_viscosity = 0.3f;
    wdef.fluid_velocity[0] = 2;
    if (threads >= 0) {
        pool = drape_task_pool_create(threads);
        assert_non_null(pool);
        drape_task_pool_attach(pool, &wdef);
    }
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_id ids[2];
    for (int k = 0; k < 2; ++k) {
        drape_surface_def def = hanging_def(k == 0 ? 40 : 10, 3000);
        def.resolution[1] = k == 0 ? 70 : 12;
        def.material.damping = 0.05f;
        def.material.curvature[0] = def.material.curvature[1] = def.material.curvature[2] = 0.01f;
        assert_int_equal(drape_surface_create(tw.world, &def, &ids[k]), DRAPE_OK);
        pin_corners(tw.world, ids[k], def.resolution[0]);
        drape_force_def force = drape_default_force_def();
        force.node[0] = def.resolution[0] / 2;
        force.node[1] = def.resolution[1] - 1;
        force.force[2] = 0.05f;
        assert_int_equal(drape_surface_add_force(tw.world, ids[k], &force), DRAPE_OK);
    }
    for (int it = 0; it < 6; ++it) assert_int_equal(drape_world_step(tw.world, (drape_real)(1.0 / 60)), DRAPE_OK);
    uint64_t hash = 1469598103934665603ull;
    for (int k = 0; k < 2; ++k) {
        drape_surface_info info;
        drape_surface_get_info(tw.world, ids[k], &info);
        const size_t count = 3 * (size_t)info.node_count;
        drape_real* r = (drape_real*)malloc(sizeof(drape_real) * count);
        assert_non_null(r);
        drape_surface_get_positions(tw.world, ids[k], r, count);
        const unsigned char* bytes = (const unsigned char*)r;
        for (size_t i = 0; i < sizeof(drape_real) * count; ++i) hash = (hash ^ bytes[i]) * 1099511628211ull;
        free(r);
    }
    test_world_free(&tw);
    drape_task_pool_destroy(pool);
    return hash;
}

static void threads_give_bit_identical_results(void** state)
{
    (void)state;
    if (!test_threads_wanted()) {
        printf("  DRAPE_TEST_THREADS=0: the runs with the thread pool left out\n");
        skip();
    }
    const uint64_t serial = implicit_digest(-1);
    assert_true(implicit_digest(0) == serial);
    assert_true(implicit_digest(1) == serial);
    assert_true(implicit_digest(3) == serial);
}

/* The scene file's keys: "implicit" and the Newton settings. */
static void scene_file_selects_implicit(void** state)
{
    (void)state;
    const char* text = "{\"format\": \"drape-scene/1\", \"surface\": {\"shape\": \"rectangle\", \"size\": [1, 1], "
                       "\"resolution\": [8, 8]}, \"simulation\": {\"integrator\": \"implicit\", \"time_step\": 0.0166667, "
                       "\"iterations\": 3, \"newton_tolerance\": 0.02, \"newton_iterations\": 7, \"solver_tolerance\": 0.05}}";
    size_t bytes = 0;
    drape_scene_error error;
    assert_int_equal(drape_scene_workspace_size(text, strlen(text), &bytes, &error), DRAPE_SCENE_OK);
    void* workspace = malloc(bytes);
    assert_non_null(workspace);
    drape_scene scene;
    assert_int_equal(drape_scene_parse(text, strlen(text), workspace, bytes, &scene, &error), DRAPE_SCENE_OK);
    assert_int_equal(scene.surface_def.integrator, DRAPE_INTEGRATOR_IMPLICIT);
    assert_true(fabs((double)scene.surface_def.newton_tolerance - 0.02) < 1e-7);
    assert_int_equal(scene.surface_def.newton_iterations, 7);
    assert_true(fabs((double)scene.surface_def.solver_tolerance - 0.05) < 1e-7);
    free(workspace);
    /* Tethers with one Newton step: refused at the key, with the core's reason. */
    const char* tethered = "{\"format\": \"drape-scene/1\", \"surface\": {\"shape\": \"rectangle\", \"size\": [1, 1], "
                           "\"resolution\": [8, 8]}, \"simulation\": {\"integrator\": \"implicit\", \"time_step\": 0.0166667, "
                           "\"iterations\": 3, \"tethers\": true, \"newton_iterations\": 1, \"pins\": [{\"nodes\": [\"C1\"]}]}}";
    assert_int_equal(drape_scene_workspace_size(tethered, strlen(tethered), &bytes, &error), DRAPE_SCENE_OK);
    workspace = malloc(bytes);
    assert_non_null(workspace);
    assert_int_equal(drape_scene_parse(tethered, strlen(tethered), workspace, bytes, &scene, &error), DRAPE_SCENE_ERROR_SCENE);
    assert_string_equal(error.path, "simulation.newton_iterations");
    assert_non_null(strstr(error.message, "newton_iterations >= 2"));
    free(workspace);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(stiff_32_is_stable_at_frame_rate),
        cmocka_unit_test(stiff_100_is_stable_at_frame_rate),
        cmocka_unit_test(undamped_sheet_never_gains_energy),
        cmocka_unit_test(few_newton_steps_never_gain_energy),
        cmocka_unit_test(a_budget_step_keeps_up_with_moving_pins),
        cmocka_unit_test(projection_keeps_the_swing_and_never_raises_it),
        cmocka_unit_test(projection_keeps_momentum),
        cmocka_unit_test(unconverged_steps_are_counted_and_logged),
        cmocka_unit_test(semi_implicit_reports_unconverged_substeps),
        cmocka_unit_test(implicit_surfaces_fit_the_memory_bound),
        cmocka_unit_test(substeps_are_steps),
        cmocka_unit_test(scene_defaults_and_checks),
        cmocka_unit_test(scene_file_selects_implicit),
        cmocka_unit_test(threads_give_bit_identical_results),
    };
    return cmocka_run_group_tests_name("implicit", tests, NULL, NULL);
}
