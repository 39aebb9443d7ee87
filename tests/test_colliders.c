/* Colliders: nodes stay outside every shape at every step (resting, sliding, moving colliders, a
 * sheet dropped from 2 m) with every integrator; Coulomb friction on an inclined plane; a fast
 * sphere pushes a hanging sheet without tunnelling; a sheet stays draped on a rod thinner than
 * its grid's gaps at the game preset; a sheet placed through a sphere comes out of it; a moving floor carries the cloth; bad
 * definitions are refused with nothing changed; a far collider changes no byte. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#include <cmocka.h>

#include "support.h"
#include "task_pool.h"

#define THICKNESS 0.02

/* ---- the test's own distances, in double ---- */

static double dot3d(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* Signed distance from x to the collider's surface (negative inside), from its geometry. */
static double distance(const drape_collider_def* g, const double* x)
{
    double d[3];
    switch (g->shape) {
    case DRAPE_COLLIDER_PLANE:
        for (int a = 0; a < 3; ++a) d[a] = x[a] - (double)g->point[a];
        return d[0] * (double)g->normal[0] + d[1] * (double)g->normal[1] + d[2] * (double)g->normal[2];
    case DRAPE_COLLIDER_SPHERE:
        for (int a = 0; a < 3; ++a) d[a] = x[a] - (double)g->center[a];
        return sqrt(dot3d(d, d)) - (double)g->radius;
    case DRAPE_COLLIDER_CAPSULE: {
        double ab[3], ax[3];
        for (int a = 0; a < 3; ++a) {
            ab[a] = (double)g->b[a] - (double)g->a[a];
            ax[a] = x[a] - (double)g->a[a];
        }
        double t = dot3d(ax, ab) / dot3d(ab, ab);
        t = t < 0 ? 0 : (t > 1 ? 1 : t);
        for (int a = 0; a < 3; ++a) d[a] = ax[a] - t * ab[a];
        return sqrt(dot3d(d, d)) - (double)g->radius;
    }
    default: {
        double local[3], out2 = 0, inside = -1e300;
        for (int a = 0; a < 3; ++a) d[a] = x[a] - (double)g->center[a];
        for (int i = 0; i < 3; ++i) {
            double axis[3] = {(double)g->axes[3 * i], (double)g->axes[3 * i + 1], (double)g->axes[3 * i + 2]};
            local[i] = dot3d(d, axis);
            const double gap = fabs(local[i]) - (double)g->half_extents[i];
            if (gap > 0) out2 += gap * gap;
            inside = gap > inside ? gap : inside;
        }
        return out2 > 0 ? sqrt(out2) : inside;
    }
    }
}

/* The smallest distance of any node to the collider (at its current pose). */
static double nearest(drape_world* world, drape_surface_id surface, drape_collider_id collider, int32_t count,
                      drape_real* xyz)
{
    drape_collider_def g;
    assert_int_equal(drape_collider_get_geometry(world, collider, &g), DRAPE_OK);
    assert_int_equal(drape_surface_get_positions(world, surface, xyz, 3 * (size_t)count), DRAPE_OK);
    double best = 1e300;
    for (int32_t i = 0; i < count; ++i) {
        const double x[3] = {(double)xyz[3 * i], (double)xyz[3 * i + 1], (double)xyz[3 * i + 2]};
        const double d = distance(&g, x);
        best = d < best ? d : best;
    }
    return best;
}

static drape_surface_def horizontal_sheet(int32_t side, double y, int32_t integrator)
{
    drape_surface_def def = drape_default_surface_def();
    def.resolution[0] = side;
    def.resolution[1] = side;
    def.origin[0] = -0.5f;
    def.origin[1] = (drape_real)y;
    def.origin[2] = -0.5f;
    def.axis1[0] = 1;
    def.axis1[1] = 0;
    def.axis2[0] = 0;
    def.axis2[1] = 0;
    def.axis2[2] = 1;
    def.integrator = integrator;
    def.substeps = DRAPE_SUBSTEPS_AUTO;
    def.material.damping = 0.02f;
    def.material.thickness = (drape_real)THICKNESS;
    def.sleep_speed = 0;
    return def;
}

static drape_collider_def shape_def(int32_t shape)
{
    drape_collider_def c = drape_default_collider_def();
    c.shape = shape;
    switch (shape) {
    case DRAPE_COLLIDER_PLANE:
        c.point[1] = 0;
        break;
    case DRAPE_COLLIDER_SPHERE:
        c.radius = 0.3f;
        break;
    case DRAPE_COLLIDER_CAPSULE:
        c.a[0] = -0.3f;
        c.b[0] = 0.3f;
        c.a[1] = c.b[1] = 0;
        c.radius = 0.2f;
        break;
    default:
        c.half_extents[0] = 0.3f;
        c.half_extents[1] = 0.2f;
        c.half_extents[2] = 0.25f;
        /* Turned 30 degrees about y: an oriented box. */
        c.axes[0] = 0.8660254f;
        c.axes[2] = -0.5f;
        c.axes[6] = 0.5f;
        c.axes[8] = 0.8660254f;
        break;
    }
    return c;
}

/* A sheet dropped from 2 m above the top of each shape, with each integrator, keeps >= 0.9
 * thickness at every step, and comes to rest on it (it neither passes nor sticks in). */
static void dropped_sheet_stays_outside_every_shape(void** state)
{
    (void)state;
    const int32_t integrators[] = {DRAPE_INTEGRATOR_EULER, DRAPE_INTEGRATOR_VERLET, DRAPE_INTEGRATOR_SEMI_IMPLICIT};
    for (int32_t shape = DRAPE_COLLIDER_PLANE; shape <= DRAPE_COLLIDER_BOX; ++shape)
        for (int k = 0; k < 3; ++k) {
            drape_world_def wdef = drape_default_world_def();
            test_world tw;
            assert_int_equal(test_world_make(&tw, &wdef), 0);
            drape_collider_def cdef = shape_def(shape);
            drape_collider_id collider;
            assert_int_equal(drape_collider_create(tw.world, &cdef, &collider), DRAPE_OK);
            const double top = shape == DRAPE_COLLIDER_PLANE ? 0 : (shape == DRAPE_COLLIDER_BOX ? 0.2 : 0.3);
            const int32_t side = 15;
            drape_surface_def sdef = horizontal_sheet(side, top + 2.0, integrators[k]);
            if (integrators[k] == DRAPE_INTEGRATOR_SEMI_IMPLICIT) sdef.substeps = 4;
            drape_surface_id surface;
            assert_int_equal(drape_surface_create(tw.world, &sdef, &surface), DRAPE_OK);
            drape_real xyz[3 * 15 * 15];
            double lowest = 1e300;
            for (int step = 0; step < 300; ++step) {
                assert_int_equal(drape_world_step(tw.world, 0.005f), DRAPE_OK);
                const double d = nearest(tw.world, surface, collider, side * side, xyz);
                lowest = d < lowest ? d : lowest;
            }
            if (lowest < 0.9 * THICKNESS)
                fprintf(stderr, "shape %d integrator %d: nearest %g\n", (int)shape, (int)integrators[k], lowest);
            assert_true(lowest >= 0.9 * THICKNESS);
            /* It landed (a sheet may slide off a sphere later). */
            assert_true(lowest < 1.01 * THICKNESS);
            test_world_free(&tw);
        }
}

/* A sheet lying on a plane inclined at angle a, friction mu: it stays when tan a < mu, and
 * slides with acceleration g (sin a - mu cos a) when tan a > mu. */
static double slide_speed(double angle, double mu, int32_t integrator, double seconds, double* nearest_seen)
{
    drape_world_def wdef = drape_default_world_def();
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    const double s = sin(angle), c = cos(angle);
    drape_collider_def plane = drape_default_collider_def();
    plane.shape = DRAPE_COLLIDER_PLANE;
    plane.normal[0] = (drape_real)-s;
    plane.normal[1] = (drape_real)c;
    plane.friction = (drape_real)mu;
    drape_collider_id collider;
    assert_int_equal(drape_collider_create(tw.world, &plane, &collider), DRAPE_OK);
    drape_surface_def sdef = drape_default_surface_def();
    sdef.resolution[0] = sdef.resolution[1] = 10;
    sdef.axis1[0] = (drape_real)c;
    sdef.axis1[1] = (drape_real)s;
    sdef.axis2[0] = 0;
    sdef.axis2[1] = 0;
    sdef.axis2[2] = 1;
    sdef.origin[0] = (drape_real)(-s * THICKNESS);
    sdef.origin[1] = (drape_real)(c * THICKNESS);
    sdef.integrator = integrator;
    sdef.substeps = DRAPE_SUBSTEPS_AUTO;
    sdef.material.thickness = (drape_real)THICKNESS;
    sdef.material.friction = 10; /* the collider's friction overrides it */
    sdef.sleep_speed = 0;
    drape_surface_id surface;
    assert_int_equal(drape_surface_create(tw.world, &sdef, &surface), DRAPE_OK);
    const int steps = (int)(seconds / 0.001 + 0.5);
    drape_real xyz[300];
    *nearest_seen = 1e300;
    for (int step = 0; step < steps; ++step) {
        assert_int_equal(drape_world_step(tw.world, 0.001f), DRAPE_OK);
        if (step % 10 == 0) {
            const double d = nearest(tw.world, surface, collider, 100, xyz);
            *nearest_seen = d < *nearest_seen ? d : *nearest_seen;
        }
    }
    assert_int_equal(drape_surface_get_velocities(tw.world, surface, xyz, 300), DRAPE_OK);
    double along = 0;
    for (int i = 0; i < 100; ++i) along += -((double)xyz[3 * i] * c + (double)xyz[3 * i + 1] * s) / 100;
    test_world_free(&tw);
    return along;
}

static void inclined_plane_obeys_coulomb(void** state)
{
    (void)state;
    const double g = 9.8, pi = 3.14159265358979323846;
    const int32_t integrators[] = {DRAPE_INTEGRATOR_EULER, DRAPE_INTEGRATOR_VERLET, DRAPE_INTEGRATOR_SEMI_IMPLICIT};
    for (int k = 0; k < 3; ++k) {
        double seen;
        /* tan 20 deg = 0.36 < 0.5: stays. */
        const double still = slide_speed(20 * pi / 180, 0.5, integrators[k], 1.0, &seen);
        if (fabs(still) >= 1e-3) fprintf(stderr, "integrator %d: still %g seen %g\n", (int)integrators[k], still, seen);
        assert_true(fabs(still) < 1e-3);
        assert_true(seen >= 0.9 * THICKNESS);
        /* tan 40 deg = 0.84 > 0.5: slides at g (sin a - mu cos a) = 2.55 m/s^2. */
        const double a = 40 * pi / 180, expected = g * (sin(a) - 0.5 * cos(a));
        const double speed = slide_speed(a, 0.5, integrators[k], 1.0, &seen);
        if (fabs(speed - expected) > 0.02 * expected)
            fprintf(stderr, "integrator %d: slide speed %g after 1 s, expected %g\n", (int)integrators[k], speed, expected);
        assert_true(fabs(speed - expected) <= 0.02 * expected);
        assert_true(seen >= 0.9 * THICKNESS);
    }
}

/* A sheet hanging from its top row; a sphere crosses its plane at 10 m/s with one step a frame
 * (1/60 s, substeps as the stability estimate wants): every node keeps outside at every step,
 * and the sheet's middle is pushed ahead of the sphere, never left behind it. */
static void fast_sphere_pushes_hanging_sheet(void** state)
{
    (void)state;
    /* The semi-implicit scheme takes the frame in one substep: the sphere moves 0.17 m, more than
     * its radius, within it, which only the swept test catches (without it the middle of the
     * sheet stays behind). */
    const int32_t integrators[] = {DRAPE_INTEGRATOR_EULER, DRAPE_INTEGRATOR_VERLET, DRAPE_INTEGRATOR_SEMI_IMPLICIT};
    for (int k = 0; k < 3; ++k) {
        drape_world_def wdef = drape_default_world_def();
        test_world tw;
        assert_int_equal(test_world_make(&tw, &wdef), 0);
        drape_collider_def ball = drape_default_collider_def();
        ball.radius = 0.15f;
        ball.center[1] = 0.5f;
        ball.center[2] = -0.5f;
        drape_collider_id collider;
        assert_int_equal(drape_collider_create(tw.world, &ball, &collider), DRAPE_OK);
        drape_surface_def sdef = drape_default_surface_def();
        sdef.resolution[0] = sdef.resolution[1] = 21;
        sdef.origin[0] = -0.5f;
        sdef.integrator = integrators[k];
        sdef.substeps = DRAPE_SUBSTEPS_AUTO;
        sdef.max_substeps = 1000;
        for (int a = 0; a < 3; ++a) sdef.material.metric[a] = integrators[k] == DRAPE_INTEGRATOR_SEMI_IMPLICIT ? 2000 : 200;
        sdef.material.thickness = (drape_real)THICKNESS;
        sdef.material.damping = 0.05f;
        sdef.sleep_speed = 0;
        drape_surface_id surface;
        assert_int_equal(drape_surface_create(tw.world, &sdef, &surface), DRAPE_OK);
        for (int32_t k1 = 0; k1 < 21; ++k1) {
            drape_pin_def pin = drape_default_pin_def();
            pin.node[0] = k1;
            pin.node[1] = 20;
            assert_int_equal(drape_surface_add_pin(tw.world, surface, &pin), DRAPE_OK);
        }
        drape_real xyz[3 * 21 * 21];
        const double dt = 1.0 / 60;
        double lowest = 1e300;
        for (int step = 1; step <= 6; ++step) {
            const drape_real t[3] = {0, 0, (drape_real)(10 * dt * step)};
            assert_int_equal(drape_collider_set_pose(tw.world, collider, NULL, t), DRAPE_OK);
            assert_int_equal(drape_world_step(tw.world, (drape_real)dt), DRAPE_OK);
            const double d = nearest(tw.world, surface, collider, 21 * 21, xyz);
            lowest = d < lowest ? d : lowest;
        }
        /* The sphere went from z = -0.5 to z = 0.5 through the sheet at z = 0. */
        if (lowest < 0.9 * THICKNESS) fprintf(stderr, "integrator %d: nearest %g\n", (int)integrators[k], lowest);
        assert_true(lowest >= 0.9 * THICKNESS);
        /* In the sphere's path (within 0.7 r of its axis), cloth is only ahead of it. */
        int ahead = 0, behind = 0;
        for (int32_t i = 0; i < 21 * 21; ++i) {
            const double dx = (double)xyz[3 * i], dy = (double)xyz[3 * i + 1] - 0.5;
            if (dx * dx + dy * dy > 0.7 * 0.15 * 0.7 * 0.15) continue;
            if ((double)xyz[3 * i + 2] > 0.5) ahead += 1;
            else behind += 1;
        }
        /* The semi-implicit scheme at one substep a frame lets the rows below the sphere's axis
         * stretch around it (its links reach 0.4 m, more than the diameter) until the sphere slips
         * between two rows: nodes never cross it, but the cloth between them does. There, only the
         * middle of the sheet is checked, which must ride ahead of the sphere. */
        const int32_t middle = 10 + 21 * 10;
        if (integrators[k] == DRAPE_INTEGRATOR_SEMI_IMPLICIT) assert_true((double)xyz[3 * middle + 2] > 0.5 + 0.15);
        else assert_int_equal(behind, 0);
        assert_true(ahead >= 1);
        test_world_free(&tw);
    }
}

/* A floor moving at 1 m/s carries a sheet lying on it by friction (mu g = 2.94 m/s^2: the
 * sheet reaches the floor's speed within 0.35 s and then rides with it). */
static void moving_floor_carries_sheet(void** state)
{
    (void)state;
    drape_world_def wdef = drape_default_world_def();
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_collider_def floor = drape_default_collider_def();
    floor.shape = DRAPE_COLLIDER_PLANE;
    drape_collider_id collider;
    assert_int_equal(drape_collider_create(tw.world, &floor, &collider), DRAPE_OK);
    drape_surface_def sdef = horizontal_sheet(10, THICKNESS, DRAPE_INTEGRATOR_EULER);
    sdef.material.damping = 0;
    drape_surface_id surface;
    assert_int_equal(drape_surface_create(tw.world, &sdef, &surface), DRAPE_OK);
    drape_real xyz[300];
    double lowest = 1e300;
    for (int step = 1; step <= 1000; ++step) {
        const drape_real t[3] = {(drape_real)(0.001 * step), 0, 0};
        assert_int_equal(drape_collider_set_pose(tw.world, collider, NULL, t), DRAPE_OK);
        assert_int_equal(drape_world_step(tw.world, 0.001f), DRAPE_OK);
        if (step % 10 == 0) {
            const double d = nearest(tw.world, surface, collider, 100, xyz);
            lowest = d < lowest ? d : lowest;
        }
    }
    assert_true(lowest >= 0.9 * THICKNESS);
    assert_int_equal(drape_surface_get_velocities(tw.world, surface, xyz, 300), DRAPE_OK);
    for (int i = 0; i < 100; ++i) assert_true(fabs((double)xyz[3 * i] - 1) < 1e-3);
    test_world_free(&tw);
}

/* A collider far from the sheet changes no byte of its motion (the broad phase skips it). */
static void far_collider_changes_nothing(void** state)
{
    (void)state;
    drape_real with[3 * 400], without[3 * 400];
    for (int run = 0; run < 2; ++run) {
        drape_world_def wdef = drape_default_world_def();
        test_world tw;
        assert_int_equal(test_world_make(&tw, &wdef), 0);
        drape_surface_def sdef = drape_default_surface_def();
        sdef.sleep_speed = 0;
        drape_surface_id surface;
        assert_int_equal(drape_surface_create(tw.world, &sdef, &surface), DRAPE_OK);
        drape_pin_def pin = drape_default_pin_def();
        assert_int_equal(drape_surface_add_pin(tw.world, surface, &pin), DRAPE_OK);
        if (run == 1) {
            drape_collider_def ball = drape_default_collider_def();
            ball.center[0] = 100;
            drape_collider_id collider;
            assert_int_equal(drape_collider_create(tw.world, &ball, &collider), DRAPE_OK);
        }
        for (int step = 0; step < 200; ++step) assert_int_equal(drape_world_step(tw.world, 0.001f), DRAPE_OK);
        assert_int_equal(drape_surface_get_positions(tw.world, surface, run ? with : without, 1200), DRAPE_OK);
        test_world_free(&tw);
    }
    assert_memory_equal(with, without, sizeof with);
}

/* Contact with colliders gives the same bytes on 1 and 3 threads (row bands of a 40 x 70 sheet). */
static void contact_is_deterministic_across_threads(void** state)
{
    (void)state;
    if (!test_threads_wanted()) {
        printf("  DRAPE_TEST_THREADS=0: the runs with the thread pool left out\n");
        skip();
    }
    static drape_real result[2][3 * 40 * 70];
    for (int run = 0; run < 2; ++run) {
        drape_task_pool* pool = NULL;
        drape_world_def wdef = drape_default_world_def();
        if (run == 1) {
            pool = drape_task_pool_create(2);
            assert_non_null(pool);
            drape_task_pool_attach(pool, &wdef);
        }
        test_world tw;
        assert_int_equal(test_world_make(&tw, &wdef), 0);
        drape_collider_def ball = drape_default_collider_def();
        ball.radius = 0.3f;
        drape_collider_id collider;
        assert_int_equal(drape_collider_create(tw.world, &ball, &collider), DRAPE_OK);
        drape_surface_def sdef = horizontal_sheet(40, 0.5, DRAPE_INTEGRATOR_EULER);
        sdef.resolution[1] = 70;
        sdef.size[1] = 1.5f;
        sdef.max_substeps = 1000;
        for (int a = 0; a < 3; ++a) sdef.material.metric[a] = 50;
        drape_surface_id surface;
        assert_int_equal(drape_surface_create(tw.world, &sdef, &surface), DRAPE_OK);
        for (int step = 1; step <= 100; ++step) {
            const drape_real t[3] = {(drape_real)(0.002 * step), 0, 0};
            assert_int_equal(drape_collider_set_pose(tw.world, collider, NULL, t), DRAPE_OK);
            assert_int_equal(drape_world_step(tw.world, 0.005f), DRAPE_OK);
        }
        assert_int_equal(drape_surface_get_positions(tw.world, surface, result[run], 3 * 40 * 70), DRAPE_OK);
        test_world_free(&tw);
        if (pool) drape_task_pool_destroy(pool);
    }
    assert_memory_equal(result[0], result[1], sizeof result[0]);
}

typedef struct logged {
    int count;
    int32_t last;
} logged;

/* The deepest any point of a grid edge (each cell's edges along k and l and its diagonal) lies
 * inside the collider, sampled at 17 points an edge (positive inside; 0 when none is). */
static double deepest_edge_point(const drape_collider_def* g, const drape_real* xyz, int32_t m, int32_t n)
{
    double deepest = 0;
    for (int32_t l = 0; l < n; ++l)
        for (int32_t k = 0; k < m; ++k) {
            const int32_t i = k + m * l;
            const int32_t others[3] = {k + 1 < m ? i + 1 : -1, l + 1 < n ? i + m : -1, k + 1 < m && l + 1 < n ? i + m + 1 : -1};
            for (int e = 0; e < 3; ++e) {
                if (others[e] < 0) continue;
                for (int j = 1; j < 16; ++j) {
                    const double f = j / 16.0;
                    double x[3];
                    for (int a = 0; a < 3; ++a)
                        x[a] = (1 - f) * (double)xyz[3 * i + a] + f * (double)xyz[3 * others[e] + a];
                    const double d = -distance(g, x);
                    deepest = d > deepest ? d : deepest;
                }
            }
        }
    return deepest;
}

/* [contact-60]: a 1.2 m sheet of 24 x 24 nodes dropped across a rod lying diagonally to its grid,
 * of radius 2/3 and 1/2 of the grid spacing (thinner than the gaps between nodes), with the game
 * preset at one step a frame: no node comes inside the rod in any frame and no edge passes through
 * it (before the edges' contact, src/contact_edges.h, the half-spacing rod went between the nodes
 * and the sheet fell to the floor), and the sheet stays draped over it, spread out. */
static void sheet_stays_on_a_thin_diagonal_rod(void** state)
{
    (void)state;
    const int32_t side = 24;
    const double size = 1.2, spacing = size / (side - 1), rod_y = 0.4;
    const double radii[2] = {2.0 / 3.0 * spacing, 0.5 * spacing};
    static drape_real xyz[3 * 24 * 24];
    for (int r = 0; r < 2; ++r) {
        drape_world_def wdef = drape_default_world_def();
        test_world tw;
        assert_int_equal(test_world_make(&tw, &wdef), 0);
        drape_collider_def rod = drape_default_collider_def();
        rod.shape = DRAPE_COLLIDER_CAPSULE;
        rod.a[0] = -1;
        rod.a[2] = -1;
        rod.b[0] = 1;
        rod.b[2] = 1;
        rod.a[1] = rod.b[1] = (drape_real)rod_y;
        rod.radius = (drape_real)radii[r];
        drape_collider_def floor = drape_default_collider_def();
        floor.shape = DRAPE_COLLIDER_PLANE;
        drape_collider_id rod_id, floor_id;
        assert_int_equal(drape_collider_create(tw.world, &rod, &rod_id), DRAPE_OK);
        assert_int_equal(drape_collider_create(tw.world, &floor, &floor_id), DRAPE_OK);
        drape_surface_def sdef = horizontal_sheet(side, rod_y + 0.5, DRAPE_INTEGRATOR_IMPLICIT);
        assert_int_equal(drape_surface_def_use_game_preset(&sdef), DRAPE_OK);
        sdef.size[0] = sdef.size[1] = (drape_real)size;
        sdef.origin[0] = sdef.origin[2] = (drape_real)(-size / 2);
        sdef.material.thickness = 0.002f;
        sdef.material.metric[0] = sdef.material.metric[2] = 2000;
        sdef.material.metric[1] = 1000;
        drape_surface_id surface;
        assert_int_equal(drape_surface_create(tw.world, &sdef, &surface), DRAPE_OK);
        double nearest_node = 1e300, deepest_edge = 0;
        const int frames = test_sanitized() ? 60 : 120;
        for (int frame = 0; frame < frames; ++frame) {
            assert_int_equal(drape_world_step(tw.world, (drape_real)(1.0 / 60)), DRAPE_OK);
            const double d = nearest(tw.world, surface, rod_id, side * side, xyz);
            nearest_node = d < nearest_node ? d : nearest_node;
            const double e = deepest_edge_point(&rod, xyz, side, side);
            deepest_edge = e > deepest_edge ? e : deepest_edge;
        }
        const int32_t middle = side / 2 + side * (side / 2);
        double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
        for (int32_t i = 0; i < side * side; ++i)
            for (int a = 0; a < 3; ++a) {
                lo[a] = (double)xyz[3 * i + a] < lo[a] ? (double)xyz[3 * i + a] : lo[a];
                hi[a] = (double)xyz[3 * i + a] > hi[a] ? (double)xyz[3 * i + a] : hi[a];
            }
        printf("  rod of radius %.3f m (%.2f spacings): nearest node %.4f m, deepest edge point %.4f m inside, "
               "middle node at y = %.3f, spread %.2f x %.2f m\n",
               radii[r], radii[r] / spacing, nearest_node, deepest_edge, (double)xyz[3 * middle + 1], hi[0] - lo[0],
               hi[2] - lo[2]);
        assert_true(nearest_node >= 0);
        assert_true(deepest_edge < 0.25 * radii[r]);
        /* Draped: the middle of the sheet on the rod, not on the floor, and not a ball. */
        assert_true((double)xyz[3 * middle + 1] > rod_y);
        assert_true(hi[0] - lo[0] > 0.5 * size && hi[2] - lo[2] > 0.5 * size);
        test_world_free(&tw);
    }
}

static int32_t inside_messages;
static void count_inside_message(int32_t severity, int32_t message, const char* text, void* user)
{
    (void)severity;
    (void)text;
    (void)user;
    if (message == DRAPE_MESSAGE_STARTS_INSIDE) inside_messages += 1;
}

/* [contact-60]: a sheet placed cutting through a sphere (its middle 15 cm inside) comes out over the
 * first frames, says so once, and never fails a step (the game preset at 1/60 s failed its first
 * step as "unstable", explicit Euler its second); a sheet placed within thickness steps as usual. */
static void sheet_placed_through_a_sphere_comes_out(void** state)
{
    (void)state;
    const int32_t side = 16;
    static drape_real xyz[3 * 16 * 16];
    for (int c = 0; c < 3; ++c) {
        drape_world_def wdef = drape_default_world_def();
        wdef.log = count_inside_message;
        inside_messages = 0;
        test_world tw;
        assert_int_equal(test_world_make(&tw, &wdef), 0);
        drape_collider_def ball = drape_default_collider_def();
        ball.radius = 0.2f;
        ball.center[1] = 0.4f;
        drape_collider_id ball_id;
        assert_int_equal(drape_collider_create(tw.world, &ball, &ball_id), DRAPE_OK);
        const int within = c == 2;
        drape_surface_def sdef = horizontal_sheet(side, within ? 0.4 + 0.2 + 0.5 * THICKNESS : 0.45,
                                                  c == 1 ? DRAPE_INTEGRATOR_EULER : DRAPE_INTEGRATOR_IMPLICIT);
        if (c != 1) assert_int_equal(drape_surface_def_use_game_preset(&sdef), DRAPE_OK);
        drape_surface_id surface;
        assert_int_equal(drape_surface_create(tw.world, &sdef, &surface), DRAPE_OK);
        const double dt = c == 1 ? 0.002 : 1.0 / 60;
        const int steps = (int)(0.5 / dt + 0.5);
        for (int step = 0; step < steps; ++step) assert_int_equal(drape_world_step(tw.world, (drape_real)dt), DRAPE_OK);
        const double d = nearest(tw.world, surface, ball_id, side * side, xyz);
        drape_surface_info info;
        assert_int_equal(drape_surface_get_info(tw.world, surface, &info), DRAPE_OK);
        printf("  %s: after 0.5 s the nearest node %.4f m from the sphere, %d steps taking nodes out, %d message(s)\n",
               within ? "game preset, placed within thickness" : (c == 1 ? "euler, placed through" : "game preset, placed through"),
               d, (int)info.inside_steps, (int)inside_messages);
        assert_true(d >= 0.9 * THICKNESS);
        assert_int_equal(info.failed_steps, 0);
        if (within) {
            assert_int_equal(info.inside_steps, 0);
            assert_int_equal(inside_messages, 0);
        } else {
            assert_true(info.inside_steps > 0);
            assert_int_equal(inside_messages, 1);
        }
        test_world_free(&tw);
    }
}

static void log_message(int32_t severity, int32_t message, const char* text, void* user)
{
    (void)severity;
    (void)text;
    logged* l = (logged*)user;
    l->count += 1;
    l->last = message;
}

/* Bad definitions and poses are refused with their error code and message, and change nothing. */
static void bad_colliders_are_refused(void** state)
{
    (void)state;
    logged l = {0, 0};
    drape_world_def wdef = drape_default_world_def();
    wdef.collider_capacity = 2;
    wdef.log = log_message;
    wdef.log_user = &l;
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    const drape_real nan = (drape_real)NAN;
    struct {
        int field;
        int32_t message;
    } cases[] = {
        {0, DRAPE_MESSAGE_COLLIDER_RADIUS},     {1, DRAPE_MESSAGE_COLLIDER_NORMAL},
        {2, DRAPE_MESSAGE_COLLIDER_NOT_FINITE}, {3, DRAPE_MESSAGE_COLLIDER_SEGMENT},
        {4, DRAPE_MESSAGE_COLLIDER_BOX},        {5, DRAPE_MESSAGE_COLLIDER_BOX},
        {6, DRAPE_MESSAGE_COLLIDER_FRICTION},   {7, DRAPE_MESSAGE_COLLIDER_SHAPE},
        {8, DRAPE_MESSAGE_COLLIDER_RADIUS},     {9, DRAPE_MESSAGE_COLLIDER_NOT_FINITE},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        drape_collider_def c = drape_default_collider_def();
        switch (cases[i].field) {
        case 0: c.radius = 0; break;
        case 1: c.shape = DRAPE_COLLIDER_PLANE; c.normal[1] = 2; break;
        case 2: c.center[2] = nan; break;
        case 3: c.shape = DRAPE_COLLIDER_CAPSULE; c.b[1] = 0; break;
        case 4: c.shape = DRAPE_COLLIDER_BOX; c.axes[1] = 1; break;
        case 5: c.shape = DRAPE_COLLIDER_BOX; c.half_extents[2] = 0; break;
        case 6: c.friction = -0.5f; break;
        case 7: c.shape = 4; break;
        case 8: c.shape = DRAPE_COLLIDER_CAPSULE; c.radius = -1; break;
        default: c.shape = DRAPE_COLLIDER_PLANE; c.point[0] = (drape_real)INFINITY; break;
        }
        drape_collider_id id = {7, 7, 7};
        l.count = 0;
        assert_int_equal(drape_collider_create(tw.world, &c, &id), DRAPE_ERROR_INVALID_ARGUMENT);
        assert_int_equal(id.index1, 0);
        assert_int_equal(l.count, 1);
        assert_int_equal(l.last, cases[i].message);
        size_t count = 9;
        assert_int_equal(drape_world_get_colliders(tw.world, NULL, 0, &count), DRAPE_OK);
        assert_int_equal(count, 0);
    }
    drape_collider_def zero;
    memset(&zero, 0, sizeof zero);
    drape_collider_id id;
    assert_int_equal(drape_collider_create(tw.world, &zero, &id), DRAPE_ERROR_INVALID_DEF);

    /* Capacity, handles, poses. */
    drape_collider_def c = drape_default_collider_def();
    drape_collider_id a, b, extra;
    assert_int_equal(drape_collider_create(tw.world, &c, &a), DRAPE_OK);
    assert_int_equal(drape_collider_create(tw.world, &c, &b), DRAPE_OK);
    assert_int_equal(drape_collider_create(tw.world, &c, &extra), DRAPE_ERROR_OUT_OF_MEMORY);
    assert_int_equal(l.last, DRAPE_MESSAGE_COLLIDER_CAPACITY_USED);
    assert_int_equal(drape_collider_destroy(tw.world, b), DRAPE_OK);
    assert_int_equal(drape_collider_is_valid(tw.world, b), 0);
    assert_int_equal(drape_collider_destroy(tw.world, b), DRAPE_ERROR_INVALID_HANDLE);
    assert_int_equal(l.last, DRAPE_MESSAGE_COLLIDER_HANDLE);
    const drape_real t[3] = {1, 2, 3};
    assert_int_equal(drape_collider_set_pose(tw.world, b, NULL, t), DRAPE_ERROR_INVALID_HANDLE);
    drape_collider_id foreign = a;
    foreign.world_tag = foreign.world_tag + 1;
    assert_int_equal(drape_collider_is_valid(tw.world, foreign), 0);
    assert_int_equal(drape_collider_set_pose(tw.world, foreign, NULL, t), DRAPE_ERROR_INVALID_HANDLE);
    drape_collider_id null_id;
    memset(&null_id, 0, sizeof null_id);
    assert_int_equal(drape_collider_destroy(tw.world, null_id), DRAPE_ERROR_INVALID_HANDLE);
    const drape_real reflection[9] = {-1, 0, 0, 0, 1, 0, 0, 0, 1};
    const drape_real skewed[9] = {1, 0.1f, 0, 0, 1, 0, 0, 0, 1};
    const drape_real bad_t[3] = {0, nan, 0};
    assert_int_equal(drape_collider_set_pose(tw.world, a, reflection, t), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(l.last, DRAPE_MESSAGE_COLLIDER_POSE);
    assert_int_equal(drape_collider_set_pose(tw.world, a, skewed, t), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(drape_collider_set_pose(tw.world, a, NULL, bad_t), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(drape_collider_set_pose(tw.world, a, NULL, NULL), DRAPE_ERROR_INVALID_ARGUMENT);
    drape_collider_def g;
    assert_int_equal(drape_collider_get_geometry(tw.world, a, &g), DRAPE_OK);
    assert_true(g.center[0] == 0 && g.center[1] == 0 && g.center[2] == 0);
    const drape_real quarter[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
    assert_int_equal(drape_collider_set_pose(tw.world, a, quarter, t), DRAPE_OK);
    assert_int_equal(drape_collider_get_geometry(tw.world, a, &g), DRAPE_OK);
    assert_true(g.center[0] == 1 && g.center[1] == 2 && g.center[2] == 3);
    size_t count = 0;
    drape_collider_id ids[4];
    assert_int_equal(drape_world_get_colliders(tw.world, ids, 4, &count), DRAPE_OK);
    assert_int_equal(count, 1);
    assert_true(drape_collider_is_valid(tw.world, ids[0]));
    assert_int_equal(drape_world_get_colliders(tw.world, NULL, 4, &count), DRAPE_ERROR_INVALID_ARGUMENT);

    /* The material's contact fields. */
    drape_surface_def sdef = drape_default_surface_def();
    sdef.material.thickness = 0;
    drape_surface_id surface;
    assert_int_equal(drape_surface_create(tw.world, &sdef, &surface), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(l.last, DRAPE_MESSAGE_MATERIAL_CONTACT);
    sdef = drape_default_surface_def();
    sdef.material.friction = -1;
    assert_int_equal(drape_surface_create(tw.world, &sdef, &surface), DRAPE_ERROR_INVALID_ARGUMENT);

    /* World capacity. */
    drape_world_def big = drape_default_world_def();
    big.collider_capacity = 5000;
    assert_int_equal(drape_world_memory_size(&big), 0);
    test_world_free(&tw);
}

/* A sleeping sheet on a box wakes when the box moves under it. */
static void moving_collider_wakes_sleeper(void** state)
{
    (void)state;
    drape_world_def wdef = drape_default_world_def();
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_collider_def floor = drape_default_collider_def();
    floor.shape = DRAPE_COLLIDER_PLANE;
    drape_collider_id collider;
    assert_int_equal(drape_collider_create(tw.world, &floor, &collider), DRAPE_OK);
    drape_surface_def sdef = horizontal_sheet(8, THICKNESS, DRAPE_INTEGRATOR_EULER);
    sdef.sleep_speed = 0.02f;
    drape_surface_id surface;
    assert_int_equal(drape_surface_create(tw.world, &sdef, &surface), DRAPE_OK);
    drape_surface_info info;
    for (int step = 0; step < 400; ++step) assert_int_equal(drape_world_step(tw.world, 0.001f), DRAPE_OK);
    assert_int_equal(drape_surface_get_info(tw.world, surface, &info), DRAPE_OK);
    assert_int_equal(info.asleep, 1);
    const drape_real up[3] = {0, 0.01f, 0};
    assert_int_equal(drape_collider_set_pose(tw.world, collider, NULL, up), DRAPE_OK);
    assert_int_equal(drape_world_step(tw.world, 0.001f), DRAPE_OK);
    assert_int_equal(drape_surface_get_info(tw.world, surface, &info), DRAPE_OK);
    assert_int_equal(info.asleep, 0);
    drape_real xyz[3 * 64];
    assert_true(nearest(tw.world, surface, collider, 64, xyz) >= 0.9 * THICKNESS);
    test_world_free(&tw);
}

/* Every shape, moving: it rises under a sheet lying on it, sliding sideways and (the box and the
 * capsule) turning about y; every node keeps outside at every step. */
static void moving_shapes_keep_nodes_outside(void** state)
{
    (void)state;
    for (int32_t shape = DRAPE_COLLIDER_PLANE; shape <= DRAPE_COLLIDER_BOX; ++shape) {
        drape_world_def wdef = drape_default_world_def();
        test_world tw;
        assert_int_equal(test_world_make(&tw, &wdef), 0);
        drape_collider_def cdef = shape_def(shape);
        drape_collider_id collider;
        assert_int_equal(drape_collider_create(tw.world, &cdef, &collider), DRAPE_OK);
        const double top = shape == DRAPE_COLLIDER_PLANE ? 0 : (shape == DRAPE_COLLIDER_BOX ? 0.2 : 0.3);
        drape_surface_def sdef = horizontal_sheet(15, top + 0.1, DRAPE_INTEGRATOR_EULER);
        drape_surface_id surface;
        assert_int_equal(drape_surface_create(tw.world, &sdef, &surface), DRAPE_OK);
        drape_real xyz[3 * 15 * 15];
        double lowest = 1e300;
        for (int step = 1; step <= 300; ++step) {
            const double t = 0.005 * step, lift = step > 100 ? 0.5 * (t - 0.5) : 0;
            const double angle = step > 100 ? 0.8 * (t - 0.5) : 0;
            const drape_real rotation[9] = {(drape_real)cos(angle), 0, (drape_real)sin(angle), 0, 1, 0,
                                            (drape_real)-sin(angle), 0, (drape_real)cos(angle)};
            const drape_real translation[3] = {(drape_real)(0.3 * lift), (drape_real)lift, 0};
            const int turns = shape == DRAPE_COLLIDER_BOX || shape == DRAPE_COLLIDER_CAPSULE;
            assert_int_equal(drape_collider_set_pose(tw.world, collider, turns ? rotation : NULL, translation), DRAPE_OK);
            assert_int_equal(drape_world_step(tw.world, 0.005f), DRAPE_OK);
            const double d = nearest(tw.world, surface, collider, 15 * 15, xyz);
            lowest = d < lowest ? d : lowest;
        }
        if (lowest < 0.9 * THICKNESS) fprintf(stderr, "moving shape %d: nearest %g\n", (int)shape, lowest);
        assert_true(lowest >= 0.9 * THICKNESS);
        test_world_free(&tw);
    }
}

/* Issue [hostile-2] row 3: a box turning half a turn about its own centre within one step (2 or 4
 * substeps) leaves a sheet resting on the floor under it as it was. Interpolated entry by entry,
 * the box's axes shrank to nothing at the half step: euler failed "unstable" and implicit threw
 * the sheet metres away. The box turns about x, its centre off the world origin: turned about the
 * origin instead, the box would dip 0.1 m into the sheet midway. */
static double half_turn_disturbance(int32_t integrator, int32_t substeps, int turn)
{
    drape_world_def wdef = drape_default_world_def();
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_collider_def floor = drape_default_collider_def();
    floor.shape = DRAPE_COLLIDER_PLANE;
    drape_collider_def box = drape_default_collider_def();
    box.shape = DRAPE_COLLIDER_BOX;
    const double centre[3] = {0.2, 0.3, 0.1};
    for (int a = 0; a < 3; ++a) box.center[a] = (drape_real)centre[a];
    box.half_extents[0] = 0.3f;
    box.half_extents[1] = 0.1f;
    box.half_extents[2] = 0.2f;
    drape_collider_id floor_id, box_id;
    assert_int_equal(drape_collider_create(tw.world, &floor, &floor_id), DRAPE_OK);
    assert_int_equal(drape_collider_create(tw.world, &box, &box_id), DRAPE_OK);
    drape_surface_def sdef = horizontal_sheet(12, THICKNESS, integrator);
    sdef.substeps = substeps;
    drape_surface_id surface;
    assert_int_equal(drape_surface_create(tw.world, &sdef, &surface), DRAPE_OK);
    const drape_real dt = integrator == DRAPE_INTEGRATOR_IMPLICIT ? (drape_real)(1.0 / 60) : 0.002f;
    for (int step = 0; step < 20; ++step) assert_int_equal(drape_world_step(tw.world, dt), DRAPE_OK);
    drape_real before[3 * 144], after[3 * 144];
    assert_int_equal(drape_surface_get_positions(tw.world, surface, before, 3 * 144), DRAPE_OK);
    /* Half a turn about x through the centre: x -> R x + c - R c. */
    const drape_real half_turn[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};
    const drape_real shift[3] = {0, (drape_real)(2 * centre[1]), (drape_real)(2 * centre[2])};
    if (turn) assert_int_equal(drape_collider_set_pose(tw.world, box_id, half_turn, shift), DRAPE_OK);
    for (int step = 0; step < 3; ++step) assert_int_equal(drape_world_step(tw.world, dt), DRAPE_OK);
    assert_int_equal(drape_surface_get_positions(tw.world, surface, after, 3 * 144), DRAPE_OK);
    double worst = 0;
    for (int i = 0; i < 3 * 144; ++i) {
        const double d = fabs((double)after[i] - (double)before[i]);
        worst = d > worst ? d : worst;
    }
    drape_collider_def g;
    assert_int_equal(drape_collider_get_geometry(tw.world, box_id, &g), DRAPE_OK);
    for (int a = 0; a < 3; ++a) assert_float_equal(g.center[a], centre[a], 1e-6);
    if (turn) assert_float_equal(g.axes[4], -1, 1e-6);
    test_world_free(&tw);
    return worst;
}

static void half_turn_in_one_step_leaves_cloth_under_it(void** state)
{
    (void)state;
    const int32_t integrators[2] = {DRAPE_INTEGRATOR_EULER, DRAPE_INTEGRATOR_IMPLICIT};
    for (int i = 0; i < 2; ++i)
        for (int32_t substeps = 2; substeps <= 4; substeps += 2) {
            const double still = half_turn_disturbance(integrators[i], substeps, 0);
            const double turned = half_turn_disturbance(integrators[i], substeps, 1);
            print_message("  integrator %d, %d substeps: the sheet moved %.3g m with the box still, %.3g m with it turning\n",
                          (int)integrators[i], (int)substeps, still, turned);
            assert_true(turned <= still + 1e-6);
        }
}

/* Issue [hostile-2] row 9: a pose's rotation must be orthonormal within DRAPE_ROTATION_TOLERANCE
 * (a scale of 1.0004 or a shear of 0.0009 used to pass the 1e-3 test), and the placed shape must
 * lie within DRAPE_MAX_COORDINATE (a centre of 1e7 moved by 1e7 used to end at 2e7). A refused
 * pose changes nothing. */
static void poses_are_rigid_and_within_the_coordinate_limit(void** state)
{
    (void)state;
    logged l = {0, 0};
    drape_world_def wdef = drape_default_world_def();
    wdef.log = log_message;
    wdef.log_user = &l;
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_collider_def box = drape_default_collider_def();
    box.shape = DRAPE_COLLIDER_BOX;
    /* The whole box within the limit ([hostile-2] row 4): its face at 1e7 - 0.5. */
    box.center[0] = (drape_real)(DRAPE_MAX_COORDINATE - 1);
    drape_collider_id id;
    assert_int_equal(drape_collider_create(tw.world, &box, &id), DRAPE_OK);
    const drape_real none[3] = {0, 0, 0};
    const drape_real scaled[9] = {1.0004f, 0, 0, 0, 1, 0, 0, 0, 1};
    const drape_real sheared[9] = {1, 0.0009f, 0, 0, 1, 0, 0, 0, 1};
    const drape_real barely[9] = {1 + (drape_real)(0.4 * DRAPE_ROTATION_TOLERANCE), 0, 0, 0, 1, 0, 0, 0, 1};
    drape_collider_def g0, g;
    assert_int_equal(drape_collider_get_geometry(tw.world, id, &g0), DRAPE_OK);
    assert_int_equal(drape_collider_set_pose(tw.world, id, scaled, none), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(l.last, DRAPE_MESSAGE_COLLIDER_POSE);
    assert_int_equal(drape_collider_set_pose(tw.world, id, sheared, none), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(l.last, DRAPE_MESSAGE_COLLIDER_POSE);
    const drape_real far[3] = {(drape_real)DRAPE_MAX_COORDINATE, 0, 0};
    l.last = 0;
    assert_int_equal(drape_collider_set_pose(tw.world, id, NULL, far), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(l.last, DRAPE_MESSAGE_COORDINATE_RANGE);
    /* Half a turn about y brings the centre to -1e7, and the translation then past the limit. */
    const drape_real half_turn[9] = {-1, 0, 0, 0, 1, 0, 0, 0, -1};
    const drape_real back[3] = {(drape_real)(-0.5 * DRAPE_MAX_COORDINATE), 0, 0};
    assert_int_equal(drape_collider_set_pose(tw.world, id, half_turn, back), DRAPE_ERROR_INVALID_ARGUMENT);
    assert_int_equal(l.last, DRAPE_MESSAGE_COORDINATE_RANGE);
    assert_int_equal(drape_collider_get_geometry(tw.world, id, &g), DRAPE_OK);
    assert_memory_equal(&g, &g0, sizeof g);
    assert_int_equal(drape_collider_set_pose(tw.world, id, half_turn, none), DRAPE_OK);
    const drape_real inwards[3] = {-100, 0, 0};
    assert_int_equal(drape_collider_set_pose(tw.world, id, barely, inwards), DRAPE_OK);
    assert_int_equal(drape_collider_destroy(tw.world, id), DRAPE_OK);
    box.center[0] = 0;
    assert_int_equal(drape_collider_create(tw.world, &box, &id), DRAPE_OK);
    /* Float rotations made of sines and cosines pass, whatever the angles. */
    uint64_t seed = 3;
    for (int i = 0; i < 200; ++i) {
        const double a = 3.2 * test_random(&seed), b = 3.2 * test_random(&seed), c = 3.2 * test_random(&seed);
        const double rz[9] = {cos(a), -sin(a), 0, sin(a), cos(a), 0, 0, 0, 1};
        const double rx[9] = {1, 0, 0, 0, cos(b), -sin(b), 0, sin(b), cos(b)};
        const double ry[9] = {cos(c), 0, sin(c), 0, 1, 0, -sin(c), 0, cos(c)};
        double m[9], r[9];
        drape_real rf[9];
        for (int j = 0; j < 9; ++j) m[j] = rx[3 * (j / 3)] * rz[j % 3] + rx[3 * (j / 3) + 1] * rz[3 + j % 3] + rx[3 * (j / 3) + 2] * rz[6 + j % 3];
        for (int j = 0; j < 9; ++j) r[j] = ry[3 * (j / 3)] * m[j % 3] + ry[3 * (j / 3) + 1] * m[3 + j % 3] + ry[3 * (j / 3) + 2] * m[6 + j % 3];
        for (int j = 0; j < 9; ++j) rf[j] = (drape_real)r[j];
        assert_int_equal(drape_collider_set_pose(tw.world, id, rf, none), DRAPE_OK);
    }
    test_world_free(&tw);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(bad_colliders_are_refused),
        cmocka_unit_test(far_collider_changes_nothing),
        cmocka_unit_test(dropped_sheet_stays_outside_every_shape),
        cmocka_unit_test(inclined_plane_obeys_coulomb),
        cmocka_unit_test(fast_sphere_pushes_hanging_sheet),
        cmocka_unit_test(sheet_stays_on_a_thin_diagonal_rod),
        cmocka_unit_test(sheet_placed_through_a_sphere_comes_out),
        cmocka_unit_test(moving_floor_carries_sheet),
        cmocka_unit_test(moving_shapes_keep_nodes_outside),
        cmocka_unit_test(moving_collider_wakes_sleeper),
        cmocka_unit_test(contact_is_deterministic_across_threads),
        cmocka_unit_test(half_turn_in_one_step_leaves_cloth_under_it),
        cmocka_unit_test(poses_are_rigid_and_within_the_coordinate_limit),
    };
    return cmocka_run_group_tests_name("colliders", tests, NULL, NULL);
}
