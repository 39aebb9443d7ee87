/* Self-collision (docs/self-collision.md): a sheet piling onto a floor, the crumpled scene and a sheet
 * folded over a rod whose halves are pushed together never have two triangles that share no node
 * cross after a step (tests/crossings.h counts them after every step), and their layers touch at
 * about the self-collision distance; the same runs without self-collision do cross, so the count
 * can fail. Also: off costs nothing (the dumps of the sample scenes do not change: checked by
 * hand against main), the scene keys, the def checks, and thread counts give the same bytes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>

#include <cmocka.h>

#include "crossings.h"
#include "support.h"
#include "task_pool.h"

#include <drape/drape_scene.h>

/* ---- colliders as custom effects: a floor y >= 0 and a rod along z ---- */

/* A custom effect sees the surface's local positions (relative to drape_surface_info.origin), so
 * the obstacles are placed in that frame once the surface exists (the cloth never travels far
 * enough here for the frame to move). */
typedef struct obstacle {
    int rod;             ///< 0: the floor y >= floor (local); 1: a rod (infinite cylinder along z)
    double center[2];    ///< rod: x, y of its axis, local
    double floor;        ///< floor: its height, local
    double radius;       ///< rod: radius (plus the thickness the cloth keeps from it)
    double friction;     ///< tangential velocity kept per substep in contact: 1 - friction
} obstacle;

static void obstacle_effect(drape_effect_state* state, void* user)
{
    const obstacle* o = (const obstacle*)user;
    if (state->phase != DRAPE_EFFECT_PHASE_CONSTRAIN) return;
    for (int32_t i = 0; i < state->node_count; ++i) {
        double nx = 0, ny = 1, depth;
        if (!o->rod) {
            depth = o->floor - (double)state->y[i];
        } else {
            const double dx = (double)state->x[i] - o->center[0], dy = (double)state->y[i] - o->center[1];
            const double r = sqrt(dx * dx + dy * dy);
            if (r <= 0) continue;
            nx = dx / r, ny = dy / r;
            depth = o->radius - r;
        }
        if (depth <= 0) continue;
        state->x[i] += (drape_real)(depth * nx);
        state->y[i] += (drape_real)(depth * ny);
        drape_real* v[3] = {state->vx, state->vy, state->vz};
        drape_real* w[3] = {state->wx, state->wy, state->wz};
        const double vn = (double)state->vx[i] * nx + (double)state->vy[i] * ny;
        const double normal[3] = {nx, ny, 0};
        for (int a = 0; a < 3; ++a) {
            double va = (double)v[a][i] - (vn < 0 ? vn * normal[a] : 0);
            va = normal[a] != 0 ? va : va * (1 - o->friction);
            /* Verlet's half-step velocity takes the same change (it differs from v by a h / 2). */
            if (w[0]) w[a][i] += (drape_real)(va - (double)v[a][i]);
            v[a][i] = (drape_real)va;
        }
    }
}

/* ---- a run that counts crossings after every step ---- */

typedef struct run_result {
    long max_crossings;       ///< most crossing pairs after any one step
    long steps_with_crossings;
    crossing_report last;     ///< of the final state
    long most_close;          ///< most nodes within 1.5 distance of another layer after any step
    double closest;           ///< smallest node-triangle distance after any step (where measured)
    long rollbacks;           ///< nodes the fail-safe put back, summed over the steps
    long contacts;            ///< contacts of the last step
    int32_t failed;           ///< steps that did not return DRAPE_OK
    double lowest;            ///< smallest world y of any node after any step
    uint64_t digest;          ///< FNV-1a of the final positions' and velocities' bytes
    int32_t overloaded;       ///< steps whose self-collision ran out of its work budget
} run_result;

static uint64_t fnv1a(uint64_t hash, const void* data, size_t count)
{
    const unsigned char* bytes = (const unsigned char*)data;
    for (size_t i = 0; i < count; ++i) hash = (hash ^ bytes[i]) * UINT64_C(0x100000001b3);
    return hash;
}

typedef void before_step_fn(drape_world* world, drape_surface_id id, int64_t step, void* user);

/* Steps the surface, counting crossings after every step; with until_crossing, stops after the
 * first step that has some. */
static run_result run_counting_until(drape_world* world, drape_surface_id id, drape_real dt, int64_t steps,
                                     double distance, before_step_fn* before, void* user, int until_crossing)
{
    run_result r;
    memset(&r, 0, sizeof r);
    r.closest = INFINITY;
    r.lowest = INFINITY;
    drape_surface_info info;
    assert_int_equal(drape_surface_get_info(world, id, &info), DRAPE_OK);
    const int32_t m = info.resolution[0], n = info.resolution[1];
    drape_real* xyz = (drape_real*)malloc(sizeof(drape_real) * 3 * (size_t)(m * n));
    for (int64_t step = 0; step < steps; ++step) {
        if (before) before(world, id, step, user);
        if (drape_world_step(world, dt) != DRAPE_OK) r.failed += 1;
        assert_int_equal(drape_surface_get_positions(world, id, xyz, 3 * (size_t)(m * n)), DRAPE_OK);
        assert_int_equal(drape_surface_get_info(world, id, &info), DRAPE_OK);
        r.rollbacks += info.self_rollbacks;
        for (int32_t i = 0; i < m * n; ++i) r.lowest = (double)xyz[3 * i + 1] < r.lowest ? (double)xyz[3 * i + 1] : r.lowest;
        r.contacts = info.self_contacts;
        const int last = step == steps - 1;
        /* Distances after every step on small grids, else at the end (they need a wider broad phase). */
        const int measure = last || m * n <= 1000;
        const crossing_report c = crossing_count(m, n, xyz, measure ? 3 * distance : 0, 1.5 * distance);
        if (c.crossings > r.max_crossings) r.max_crossings = c.crossings;
        if (measure && c.close_nodes > r.most_close) r.most_close = c.close_nodes;
        if (measure && c.min_distance < r.closest) r.closest = c.min_distance;
        r.steps_with_crossings += c.crossings > 0;
        if (last || (until_crossing && c.crossings > 0)) r.last = c;
        if (until_crossing && c.crossings > 0) break;
    }
    r.overloaded = info.self_overloaded_steps;
    r.digest = fnv1a(UINT64_C(0xcbf29ce484222325), xyz, sizeof(drape_real) * 3 * (size_t)(m * n));
    assert_int_equal(drape_surface_get_velocities(world, id, xyz, 3 * (size_t)(m * n)), DRAPE_OK);
    r.digest = fnv1a(r.digest, xyz, sizeof(drape_real) * 3 * (size_t)(m * n));
    free(xyz);
    return r;
}

static run_result run_counting(drape_world* world, drape_surface_id id, drape_real dt, int64_t steps, double distance,
                               before_step_fn* before, void* user)
{
    return run_counting_until(world, id, dt, steps, distance, before, user, 0);
}

static void print_result(const char* name, int on, const run_result* r, double distance)
{
    printf("  %s, self_collision %s: max crossings %ld (%ld steps with any), final %ld; final closest node-triangle "
           "%.4g (distance %.4g), %ld nodes within 1.5 distance (most over the run %ld, closest %.4g), %ld rolled back, "
           "%d failed steps\n",
           name, on ? "on" : "off", r->max_crossings, r->steps_with_crossings, r->last.crossings, r->last.min_distance,
           distance, r->last.close_nodes, r->most_close, r->closest, r->rollbacks, r->failed);
}

/* ---- 1. a sheet released just above the ground piles onto itself ---- */

static drape_surface_def pile_def(int on, int integrator)
{
    drape_surface_def def = drape_default_surface_def();
    def.resolution[0] = 24;
    def.resolution[1] = 24;
    def.size[0] = 1;
    def.size[1] = 1;
    /* Upright, leaning a little, its lower border 2 cm above the floor. */
    def.origin[0] = -0.5f;
    def.origin[1] = 0.02f;
    def.axis1[0] = 1, def.axis1[1] = 0, def.axis1[2] = 0;
    def.axis2[0] = 0, def.axis2[1] = 0.9950042f, def.axis2[2] = 0.0998334f;
    def.material.metric[0] = def.material.metric[1] = def.material.metric[2] = 200;
    def.material.curvature[0] = def.material.curvature[1] = def.material.curvature[2] = 0.0005f;
    def.material.damping = 0.02f;
    def.integrator = integrator;
    def.substeps = DRAPE_SUBSTEPS_AUTO;
    def.max_substeps = 512;
    def.sleep_speed = 0;
    def.self_collision = on;
    return def;
}

/* How a pile runs: its floor a custom effect (the default) or a plane collider of the world, and
 * optionally with tethers to a pinned upper corner. */
typedef struct pile_options {
    int collider;   ///< 1: a drape_collider plane y = 0 instead of the custom effect
    int tethers;    ///< 1: tethers on, the upper left corner pinned
    int steps;      ///< steps of 1/60 s (0: 90)
} pile_options;

static run_result run_pile_with(int on, int integrator, int threads, const pile_options* options)
{
    obstacle floor_effect = {0, {0, 0}, 0, 0, 0.5};
    drape_world_def wdef = drape_default_world_def();
    drape_task_pool* pool = NULL;
    if (threads > 0) {
        pool = drape_task_pool_create(threads);
        assert_non_null(pool);
        drape_task_pool_attach(pool, &wdef);
    }
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_def def = pile_def(on, integrator);
    if (options->collider) {
        drape_collider_def plane = drape_default_collider_def();
        plane.shape = DRAPE_COLLIDER_PLANE;
        plane.normal[0] = 0, plane.normal[1] = 1, plane.normal[2] = 0;
        plane.friction = 0.5f;
        drape_collider_id collider;
        assert_int_equal(drape_collider_create(tw.world, &plane, &collider), DRAPE_OK);
    } else {
        def.effect = obstacle_effect;
        def.effect_user = &floor_effect;
    }
    def.tethers = options->tethers;
    drape_surface_id id;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    if (options->tethers) {
        drape_pin_def pin = drape_default_pin_def();
        pin.node[0] = 0;
        pin.node[1] = def.resolution[1] - 1;
        assert_int_equal(drape_surface_add_pin(tw.world, id, &pin), DRAPE_OK);
    }
    drape_surface_info info;
    assert_int_equal(drape_surface_get_info(tw.world, id, &info), DRAPE_OK);
    floor_effect.floor = 0 - info.origin[1];
    const int steps = options->steps > 0 ? options->steps : 90;
    const run_result r = run_counting(tw.world, id, (drape_real)(1.0 / 60), steps, 0.01, NULL, NULL);
    test_world_free(&tw);
    if (pool) drape_task_pool_destroy(pool);
    return r;
}

static run_result run_pile(int on, int integrator, int threads)
{
    const pile_options plain = {0, 0, 0};
    return run_pile_with(on, integrator, threads, &plain);
}

static void pile_never_crosses(void** state)
{
    (void)state;
    const int integrators[3] = {DRAPE_INTEGRATOR_EULER, DRAPE_INTEGRATOR_VERLET, DRAPE_INTEGRATOR_SEMI_IMPLICIT};
    const char* names[3] = {"pile euler", "pile verlet", "pile semi-implicit"};
    for (int k = 0; k < 3; ++k) {
        const run_result off = run_pile(0, integrators[k], 0);
        const run_result on = run_pile(1, integrators[k], 0);
        print_result(names[k], 0, &off, 0.01);
        print_result(names[k], 1, &on, 0.01);
        assert_true(off.max_crossings > 0);
        assert_int_equal(on.max_crossings, 0);
        assert_int_equal(on.failed, 0);
        assert_int_equal(on.overloaded, 0);
        /* The layers touch: nodes rest at about the distance from other layers, none far inside it. */
        assert_true(on.last.close_nodes > 20);
        assert_true(on.last.min_distance > 0.3 * 0.01);
    }
}

/* A pile on a plane collider of the world, off and on: off crosses, on never does and fails no step,
 * and the collider's contract (every node at least 0.9 thickness above the plane) holds after the
 * self-collision pass too. Returns the run with self-collision on. */
static run_result pile_on_collider(const char* name, int integrator, const pile_options* options)
{
    const run_result off = run_pile_with(0, integrator, 0, options);
    const run_result on = run_pile_with(1, integrator, 0, options);
    print_result(name, 0, &off, 0.01);
    print_result(name, 1, &on, 0.01);
    printf("  lowest node: %.5g (off), %.5g (on); thickness 0.01\n", off.lowest, on.lowest);
    assert_true(off.max_crossings > 0);
    assert_int_equal(on.max_crossings, 0);
    assert_int_equal(on.failed, 0);
    assert_int_equal(on.overloaded, 0); /* a pile costs much, but stays inside the work budget */
    assert_true(on.lowest >= 0.9 * 0.01);
    return on;
}

/* The pile with the implicit integrator at one step of 1/60 s (one substep). */
static void pile_implicit_on_collider(void** state)
{
    (void)state;
    const pile_options collider = {1, 0, 0};
    const run_result on = pile_on_collider("pile implicit on a collider", DRAPE_INTEGRATOR_IMPLICIT, &collider);
    assert_true(on.last.close_nodes > 20);
}

/* The pile with tethers to a pinned corner (Euler, auto substeps). */
static void pile_with_tethers(void** state)
{
    (void)state;
    const pile_options tethered = {1, 1, 0};
    (void)pile_on_collider("pile with tethers", DRAPE_INTEGRATOR_EULER, &tethered);
}

/* ---- 2. the crumpled cloth ---- */

static drape_scene* load_scene(const char* path, void** workspace)
{
    size_t length = 0;
    char* text = test_read_file(path, &length, 0);
    assert_non_null(text);
    size_t bytes = 0;
    assert_int_equal(drape_scene_workspace_size(text, length, &bytes, NULL), DRAPE_SCENE_OK);
    *workspace = malloc(bytes);
    drape_scene* scene = (drape_scene*)malloc(sizeof *scene);
    assert_int_equal(drape_scene_parse(text, length, *workspace, bytes, scene, NULL), DRAPE_SCENE_OK);
    free(text);
    return scene;
}

/* The crumpled scene built in a block of its own, self-collision on or off, with a log callback. */
typedef struct crumpled_world {
    drape_scene* scene;
    void* workspace;
    void* memory;
    drape_world* world;
    drape_surface_id id;
} crumpled_world;

static crumpled_world build_crumpled(int on, drape_log_fn* log, void* log_user)
{
    crumpled_world c;
    c.scene = load_scene("samples/scenes/crumpled.json", &c.workspace);
    assert_int_equal(c.scene->surface_def.self_collision, 1); /* the scene turns it on */
    c.scene->surface_def.self_collision = on;
    c.scene->world_def.log = log;
    c.scene->world_def.log_user = log_user;
    const size_t bytes = drape_world_memory_size(&c.scene->world_def);
    c.memory = NULL;
    assert_int_equal(posix_memalign(&c.memory, DRAPE_MEMORY_ALIGNMENT, bytes), 0);
    c.world = NULL;
    assert_int_equal(drape_scene_build(c.scene, c.memory, bytes, &c.world, &c.id, NULL), DRAPE_SCENE_OK);
    return c;
}

static void destroy_crumpled(crumpled_world* c)
{
    drape_world_destroy(c->world);
    free(c->memory);
    free(c->scene);
    free(c->workspace);
}

static run_result run_crumpled(int on, int64_t iterations)
{
    crumpled_world c = build_crumpled(on, NULL, NULL);
    const double distance = (double)c.scene->surface_def.material.thickness;
    /* Without self-collision, only until the first crossing: it shows the check can fail. */
    const run_result r = run_counting_until(c.world, c.id, c.scene->time_step, iterations, distance, NULL, NULL, !on);
    destroy_crumpled(&c);
    return r;
}

static void crumpled_never_crosses(void** state)
{
    (void)state;
    /* The sheet first folds onto itself at about iteration 9600 (without self-collision the
     * crossings start there). DRAPE_CRUMPLED_ITERATIONS=20000 checks the whole run (minutes). */
    const char* env = getenv("DRAPE_CRUMPLED_ITERATIONS");
    /* In the sanitizer build (test_sanitized) the first 1200 iterations exercise the pass, without the folds. */
    const int64_t iterations = env ? atol(env) : (test_sanitized() ? 1200 : 10500);
    const run_result off = run_crumpled(0, iterations);
    const run_result on = run_crumpled(1, iterations);
    print_result("crumpled", 0, &off, 0.01);
    print_result("crumpled", 1, &on, 0.01);
    if (iterations < 10000) return; /* no fold yet */
    assert_true(off.max_crossings > 0);
    assert_int_equal(on.max_crossings, 0);
    assert_int_equal(on.failed, 0);
    assert_int_equal(on.overloaded, 0);
    assert_true(on.last.close_nodes > 0);
}

/* ---- the work budget ---- */

static void count_overload(int32_t severity, int32_t message, const char* text, void* user)
{
    (void)text;
    if (severity == DRAPE_LOG_WARNING && message == DRAPE_MESSAGE_SELF_COLLISION_OVERLOADED) *(int*)user += 1;
}

/* The crumpled scene at a time step of 5 s (found by the scene fuzzer, where one step took 7
 * minutes): the explicit step flings the pushed borders some 250 m across the sheet, and every box
 * of the swept borders overlaps every other. The step ends within the work budget
 * (src/self_collision.h), says so in its counter and its log, and still leaves no crossing. */
static void a_step_across_itself_stays_within_its_budget(void** state)
{
    (void)state;
    int warnings = 0;
    crumpled_world c = build_crumpled(1, count_overload, &warnings);
    const run_result r = run_counting(c.world, c.id, (drape_real)5.001, 1, 0.01, NULL, NULL);
    printf("  one step of 5.001 s: %d overloaded, %d warnings, %ld crossings, %ld nodes rolled back\n", r.overloaded,
           warnings, r.max_crossings, r.rollbacks);
    assert_int_equal(r.failed, 0);
    assert_int_equal(r.overloaded, 1);
    assert_int_equal(warnings, 1);
    assert_int_equal(r.max_crossings, 0);
    destroy_crumpled(&c);
}

/* ---- 3. a sheet folded over a rod, its halves pushed together ---- */

typedef struct rod_push {
    int32_t m, n;
    int64_t from;
    drape_real force;
} rod_push;

static void push_halves(drape_world* world, drape_surface_id id, int64_t step, void* user)
{
    const rod_push* p = (const rod_push*)user;
    if (step != p->from) return;
    /* The two free borders (columns 0 and m - 1 hang on either side) pushed towards each other. */
    for (int32_t l = 0; l < p->n; ++l)
        for (int side = 0; side < 2; ++side) {
            drape_force_def f = drape_default_force_def();
            f.node[0] = side ? p->m - 1 : 0;
            f.node[1] = l;
            f.force[0] = side ? -p->force : p->force;
            f.from = p->from;
            assert_int_equal(drape_surface_add_force(world, id, &f), DRAPE_OK);
        }
}

static run_result run_rod(int on)
{
    obstacle rod = {1, {0, 0.5}, 0, 0.06 + 0.01, 0.3};
    drape_world_def wdef = drape_default_world_def();
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_def def = drape_default_surface_def();
    def.resolution[0] = 30;
    def.resolution[1] = 12;
    def.size[0] = 1.2f;
    def.size[1] = 0.5f;
    def.origin[0] = -0.6f, def.origin[1] = 0.58f, def.origin[2] = -0.25f;
    def.axis1[0] = 1, def.axis1[1] = 0, def.axis1[2] = 0;
    def.axis2[0] = 0, def.axis2[1] = 0, def.axis2[2] = 1;
    def.material.metric[0] = def.material.metric[1] = def.material.metric[2] = 300;
    def.material.curvature[0] = def.material.curvature[1] = def.material.curvature[2] = 0.001f;
    def.material.damping = 0.05f;
    def.substeps = DRAPE_SUBSTEPS_AUTO;
    def.max_substeps = 512;
    def.sleep_speed = 0;
    def.self_collision = on;
    def.effect = obstacle_effect;
    def.effect_user = &rod;
    drape_surface_id id;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    drape_surface_info info;
    assert_int_equal(drape_surface_get_info(tw.world, id, &info), DRAPE_OK);
    rod.center[0] = 0 - info.origin[0];
    rod.center[1] = 0.5 - info.origin[1];
    rod_push push = {30, 12, 40, 0.004f};
    const run_result r = run_counting(tw.world, id, (drape_real)(1.0 / 60), 150, 0.01, push_halves, &push);
    test_world_free(&tw);
    return r;
}

static void rod_fold_never_crosses(void** state)
{
    (void)state;
    const run_result off = run_rod(0);
    const run_result on = run_rod(1);
    print_result("rod", 0, &off, 0.01);
    print_result("rod", 1, &on, 0.01);
    assert_true(off.max_crossings > 0);
    assert_int_equal(on.max_crossings, 0);
    assert_int_equal(on.failed, 0);
    /* The halves met: many nodes at about the distance from the other half, none far inside it. */
    assert_true(on.most_close > 30);
    assert_true(on.closest > 0.3 * 0.01);
}

/* ---- the rest of the contract ---- */

/* Final positions and velocities byte for byte at 0, 1 and 3 extra threads: Euler on the custom
 * floor, implicit on the collider. */
static void threads_give_the_same_bytes(void** state)
{
    (void)state;
    if (!test_threads_wanted()) {
        printf("  DRAPE_TEST_THREADS=0: the runs with the thread pool left out\n");
        skip();
    }
    const pile_options plain = {0, 0, 40}, collider = {1, 0, 40};
    const int integrators[2] = {DRAPE_INTEGRATOR_EULER, DRAPE_INTEGRATOR_IMPLICIT};
    for (int k = 0; k < 2; ++k) {
        const pile_options* options = k == 0 ? &plain : &collider;
        const run_result none = run_pile_with(1, integrators[k], 0, options);
        for (int threads = 1; threads <= 3; threads += 2) {
            const run_result some = run_pile_with(1, integrators[k], threads, options);
            assert_true(none.digest == some.digest);
            assert_int_equal(none.rollbacks, some.rollbacks);
            assert_int_equal(none.contacts, some.contacts);
        }
        assert_true(none.contacts > 0);
    }
}

static void defs_and_keys(void** state)
{
    (void)state;
    drape_material mat = drape_default_material();
    assert_true(mat.thickness == (drape_real)0.01);
    assert_true(mat.friction == (drape_real)0.3);
    drape_surface_def def = drape_default_surface_def();
    assert_int_equal(def.self_collision, 0);
    drape_world_def wdef = drape_default_world_def();
    test_world tw;
    assert_int_equal(test_world_make(&tw, &wdef), 0);
    drape_surface_id id;
    def.self_collision = 2;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_ERROR_INVALID_ARGUMENT);
    def.self_collision = 1;
    def.material.thickness = 0;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_ERROR_INVALID_ARGUMENT);
    def.material.thickness = 0.01f;
    def.material.friction = -1;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_ERROR_INVALID_ARGUMENT);
    def.material.friction = 0.3f;
    assert_int_equal(drape_surface_create(tw.world, &def, &id), DRAPE_OK);
    /* A flat sheet at rest in no gravity: no contact, nothing moves. */
    drape_world_set_gravity(tw.world, (drape_real[3]){0, 0, 0});
    assert_int_equal(drape_world_step(tw.world, (drape_real)0.001), DRAPE_OK);
    drape_surface_info info;
    assert_int_equal(drape_surface_get_info(tw.world, id, &info), DRAPE_OK);
    assert_int_equal(info.self_contacts, 0);
    assert_int_equal(info.self_rollbacks, 0);
    test_world_free(&tw);
    assert_string_equal(drape_message_string(DRAPE_MESSAGE_SELF_COLLISION), "self_collision must be 0 or 1");

    const char* text = "{\"format\": \"drape-scene/1\", \"surface\": {\"material\": {\"thickness\": 0.004, \"friction\": 0.5}},"
                       " \"simulation\": {\"self_collision\": true}}";
    size_t bytes = 0;
    assert_int_equal(drape_scene_workspace_size(text, strlen(text), &bytes, NULL), DRAPE_SCENE_OK);
    void* workspace = malloc(bytes);
    drape_scene scene;
    assert_int_equal(drape_scene_parse(text, strlen(text), workspace, bytes, &scene, NULL), DRAPE_SCENE_OK);
    assert_int_equal(scene.surface_def.self_collision, 1);
    assert_true(scene.surface_def.material.thickness == (drape_real)0.004);
    assert_true(scene.surface_def.material.friction == (drape_real)0.5);
    free(workspace);
    const char* bad = "{\"format\": \"drape-scene/1\", \"simulation\": {\"self_collision\": 1}}";
    assert_int_equal(drape_scene_workspace_size(bad, strlen(bad), &bytes, NULL), DRAPE_SCENE_OK);
    workspace = malloc(bytes);
    drape_scene_error error;
    assert_int_not_equal(drape_scene_parse(bad, strlen(bad), workspace, bytes, &scene, &error), DRAPE_SCENE_OK);
    assert_string_equal(error.path, "simulation.self_collision");
    free(workspace);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(defs_and_keys),
        cmocka_unit_test(pile_never_crosses),
        cmocka_unit_test(rod_fold_never_crosses),
        cmocka_unit_test(pile_implicit_on_collider),
        cmocka_unit_test(pile_with_tethers),
        cmocka_unit_test(threads_give_the_same_bytes),
        cmocka_unit_test(crumpled_never_crosses),
        cmocka_unit_test(a_step_across_itself_stays_within_its_budget),
    };
    return cmocka_run_group_tests_name("self_collision", tests, NULL, NULL);
}
