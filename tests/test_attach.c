/* Attachments: moving pins (drape_surface_set_pin_targets), materials in physical units
 * (drape_material_set_stiffness and the strip under tension), and tethers. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#include <cmocka.h>

#include "support.h"
#include "task_pool.h"

typedef struct rig {
    test_world tw;
    drape_surface_id id;
    int32_t m, n, count;
} rig;

static void rig_make(rig* r, const drape_world_def* wdef, const drape_surface_def* def)
{
    assert_int_equal(test_world_make(&r->tw, wdef), 0);
    assert_int_equal(drape_surface_create(r->tw.world, def, &r->id), DRAPE_OK);
    r->m = def->resolution[0];
    r->n = def->resolution[1];
    r->count = r->m * r->n;
}

static drape_real* get(rig* r, int which)
{
    const size_t count = 3 * (size_t)r->count;
    drape_real* v = malloc(sizeof(drape_real) * count);
    assert_non_null(v);
    if (which == 0) assert_int_equal(drape_surface_get_positions(r->tw.world, r->id, v, count), DRAPE_OK);
    else if (which == 1) assert_int_equal(drape_surface_get_velocities(r->tw.world, r->id, v, count), DRAPE_OK);
    else assert_int_equal(drape_surface_get_rest_positions(r->tw.world, r->id, v, count), DRAPE_OK);
    return v;
}

static void pin(rig* r, int32_t k, int32_t l, int64_t from, int64_t until)
{
    drape_pin_def p = drape_default_pin_def();
    p.node[0] = k;
    p.node[1] = l;
    p.from = from;
    p.until = until;
    assert_int_equal(drape_surface_add_pin(r->tw.world, r->id, &p), DRAPE_OK);
}

static drape_surface_info info_of(rig* r)
{
    drape_surface_info info;
    assert_int_equal(drape_surface_get_info(r->tw.world, r->id, &info), DRAPE_OK);
    return info;
}

/* A 1.5 m sheet hanging in the x-y plane (k along x, l up), pinned along its top row l = n - 1. */
static drape_surface_def hanging_def(int32_t m, int32_t n, drape_real metric, int32_t integrator)
{
    drape_surface_def def = drape_default_surface_def();
    def.resolution[0] = m;
    def.resolution[1] = n;
    def.size[0] = 1.5f;
    def.size[1] = 1.5f;
    def.integrator = integrator;
    def.substeps = DRAPE_SUBSTEPS_AUTO;
    def.max_substeps = 4096;
    def.sleep_speed = 0;
    def.material.damping = 0.05f;
    for (int a = 0; a < 3; ++a) {
        def.material.metric[a] = metric;
        def.material.curvature[a] = 1e-4f;
    }
    return def;
}

/* The path of the moving pins: offsets in metres at time t. */
static void shoulder(double t, double out[3])
{
    out[0] = 0.2 * sin(3.0 * t);
    out[1] = 0.1 * t;
    out[2] = 0.05 * (1 - cos(2.0 * t));
}

/* ---- moving pins ---- */

/* What the custom effect saw of the first pinned node in each substep's forces phase. */
typedef struct watch {
    int32_t node;
    int32_t calls;
    drape_real seen[1024][6];
} watch;

static void watch_effect(drape_effect_state* state, void* user)
{
    watch* w = (watch*)user;
    if (state->phase != DRAPE_EFFECT_PHASE_FORCES || w->calls >= 1024) return;
    const int32_t i = w->node;
    const drape_real seen[6] = {state->x[i], state->y[i], state->z[i], state->vx[i], state->vy[i], state->vz[i]};
    memcpy(w->seen[w->calls++], seen, sizeof seen);
}

/* The top row follows the targets set each frame: after every step each pinned node sits exactly
 * at its target, with the velocity (target - previous target) / dt as drape_real computes it; within
 * a step (64 fixed substeps, seen by a custom effect) it goes along the straight line with that velocity.
 * Euler and Verlet; "semi-implicit" at its one substep a step too (its own energy gain at 64 fixed
 * substeps with this material is [frame-rate] item 2's, not the pins'). */
static void moving_pins_follow_their_path(void** state)
{
    (void)state;
    for (int integrator = DRAPE_INTEGRATOR_EULER; integrator <= DRAPE_INTEGRATOR_IMPLICIT; ++integrator)
        for (int fixed = 0; fixed <= (integrator == DRAPE_INTEGRATOR_SEMI_IMPLICIT ? 0 : 1); ++fixed) {
            drape_world_def wdef = drape_default_world_def();
            drape_surface_def def = hanging_def(16, 16, 200, integrator);
            watch w;
            memset(&w, 0, sizeof w);
            if (fixed) {
                def.substeps = 64;
                def.effect = watch_effect;
                def.effect_user = &w;
            }
            rig r;
            rig_make(&r, &wdef, &def);
            for (int32_t k = 0; k < r.m; ++k) pin(&r, k, r.n - 1, 0, DRAPE_FOREVER);
            w.node = r.m * (r.n - 1);
            drape_real* rest = get(&r, 2);
            const drape_real dt = 1.0f / 60;
            drape_real* previous = malloc(sizeof(drape_real) * 3 * (size_t)r.m);
            drape_real* targets = malloc(sizeof(drape_real) * 3 * (size_t)r.m);
            for (int32_t k = 0; k < r.m; ++k)
                for (int a = 0; a < 3; ++a) previous[3 * k + a] = rest[3 * (k + r.m * (r.n - 1)) + a];
            for (int step = 1; step <= 60; ++step) {
                double offset[3];
                shoulder(step * (double)dt, offset);
                for (int32_t k = 0; k < r.m; ++k)
                    for (int a = 0; a < 3; ++a)
                        targets[3 * k + a] = (drape_real)((double)rest[3 * (k + r.m * (r.n - 1)) + a] + offset[a]);
                assert_int_equal(drape_surface_set_pin_targets(r.tw.world, r.id, 0, r.m, targets), DRAPE_OK);
                w.calls = 0;
                assert_int_equal(drape_world_step(r.tw.world, dt), DRAPE_OK);
                drape_real* x = get(&r, 0);
                drape_real* v = get(&r, 1);
                const drape_real inv_dt = 1 / dt;
                for (int32_t k = 0; k < r.m; ++k) {
                    const int32_t i = k + r.m * (r.n - 1);
                    for (int a = 0; a < 3; ++a) {
                        assert_true(x[3 * i + a] == targets[3 * k + a]);
                        const drape_real velocity = (targets[3 * k + a] - previous[3 * k + a]) * inv_dt;
                        assert_true(v[3 * i + a] == velocity);
                    }
                }
                if (fixed) {
                    /* Substep j's forces see the node at start + (j / S) (target - start), moving with the
                     * path (the guard may have retried with S = 256: the last attempt is the one kept). */
                    const int substeps = info_of(&r).last_substeps;
                    assert_true(w.calls >= substeps && (substeps == 64 || substeps == 256));
                    for (int j = 0; j < substeps; ++j)
                        for (int a = 0; a < 3; ++a) {
                            const drape_real d = targets[a] - previous[a];
                            const drape_real along = previous[a] + d * ((drape_real)j / (drape_real)substeps);
                            const drape_real* seen = w.seen[w.calls - substeps + j];
                            assert_true(seen[a] == along);
                            assert_true(seen[3 + a] == d * inv_dt);
                        }
                }
                memcpy(previous, targets, sizeof(drape_real) * 3 * (size_t)r.m);
                free(x);
                free(v);
            }
            /* The cloth below followed: its top free row moved with the pins. */
            drape_real* x = get(&r, 0);
            const int32_t below = r.m / 2 + r.m * (r.n - 2);
            assert_true(fabs((double)(x[3 * below + 1] - rest[3 * below + 1]) - 0.1) < 0.05);
            /* Held still afterwards (no new target): the pins stop, velocity 0. */
            assert_int_equal(drape_world_step(r.tw.world, dt), DRAPE_OK);
            drape_real* v = get(&r, 1);
            free(x);
            x = get(&r, 0);
            for (int32_t k = 0; k < r.m; ++k) {
                const int32_t i = k + r.m * (r.n - 1);
                for (int a = 0; a < 3; ++a) {
                    assert_true(x[3 * i + a] == targets[3 * k + a]);
                    assert_true(v[3 * i + a] == 0);
                }
            }
            printf("  %s, %s substeps: 61 steps on the path, last step %d substeps\n",
                   integrator == DRAPE_INTEGRATOR_EULER    ? "euler"
               : integrator == DRAPE_INTEGRATOR_VERLET ? "verlet"
               : integrator == DRAPE_INTEGRATOR_SEMI_IMPLICIT ? "semi-implicit"
                                                             : "implicit", fixed ? "64" : "auto",
                   info_of(&r).last_substeps);
            free(x);
            free(v);
            free(rest);
            free(previous);
            free(targets);
            test_world_free(&r.tw);
        }
}

static void bytes_equal(rig* r, const drape_real* x, const drape_real* v)
{
    drape_real* x2 = get(r, 0);
    drape_real* v2 = get(r, 1);
    assert_memory_equal(x, x2, sizeof(drape_real) * 3 * (size_t)r->count);
    assert_memory_equal(v, v2, sizeof(drape_real) * 3 * (size_t)r->count);
    free(x2);
    free(v2);
}

/* A step that fails (DRAPE_ERROR_UNSTABLE: a time step far past the limit, no room to retry) leaves
 * every node exactly as it was, the moving pins, a pin that starts at that iteration and its
 * velocity included, for Euler and Verlet; the report says what the step needed; after it, a
 * sound step carries the pins on to their targets. */
static void failed_step_leaves_the_state_as_it_was(void** state)
{
    (void)state;
    for (int integrator = DRAPE_INTEGRATOR_EULER; integrator <= DRAPE_INTEGRATOR_VERLET; ++integrator) {
        drape_world_def wdef = drape_default_world_def();
        drape_surface_def def = hanging_def(12, 12, 2000, integrator);
        def.substeps = 1;
        def.max_substeps = 1;
        rig r;
        rig_make(&r, &wdef, &def);
        for (int32_t k = 0; k < r.m; ++k) pin(&r, k, r.n - 1, 0, DRAPE_FOREVER);
        pin(&r, 0, 0, 3, DRAPE_FOREVER); /* starts at iteration 3, the failing step */
        drape_real* rest = get(&r, 2);
        drape_real targets[36];
        for (int step = 0; step < 3; ++step) {
            for (int32_t k = 0; k < r.m; ++k)
                for (int a = 0; a < 3; ++a)
                    targets[3 * k + a] = rest[3 * (k + r.m * (r.n - 1)) + a] + (a == 0 ? 0.0005f * (drape_real)(step + 1) : 0);
            assert_int_equal(drape_surface_set_pin_targets(r.tw.world, r.id, 0, r.m, targets), DRAPE_OK);
            assert_int_equal(drape_world_step(r.tw.world, 0.0002f), DRAPE_OK);
        }
        drape_real* x = get(&r, 0);
        drape_real* v = get(&r, 1);
        for (int32_t k = 0; k < r.m; ++k) targets[3 * k] += 0.3f;
        assert_int_equal(drape_surface_set_pin_targets(r.tw.world, r.id, 0, r.m, targets), DRAPE_OK);
        assert_int_equal(drape_world_step(r.tw.world, 0.05f), DRAPE_ERROR_UNSTABLE);
        bytes_equal(&r, x, v);
        const drape_surface_info info = info_of(&r);
        printf("  %s: failed after %d substep(s); the estimate asks for %d\n",
               integrator == DRAPE_INTEGRATOR_EULER ? "euler" : "verlet", info.last_substeps, info.needed_substeps);
        assert_int_equal(info.iteration, 3);
        assert_int_equal(info.failed_steps, 1);
        assert_true(info.needed_substeps > 1);
        /* The same failure again: the same bytes. */
        assert_int_equal(drape_world_step(r.tw.world, 0.05f), DRAPE_ERROR_UNSTABLE);
        bytes_equal(&r, x, v);
        /* A sound step still goes to the targets set before the failures. */
        assert_int_equal(drape_world_step(r.tw.world, 0.0002f), DRAPE_OK);
        free(x);
        x = get(&r, 0);
        for (int32_t k = 0; k < r.m; ++k) assert_true(x[3 * (k + r.m * (r.n - 1))] == targets[3 * k]);
        assert_int_equal(info_of(&r).needed_substeps, 0);
        free(x);
        free(v);
        free(rest);
        test_world_free(&r.tw);
    }
}

typedef struct logged {
    int32_t count;
    int32_t last;
} logged;

static void log_message(int32_t severity, int32_t message, const char* text, void* user)
{
    (void)severity;
    (void)text;
    logged* l = (logged*)user;
    l->count += 1;
    l->last = message;
}

/* Bad calls are refused with their message, and change nothing. */
static void pin_targets_refuse_bad_arguments(void** state)
{
    (void)state;
    logged l = {0, 0};
    drape_world_def wdef = drape_default_world_def();
    wdef.log = log_message;
    wdef.log_user = &l;
    drape_surface_def def = hanging_def(8, 8, 200, DRAPE_INTEGRATOR_EULER);
    rig r;
    rig_make(&r, &wdef, &def);
    pin(&r, 0, 7, 0, DRAPE_FOREVER);
    pin(&r, 7, 7, 0, DRAPE_FOREVER);
    drape_real xyz[6] = {0, 1, 0, 1, 1, 0};
    assert_int_equal(drape_surface_set_pin_targets(r.tw.world, r.id, 1, 2, xyz), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(l.last, DRAPE_MESSAGE_PIN_RANGE);
    assert_int_equal(drape_surface_set_pin_targets(r.tw.world, r.id, -1, 1, xyz), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(drape_surface_set_pin_targets(r.tw.world, r.id, 0, -1, xyz), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(drape_surface_set_pin_targets(r.tw.world, r.id, 0, 1, NULL), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(l.last, DRAPE_MESSAGE_NULL_ARGUMENT);
    xyz[4] = NAN;
    assert_int_equal(drape_surface_set_pin_targets(r.tw.world, r.id, 0, 2, xyz), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(l.last, DRAPE_MESSAGE_PIN_TARGETS_NOT_FINITE);
    xyz[4] = INFINITY;
    assert_int_equal(drape_surface_set_pin_targets(r.tw.world, r.id, 0, 2, xyz), DRAPE_ERROR_INVALID_ARGUMENT);
    const drape_surface_id stale = {r.id.index1, (uint16_t)(r.id.generation + 1), r.id.world_tag};
    assert_int_equal(drape_surface_set_pin_targets(r.tw.world, stale, 0, 1, xyz), DRAPE_ERROR_INVALID_HANDLE);
    assert_int_equal(drape_surface_set_pin_targets(r.tw.world, r.id, 0, 0, NULL), DRAPE_OK);
    /* Nothing moved: the pins hold at rest. */
    drape_real* rest = get(&r, 2);
    assert_int_equal(drape_world_step(r.tw.world, 0.001f), DRAPE_OK);
    drape_real* x = get(&r, 0);
    for (int a = 0; a < 3; ++a) {
        assert_true(x[3 * 56 + a] == rest[3 * 56 + a]);
        assert_true(x[3 * 63 + a] == rest[3 * 63 + a]);
    }
    assert_string_equal(drape_message_string(DRAPE_MESSAGE_PIN_RANGE), "first_pin and count must name pins the surface has");
    free(rest);
    free(x);
    test_world_free(&r.tw);
}

/* ---- materials in physical units ---- */

static void stiffness_sets_metric_and_curvature(void** state)
{
    (void)state;
    drape_material mat = drape_default_material();
    assert_int_equal(drape_material_set_stiffness(&mat, 8000, 2e-5f), DRAPE_OK);
    for (int a = 0; a < 3; ++a) {
        assert_true(mat.metric[a] == 1000);
        assert_true(mat.curvature[a] == 1e-5f);
    }
    const drape_material before = mat;
    assert_int_equal(drape_material_set_stiffness(&mat, -1, 0), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(drape_material_set_stiffness(&mat, 1, NAN), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(drape_material_set_stiffness(&mat, INFINITY, 1), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(drape_material_set_stiffness(NULL, 1, 1), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_memory_equal(&before, &mat, sizeof mat);
}

/* A strip 4 m long and 0.2 m wide, its end k = 0 pinned, pulled at k = m - 1 by a tension T (N/m)
 * shared over the end's nodes by their dual-cell widths, relaxes (heavy damping) to a static strain
 * of T / Y: measured on the middle half of the strip, away from the border cells, whose one-sided
 * differences weight their edges differently (docs/materials.md). */
static void strip_under_tension_stretches_by_t_over_y(void** state)
{
    (void)state;
    const double Y = 2000, tension = 2; /* strain 1e-3 */
    drape_world_def wdef = drape_default_world_def();
    wdef.gravity[1] = 0;
    wdef.constraint_capacity = 64;
    drape_surface_def def = drape_default_surface_def();
    def.resolution[0] = 41;
    def.resolution[1] = 3;
    def.size[0] = 4;
    def.size[1] = 0.2f;
    def.substeps = DRAPE_SUBSTEPS_AUTO;
    def.max_substeps = 1000;
    def.sleep_speed = 0;
    def.material.density = 0.2f;
    def.material.damping = 8;
    assert_int_equal(drape_material_set_stiffness(&def.material, (drape_real)Y, 0), DRAPE_OK);
    rig r;
    rig_make(&r, &wdef, &def);
    const double h2 = 0.1;
    for (int32_t l = 0; l < r.n; ++l) {
        pin(&r, 0, l, 0, DRAPE_FOREVER);
        drape_force_def f = drape_default_force_def();
        f.node[0] = r.m - 1;
        f.node[1] = l;
        f.force[0] = (drape_real)(tension * h2 * (l == 0 || l == r.n - 1 ? 0.5 : 1));
        assert_int_equal(drape_surface_add_force(r.tw.world, r.id, &f), DRAPE_OK);
    }
    for (int step = 0; step < 240; ++step) assert_int_equal(drape_world_step(r.tw.world, 1.0f / 60), DRAPE_OK);
    drape_real* x = get(&r, 0);
    drape_real* v = get(&r, 1);
    printf("  fastest node %.3g m/s after 4 s, %d substeps a step\n", test_max_abs(v, 3 * (size_t)r.count), info_of(&r).last_substeps);
    assert_true(test_max_abs(v, 3 * (size_t)r.count) < 5e-3); /* static: the end has moved 4 mm, settling at < 1 mm/s */
    const int32_t a = 10, b = 30, l = 1;
    const double length = (double)(x[3 * (b + r.m * l)] - x[3 * (a + r.m * l)]), rest = 0.1 * (b - a);
    const double strain = length / rest - 1, expected = tension / Y;
    printf("  strain %.6g, T / Y = %.6g (%.2f %%)\n", strain, expected, 100 * (strain / expected - 1));
    assert_true(fabs(strain / expected - 1) < 0.01);
    free(x);
    free(v);
    test_world_free(&r.tw);
}

/* ---- tethers ---- */

/* The limits as the core defines them, computed independently: the rest chord lengths over 16
 * neighbours, shortest paths from each pinned node by relaxation until nothing changes; d[p][i]. */
static double* reference_distances(rig* r, const int32_t* pinned, int pins)
{
    drape_real* rest = get(r, 2);
    double* d = malloc(sizeof(double) * (size_t)pins * (size_t)r->count);
    static const int dk[16] = {1, -1, 0, 0, 1, 1, -1, -1, 2, 2, -2, -2, 1, 1, -1, -1};
    static const int dl[16] = {0, 0, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 2, -2, 2, -2};
    for (int p = 0; p < pins; ++p) {
        double* dp = d + (size_t)p * (size_t)r->count;
        for (int32_t i = 0; i < r->count; ++i) dp[i] = HUGE_VAL;
        dp[pinned[p]] = 0;
        for (int changed = 1; changed;) {
            changed = 0;
            for (int32_t i = 0; i < r->count; ++i) {
                if (dp[i] == HUGE_VAL) continue;
                const int32_t k = i % r->m, l = i / r->m;
                for (int e = 0; e < 16; ++e) {
                    const int32_t kk = k + dk[e], ll = l + dl[e];
                    if (kk < 0 || kk >= r->m || ll < 0 || ll >= r->n) continue;
                    const int32_t j = kk + r->m * ll;
                    double c = 0;
                    for (int a = 0; a < 3; ++a) c += ((double)rest[3 * i + a] - (double)rest[3 * j + a]) * ((double)rest[3 * i + a] - (double)rest[3 * j + a]);
                    if (dp[i] + sqrt(c) < dp[j] - 1e-12) {
                        dp[j] = dp[i] + sqrt(c);
                        changed = 1;
                    }
                }
            }
        }
    }
    free(rest);
    return d;
}

/* The worst ratio, over free nodes, of the distance to the nearest pinned node (by geodesic) over
 * that geodesic; the tethers keep it <= 1 (to rounding). */
static double worst_tether_ratio(rig* r, const int32_t* pinned, int pins, const double* d)
{
    drape_real* x = get(r, 0);
    double worst = 0;
    for (int32_t i = 0; i < r->count; ++i) {
        double best = HUGE_VAL, ratio = HUGE_VAL;
        for (int p = 0; p < pins; ++p) best = d[(size_t)p * (size_t)r->count + (size_t)i] < best ? d[(size_t)p * (size_t)r->count + (size_t)i] : best;
        if (best == 0 || best == HUGE_VAL) continue;
        for (int p = 0; p < pins; ++p) {
            if (d[(size_t)p * (size_t)r->count + (size_t)i] > best * (1 + 1e-9)) continue; /* a nearest pin */
            double e = 0;
            for (int a = 0; a < 3; ++a) e += ((double)x[3 * i + a] - (double)x[3 * pinned[p] + a]) * ((double)x[3 * i + a] - (double)x[3 * pinned[p] + a]);
            ratio = sqrt(e) / best < ratio ? sqrt(e) / best : ratio;
        }
        worst = ratio > worst ? ratio : worst;
    }
    free(x);
    return worst;
}

/* A soft sheet hung from its two top corners: without tethers it stretches well past the rest
 * geodesics; with them no node is ever beyond its limit after a step, for Euler and Verlet. */
static void tethered_nodes_stay_within_their_limits(void** state)
{
    (void)state;
    for (int integrator = DRAPE_INTEGRATOR_EULER; integrator <= DRAPE_INTEGRATOR_IMPLICIT; ++integrator) {
        double worst[2] = {0, 0};
        for (int tethers = 0; tethers <= 1; ++tethers) {
            drape_world_def wdef = drape_default_world_def();
            drape_surface_def def = hanging_def(20, 20, 20, integrator);
            def.tethers = tethers;
            rig r;
            rig_make(&r, &wdef, &def);
            const int32_t pinned[2] = {r.m * (r.n - 1), r.m * r.n - 1};
            pin(&r, 0, r.n - 1, 0, DRAPE_FOREVER);
            pin(&r, r.m - 1, r.n - 1, 0, DRAPE_FOREVER);
            double* d = reference_distances(&r, pinned, 2);
            for (int step = 0; step < 90; ++step) {
                assert_int_equal(drape_world_step(r.tw.world, 1.0f / 60), DRAPE_OK);
                const double ratio = worst_tether_ratio(&r, pinned, 2, d);
                worst[tethers] = ratio > worst[tethers] ? ratio : worst[tethers];
                if (tethers) assert_true(ratio <= 1 + 1e-5);
            }
            if (tethers) assert_int_equal(info_of(&r).tethered_nodes, r.count - 2);
            free(d);
            test_world_free(&r.tw);
        }
        printf("  %s: worst distance / limit %.4f without tethers, %.7f with\n",
               integrator == DRAPE_INTEGRATOR_EULER    ? "euler"
               : integrator == DRAPE_INTEGRATOR_VERLET ? "verlet"
               : integrator == DRAPE_INTEGRATOR_SEMI_IMPLICIT ? "semi-implicit"
                                                             : "implicit",
               worst[0], worst[1]);
        assert_true(worst[0] > 1.05);
    }
}

/* A tether never pushes: from the same state (the rest shape with random velocities) one substep
 * with and without tethers; every node that ends within its limit without tethers is bit for bit
 * the same with them (position and velocity), and every node that ends beyond it is put on it. */
static void tethers_never_push(void** state)
{
    (void)state;
    drape_real* x[2];
    drape_real* v[2];
    double* d = NULL;
    const int32_t pinned[2] = {20 * 19, 20 * 20 - 1};
    rig r[2];
    uint64_t seed = 12345;
    drape_real* velocities = malloc(sizeof(drape_real) * 1200);
    for (int i = 0; i < 1200; ++i) velocities[i] = (drape_real)(0.5 * test_random(&seed));
    for (int tethers = 0; tethers <= 1; ++tethers) {
        drape_world_def wdef = drape_default_world_def();
        drape_surface_def def = hanging_def(20, 20, 100, DRAPE_INTEGRATOR_EULER);
        def.substeps = 1;
        def.tethers = tethers;
        rig_make(&r[tethers], &wdef, &def);
        pin(&r[tethers], 0, 19, 0, DRAPE_FOREVER);
        pin(&r[tethers], 19, 19, 0, DRAPE_FOREVER);
        assert_int_equal(drape_surface_set_velocities(r[tethers].tw.world, r[tethers].id, velocities, 1200), DRAPE_OK);
        assert_int_equal(drape_world_step(r[tethers].tw.world, 1e-4f), DRAPE_OK);
        x[tethers] = get(&r[tethers], 0);
        v[tethers] = get(&r[tethers], 1);
    }
    d = reference_distances(&r[0], pinned, 2);
    int inside = 0, beyond = 0;
    for (int32_t i = 0; i < 400; ++i) {
        if (i == pinned[0] || i == pinned[1]) continue;
        const int p = d[i] <= d[400 + i] ? 0 : 1;
        const double limit = d[(size_t)p * 400 + (size_t)i];
        double e[2] = {0, 0};
        for (int t = 0; t < 2; ++t)
            for (int a = 0; a < 3; ++a)
                e[t] += ((double)x[t][3 * i + a] - (double)x[t][3 * pinned[p] + a]) *
                        ((double)x[t][3 * i + a] - (double)x[t][3 * pinned[p] + a]);
        if (d[i] == d[400 + i]) continue; /* either corner may be the anchor */
        if (sqrt(e[0]) <= limit) {
            assert_memory_equal(&x[0][3 * i], &x[1][3 * i], 3 * sizeof(drape_real));
            assert_memory_equal(&v[0][3 * i], &v[1][3 * i], 3 * sizeof(drape_real));
            ++inside;
        } else if (sqrt(e[0]) > limit * (1 + 1e-5)) {
            assert_true(sqrt(e[1]) <= limit * (1 + 1e-5) && sqrt(e[1]) >= limit * (1 - 1e-5));
            ++beyond;
        }
    }
    printf("  %d nodes within their limit untouched, %d beyond it put on it\n", inside, beyond);
    assert_true(inside > 100 && beyond > 20);
    for (int a = 0; a < 2; ++a) {
        free(x[a]);
        free(v[a]);
        test_world_free(&r[a].tw);
    }
    free(d);
    free(velocities);
}

/* Tethers follow moving pins (the top row carried sideways and up, fast), and a released pin
 * drops its tethers: the nodes are re-anchored to the pins left, and with none left nothing is
 * tethered. */
static void tethers_follow_moving_and_released_pins(void** state)
{
    (void)state;
    drape_world_def wdef = drape_default_world_def();
    drape_surface_def def = hanging_def(16, 16, 20, DRAPE_INTEGRATOR_EULER);
    def.tethers = 1;
    rig r;
    rig_make(&r, &wdef, &def);
    const int32_t pinned[2] = {r.m * (r.n - 1), r.m * r.n - 1};
    pin(&r, 0, r.n - 1, 0, DRAPE_FOREVER);   /* pin 0, moves */
    pin(&r, r.m - 1, r.n - 1, 0, 60);        /* pin 1, moves, released at iteration 60 */
    double* d = reference_distances(&r, pinned, 2);
    double* d0 = reference_distances(&r, pinned, 1);
    drape_real* rest = get(&r, 2);
    double worst = 0;
    for (int step = 1; step <= 120; ++step) {
        double offset[3];
        shoulder(2.0 * step / 60.0, offset);
        drape_real targets[6];
        for (int p = 0; p < 2; ++p)
            for (int a = 0; a < 3; ++a) targets[3 * p + a] = (drape_real)((double)rest[3 * pinned[p] + a] + 2 * offset[a]);
        assert_int_equal(drape_surface_set_pin_targets(r.tw.world, r.id, 0, 2, targets), DRAPE_OK);
        const drape_result result = drape_world_step(r.tw.world, 1.0f / 60);
        if (result != DRAPE_OK) {
            const drape_surface_info info = info_of(&r);
            printf("  step %d: %s, rejected %d, substeps %d, needed %d\n", step, drape_result_string(result),
                   info.rejected_steps, info.last_substeps, info.needed_substeps);
        }
        assert_int_equal(result, DRAPE_OK);
        /* Step s is iteration s - 1: pin 1 holds through step 60 (iteration 59). */
        const double ratio = step <= 60 ? worst_tether_ratio(&r, pinned, 2, d) : worst_tether_ratio(&r, pinned, 1, d0);
        worst = ratio > worst ? ratio : worst;
        assert_true(ratio <= 1 + 1e-5);
        if (step == 60) assert_int_equal(info_of(&r).tethered_nodes, r.count - 2);
        if (step == 61) assert_int_equal(info_of(&r).tethered_nodes, r.count - 1);
    }
    /* The released corner swung away further than the limits it had from itself. */
    drape_real* x = get(&r, 0);
    double corner = 0;
    for (int a = 0; a < 3; ++a) corner += ((double)x[3 * pinned[1] + a] - (double)x[3 * pinned[0] + a]) * ((double)x[3 * pinned[1] + a] - (double)x[3 * pinned[0] + a]);
    printf("  worst distance / limit %.7f; the released corner is %.3f m from the held one (rest 1.5 m)\n", worst,
           sqrt(corner));
    /* With every pin gone, nothing is tethered. */
    assert_int_equal(drape_surface_clear_constraints(r.tw.world, r.id), DRAPE_OK);
    assert_int_equal(drape_world_step(r.tw.world, 1.0f / 60), DRAPE_OK);
    assert_int_equal(info_of(&r).tethered_nodes, 0);
    pin(&r, 3, 3, 0, 1);
    assert_int_equal(drape_world_step(r.tw.world, 1.0f / 60), DRAPE_OK);
    assert_int_equal(info_of(&r).tethered_nodes, 0); /* the pin's interval is over at this iteration */
    free(x);
    free(rest);
    free(d);
    free(d0);
    test_world_free(&r.tw);
}

/* Tethers and moving pins give the same bits whatever the thread count. */
static uint64_t tether_digest(int32_t threads, int32_t integrator)
{
    drape_task_pool* pool = NULL;
    drape_world_def wdef = drape_default_world_def();
    if (threads >= 0) {
        pool = drape_task_pool_create(threads);
        assert_non_null(pool);
        drape_task_pool_attach(pool, &wdef);
    }
    drape_surface_def def = hanging_def(48, 60, 30, integrator);
    def.tethers = 1;
    rig r;
    rig_make(&r, &wdef, &def);
    for (int32_t k = 0; k < r.m; k += 4) pin(&r, k, r.n - 1, 0, DRAPE_FOREVER);
    pin(&r, r.m - 1, r.n - 1, 0, 20);
    drape_real* rest = get(&r, 2);
    uint64_t hash = 1469598103934665603ull;
    for (int step = 1; step <= 30; ++step) {
        double offset[3];
        shoulder(step / 60.0, offset);
        drape_real targets[3 * 12];
        for (int p = 0; p < 12; ++p)
            for (int a = 0; a < 3; ++a)
                targets[3 * p + a] = (drape_real)((double)rest[3 * (4 * p + r.m * (r.n - 1)) + a] + offset[a]);
        assert_int_equal(drape_surface_set_pin_targets(r.tw.world, r.id, 0, 12, targets), DRAPE_OK);
        assert_int_equal(drape_world_step(r.tw.world, 1.0f / 60), DRAPE_OK);
    }
    drape_real* x = get(&r, 0);
    drape_real* v = get(&r, 1);
    const unsigned char* bytes[2] = {(const unsigned char*)x, (const unsigned char*)v};
    for (int b = 0; b < 2; ++b)
        for (size_t i = 0; i < sizeof(drape_real) * 3 * (size_t)r.count; ++i) hash = (hash ^ bytes[b][i]) * 1099511628211ull;
    free(x);
    free(v);
    free(rest);
    test_world_free(&r.tw);
    drape_task_pool_destroy(pool);
    return hash;
}

static void tethers_are_bit_identical_across_threads(void** state)
{
    (void)state;
    if (!test_threads_wanted()) {
        printf("  DRAPE_TEST_THREADS=0: the runs with the thread pool left out\n");
        skip();
    }
    for (int integrator = DRAPE_INTEGRATOR_EULER; integrator <= DRAPE_INTEGRATOR_IMPLICIT; ++integrator) {
        if (integrator == DRAPE_INTEGRATOR_SEMI_IMPLICIT) continue; /* one whole-surface solve: no bands to split */
        const uint64_t alone = tether_digest(-1, integrator);
        for (int32_t threads = 1; threads <= 4; threads *= 2) assert_true(tether_digest(threads, integrator) == alone);
    }
}

/* A def with tethers 2 is refused; tethers on costs memory only where asked for. */
static void tethers_def_is_checked(void** state)
{
    (void)state;
    drape_world_def wdef = drape_default_world_def();
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_def def = drape_default_surface_def();
    def.tethers = 2;
    drape_surface_id id;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_ERROR_INVALID_ARGUMENT);
    drape_world_counters before, plain, tethered;
    def.tethers = 0;
    drape_world_get_counters(tw.world, &before);
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    drape_world_get_counters(tw.world, &plain);
    def.tethers = 1;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    drape_world_get_counters(tw.world, &tethered);
    printf("  a 20 x 20 surface takes %lu bytes, %lu with tethers\n", (unsigned long)(plain.bytes_used - before.bytes_used),
           (unsigned long)(tethered.bytes_used - plain.bytes_used));
    assert_true(tethered.bytes_used - plain.bytes_used >= plain.bytes_used - before.bytes_used + 400 * 20);
    test_world_free(&tw);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(moving_pins_follow_their_path),
        cmocka_unit_test(failed_step_leaves_the_state_as_it_was),
        cmocka_unit_test(pin_targets_refuse_bad_arguments),
        cmocka_unit_test(stiffness_sets_metric_and_curvature),
        cmocka_unit_test(strip_under_tension_stretches_by_t_over_y),
        cmocka_unit_test(tethered_nodes_stay_within_their_limits),
        cmocka_unit_test(tethers_never_push),
        cmocka_unit_test(tethers_follow_moving_and_released_pins),
        cmocka_unit_test(tethers_are_bit_identical_across_threads),
        cmocka_unit_test(tethers_def_is_checked),
    };
    return cmocka_run_group_tests_name("attach", tests, NULL, NULL);
}
