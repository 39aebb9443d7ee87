/* Surfaces: every public drape_surface_* call (create, destroy, handles, the state's getters and
 * setters, energy, teleport, pins and forces) and the surface def's defaults. The memory layout
 * and initial state are in surface_layout.c; the constraint records in constraints.c. */
#include "surface.h"

#include "constraints.h"
#include "implicit.h"
#include "local_frame.h"
#include "model.h"
#include "scheme.h"
#include "stability.h"
#include "world.h"

#include <string.h>

/* ---- defaults and creation ---- */

/* The surface behind a handle, for a call that may not run while the world steps: NULL with
 * *result set (DRAPE_ERROR_INVALID_ARGUMENT, DRAPE_ERROR_BUSY or DRAPE_ERROR_INVALID_HANDLE). */
static surface* resolve_idle(const drape_world* world, drape_surface_id id, const char* caller, drape_result* result)
{
    *result = drape_world_check_idle(world, caller);
    if (*result != DRAPE_OK) return NULL;
    surface* s = drape_world_resolve(world, id, caller);
    *result = s ? DRAPE_OK : DRAPE_ERROR_INVALID_HANDLE;
    return s;
}

drape_material drape_default_material(void)
{
    drape_material material;
    memset(&material, 0, sizeof material);
    material.density = (drape_real)0.2;
    for (int a = 0; a < 3; ++a) {
        material.metric[a] = 2000;
        material.curvature[a] = (drape_real)0.5;
    }
    material.thickness = (drape_real)0.01;
    material.friction = (drape_real)0.3;
    return material;
}

drape_surface_def drape_default_surface_def(void)
{
    drape_surface_def def;
    memset(&def, 0, sizeof def);
    def.resolution[0] = 20;
    def.resolution[1] = 20;
    def.size[0] = 1;
    def.size[1] = 1;
    def.axis1[0] = 1;
    def.axis2[1] = 1;
    def.material = drape_default_material();
    def.boundary = DRAPE_BOUNDARY_INWARD;
    def.integrator = DRAPE_INTEGRATOR_EULER;
    def.substeps = 1;
    def.max_substeps = 64;
    def.sleep_speed = (drape_real)0.02;
    def.solver_tolerance = (drape_real)1e-4;
    def.solver_iterations = 50;
    def.newton_tolerance = (drape_real)1e-2;
    def.newton_iterations = 10;
    def.strain_limit = (drape_real)2;
    def.internal_value = DEF_COOKIE;
    return def;
}

drape_result drape_surface_def_use_game_preset(drape_surface_def* def)
{
    if (def == NULL) return DRAPE_ERROR_INVALID_ARGUMENT;
    /* Each value and why: docs/characters.md, "The game preset". */
    def->integrator = DRAPE_INTEGRATOR_IMPLICIT;
    def->substeps = 1;
    def->max_substeps = 16;
    def->solver_tolerance = (drape_real)0.05;
    def->solver_iterations = 50;
    def->newton_tolerance = (drape_real)1e-2;
    def->newton_iterations = 10;
    def->strain_limit = (drape_real)0.5;
    def->strain_retry = 1;
    return DRAPE_OK;
}

int32_t drape_surface_is_valid(const drape_world* world, drape_surface_id surface_id)
{
    if (!drape_world_is_live(world) || surface_id.index1 == 0 || surface_id.index1 > world->def.surface_capacity ||
        surface_id.world_tag != world->tag)
        return 0;
    const surface_slot* slot = &world->slots[surface_id.index1 - 1];
    return slot->surface != NULL && slot->generation == surface_id.generation;
}

static int unit_and_orthogonal(const drape_real* a, const drape_real* b)
{
    const double aa = (double)(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    const double bb = (double)(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    const double ab = (double)(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
    return aa > 0.999 && aa < 1.001 && bb > 0.999 && bb < 1.001 && ab > -1e-3 && ab < 1e-3;
}

static drape_message surface_def_problem(const drape_surface_def* def)
{
    if (def->resolution[0] < 3 || def->resolution[1] < 3) return DRAPE_MESSAGE_SURFACE_RESOLUTION_SMALL;
    if (def->resolution[0] > 65536 || def->resolution[1] > 65536) return DRAPE_MESSAGE_SURFACE_RESOLUTION_LARGE;
    if (!real_all_finite(def->size, 2) || def->size[0] <= 0 || def->size[1] <= 0) return DRAPE_MESSAGE_SURFACE_SIZE;
    if (!real_all_finite(def->origin, 3) || !real_all_finite(def->axis1, 3) || !real_all_finite(def->axis2, 3))
        return DRAPE_MESSAGE_SURFACE_PLACEMENT_NOT_FINITE;
    if (!unit_and_orthogonal(def->axis1, def->axis2)) return DRAPE_MESSAGE_SURFACE_AXES;
    const drape_material* mat = &def->material;
    if (!real_is_finite(mat->density) || mat->density <= 0) return DRAPE_MESSAGE_MATERIAL_DENSITY;
    if (!real_is_finite(mat->damping) || mat->damping < 0) return DRAPE_MESSAGE_MATERIAL_DAMPING;
    if (!real_all_finite(mat->metric, 3) || !real_all_finite(mat->curvature, 3) || !real_all_finite(mat->coupling, 3))
        return DRAPE_MESSAGE_MATERIAL_NOT_FINITE;
    for (int a = 0; a < 3; ++a)
        if (mat->metric[a] < 0 || mat->curvature[a] < 0) return DRAPE_MESSAGE_MATERIAL_NEGATIVE;
    if (!real_is_finite(mat->thickness) || !(mat->thickness > 0) || !((double)mat->thickness <= DRAPE_MAX_THICKNESS) ||
        !real_is_finite(mat->friction) || mat->friction < 0)
        return DRAPE_MESSAGE_MATERIAL_CONTACT;
    if (def->boundary != DRAPE_BOUNDARY_INWARD && def->boundary != DRAPE_BOUNDARY_ZEROED)
        return DRAPE_MESSAGE_SURFACE_BOUNDARY;
    const drape_scheme* scheme = drape_scheme_of(def->integrator);
    if (scheme == NULL) return DRAPE_MESSAGE_SURFACE_INTEGRATOR;
    if (!real_is_finite(def->solver_tolerance) || !(def->solver_tolerance > 0) || !(def->solver_tolerance < 1))
        return DRAPE_MESSAGE_SOLVER_TOLERANCE;
    if (def->solver_iterations < 1 || def->solver_iterations > 100000) return DRAPE_MESSAGE_SOLVER_ITERATIONS;
    if (!real_is_finite(def->newton_tolerance) || !(def->newton_tolerance > 0) || !(def->newton_tolerance < 1))
        return DRAPE_MESSAGE_NEWTON_TOLERANCE;
    if (def->newton_iterations < 1 || def->newton_iterations > 1000) return DRAPE_MESSAGE_NEWTON_ITERATIONS;
    if ((def->substeps < 1 && def->substeps != DRAPE_SUBSTEPS_AUTO) || def->substeps > 100000)
        return DRAPE_MESSAGE_SUBSTEPS;
    if (def->max_substeps < 1 || def->max_substeps > 100000) return DRAPE_MESSAGE_MAX_SUBSTEPS;
    if (def->tethers != 0 && def->tethers != 1) return DRAPE_MESSAGE_SURFACE_TETHERS;
    const drape_message objection = scheme->def_problem ? scheme->def_problem(def) : DRAPE_MESSAGE_NONE;
    if (objection != DRAPE_MESSAGE_NONE) return objection;
    if (def->self_collision != 0 && def->self_collision != 1) return DRAPE_MESSAGE_SELF_COLLISION;
    if (def->geometry != DRAPE_GEOMETRY_PAPER && def->geometry != DRAPE_GEOMETRY_CENTRED) return DRAPE_MESSAGE_SURFACE_GEOMETRY;
    if (def->implicit_scheme < DRAPE_IMPLICIT_BACKWARD_EULER || def->implicit_scheme > DRAPE_IMPLICIT_BDF2_PROJECTED)
        return DRAPE_MESSAGE_IMPLICIT_SCHEME;
    if (!real_is_finite(def->strain_limit) || def->strain_limit < 0 || (def->strain_retry != 0 && def->strain_retry != 1))
        return DRAPE_MESSAGE_STRAIN_LIMIT;
    if (!real_is_finite(def->max_speed) || def->max_speed < 0) return DRAPE_MESSAGE_MAX_SPEED;
    if (!real_is_finite(def->sleep_speed) || def->sleep_speed < 0) return DRAPE_MESSAGE_SLEEP_SPEED;
    const double h1 = (double)def->size[0] / (def->resolution[0] - 1), h2 = (double)def->size[1] / (def->resolution[1] - 1);
    if (!(h1 >= DRAPE_MIN_SPACING && h2 >= DRAPE_MIN_SPACING && h1 <= DRAPE_MAX_SPACING && h2 <= DRAPE_MAX_SPACING))
        return DRAPE_MESSAGE_GRID_SPACING;
    /* Stiffer, a rigid sheet's fall under gravity was lost in the rounding of its elastic energy. */
    const double stiffest = DRAPE_MAX_STIFFNESS_RATIO * (double)mat->density * DRAPE_REFERENCE_GRAVITY * (h1 < h2 ? h1 : h2) /
                            (double)REAL_EPSILON;
    for (int a = 0; a < 3; ++a)
        if (!((double)mat->metric[a] <= stiffest)) return DRAPE_MESSAGE_MATERIAL_TOO_STIFF;
    /* The far corner too, so that every rest position lies within the coordinate limit. */
    double corner = 0;
    for (int a = 0; a < 3; ++a) {
        const double reach = fabs((double)def->origin[a]) + fabs((double)def->size[0] * (double)def->axis1[a]) +
                             fabs((double)def->size[1] * (double)def->axis2[a]);
        corner = reach > corner ? reach : corner;
    }
    if (!(corner <= DRAPE_MAX_COORDINATE)) return DRAPE_MESSAGE_COORDINATE_RANGE;
    return DRAPE_MESSAGE_NONE;
}

drape_result drape_surface_create(drape_world* world, const drape_surface_def* def, drape_surface_id* out_surface)
{
    static const char caller[] = "drape_surface_create";
    if (out_surface) memset(out_surface, 0, sizeof *out_surface);
    const drape_result idle = drape_world_check_idle(world, caller);
    if (idle != DRAPE_OK) return idle;
    if (!def || !out_surface) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_NULL_ARGUMENT);
    if (def->internal_value != DEF_COOKIE)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_DEF, caller, DRAPE_MESSAGE_DEF_NOT_DEFAULTED);
    const drape_message problem = surface_def_problem(def);
    if (problem != DRAPE_MESSAGE_NONE) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, problem);
    const int32_t m = def->resolution[0], n = def->resolution[1];
    const uint64_t count = (uint64_t)m * (uint64_t)n;
    const int32_t slot_index = drape_world_next_slot(world);
    if (slot_index < 0)
        return drape_world_fail(world, DRAPE_ERROR_OUT_OF_MEMORY, caller, DRAPE_MESSAGE_SURFACE_CAPACITY_USED);
    if (count > world->def.node_capacity - world->node_count)
        return drape_world_fail(world, DRAPE_ERROR_OUT_OF_MEMORY, caller, DRAPE_MESSAGE_NODE_CAPACITY_USED);
    /* May compact the pool: surface pointers taken before this call are stale after it. */
    unsigned char* block =
        drape_memory_pool_alloc(&world->pool, drape_layout_bytes(m, n, def->integrator, def->tethers), (uint32_t)slot_index);
    if (!block) return drape_world_fail(world, DRAPE_ERROR_OUT_OF_MEMORY, caller, DRAPE_MESSAGE_MEMORY_FULL);
    surface* s = (surface*)(void*)block;
    memset(s, 0, sizeof *s);
    s->m = m;
    s->n = n;
    s->count = (int32_t)count;
    s->integrator = def->integrator; /* the layout depends on it */
    s->scheme = drape_scheme_of(def->integrator); /* and on its scheme */
    s->tethers = def->tethers;       /* and on this */
    drape_layout_arrays(s);
    drape_layout_init(s, def);
    drape_world_take_slot(world, slot_index, s, out_surface);
    return DRAPE_OK;
}

drape_result drape_surface_destroy(drape_world* world, drape_surface_id surface_id)
{
    drape_result result;
    surface* s = resolve_idle(world, surface_id, "drape_surface_destroy", &result);
    if (!s) return result;
    drape_constraints_release(&world->constraints, &s->pins);
    drape_constraints_release(&world->constraints, &s->forces);
    drape_world_release_slot(world, surface_id);
    drape_memory_pool_free(&world->pool, (unsigned char*)s);
    return DRAPE_OK;
}

/* ---- the public calls that read and write a surface ----
 * Positions cross the API in world coordinates and live in the arrays in the surface's local
 * frame (surface.h): every call below converts where it reads or writes them. */

static drape_result check_capacity(const drape_world* world, const surface* s, const void* xyz, size_t capacity,
                                   const char* caller)
{
    if (!xyz) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_NULL_ARGUMENT);
    if (capacity < 3 * (size_t)s->count)
        return drape_world_fail(world, DRAPE_ERROR_BUFFER_TOO_SMALL, caller, DRAPE_MESSAGE_ARRAY_TOO_SHORT);
    return DRAPE_OK;
}

/* Interleaves x, y, z (plus offset, in double, then rounded once) into xyz. */
static void interleave(const surface* s, const drape_real* x, const drape_real* y, const drape_real* z,
                       const double offset[3], drape_real* xyz)
{
    for (int32_t i = 0; i < s->count; ++i) {
        xyz[3 * i] = (drape_real)((double)x[i] + offset[0]);
        xyz[3 * i + 1] = (drape_real)((double)y[i] + offset[1]);
        xyz[3 * i + 2] = (drape_real)((double)z[i] + offset[2]);
    }
}

/* 1 if the three arrays hold only finite numbers. */
static int all_finite3(const surface* s, const drape_real* x, const drape_real* y, const drape_real* z)
{
    const size_t count = (size_t)s->count;
    return real_all_finite(x, count) && real_all_finite(y, count) && real_all_finite(z, count);
}

static const double no_offset[3] = {0, 0, 0};

static drape_result read_vectors(const drape_world* world, drape_surface_id id, drape_real* xyz, size_t capacity,
                                 int which, const char* caller)
{
    drape_result result;
    const surface* s = resolve_idle(world, id, caller, &result);
    if (!s) return result;
    result = check_capacity(world, s, xyz, capacity, caller);
    if (result != DRAPE_OK) return result;
    if (which == 0) interleave(s, s->x, s->y, s->z, s->origin, xyz);
    else if (which == 1) interleave(s, s->rx, s->ry, s->rz, s->origin, xyz);
    else interleave(s, s->vx, s->vy, s->vz, no_offset, xyz);
    return DRAPE_OK;
}

drape_result drape_surface_get_positions(const drape_world* world, drape_surface_id surface_id, drape_real* xyz,
                                         size_t capacity)
{
    return read_vectors(world, surface_id, xyz, capacity, 0, "drape_surface_get_positions");
}

drape_result drape_surface_get_rest_positions(const drape_world* world, drape_surface_id surface_id, drape_real* xyz,
                                              size_t capacity)
{
    return read_vectors(world, surface_id, xyz, capacity, 1, "drape_surface_get_rest_positions");
}

drape_result drape_surface_get_velocities(const drape_world* world, drape_surface_id surface_id, drape_real* xyz,
                                          size_t capacity)
{
    return read_vectors(world, surface_id, xyz, capacity, 2, "drape_surface_get_velocities");
}

drape_result drape_surface_get_normals(drape_world* world, drape_surface_id surface_id, drape_real* xyz, size_t capacity)
{
    static const char caller[] = "drape_surface_get_normals";
    drape_result result;
    surface* s = resolve_idle(world, surface_id, caller, &result);
    if (!s) return result;
    result = check_capacity(world, s, xyz, capacity, caller);
    if (result != DRAPE_OK) return result;
    /* The normals come with the stress pass; the force arrays are scratch between steps. */
    int32_t degenerate = 0;
    drape_model_stress_rows(s, 0, s->n, MODEL_NORMALS, &degenerate, s->band_scratch);
    s->degenerate_nodes = degenerate;
    if (!all_finite3(s, s->nx, s->ny, s->nz))
        return drape_world_fail(world, DRAPE_ERROR_OVERFLOW, caller, DRAPE_MESSAGE_OVERFLOW);
    interleave(s, s->nx, s->ny, s->nz, no_offset, xyz);
    return DRAPE_OK;
}

drape_result drape_surface_get_internal_forces(drape_world* world, drape_surface_id surface_id, drape_real* xyz,
                                               size_t capacity)
{
    static const char caller[] = "drape_surface_get_internal_forces";
    drape_result result;
    surface* s = resolve_idle(world, surface_id, caller, &result);
    if (!s) return result;
    result = check_capacity(world, s, xyz, capacity, caller);
    if (result != DRAPE_OK) return result;
    drape_model_internal_force(s, drape_model_flags_for(s->effects_own | EFFECT_FLUID));
    if (!all_finite3(s, s->fx, s->fy, s->fz))
        return drape_world_fail(world, DRAPE_ERROR_OVERFLOW, caller, DRAPE_MESSAGE_OVERFLOW);
    interleave(s, s->fx, s->fy, s->fz, no_offset, xyz);
    return DRAPE_OK;
}

static drape_result write_vectors(drape_world* world, drape_surface_id id, const drape_real* xyz, size_t count,
                                  int positions, const char* caller)
{
    drape_result result;
    surface* s = resolve_idle(world, id, caller, &result);
    if (!s) return result;
    result = check_capacity(world, s, xyz, count, caller);
    if (result != DRAPE_OK) return result;
    if (!real_all_finite(xyz, 3 * (size_t)s->count))
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_ARRAY_NOT_FINITE);
    if (!real_all_within(xyz, 3 * (size_t)s->count, positions ? DRAPE_MAX_COORDINATE : DRAPE_MAX_VELOCITY))
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller,
                                positions ? DRAPE_MESSAGE_COORDINATE_RANGE : DRAPE_MESSAGE_VELOCITY_RANGE);
    drape_real *x = positions ? s->x : s->vx, *y = positions ? s->y : s->vy, *z = positions ? s->z : s->vz;
    const double* offset = positions ? s->origin : no_offset;
    for (int32_t i = 0; i < s->count; ++i) {
        x[i] = (drape_real)((double)xyz[3 * i] - offset[0]);
        y[i] = (drape_real)((double)xyz[3 * i + 1] - offset[1]);
        z[i] = (drape_real)((double)xyz[3 * i + 2] - offset[2]);
    }
    s->verlet_started = 0; /* Verlet restarts from the new state */
    if (s->implicit) s->implicit->history = 0; /* and BDF2 (its first step backward Euler) */
    surface_wake_up(s);
    return DRAPE_OK;
}

drape_result drape_surface_set_positions(drape_world* world, drape_surface_id surface_id, const drape_real* xyz,
                                         size_t count)
{
    return write_vectors(world, surface_id, xyz, count, 1, "drape_surface_set_positions");
}

drape_result drape_surface_set_velocities(drape_world* world, drape_surface_id surface_id, const drape_real* xyz,
                                          size_t count)
{
    return write_vectors(world, surface_id, xyz, count, 0, "drape_surface_set_velocities");
}

drape_result drape_surface_get_energy(drape_world* world, drape_surface_id surface_id, drape_energy* energy)
{
    static const char caller[] = "drape_surface_get_energy";
    drape_result result;
    surface* s = resolve_idle(world, surface_id, caller, &result);
    if (!s) return result;
    if (!energy) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_NULL_ARGUMENT);
    int32_t degenerate = 0;
    const uint32_t flags = drape_model_flags_for(s->effects_own) | MODEL_ENERGY;
    const double internal = drape_model_stress_rows(s, 0, s->n, flags, &degenerate, s->band_scratch);
    double kinetic = 0, gravity = 0, mass_total = 0;
    const double g[3] = {(double)world->gravity[0], (double)world->gravity[1], (double)world->gravity[2]};
    for (int32_t i = 0; i < s->count; ++i) {
        const double mass = 1 / (double)s->inv_mass[i];
        const double vx = (double)s->vx[i], vy = (double)s->vy[i], vz = (double)s->vz[i];
        kinetic += 0.5 * mass * (vx * vx + vy * vy + vz * vz);
        gravity -= mass * (g[0] * (double)s->x[i] + g[1] * (double)s->y[i] + g[2] * (double)s->z[i]);
        mass_total += mass;
    }
    /* -sum m g . (origin + r_local): the origin's part once, from the total mass. */
    gravity -= mass_total * (g[0] * s->origin[0] + g[1] * s->origin[1] + g[2] * s->origin[2]);
    if (!(internal - internal == 0 && kinetic - kinetic == 0 && gravity - gravity == 0))
        return drape_world_fail(world, DRAPE_ERROR_OVERFLOW, caller, DRAPE_MESSAGE_OVERFLOW);
    energy->internal = internal;
    energy->kinetic = kinetic;
    energy->gravity = gravity;
    return DRAPE_OK;
}

drape_result drape_surface_get_info(const drape_world* world, drape_surface_id surface_id, drape_surface_info* info)
{
    static const char caller[] = "drape_surface_get_info";
    /* Allowed while the world steps (it only reads counters). */
    const surface* s = drape_world_resolve(world, surface_id, caller);
    if (!s) return drape_world_is_live(world) ? DRAPE_ERROR_INVALID_HANDLE : DRAPE_ERROR_INVALID_ARGUMENT;
    if (!info) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_NULL_ARGUMENT);
    memset(info, 0, sizeof *info);
    info->resolution[0] = s->m;
    info->resolution[1] = s->n;
    info->node_count = s->count;
    info->boundary = s->boundary;
    info->integrator = s->integrator;
    info->substeps = s->substeps;
    info->pin_count = s->pins.count;
    info->force_count = s->forces.count;
    info->degenerate_nodes = s->degenerate_nodes;
    info->last_substeps = s->last_substeps;
    info->solver_iterations = s->solver_last_iterations;
    info->solver_residual = s->solver_last_residual;
    info->newton_iterations = s->newton_last_iterations;
    info->newton_residual = s->newton_last_residual;
    info->unconverged_steps = s->unconverged_steps;
    info->self_overloaded_steps = s->self_overloaded_steps;
    info->energy_limited_steps = s->energy_limited_steps;
    info->max_strain = drape_guard_max_strain(s, 0);
    info->overstretched_steps = s->overstretched_steps;
    info->inside_steps = s->inside_steps;
    info->needed_substeps = s->needed_substeps;
    info->solver_iterations_total = s->solver_iterations_total;
    info->tethered_nodes = s->tethered_nodes;
    info->self_contacts = s->self_contacts;
    info->self_rollbacks = s->self_rollbacks;
    info->rejected_steps = s->rejected_steps;
    info->failed_steps = s->failed_steps;
    info->asleep = s->asleep;
    info->iteration = s->iteration;
    info->spacing[0] = s->h1;
    info->spacing[1] = s->h2;
    info->user_data = s->user_data;
    for (int a = 0; a < 3; ++a) info->origin[a] = s->origin[a];
    return DRAPE_OK;
}

drape_result drape_surface_stable_time_step(drape_world* world, drape_surface_id surface_id, drape_real* time_step)
{
    static const char caller[] = "drape_surface_stable_time_step";
    drape_result result;
    surface* s = resolve_idle(world, surface_id, caller, &result);
    if (!s) return result;
    if (!time_step) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_NULL_ARGUMENT);
    const double dt = drape_stable_time_step(world, s);
    if (!(dt > 0)) return drape_world_fail(world, DRAPE_ERROR_OVERFLOW, caller, DRAPE_MESSAGE_OVERFLOW);
    *time_step = dt > (double)REAL_MAX ? REAL_MAX : (drape_real)dt;
    return DRAPE_OK;
}

/* x <- R x, R row-major. */
static void rotate(const drape_real* rotation, drape_real* x, drape_real* y, drape_real* z)
{
    const drape_real a = *x, b = *y, c = *z;
    *x = rotation[0] * a + rotation[1] * b + rotation[2] * c;
    *y = rotation[3] * a + rotation[4] * b + rotation[5] * c;
    *z = rotation[6] * a + rotation[7] * b + rotation[8] * c;
}

drape_result drape_surface_teleport(drape_world* world, drape_surface_id surface_id, const drape_real rotation[9],
                                    const drape_real translation[3], int32_t keep_velocity)
{
    static const char caller[] = "drape_surface_teleport";
    drape_result result;
    surface* s = resolve_idle(world, surface_id, caller, &result);
    if (!s) return result;
    if (!rotation || !translation || !real_all_finite(rotation, 9) || !real_all_finite(translation, 3))
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_TELEPORT_NOT_FINITE);
    /* R must be a rotation: R R^T = I and det R = +1, to 1e-4. */
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            const double rr = (double)(rotation[3 * i] * rotation[3 * j] + rotation[3 * i + 1] * rotation[3 * j + 1] +
                                       rotation[3 * i + 2] * rotation[3 * j + 2]);
            if (fabs(rr - (i == j ? 1.0 : 0.0)) > 1e-4)
                return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_TELEPORT_NOT_ORTHONORMAL);
        }
    const double det = (double)(rotation[0] * (rotation[4] * rotation[8] - rotation[5] * rotation[7]) -
                                rotation[1] * (rotation[3] * rotation[8] - rotation[5] * rotation[6]) +
                                rotation[2] * (rotation[3] * rotation[7] - rotation[4] * rotation[6]));
    if (det < 0) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_TELEPORT_REFLECTION);
    /* world' = R (origin + local) + t = (R origin + t) + R local: the translation moves the
     * origin (in double), the rotation turns the local arrays about it. Refuse, before changing
     * anything, a move that takes any position past the coordinate limit. */
    double origin[3];
    for (int a = 0; a < 3; ++a)
        origin[a] = (double)rotation[3 * a] * s->origin[0] + (double)rotation[3 * a + 1] * s->origin[1] +
                    (double)rotation[3 * a + 2] * s->origin[2] + (double)translation[a];
    const drape_real* const positions[6] = {s->x, s->y, s->z, s->rx, s->ry, s->rz};
    double reach = 0;
    for (int a = 0; a < 6; ++a) reach = drape_local_frame_largest(positions[a], s->count, reach);
    for (const constraint_record* pin = drape_constraints_first(&world->constraints, &s->pins); pin;
         pin = drape_constraints_next(&world->constraints, pin))
        for (int a = 0; a < 3; ++a) {
            if (pin->has_target && fabs((double)pin->value[a]) > reach) reach = fabs((double)pin->value[a]);
            if (fabs((double)pin->start[a]) > reach) reach = fabs((double)pin->start[a]); /* a moving pin's start */
        }
    const double far = fabs(origin[0]) + fabs(origin[1]) + fabs(origin[2]) + 1.7320508075688772 * reach;
    if (!(far <= DRAPE_MAX_COORDINATE))
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_COORDINATE_RANGE);
    /* |R v| = |v| up to rounding: a velocity within the limit stays finite. */
    for (int a = 0; a < 3; ++a) s->origin[a] = origin[a];
    for (int32_t i = 0; i < s->count; ++i) {
        rotate(rotation, &s->x[i], &s->y[i], &s->z[i]);
        rotate(rotation, &s->wx[i], &s->wy[i], &s->wz[i]);
        rotate(rotation, &s->rx[i], &s->ry[i], &s->rz[i]);
        if (keep_velocity) rotate(rotation, &s->vx[i], &s->vy[i], &s->vz[i]);
        else s->vx[i] = s->vy[i] = s->vz[i] = 0;
    }
    if (!keep_velocity) s->verlet_started = 0;
    if (s->implicit) s->implicit->history = 0; /* BDF2's previous state was not moved */
    surface_wake_up(s);
    static const drape_real none[3] = {0, 0, 0};
    drape_constraints_move_targets(&world->constraints, &s->pins, rotation, none);
    return DRAPE_OK;
}

drape_result drape_surface_wake(drape_world* world, drape_surface_id surface_id)
{
    drape_result result;
    surface* s = resolve_idle(world, surface_id, "drape_surface_wake", &result);
    if (!s) return result;
    surface_wake_up(s);
    return DRAPE_OK;
}

/* ---- pins and point forces ---- */

static drape_result add_record(drape_world* world, surface* s, const int32_t node[2], int64_t from, int64_t until,
                               int32_t has_target, const drape_real value[3], int pin, const char* caller)
{
    if (node[0] < 0 || node[0] >= s->m || node[1] < 0 || node[1] >= s->n)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_NODE_OUTSIDE_GRID);
    if (from < 0 || (until != DRAPE_FOREVER && until < from))
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_CONSTRAINT_INTERVAL);
    if (has_target != 0 && has_target != 1)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_PIN_HAS_TARGET);
    const int has_value = pin == 0 || has_target;
    if (has_value && !real_all_finite(value, 3))
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_CONSTRAINT_NOT_FINITE);
    if (has_value && !real_all_within(value, 3, pin ? DRAPE_MAX_COORDINATE : DRAPE_MAX_FORCE))
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller,
                                pin ? DRAPE_MESSAGE_COORDINATE_RANGE : DRAPE_MESSAGE_FORCE_RANGE);
    constraint_record* c = drape_constraints_append(&world->constraints, pin ? &s->pins : &s->forces);
    if (!c) return drape_world_fail(world, DRAPE_ERROR_OUT_OF_MEMORY, caller, DRAPE_MESSAGE_CONSTRAINT_CAPACITY_USED);
    c->node = node[0] + s->m * node[1];
    c->has_target = has_target;
    c->from = from;
    c->until = until;
    if (pin && has_target) surface_to_local(s, value, c->value); /* a target is a position */
    else for (int a = 0; a < 3; ++a) c->value[a] = has_value ? value[a] : 0;
    if (pin) {
        const drape_real rest[3] = {s->rx[c->node], s->ry[c->node], s->rz[c->node]};
        for (int a = 0; a < 3; ++a) c->start[a] = has_target ? c->value[a] : rest[a];
        s->tethers_dirty = 1;
    }
    drape_layout_update_effects(s);
    surface_wake_up(s);
    return DRAPE_OK;
}

drape_result drape_surface_add_pin(drape_world* world, drape_surface_id surface_id, const drape_pin_def* pin)
{
    static const char caller[] = "drape_surface_add_pin";
    drape_result result;
    surface* s = resolve_idle(world, surface_id, caller, &result);
    if (!s) return result;
    if (!pin) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_NULL_ARGUMENT);
    if (pin->internal_value != DEF_COOKIE)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_DEF, caller, DRAPE_MESSAGE_DEF_NOT_DEFAULTED);
    return add_record(world, s, pin->node, pin->from, pin->until, pin->has_target, pin->target, 1, caller);
}

drape_result drape_surface_add_force(drape_world* world, drape_surface_id surface_id, const drape_force_def* force)
{
    static const char caller[] = "drape_surface_add_force";
    drape_result result;
    surface* s = resolve_idle(world, surface_id, caller, &result);
    if (!s) return result;
    if (!force) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_NULL_ARGUMENT);
    if (force->internal_value != DEF_COOKIE)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_DEF, caller, DRAPE_MESSAGE_DEF_NOT_DEFAULTED);
    return add_record(world, s, force->node, force->from, force->until, 0, force->force, 0, caller);
}

drape_result drape_surface_clear_constraints(drape_world* world, drape_surface_id surface_id)
{
    drape_result result;
    surface* s = resolve_idle(world, surface_id, "drape_surface_clear_constraints", &result);
    if (!s) return result;
    drape_constraints_release(&world->constraints, &s->pins);
    drape_constraints_release(&world->constraints, &s->forces);
    s->pins_moving = 0;
    s->tethers_dirty = 1;
    s->tethered_nodes = 0;
    drape_layout_update_effects(s);
    return DRAPE_OK;
}

drape_result drape_surface_set_pin_targets(drape_world* world, drape_surface_id surface_id, int32_t first_pin,
                                           int32_t count, const drape_real* xyz)
{
    static const char caller[] = "drape_surface_set_pin_targets";
    drape_result result;
    surface* s = resolve_idle(world, surface_id, caller, &result);
    if (!s) return result;
    if (!xyz && count > 0) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_NULL_ARGUMENT);
    if (first_pin < 0 || count < 0 || count > s->pins.count - first_pin)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_PIN_RANGE);
    /* Check everything before changing anything; targets obey the limit of every position. */
    for (int32_t j = 0; j < count; ++j) {
        if (!real_all_finite(xyz + 3 * j, 3))
            return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_PIN_TARGETS_NOT_FINITE);
        if (!real_all_within(xyz + 3 * j, 3, DRAPE_MAX_COORDINATE))
            return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_COORDINATE_RANGE);
    }
    constraint_record* c = drape_constraints_at(&world->constraints, &s->pins, first_pin);
    for (int32_t j = 0; j < count; ++j, c = drape_constraints_next(&world->constraints, c)) {
        DRAPE_ASSERT(c != NULL);
        drape_real local[3];
        surface_to_local(s, xyz + 3 * j, local);
        if (drape_constraints_retarget(c, local)) s->pins_moving = 1;
    }
    surface_wake_up(s);
    return DRAPE_OK;
}

drape_result drape_material_set_stiffness(drape_material* material, drape_real stretch_stiffness,
                                          drape_real bending_stiffness)
{
    if (!material || !real_is_finite(stretch_stiffness) || !real_is_finite(bending_stiffness) ||
        stretch_stiffness < 0 || bending_stiffness < 0)
        return DRAPE_ERROR_INVALID_ARGUMENT;
    /* docs/materials.md: W = Phi eps^2 with eps11 = (1 + e)^2 - 1 ~ 2e gives W = 4 Phi e^2 = Y e^2 / 2;
     * W = Psi kappa^2 = D kappa^2 / 2. */
    for (int a = 0; a < 3; ++a) {
        material->metric[a] = stretch_stiffness / 8;
        material->curvature[a] = bending_stiffness / 2;
    }
    return DRAPE_OK;
}

