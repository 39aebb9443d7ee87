/* The step of one surface (src/step.h). Per substep, in this order: the stress pass of the state
 * at t, the forces (model, then effects, then a custom effect), the scheme's update, the speed
 * clamp, the contact with colliders (src/contact.h: a projection and velocity filter on the updated
 * nodes, whatever the scheme), a custom effect's constrain phase, then pins again so held nodes end
 * exactly in place (moving pins at their path's point for the substep, src/effects.h), then the
 * tethers' limit (src/tethers.h). Between substeps, and after the accepted step, the self-collision
 * pass of a surface that asks for it (src/self_collision.h). The plan (drape_step_plan) says which
 * of these stages a step runs; run_stage is the one place that runs each. */
#include "step.h"

#include "bands.h"
#include "contact_edges.h"
#include "effects.h"
#include "local_frame.h"
#include "model.h"
#include "self_collision.h"
#include "stability.h"
#include "tethers.h"

#include <math.h>
#include <string.h>

/* ---- the plan ---- */

static void plan_add(step_plan* plan, step_stage stage)
{
    DRAPE_ASSERT(plan->count < STEP_PLAN_CAPACITY && (plan->count == 0 || plan->stage[plan->count - 1] < stage));
    plan->stage[plan->count++] = (uint8_t)stage;
}

/* effects: the step's, with EFFECT_TETHERS only where nodes are tethered and EFFECT_CONTACT_EDGES
 * where a collider is thin enough to pass between nodes. A scheme that advances each node from its
 * own force runs the substep band by band, in two passes over the bands (stress, then everything
 * else), when nothing between the force and the update needs the whole surface; a custom effect,
 * the edges' contact (an edge moves nodes of two rows), or a scheme that solves over the whole
 * surface, needs the stages one by one. */
static void step_plan_for(const drape_scheme* scheme, uint32_t effects, int clamp, step_plan* plan)
{
    const uint32_t traits = scheme->traits;
    plan->count = 0;
    plan->sums = -1;
    plan_add(plan, STAGE_STRESS);
    if ((traits & SCHEME_BAND_LOCAL) && !(effects & (EFFECT_CUSTOM | EFFECT_CONTACT_EDGES))) {
        plan_add(plan, STAGE_BAND_FUSED);
        if (effects & EFFECT_TETHERS) plan_add(plan, STAGE_BAND_TETHERS);
        plan->sums = plan->count - 1;
    } else {
        if (scheme->begin) plan_add(plan, STAGE_BEGIN);
        if (traits & SCHEME_FORCES_AT_T) {
            plan_add(plan, STAGE_GATHER);
            if (effects & EFFECT_FORCES) plan_add(plan, STAGE_POINT_FORCES);
        }
        if (effects & EFFECT_CUSTOM) plan_add(plan, STAGE_CUSTOM_FORCES);
        if ((traits & SCHEME_PINS_AHEAD) && (effects & EFFECT_PINS)) plan_add(plan, STAGE_PINS_AHEAD);
        plan_add(plan, STAGE_ADVANCE);
        if (clamp) plan_add(plan, STAGE_CLAMP);
        if (effects & EFFECT_CONTACT) plan_add(plan, STAGE_CONTACT);
        if ((effects & EFFECT_CONTACT) && (effects & EFFECT_CONTACT_EDGES)) plan_add(plan, STAGE_CONTACT_EDGES);
        if (effects & EFFECT_CUSTOM) plan_add(plan, STAGE_CUSTOM_CONSTRAIN);
        if (effects & EFFECT_PINS) plan_add(plan, STAGE_PINS);
        if (effects & EFFECT_TETHERS) plan_add(plan, STAGE_TETHERS);
    }
    if (effects & EFFECT_SELF_COLLISION) plan_add(plan, STAGE_SELF_COLLISION);
    if (plan->sums < 0) plan_add(plan, STAGE_GUARD_SUMS);
}

void drape_step_plan_of(int32_t integrator, uint32_t effects, int clamp, step_plan* plan)
{
    const drape_scheme* scheme = drape_scheme_of(integrator);
    DRAPE_ASSERT(scheme != NULL);
    step_plan_for(scheme, effects, clamp, plan);
}

/* ---- the shared projections ---- */

/* The optional speed clamp: scales every velocity above max_speed down to it and pulls the
 * position back along with it (a half-step velocity takes the clamped value). */
static void clamp_speed(surface* s, drape_real h, int32_t begin, int32_t end)
{
    const drape_real limit = s->max_speed, limit2 = limit * limit;
    const int half_step = surface_scheme_has(s, SCHEME_HALF_STEP_VELOCITY);
    for (int32_t i = begin; i < end; ++i) {
        const drape_real v2 = s->vx[i] * s->vx[i] + s->vy[i] * s->vy[i] + s->vz[i] * s->vz[i];
        if (v2 <= limit2) continue;
        const drape_real scale = limit / real_sqrt(v2);
        const drape_real vx = s->vx[i] * scale, vy = s->vy[i] * scale, vz = s->vz[i] * scale;
        s->x[i] -= (s->vx[i] - vx) * h;
        s->y[i] -= (s->vy[i] - vy) * h;
        s->z[i] -= (s->vz[i] - vz) * h;
        if (half_step) {
            s->wx[i] = vx;
            s->wy[i] = vy;
            s->wz[i] = vz;
        }
        s->vx[i] = vx;
        s->vy[i] = vy;
        s->vz[i] = vz;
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
    if (surface_scheme_has(s, SCHEME_HALF_STEP_VELOCITY) && s->verlet_started) {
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

/* ---- the substep runner ---- */

/* What the stages of one substep share (the band tasks' context). */
typedef struct substep_run {
    scheme_substep sub;  ///< what the scheme's hooks get
    bands_pass pass;     ///< the force passes' context
    pin_path path;       ///< where moving pins are at the end of this substep
    int32_t step, substeps, self_every;
    int sums;            ///< the band stage running takes the guard's sums (the plan's, on the last substep)
    double internal;     ///< the internal energy the guard's budget takes (first substep, or second with colliders)
    double custom;       ///< the custom effect's and the colliders' work bounds over the step
} substep_run;

/* The run a band task was handed, for bands [begin, end). */
static substep_run* run_of(void* context, int32_t begin, int32_t end)
{
    substep_run* run = (substep_run*)context;
    /* The task callbacks are the caller's: a range outside [0, band_count) would write past the arrays. */
    DRAPE_ASSERT(begin >= 0 && begin <= end && end <= run->sub.s->band_count);
    return run;
}

/* Per band, the whole substep after the stress pass: the gather and field forces, then for the
 * band's own nodes the point forces, the update, the clamp, the contact, the pins and the guard's
 * sums (none of these touches anything outside the band). */
static void fused_task(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    (void)worker;
    substep_run* run = run_of(context, begin, end);
    surface* s = run->sub.s;
    const uint32_t effects = run->sub.effects, wide = run->pass.flags & MODEL_WIDE;
    const drape_real h = run->sub.h;
    for (int32_t b = begin; b < end; ++b) {
        drape_bands_gather_band(&run->pass, b);
        const band_range r = band_range_of(s, b);
        if (effects & EFFECT_FORCES) drape_effects_add_point_forces(run->sub.world, s, r.first, r.last);
        s->scheme->advance_band(s, h, wide, r.first, r.last);
        if (s->max_speed > 0) clamp_speed(s, h, r.first, r.last);
        /* band_energy is free after the stress pass's sum: it carries the contact's work bound. */
        if (effects & EFFECT_CONTACT) s->band_energy[b] = drape_contact_apply(run->sub.world, s, r.first, r.last, &run->sub.contact);
        if (effects & EFFECT_PINS) drape_effects_apply_pins(run->sub.world, s, r.first, r.last, &run->path);
        if (run->sums) drape_guard_sum_band(s, b, 1, wide);
    }
}

/* The update of a band-local scheme, where it runs as a stage of its own: one call for the task's
 * bands (each node on its own, so the split does not change a bit). */
static void advance_task(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    (void)worker;
    const substep_run* run = run_of(context, begin, end);
    surface* s = run->sub.s;
    s->scheme->advance_band(s, run->sub.h, run->pass.flags & MODEL_WIDE, band_range_of(s, begin).first,
                            band_range_of(s, end - 1).last);
}

static void clamp_task(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    (void)worker;
    const substep_run* run = run_of(context, begin, end);
    clamp_speed(run->sub.s, run->sub.h, band_range_of(run->sub.s, begin).first, band_range_of(run->sub.s, end - 1).last);
}

static void contact_task(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    (void)worker;
    const substep_run* run = run_of(context, begin, end);
    for (int32_t b = begin; b < end; ++b) {
        const band_range r = band_range_of(run->sub.s, b);
        run->sub.s->band_energy[b] = drape_contact_apply(run->sub.world, run->sub.s, r.first, r.last, &run->sub.contact);
    }
}

/* The tethers' limit on the band's nodes (after every band's update and pins: it reads the pinned
 * anchors anywhere on the grid), then, when this stage takes them, the guard's sums. */
static void tether_task(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    (void)worker;
    const substep_run* run = run_of(context, begin, end);
    surface* s = run->sub.s;
    for (int32_t b = begin; b < end; ++b) {
        const band_range r = band_range_of(s, b);
        s->tether_work[b] += drape_tethers_project(s, r.first, r.last, run->sub.h);
        if (run->sums) drape_guard_sum_band(s, b, 1, run->pass.flags & MODEL_WIDE);
    }
}

static void sums_task(int32_t begin, int32_t end, uint32_t worker, void* context)
{
    (void)worker;
    const substep_run* run = run_of(context, begin, end);
    for (int32_t b = begin; b < end; ++b) drape_guard_sum_band(run->sub.s, b, 1, run->pass.flags & MODEL_WIDE);
}

/* The colliders' work bounds, one a band, into the custom sum (in band order). */
static void add_contact_work(substep_run* run)
{
    for (int32_t b = 0; b < run->sub.s->band_count; ++b) run->custom += run->sub.s->band_energy[b];
}

/* Runs stage k of the plan for the current substep. */
static void run_stage(substep_run* run, const step_plan* plan, int32_t k, double* kinetic)
{
    drape_world* world = run->sub.world;
    surface* s = run->sub.s;
    const int parallel = run->sub.parallel, last = run->step == run->substeps - 1;
    const drape_real h = run->sub.h;
    DRAPE_ASSERT(k >= 0 && k < plan->count && (k == 0 || plan->stage[k] > plan->stage[k - 1]));
    run->sums = last && k == plan->sums;
    switch ((step_stage)plan->stage[k]) {
    case STAGE_STRESS: {
        const int save = run->pass.save;
        const double energy = drape_bands_stress(&run->pass, parallel);
        if (save) *kinetic = drape_guard_kinetic(s);
        /* The guard's budget (src/stability.c): the energy at the start, or the energy the first
         * substep's contact projection stored, if larger. */
        if (run->step == 0 || (run->step == 1 && (run->sub.effects & EFFECT_CONTACT) && energy > run->internal))
            run->internal = energy;
        run->sub.internal = energy;
        break;
    }
    case STAGE_BEGIN: s->scheme->begin(&run->sub); break;
    case STAGE_GATHER: drape_bands_gather(&run->pass, parallel); break;
    case STAGE_POINT_FORCES: drape_effects_add_point_forces(world, s, 0, s->count); break;
    case STAGE_CUSTOM_FORCES: run->custom += call_effect(s, DRAPE_EFFECT_PHASE_FORCES, h); break;
    case STAGE_PINS_AHEAD: {
        /* Taken at t + h: moving pins go to their end of the substep before the update (no work
         * counted: STAGE_PINS after it counts it). */
        pin_path ahead = run->path;
        ahead.first_pass = 1;
        drape_effects_apply_pins(world, s, 0, s->count, &ahead);
        break;
    }
    case STAGE_ADVANCE:
        run->sub.work = &run->custom;
        if (s->scheme->advance) s->scheme->advance(&run->sub);
        else drape_bands_run(world, s, parallel, advance_task, run);
        if (surface_scheme_has(s, SCHEME_HALF_STEP_VELOCITY)) s->verlet_started = 1;
        break;
    case STAGE_CLAMP: drape_bands_run(world, s, parallel, clamp_task, run); break;
    case STAGE_CONTACT:
        /* A solve that held contact as a potential (src/implicit.c) leaves the rest to this hook,
         * which takes it to thickness exactly, as for every scheme (src/contact.h). */
        drape_bands_run(world, s, parallel, contact_task, run);
        add_contact_work(run);
        break;
    case STAGE_CONTACT_EDGES: run->custom += drape_contact_edges_apply(world, s, &run->sub.contact); break;
    case STAGE_CUSTOM_CONSTRAIN: run->custom += call_effect(s, DRAPE_EFFECT_PHASE_CONSTRAIN, h); break;
    case STAGE_PINS:
        /* After a solve that left the held nodes at v = 0, this gives them their path's velocity
         * back (and counts their work). */
        drape_effects_apply_pins(world, s, 0, s->count, &run->path);
        break;
    case STAGE_BAND_FUSED:
        drape_bands_run(world, s, parallel, fused_task, run);
        if (surface_scheme_has(s, SCHEME_HALF_STEP_VELOCITY)) s->verlet_started = 1;
        if (run->sub.effects & EFFECT_CONTACT) add_contact_work(run);
        break;
    case STAGE_TETHERS:
        /* What a solve left past a tether's limit went back inside it, before its energy check
         * (src/implicit.c); this takes what contact or a custom effect moved past one since, and
         * again a node that the first projection's rounding left a hair past (its margin, a
         * relative 1e-6 of the limit, can be under an ulp of the coordinates next to a pin: 8e-8
         * of the limit past, on the 32 x 32 tethered square). */
        s->tether_work[0] += drape_tethers_project(s, 0, s->count, h);
        break;
    case STAGE_BAND_TETHERS: drape_bands_run(world, s, parallel, tether_task, run); break;
    case STAGE_SELF_COLLISION:
        if (!last && (run->step + 1) % run->self_every == 0) drape_self_collision_step(world, s, 0);
        break;
    case STAGE_GUARD_SUMS:
        if (last) drape_bands_run(world, s, parallel, sums_task, run);
        break;
    default: DRAPE_ASSERT(0); break;
    }
}

/* substeps substeps of h; returns the internal energy at the start (first force pass), adds the
 * custom effect's and the colliders' work bounds into *custom and leaves the guard's sums of the
 * final state in the band scratch. With save set, the first stress pass also keeps the state and
 * its kinetic energy (into *kinetic). */
static double run_substeps(drape_world* world, surface* s, const step_plan* plan, uint32_t effects, uint32_t flags,
                           drape_real dt, int32_t substeps, int parallel, int save, double* kinetic, double* custom)
{
    substep_run run;
    memset(&run, 0, sizeof run);
    run.sub.world = world;
    run.sub.s = s;
    run.sub.effects = effects;
    run.sub.flags = flags;
    run.sub.h = dt / (drape_real)substeps;
    run.sub.parallel = parallel;
    run.sub.contact.h = run.sub.h;
    run.pass.world = world;
    run.pass.s = s;
    run.pass.fields = effects;
    run.path.inv_dt = 1 / dt;
    run.path.substep_time = run.sub.h;
    run.path.first_pass = 0;
    run.substeps = substeps;
    if ((effects & EFFECT_TETHERS) && s->tethered_nodes > 0) memset(s->tether_work, 0, sizeof(double) * (size_t)s->band_count);
    /* Self-collision also between substeps, often enough that nothing moves more than a fraction
     * of the distance between two passes (the last pass follows the accepted step). */
    run.self_every = (effects & EFFECT_SELF_COLLISION) ? drape_self_collision_interval(world, s, run.sub.h, substeps) : substeps;
    s->self_passes = 0;
    s->self_overloaded = 0;
    const int energy_each = surface_scheme_has(s, SCHEME_ENERGY_EACH_SUBSTEP);
    for (int32_t step = 0; step < substeps; ++step) {
        run.step = step;
        const int energy = energy_each || step == 0 || (step == 1 && (effects & EFFECT_CONTACT));
        run.pass.flags = flags | (energy ? (uint32_t)MODEL_ENERGY : 0u);
        run.pass.save = save && step == 0;
        run.path.along = (drape_real)(step + 1) / (drape_real)substeps;
        run.path.end = step == substeps - 1;
        run.sub.contact.alpha0 = (double)step / (double)substeps;
        run.sub.contact.alpha1 = (double)(step + 1) / (double)substeps;
        for (int32_t k = 0; k < plan->count; ++k) run_stage(&run, plan, k, kinetic);
    }
    *custom = run.custom;
    return run.internal;
}

/* ---- the step ---- */

/* Nodes that began a substep of the current attempt inside a collider (src/contact.h). */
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

drape_result drape_step_surface(drape_world* world, surface* s, drape_real dt, int parallel)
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
    const int tethered = (effects & EFFECT_TETHERS) && s->tethered_nodes > 0;
    const int edges = (effects & EFFECT_CONTACT) && drape_contact_edges_wanted(world, s);
    step_plan plan;
    step_plan_for(s->scheme, (tethered ? effects : effects & ~(uint32_t)EFFECT_TETHERS) | (edges ? (uint32_t)EFFECT_CONTACT_EDGES : 0u),
                  s->max_speed > 0, &plan);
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
    /* "auto" follows the explicit limit, which a solved scheme does not have: one substep, more
     * only after the guard rejected a step. */
    const int solved = !surface_scheme_has(s, SCHEME_EXPLICIT_LIMIT);
    int32_t substeps = s->substeps != DRAPE_SUBSTEPS_AUTO ? s->substeps : (solved ? 1 : auto_substeps(world, s, dt));
    if (s->scheme->longest_substep > 0 && dt > s->scheme->longest_substep * (drape_real)substeps &&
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
        budget.internal = run_substeps(world, s, &plan, effects, flags, dt, substeps, parallel, attempt == 0 && !keep_first,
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
        if (tethered)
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
            if (!(s->release_calm > 0)) s->release_kinetic = budget.kinetic;
            s->release_calm = CONTACT_RELEASE_CALM_TIME;
            s->inside_steps += 1;
            if (!(s->warned & SURFACE_WARNED_INSIDE)) {
                s->warned |= SURFACE_WARNED_INSIDE;
                drape_log_warning(world->def.log, world->def.log_user, "drape_world_step", DRAPE_MESSAGE_STARTS_INSIDE);
            }
        }
        if (s->release_calm > 0) {
            s->release_calm -= (double)dt;
            (void)drape_contact_calm(s, s->release_kinetic);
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
