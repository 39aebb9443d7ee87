/* Time integration. Per substep: pins, internal force (model), external forces (effects),
 * then the update of the chosen scheme, the contact with colliders (src/contact.h: a projection
 * and velocity filter on the updated nodes, whatever the scheme), then pins again so held nodes
 * end exactly in place (moving pins at their path's point for the substep, src/effects.h), then
 * the tethers' limit (src/tethers.h). Between substeps, and after the accepted step, the
 * self-collision pass of a surface that asks for it (src/self_collision.h). */
#include "integrators.h"

#include "check.h"
#include "contact.h"
#include "contact_edges.h"
#include "effects.h"
#include "local_frame.h"
#include "implicit.h"
#include "model.h"
#include "self_collision.h"
#include "semi_implicit.h"
#include "stability.h"
#include "tethers.h"
#include "vectorize.h"

#include <math.h>
#include <string.h>

/* Eqs. 17-19: a from the state at t; v += a dt; r += v dt. */
static DRAPE_ALWAYS_INLINE void euler_update(surface* s, drape_real h, int32_t begin, int32_t end)
{
    drape_real* restrict x = s->x;
    drape_real* restrict y = s->y;
    drape_real* restrict z = s->z;
    drape_real* restrict vx = s->vx;
    drape_real* restrict vy = s->vy;
    drape_real* restrict vz = s->vz;
    const drape_real* restrict fx = s->fx;
    const drape_real* restrict fy = s->fy;
    const drape_real* restrict fz = s->fz;
    const drape_real* restrict inv_mass = s->inv_mass;
    /* Inlined into the band task, GCC leaves this loop scalar without the pragma. */
    DRAPE_SIMD_LOOP("omp simd")
    for (int32_t i = begin; i < end; ++i) {
        const drape_real c = inv_mass[i] * h;
        vx[i] += fx[i] * c;
        vy[i] += fy[i] * c;
        vz[i] += fz[i] * c;
        x[i] += vx[i] * h;
        y[i] += vy[i] * h;
        z[i] += vz[i] * h;
    }
}

/* Eq. 20, r(t + h) = 2 r(t) - r(t - h) + a h^2, in its leapfrog form: with the half-step
 * velocity w = (r(t) - r(t - h)) / h it reads w += a h, r += w h, which gives the same
 * positions in exact arithmetic but, unlike 2 r - r(t - h), does not subtract two nearly equal
 * positions (in float that lost the step's digits at small h). A changed step needs nothing
 * special (w is a velocity). The first step starts from r(-h) = r(0) - v(0) h + a(0) h^2 / 2,
 * i.e. w = v + a h / 2, which makes it second order. */
static DRAPE_ALWAYS_INLINE void verlet_axis(drape_real* restrict r, drape_real* restrict w, drape_real* restrict v,
                                            const drape_real* restrict f, const drape_real* restrict inv_mass,
                                            int32_t begin, int32_t end, drape_real h, int started)
{
    const drape_real half_h = h / 2;
    for (int32_t i = begin; i < end; ++i) {
        const drape_real a = f[i] * inv_mass[i];
        const drape_real half = (started ? w[i] : v[i] - a * half_h) + a * h;
        r[i] += half * h;
        w[i] = half;
        /* v(t + h) = w(t + h / 2) + a(t) h / 2 + O(h^2): second order, for damping, the fluid
         * and the kinetic energy. */
        v[i] = half + a * half_h;
    }
}

static DRAPE_ALWAYS_INLINE void verlet_update(surface* s, drape_real h, int32_t begin, int32_t end)
{
    const int started = s->verlet_started;
    verlet_axis(s->x, s->wx, s->vx, s->fx, s->inv_mass, begin, end, h, started);
    verlet_axis(s->y, s->wy, s->vy, s->fy, s->inv_mass, begin, end, h, started);
    verlet_axis(s->z, s->wz, s->vz, s->fz, s->inv_mass, begin, end, h, started);
}

/* The optional speed clamp: scales every velocity above max_speed down to it and pulls the
 * position back along with it (Verlet's half-step velocity takes the clamped value). */
static DRAPE_ALWAYS_INLINE void clamp_speed(surface* s, drape_real h, int32_t begin, int32_t end)
{
    const drape_real limit = s->max_speed, limit2 = limit * limit;
    const int verlet = s->integrator == DRAPE_INTEGRATOR_VERLET;
    for (int32_t i = begin; i < end; ++i) {
        const drape_real v2 = s->vx[i] * s->vx[i] + s->vy[i] * s->vy[i] + s->vz[i] * s->vz[i];
        if (v2 <= limit2) continue;
        const drape_real scale = limit / real_sqrt(v2);
        const drape_real vx = s->vx[i] * scale, vy = s->vy[i] * scale, vz = s->vz[i] * scale;
        s->x[i] -= (s->vx[i] - vx) * h;
        s->y[i] -= (s->vy[i] - vy) * h;
        s->z[i] -= (s->vz[i] - vz) * h;
        if (verlet) {
            s->wx[i] = vx;
            s->wy[i] = vy;
            s->wz[i] = vz;
        }
        s->vx[i] = vx;
        s->vy[i] = vy;
        s->vz[i] = vz;
    }
}

/* What the band tasks of one substep share. A substep is two passes over the row bands, each
 * band independent of the others: stress (geometry and energy), then gather with the field
 * forces, fused with the point forces, the update, the pins and the guard's sums of the band's
 * own nodes. A custom effect or the semi-implicit solve, which need the whole surface between
 * the force and the update, split the second pass (run_substeps). */
typedef struct substep_work {
    drape_world* world;
    surface* s;
    uint32_t effects, flags;
    drape_real h;
    int save;   ///< the stress task keeps the state first (the guard's backup)
    int fused;  ///< the gather task also adds point forces, updates, holds pins
    int check;  ///< ... and sums the state for the guard (last substep)
    contact_substep contact; ///< where the substep lies in the step, for moving colliders
    int tether_check; ///< the tether task sums the state for the guard (last substep, tethers on)
    pin_path path; ///< where moving pins are at the end of this substep
} substep_work;

static void band_nodes(const surface* s, int32_t band, int32_t* first, int32_t* last)
{
    DRAPE_ASSERT(band >= 0 && band < s->band_count);
    *first = band * SURFACE_BAND_ROWS * s->m;
    *last = *first + SURFACE_BAND_ROWS * s->m < s->count ? *first + SURFACE_BAND_ROWS * s->m : s->count;
}

static void stress_task(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    (void)worker;
    substep_work* work = (substep_work*)context;
    /* The task callbacks are the caller's: a range outside [0, band_count) would write past the arrays. */
    DRAPE_ASSERT(begin >= 0 && begin <= end && end <= work->s->band_count);
    surface* s = work->s;
    for (int32_t b = begin; b < end; ++b) {
        if (work->save) {
            drape_guard_save_band(s, b);
            drape_guard_sum_band(s, b, 0, work->flags & MODEL_WIDE);
        }
        const int32_t r0 = b * SURFACE_BAND_ROWS, r1 = r0 + SURFACE_BAND_ROWS < s->n ? r0 + SURFACE_BAND_ROWS : s->n;
        int32_t degenerate = 0;
        s->band_energy[b] = drape_model_stress_rows(s, r0, r1, work->flags, &degenerate, s->band_scratch + 9 * s->m * b);
        s->band_degenerate[b] = degenerate;
    }
}

static DRAPE_ALWAYS_INLINE void update_nodes_body(const substep_work* work, int32_t first, int32_t last)
{
    surface* s = work->s;
    if (s->integrator == DRAPE_INTEGRATOR_VERLET) verlet_update(s, work->h, first, last);
    else euler_update(s, work->h, first, last);
    if (s->max_speed > 0) clamp_speed(s, work->h, first, last);
}

DRAPE_KERNEL_COPIES(update_nodes, (const substep_work* work, int32_t first, int32_t last), (work, first, last))

static void update_nodes(const substep_work* work, int32_t first, int32_t last)
{
    DRAPE_KERNEL_RUN(work->flags & MODEL_WIDE, update_nodes, (work, first, last));
}

/* Gather and field forces; fused, also the rest of the substep for the band's own nodes (the
 * point forces, the update, the pins and the guard's sums touch nothing outside the band). */
static void gather_task(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    (void)worker;
    substep_work* work = (substep_work*)context;
    DRAPE_ASSERT(begin >= 0 && begin <= end && end <= work->s->band_count);
    surface* s = work->s;
    for (int32_t b = begin; b < end; ++b) {
        const int32_t r0 = b * SURFACE_BAND_ROWS, r1 = r0 + SURFACE_BAND_ROWS < s->n ? r0 + SURFACE_BAND_ROWS : s->n;
        drape_model_gather_rows(s, r0, r1, work->flags, s->band_scratch + 9 * s->m * b);
        drape_effects_add_field_forces(work->world, s, work->effects, r0, r1, work->flags & MODEL_WIDE);
        if (!work->fused) continue;
        int32_t first, last;
        band_nodes(s, b, &first, &last);
        if (work->effects & EFFECT_FORCES) drape_effects_add_point_forces(work->world, s, first, last);
        update_nodes(work, first, last);
        /* band_energy is free after the stress pass's sum: it carries the contact's work bound. */
        if (work->effects & EFFECT_CONTACT) s->band_energy[b] = drape_contact_apply(work->world, s, first, last, &work->contact);
        if (work->effects & EFFECT_PINS) drape_effects_apply_pins(work->world, s, first, last, &work->path);
        if (work->check) drape_guard_sum_band(s, b, 1, work->flags & MODEL_WIDE);
    }
}

/* The contact of each band, where the update ran over the whole surface. */
static void contact_task(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    (void)worker;
    substep_work* work = (substep_work*)context;
    DRAPE_ASSERT(begin >= 0 && begin <= end && end <= work->s->band_count);
    for (int32_t b = begin; b < end; ++b) {
        int32_t first, last;
        band_nodes(work->s, b, &first, &last);
        work->s->band_energy[b] = drape_contact_apply(work->world, work->s, first, last, &work->contact);
    }
}

/* The tethers' limit on the band's nodes (after every band's update and pins: it reads the pinned
 * anchors anywhere on the grid), then, after the last substep, the guard's sums. */
static void tether_task(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    (void)worker;
    substep_work* work = (substep_work*)context;
    DRAPE_ASSERT(begin >= 0 && begin <= end && end <= work->s->band_count);
    for (int32_t b = begin; b < end; ++b) {
        int32_t first, last;
        band_nodes(work->s, b, &first, &last);
        work->s->tether_work[b] += drape_tethers_project(work->s, first, last, work->h);
        if (work->tether_check) drape_guard_sum_band(work->s, b, 1, work->flags & MODEL_WIDE);
    }
}

static void update_task(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    (void)worker;
    substep_work* work = (substep_work*)context;
    DRAPE_ASSERT(begin >= 0 && begin <= end && end <= work->s->band_count);
    int32_t first, last, unused;
    band_nodes(work->s, begin, &first, &unused);
    band_nodes(work->s, end - 1, &unused, &last);
    update_nodes(work, first, last);
}

static void check_task(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    (void)worker;
    substep_work* work = (substep_work*)context;
    DRAPE_ASSERT(begin >= 0 && begin <= end && end <= work->s->band_count);
    for (int32_t b = begin; b < end; ++b) drape_guard_sum_band(work->s, b, 1, work->flags & MODEL_WIDE);
}

/* Runs task over the surface's bands, through the world's task callbacks when it has them and
 * the surface is asked to (parallel), else on the calling thread. */
void drape_integrator_run_bands(const drape_world* world, const surface* s, int parallel, drape_task_fn* task, void* context)
{
    if (parallel && world->def.enqueue_task && s->band_count > 1) {
        void* token = world->def.enqueue_task(task, s->band_count, 1, context, world->def.task_user);
        if (token) world->def.finish_task(token, world->def.task_user);
    } else {
        task(0, s->band_count, 0, context);
    }
}

/* Calls the surface's custom effect for one phase; returns the work bound it reports. */
static double call_effect(surface* s, int32_t phase, drape_real h)
{
    drape_effect_state state;
    memset(&state, 0, sizeof state);
    state.resolution[0] = s->m;
    state.resolution[1] = s->n;
    state.node_count = s->count;
    state.phase = phase;
    state.iteration = s->iteration;
    state.time_step = h;
    state.x = s->x;
    state.y = s->y;
    state.z = s->z;
    state.vx = s->vx;
    state.vy = s->vy;
    state.vz = s->vz;
    if (s->integrator == DRAPE_INTEGRATOR_VERLET && s->verlet_started) {
        state.wx = s->wx;
        state.wy = s->wy;
        state.wz = s->wz;
    }
    state.fx = s->fx;
    state.fy = s->fy;
    state.fz = s->fz;
    state.inverse_mass = s->inv_mass;
    for (int a = 0; a < 3; ++a) state.origin[a] = s->origin[a];
    s->effect(&state, s->effect_user);
    return state.work_bound > 0 && state.work_bound < 1e300 ? state.work_bound : 0;
}

/* substeps substeps of h; returns the internal energy at the start (first force pass), adds the
 * custom effect's work bounds to *custom and leaves the guard's sums of the final state in the
 * band scratch. With save set, the first stress pass also keeps the state and its kinetic energy
 * (into *kinetic). A substep is two passes over the bands when nothing between the force and the
 * update needs the whole surface, else four. */
static double run_substeps(drape_world* world, surface* s, uint32_t effects, uint32_t flags, drape_real dt,
                           int32_t substeps, int parallel, int save, double* kinetic, double* custom)
{
    const drape_real h = dt / (drape_real)substeps;
    double internal = 0;
    *custom = 0;
    substep_work work;
    work.world = world;
    work.s = s;
    work.effects = effects;
    work.h = h;
    work.flags = flags;
    const int tethered = (effects & EFFECT_TETHERS) && s->tethered_nodes > 0;
    if (tethered) memset(s->tether_work, 0, sizeof(double) * (size_t)s->band_count);
    work.path.inv_dt = 1 / dt;
    work.path.substep_time = h;
    work.path.first_pass = 0;
    /* Self-collision also between substeps, often enough that nothing moves more than a fraction
     * of the distance between two passes (the last pass follows the accepted step). */
    const int32_t self_every =
        (effects & EFFECT_SELF_COLLISION) ? drape_self_collision_interval(world, s, h, substeps) : substeps;
    s->self_passes = 0;
    s->self_overloaded = 0;
    /* A collider thinner than about the spacing may pass between nodes: the edges' contact follows
     * the nodes' (src/contact_edges.h), over the whole surface. */
    const int edges = (effects & EFFECT_CONTACT) && drape_contact_edges_wanted(world, s);
    if (s->integrator == DRAPE_INTEGRATOR_IMPLICIT) {
        /* Backward Euler (src/implicit.c): the same phases, the update replaced by a Newton solve. */
        for (int32_t step = 0; step < substeps; ++step) {
            const double start = drape_implicit_begin(world, s, effects, flags, h, parallel, save && step == 0, kinetic);
            if (step == 0 || (step == 1 && (effects & EFFECT_CONTACT) && start > internal)) internal = start;
            if (effects & EFFECT_CUSTOM) *custom += call_effect(s, DRAPE_EFFECT_PHASE_FORCES, h);
            work.path.along = (drape_real)(step + 1) / (drape_real)substeps;
            work.path.end = step == substeps - 1;
            if (effects & EFFECT_PINS) {
                /* Backward Euler takes the held nodes at t + h: moving pins go to their end of the
                 * substep before the solve (no work counted: the pass after the solve counts it). */
                pin_path before = work.path;
                before.first_pass = 1;
                drape_effects_apply_pins(world, s, 0, s->count, &before);
            }
            work.contact.alpha0 = (double)step / (double)substeps;
            work.contact.alpha1 = (double)(step + 1) / (double)substeps;
            work.contact.h = h;
            drape_implicit_finish(world, s, effects, flags, h, parallel, &work.contact);
            *custom += s->implicit->contact_work;
            if (s->max_speed > 0) clamp_speed(s, h, 0, s->count);
            if (effects & EFFECT_CONTACT) {
                /* The solve held contact as a potential (src/implicit.c); the hook after it, as for
                 * every scheme (src/contact.h), takes the rest to thickness exactly. */
                drape_integrator_run_bands(world, s, parallel, contact_task, &work);
                for (int32_t b = 0; b < s->band_count; ++b) *custom += s->band_energy[b];
                if (edges) *custom += drape_contact_edges_apply(world, s, &work.contact);
            }
            if (effects & EFFECT_CUSTOM) *custom += call_effect(s, DRAPE_EFFECT_PHASE_CONSTRAIN, h);
            /* The solve left the held nodes at v = 0: the pins give them their path's velocity back
             * (and count their work). What the solve left past a tether's limit went back inside the
             * step, before its energy check (src/implicit.c); this projection takes what contact or a
             * custom effect moved past one since, and again a node that the first one's rounding
             * left a hair past (its margin, a relative 1e-6 of the limit, can be under an ulp of the
             * coordinates next to a pin: 8e-8 of the limit past, on the 32 x 32 tethered square). */
            if (effects & EFFECT_PINS) drape_effects_apply_pins(world, s, 0, s->count, &work.path);
            if (tethered) s->tether_work[0] += drape_tethers_project(s, 0, s->count, h);
            if (step + 1 < substeps && (step + 1) % self_every == 0) drape_self_collision_step(world, s, 0);
        }
        drape_integrator_run_bands(world, s, parallel, check_task, &work);
        return internal;
    }
    const int whole = (effects & EFFECT_CUSTOM) || s->integrator == DRAPE_INTEGRATOR_SEMI_IMPLICIT || edges;
    for (int32_t step = 0; step < substeps; ++step) {
        work.flags = flags | (step == 0 || (step == 1 && (effects & EFFECT_CONTACT)) ? (uint32_t)MODEL_ENERGY : 0u);
        work.path.along = (drape_real)(step + 1) / (drape_real)substeps;
        work.path.end = step == substeps - 1;
        work.save = save && step == 0;
        work.fused = !whole;
        work.check = !whole && !tethered && step == substeps - 1;
        work.tether_check = !whole && tethered && step == substeps - 1;
        work.contact.alpha0 = (double)step / (double)substeps;
        work.contact.alpha1 = (double)(step + 1) / (double)substeps;
        work.contact.h = h;
        drape_integrator_run_bands(world, s, parallel, stress_task, &work);
        if (work.save) *kinetic = drape_guard_kinetic(s);
        if (step == 0) {
            for (int32_t b = 0; b < s->band_count; ++b) internal += s->band_energy[b];
        } else if (step == 1 && (effects & EFFECT_CONTACT)) {
            /* The guard's budget (src/stability.c): the energy the first projection stored. */
            double after = 0;
            for (int32_t b = 0; b < s->band_count; ++b) after += s->band_energy[b];
            if (after > internal) internal = after;
        }
        if (flags & (MODEL_CURVATURE | MODEL_NORMALS)) {
            int32_t degenerate = 0;
            for (int32_t b = 0; b < s->band_count; ++b) degenerate += s->band_degenerate[b];
            s->degenerate_nodes = degenerate;
        }
        drape_integrator_run_bands(world, s, parallel, gather_task, &work);
        if (!whole && tethered) drape_integrator_run_bands(world, s, parallel, tether_task, &work);
        if (whole) {
            if (effects & EFFECT_FORCES) drape_effects_add_point_forces(world, s, 0, s->count);
            if (effects & EFFECT_CUSTOM) *custom += call_effect(s, DRAPE_EFFECT_PHASE_FORCES, h);
            if (s->integrator == DRAPE_INTEGRATOR_SEMI_IMPLICIT) {
                drape_semi_implicit_update(world, s, effects, h);
                if (s->max_speed > 0) clamp_speed(s, h, 0, s->count);
            } else {
                drape_integrator_run_bands(world, s, parallel, update_task, &work);
            }
        }
        if (whole && (effects & EFFECT_CONTACT)) drape_integrator_run_bands(world, s, parallel, contact_task, &work);
        if (effects & EFFECT_CONTACT)
            for (int32_t b = 0; b < s->band_count; ++b) *custom += s->band_energy[b];
        if (edges) *custom += drape_contact_edges_apply(world, s, &work.contact);
        if (s->integrator == DRAPE_INTEGRATOR_VERLET) s->verlet_started = 1;
        if (whole) {
            if (effects & EFFECT_CUSTOM) *custom += call_effect(s, DRAPE_EFFECT_PHASE_CONSTRAIN, h);
            if (effects & EFFECT_PINS) drape_effects_apply_pins(world, s, 0, s->count, &work.path);
            if (tethered) s->tether_work[0] += drape_tethers_project(s, 0, s->count, h);
        }
        if (step + 1 < substeps && (step + 1) % self_every == 0) drape_self_collision_step(world, s, 0);
    }
    if (whole) drape_integrator_run_bands(world, s, parallel, check_task, &work);
    return internal;
}

/* Nodes that began a substep of the current attempt inside a collider. */
static int32_t surface_nodes_inside(const surface* s)
{
    int32_t inside = 0;
    for (int32_t b = 0; b < s->band_count; ++b) inside += s->band_inside[b];
    return inside;
}

/* A surface that stayed slower than its sleep speed for DRAPE_SLEEP_STEPS steps, with nothing
 * scheduled to change and no custom effect (which may change anything), falls asleep: it
 * stops, exactly, and skips its steps until something wakes it. */
static void update_sleep(const drape_world* world, surface* s, uint32_t effects, double fastest2)
{
    const double limit = (double)s->sleep_speed;
    if (limit <= 0 || fastest2 >= limit * limit || (effects & EFFECT_CUSTOM) || drape_effects_pending(world, s)) {
        s->calm_steps = 0;
        return;
    }
    if (++s->calm_steps < DRAPE_SLEEP_STEPS) return;
    s->asleep = 1;
    const size_t bytes = sizeof(drape_real) * (size_t)s->count;
    memset(s->vx, 0, bytes);
    memset(s->vy, 0, bytes);
    memset(s->vz, 0, bytes);
    s->verlet_started = 0;
}

/* The substeps the stability estimate asks for at dt, without the max_substeps ceiling (reported
 * after a failed step); -1 when the estimate is not finite. */
static int32_t needed_substeps(const drape_world* world, surface* s, drape_real dt)
{
    const double stable = drape_stable_time_step(world, s) * STABILITY_SAFETY;
    if (!(stable > 0)) return -1;
    const double wanted = ceil((double)dt / stable);
    return wanted < 1 ? 1 : (wanted < 2147483647.0 ? (int32_t)wanted : 2147483647);
}

static int32_t auto_substeps(const drape_world* world, surface* s, drape_real dt)
{
    const double stable = drape_stable_time_step(world, s) * STABILITY_SAFETY;
    if (!(stable > 0)) return s->max_substeps;
    const double wanted = ceil((double)dt / stable);
    return wanted < 1 ? 1 : (wanted > (double)s->max_substeps ? s->max_substeps : (int32_t)wanted);
}

drape_result drape_integrator_step(drape_world* world, surface* s, drape_real dt, int parallel)
{
    if (s->asleep) {
        s->iteration += 1;
        return DRAPE_OK;
    }
    const uint32_t effects = s->effects_own | drape_world_environment_effects(world);
    /* The wide kernels pay off from rows of 16 nodes on; shorter rows run mostly in the scalar
     * border code and the vector remainder, where they measured slower (8x8: 0.93x). */
    const uint32_t flags = drape_model_flags_for(effects) | (s->m >= 16 ? world->model_flags : 0u);
    if (effects & EFFECT_TETHERS) drape_tethers_prepare(world, s);
    if (s->tethers && !(effects & EFFECT_TETHERS && s->tethered_nodes > 0) && !(s->warned & SURFACE_WARNED_TETHERS)) {
        s->warned |= SURFACE_WARNED_TETHERS;
        drape_log_warning(world->def.log, world->def.log_user, "drape_world_step", DRAPE_MESSAGE_TETHERS_UNANCHORED);
    }
    /* Pins that move their nodes (a pin that starts, a new target, a moving pin whose path changed
     * its velocity) change the state before the first substep: then the whole state is kept first,
     * so that a failed step undoes them too, and they are applied again before every attempt. Pins
     * that already hold their nodes keep the cheaper way: the first stress pass keeps the state
     * band by band. */
    const int pins = (effects & EFFECT_PINS) != 0;
    const int keep_first = pins && drape_effects_pins_would_move(world, s, 1 / dt);
    pin_path start;
    start.along = 0;
    start.inv_dt = 1 / dt;
    start.substep_time = 0;
    start.end = 0;
    start.first_pass = 1;
    guard_budget budget;
    budget.time_step = dt;
    if (keep_first) {
        for (int32_t b = 0; b < s->band_count; ++b) {
            drape_guard_save_band(s, b);
            drape_guard_sum_band(s, b, 0, flags & MODEL_WIDE);
        }
        budget.kinetic = drape_guard_kinetic(s);
    }
    /* "auto" follows the explicit limit, which the (semi-)implicit schemes do not have: one substep,
     * more only after the guard rejected a step. */
    const int solved = s->integrator == DRAPE_INTEGRATOR_SEMI_IMPLICIT || s->integrator == DRAPE_INTEGRATOR_IMPLICIT;
    int32_t substeps = s->substeps != DRAPE_SUBSTEPS_AUTO ? s->substeps : (solved ? 1 : auto_substeps(world, s, dt));
    if (s->integrator == DRAPE_INTEGRATOR_IMPLICIT && dt > (drape_real)0.1 * (drape_real)substeps &&
        !(s->warned & SURFACE_WARNED_LONG_SUBSTEP)) {
        s->warned |= SURFACE_WARNED_LONG_SUBSTEP;
        drape_log_warning(world->def.log, world->def.log_user, "drape_world_step", DRAPE_MESSAGE_LONG_SUBSTEP);
    }
    /* After a rejection the surface keeps the substeps that worked for a while, rather than
     * failing and retrying every step. */
    if (s->boost_steps_left > 0) {
        s->boost_steps_left -= 1;
        if (s->boost_substeps > substeps) substeps = s->boost_substeps;
    }
    double fastest2 = 0;
    int out_of_range_seen = 0; /* an attempt left a state past the API's limits: the failure says so */
    for (int attempt = 0;; ++attempt) {
        if (pins && (attempt == 0 || keep_first)) drape_effects_apply_pins(world, s, 0, s->count, &start);
        memset(s->band_inside, 0, sizeof(int32_t) * (size_t)s->band_count);
        if (s->pins_moving) drape_effects_clear_pin_work(world, s);
        budget.internal = run_substeps(world, s, effects, flags, dt, substeps, parallel, attempt == 0 && !keep_first,
                                       &budget.kinetic, &budget.custom);
        if ((effects & EFFECT_CONTACT) && surface_nodes_inside(s) > 0) {
            /* Nodes taken out of a collider they began the step inside (src/contact.h): the energy
             * the release allows (the whole cloth at its speed) is the guard's to allow too. The
             * solved schemes are calmed to it before the check (the guard's sums taken again), so
             * that the strain the release stores does not go into motion; an explicit step is
             * checked as it is and calmed after, since past its stable limit its energy grows
             * geometrically and a calm first would hide that from the guard. */
            if (solved) {
                budget.custom += drape_contact_calm(s, budget.kinetic);
                for (int32_t b = 0; b < s->band_count; ++b) drape_guard_sum_band(s, b, 1, flags & MODEL_WIDE);
            } else {
                budget.custom += drape_contact_release_allowance(s);
            }
        }
        budget.pins = s->pins_moving ? drape_effects_pin_work(world, s, 1 / dt) : 0;
        budget.tethers = 0;
        if ((effects & EFFECT_TETHERS) && s->tethered_nodes > 0)
            for (int32_t b = 0; b < s->band_count; ++b) budget.tethers += s->tether_work[b];
        int overstretched = 0, out_of_range = 0;
        if (drape_guard_accept(world, s, &budget, effects, &fastest2) &&
            /* An ok step leaves nothing the API would refuse: pins that jump 9.9e6 m, or a collider
             * that pushes cloth past the coordinate limit, fail the step instead. */
            !(out_of_range = !drape_guard_in_range(s, fastest2))) {
            /* The strain limit (docs/characters.md, "Blow-ups"): what no cloth does, an edge past the
             * limit that the step took further than its start had it, is reported, and with strain_retry
             * undone like an energy gain. The solved schemes only: an explicit blow-up grows the
             * energy geometrically and the guard above undoes it within a few steps, where an
             * implicit step's energy is held and its strain is what shows (a pass over the edges is
             * 20 % of a paper flag's explicit step, and nothing against an implicit one). */
            if (!solved || !(s->strain_limit > 0) || !drape_guard_strain_past(s, s->strain_limit)) break;
            const drape_real strain = drape_guard_max_strain(s, 0);
            if (!(strain > s->strain_limit) || !(strain > drape_guard_max_strain(s, 1))) break;
            s->overstretched_steps += 1;
            drape_log_warning(world->def.log, world->def.log_user, "drape_world_step", DRAPE_MESSAGE_OVERSTRETCHED);
            /* Nodes coming out of a collider they began inside (src/contact.h) stretch their
             * neighbours by design: more substeps would not change that, and the step is no blow-up. */
            if (!s->strain_retry || surface_nodes_inside(s) > 0) break;
            overstretched = 1;
        }
        out_of_range_seen |= out_of_range;
        drape_guard_restore(s);
        s->rejected_steps += 1;
        if (substeps >= s->max_substeps) {
            s->last_substeps = substeps;
            s->needed_substeps = overstretched || out_of_range_seen ? -1 : needed_substeps(world, s, dt);
            s->failed_steps += 1;
            s->last_failure = out_of_range_seen ? DRAPE_MESSAGE_STEP_OUT_OF_RANGE
                              : overstretched   ? DRAPE_MESSAGE_OVERSTRETCHED_FAILED
                                                : DRAPE_MESSAGE_UNSTABLE;
            return drape_world_fail(world, DRAPE_ERROR_UNSTABLE, "drape_world_step", (drape_message)s->last_failure);
        }
        /* Four times the substeps, not two: a retry just at the limit would grow slowly. */
        substeps = substeps <= s->max_substeps / 4 ? substeps * 4 : s->max_substeps;
        s->boost_substeps = substeps;
        s->boost_steps_left = GUARD_BOOST_STEPS;
    }
    /* After the accepted step, whatever the scheme (src/self_collision.h): backup still holds its start. */
    if (effects & EFFECT_SELF_COLLISION) drape_self_collision_step(world, s, 1);
    if (effects & EFFECT_CONTACT) {
        if (surface_nodes_inside(s) > 0) {
            if (s->release_calm == 0) s->release_kinetic = budget.kinetic;
            s->release_calm = CONTACT_RELEASE_CALM_TIME;
            s->inside_steps += 1;
            if (!(s->warned & SURFACE_WARNED_INSIDE)) {
                s->warned |= SURFACE_WARNED_INSIDE;
                drape_log_warning(world->def.log, world->def.log_user, "drape_world_step", DRAPE_MESSAGE_STARTS_INSIDE);
            }
        }
        if (s->release_calm > 0) {
            s->release_calm -= (double)dt;
            drape_contact_calm(s, s->release_kinetic);
        }
    }
    s->last_substeps = substeps;
    s->needed_substeps = 0;
    if (s->pins_moving) drape_effects_pins_arrived(world, s);
    s->iteration += 1;
    update_sleep(world, s, effects, fastest2);
    drape_local_frame_follow(world, s);
    return DRAPE_OK;
}
