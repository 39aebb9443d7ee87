/* Surfaces: every public drape_surface_* call (create, destroy, handles, the state's getters and
 * setters, energy, teleport, pins and forces) and the surface def's defaults. The memory layout
 * and initial state are in surface_layout.c; the constraint records in constraints.c. */
#include "surface.h"

#include "constraints.h"
#include "model.h"
#include "stability.h"
#include "world.h"

#include <string.h>

/* ---- defaults and creation ---- */

drape_material drape_default_material(void)
{
    drape_material material;
    memset(&material, 0, sizeof material);
    material.density = (drape_real)0.2;
    for (int a = 0; a < 3; ++a) {
        material.metric[a] = 2000;
        material.curvature[a] = (drape_real)0.5;
    }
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
    def.internal_value = DEF_COOKIE;
    return def;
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
    if (def->boundary != DRAPE_BOUNDARY_INWARD && def->boundary != DRAPE_BOUNDARY_ZEROED)
        return DRAPE_MESSAGE_SURFACE_BOUNDARY;
    if (def->integrator != DRAPE_INTEGRATOR_EULER && def->integrator != DRAPE_INTEGRATOR_VERLET &&
        def->integrator != DRAPE_INTEGRATOR_SEMI_IMPLICIT)
        return DRAPE_MESSAGE_SURFACE_INTEGRATOR;
    if (!real_is_finite(def->solver_tolerance) || !(def->solver_tolerance > 0) || !(def->solver_tolerance < 1))
        return DRAPE_MESSAGE_SOLVER_TOLERANCE;
    if (def->solver_iterations < 1 || def->solver_iterations > 100000) return DRAPE_MESSAGE_SOLVER_ITERATIONS;
    if ((def->substeps < 1 && def->substeps != DRAPE_SUBSTEPS_AUTO) || def->substeps > 100000)
        return DRAPE_MESSAGE_SUBSTEPS;
    if (def->max_substeps < 1 || def->max_substeps > 100000) return DRAPE_MESSAGE_MAX_SUBSTEPS;
    if (!real_is_finite(def->max_speed) || def->max_speed < 0) return DRAPE_MESSAGE_MAX_SPEED;
    if (!real_is_finite(def->sleep_speed) || def->sleep_speed < 0) return DRAPE_MESSAGE_SLEEP_SPEED;
    const double h1 = (double)def->size[0] / (def->resolution[0] - 1), h2 = (double)def->size[1] / (def->resolution[1] - 1);
    if (!(h1 > 1e-6 && h2 > 1e-6 && h1 < 1e6 && h2 < 1e6)) return DRAPE_MESSAGE_GRID_SPACING;
    return DRAPE_MESSAGE_NONE;
}

drape_result drape_surface_create(drape_world* world, const drape_surface_def* def, drape_surface_id* out_surface)
{
    static const char caller[] = "drape_surface_create";
    if (out_surface) memset(out_surface, 0, sizeof *out_surface);
    if (!drape_world_is_live(world)) return DRAPE_ERROR_INVALID_ARGUMENT;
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
    unsigned char* block = drape_memory_pool_alloc(&world->pool, drape_layout_bytes(m, n), (uint32_t)slot_index);
    if (!block) return drape_world_fail(world, DRAPE_ERROR_OUT_OF_MEMORY, caller, DRAPE_MESSAGE_MEMORY_FULL);
    surface* s = (surface*)(void*)block;
    memset(s, 0, sizeof *s);
    s->m = m;
    s->n = n;
    s->count = (int32_t)count;
    drape_layout_arrays(s);
    drape_layout_init(s, def);
    drape_world_take_slot(world, slot_index, s, out_surface);
    return DRAPE_OK;
}

drape_result drape_surface_destroy(drape_world* world, drape_surface_id surface_id)
{
    surface* s = drape_world_resolve(world, surface_id, "drape_surface_destroy");
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
    drape_constraints_release(&world->constraints, &s->pins);
    drape_constraints_release(&world->constraints, &s->forces);
    drape_world_release_slot(world, surface_id);
    drape_memory_pool_free(&world->pool, (unsigned char*)s);
    return DRAPE_OK;
}

/* ---- the public calls that read and write a surface ---- */

static drape_result check_capacity(const drape_world* world, const surface* s, const void* xyz, size_t capacity,
                                   const char* caller)
{
    if (!xyz) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_NULL_ARGUMENT);
    if (capacity < 3 * (size_t)s->count)
        return drape_world_fail(world, DRAPE_ERROR_BUFFER_TOO_SMALL, caller, DRAPE_MESSAGE_ARRAY_TOO_SHORT);
    return DRAPE_OK;
}

static void interleave(const surface* s, const drape_real* x, const drape_real* y, const drape_real* z, drape_real* xyz)
{
    for (int32_t i = 0; i < s->count; ++i) {
        xyz[3 * i] = x[i];
        xyz[3 * i + 1] = y[i];
        xyz[3 * i + 2] = z[i];
    }
}

static drape_result read_vectors(const drape_world* world, drape_surface_id id, drape_real* xyz, size_t capacity,
                                 int which, const char* caller)
{
    const surface* s = drape_world_resolve(world, id, caller);
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
    drape_result result = check_capacity(world, s, xyz, capacity, caller);
    if (result != DRAPE_OK) return result;
    if (which == 0) interleave(s, s->x, s->y, s->z, xyz);
    else if (which == 1) interleave(s, s->rx, s->ry, s->rz, xyz);
    else interleave(s, s->vx, s->vy, s->vz, xyz);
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
    surface* s = drape_world_resolve(world, surface_id, caller);
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
    drape_result result = check_capacity(world, s, xyz, capacity, caller);
    if (result != DRAPE_OK) return result;
    /* The normals come with the stress pass; the force arrays are scratch between steps. */
    int32_t degenerate = 0;
    drape_model_stress_rows(s, 0, s->n, MODEL_NORMALS, &degenerate, s->band_scratch);
    s->degenerate_nodes = degenerate;
    interleave(s, s->nx, s->ny, s->nz, xyz);
    return DRAPE_OK;
}

drape_result drape_surface_get_internal_forces(drape_world* world, drape_surface_id surface_id, drape_real* xyz,
                                               size_t capacity)
{
    static const char caller[] = "drape_surface_get_internal_forces";
    surface* s = drape_world_resolve(world, surface_id, caller);
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
    drape_result result = check_capacity(world, s, xyz, capacity, caller);
    if (result != DRAPE_OK) return result;
    drape_model_internal_force(s, drape_model_flags_for(s->effects_own | EFFECT_FLUID));
    interleave(s, s->fx, s->fy, s->fz, xyz);
    return DRAPE_OK;
}

static drape_result write_vectors(drape_world* world, drape_surface_id id, const drape_real* xyz, size_t count,
                                  int positions, const char* caller)
{
    surface* s = drape_world_resolve(world, id, caller);
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
    drape_result result = check_capacity(world, s, xyz, count, caller);
    if (result != DRAPE_OK) return result;
    if (!real_all_finite(xyz, 3 * (size_t)s->count))
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_ARRAY_NOT_FINITE);
    drape_real *x = positions ? s->x : s->vx, *y = positions ? s->y : s->vy, *z = positions ? s->z : s->vz;
    for (int32_t i = 0; i < s->count; ++i) {
        x[i] = xyz[3 * i];
        y[i] = xyz[3 * i + 1];
        z[i] = xyz[3 * i + 2];
    }
    s->verlet_started = 0; /* Verlet restarts from the new state */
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
    surface* s = drape_world_resolve(world, surface_id, caller);
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
    if (!energy) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_NULL_ARGUMENT);
    int32_t degenerate = 0;
    const uint32_t flags = drape_model_flags_for(s->effects_own) | MODEL_ENERGY;
    energy->internal = drape_model_stress_rows(s, 0, s->n, flags, &degenerate, s->band_scratch);
    double kinetic = 0, gravity = 0;
    const double g[3] = {(double)world->gravity[0], (double)world->gravity[1], (double)world->gravity[2]};
    for (int32_t i = 0; i < s->count; ++i) {
        const double mass = 1 / (double)s->inv_mass[i];
        const double vx = (double)s->vx[i], vy = (double)s->vy[i], vz = (double)s->vz[i];
        kinetic += 0.5 * mass * (vx * vx + vy * vy + vz * vz);
        gravity -= mass * (g[0] * (double)s->x[i] + g[1] * (double)s->y[i] + g[2] * (double)s->z[i]);
    }
    energy->kinetic = kinetic;
    energy->gravity = gravity;
    return DRAPE_OK;
}

drape_result drape_surface_get_info(const drape_world* world, drape_surface_id surface_id, drape_surface_info* info)
{
    static const char caller[] = "drape_surface_get_info";
    const surface* s = drape_world_resolve(world, surface_id, caller);
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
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
    info->rejected_steps = s->rejected_steps;
    info->failed_steps = s->failed_steps;
    info->asleep = s->asleep;
    info->iteration = s->iteration;
    info->spacing[0] = s->h1;
    info->spacing[1] = s->h2;
    info->user_data = s->user_data;
    return DRAPE_OK;
}

drape_result drape_surface_stable_time_step(drape_world* world, drape_surface_id surface_id, drape_real* time_step)
{
    static const char caller[] = "drape_surface_stable_time_step";
    surface* s = drape_world_resolve(world, surface_id, caller);
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
    if (!time_step) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_NULL_ARGUMENT);
    const double dt = drape_stable_time_step(world, s);
    *time_step = dt > (double)REAL_MAX ? REAL_MAX : (drape_real)dt;
    return DRAPE_OK;
}

static void rotate(const drape_real* rotation, drape_real* x, drape_real* y, drape_real* z, const drape_real* t)
{
    const drape_real a = *x, b = *y, c = *z;
    *x = rotation[0] * a + rotation[1] * b + rotation[2] * c + t[0];
    *y = rotation[3] * a + rotation[4] * b + rotation[5] * c + t[1];
    *z = rotation[6] * a + rotation[7] * b + rotation[8] * c + t[2];
}

drape_result drape_surface_teleport(drape_world* world, drape_surface_id surface_id, const drape_real rotation[9],
                                    const drape_real translation[3], int32_t keep_velocity)
{
    static const char caller[] = "drape_surface_teleport";
    surface* s = drape_world_resolve(world, surface_id, caller);
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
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
    const drape_real none[3] = {0, 0, 0};
    /* Refuse a move that would overflow anything, before changing anything. */
    drape_real probe = 0;
    for (int32_t i = 0; i < s->count; ++i) {
        drape_real a = s->x[i], b = s->y[i], c = s->z[i], d = s->rx[i], e = s->ry[i], f = s->rz[i];
        rotate(rotation, &a, &b, &c, translation);
        rotate(rotation, &d, &e, &f, translation);
        probe += (a - a) + (b - b) + (c - c) + (d - d) + (e - e) + (f - f);
    }
    for (const constraint_record* pin = drape_constraints_first(&world->constraints, &s->pins); pin;
         pin = drape_constraints_next(&world->constraints, pin)) {
        drape_real a = pin->value[0], b = pin->value[1], c = pin->value[2];
        rotate(rotation, &a, &b, &c, translation);
        probe += (a - a) + (b - b) + (c - c);
    }
    if (probe != 0)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_TELEPORT_OVERFLOW);
    for (int32_t i = 0; i < s->count; ++i) {
        rotate(rotation, &s->x[i], &s->y[i], &s->z[i], translation);
        rotate(rotation, &s->wx[i], &s->wy[i], &s->wz[i], none);
        rotate(rotation, &s->rx[i], &s->ry[i], &s->rz[i], translation);
        if (keep_velocity) rotate(rotation, &s->vx[i], &s->vy[i], &s->vz[i], none);
        else s->vx[i] = s->vy[i] = s->vz[i] = 0;
    }
    if (!keep_velocity) s->verlet_started = 0;
    surface_wake_up(s);
    for (constraint_record* c = drape_constraints_first(&world->constraints, &s->pins); c;
         c = drape_constraints_next(&world->constraints, c)) {
        if (c->has_target) rotate(rotation, &c->value[0], &c->value[1], &c->value[2], translation);
    }
    return DRAPE_OK;
}

drape_result drape_surface_wake(drape_world* world, drape_surface_id surface_id)
{
    surface* s = drape_world_resolve(world, surface_id, "drape_surface_wake");
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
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
    if ((pin == 0 || has_target) && !real_all_finite(value, 3))
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_CONSTRAINT_NOT_FINITE);
    constraint_record* c = drape_constraints_append(&world->constraints, pin ? &s->pins : &s->forces);
    if (!c) return drape_world_fail(world, DRAPE_ERROR_OUT_OF_MEMORY, caller, DRAPE_MESSAGE_CONSTRAINT_CAPACITY_USED);
    c->node = node[0] + s->m * node[1];
    c->has_target = has_target;
    c->from = from;
    c->until = until;
    for (int a = 0; a < 3; ++a) c->value[a] = (pin == 0 || has_target) ? value[a] : 0;
    drape_layout_update_effects(s);
    surface_wake_up(s);
    return DRAPE_OK;
}

drape_result drape_surface_add_pin(drape_world* world, drape_surface_id surface_id, const drape_pin_def* pin)
{
    static const char caller[] = "drape_surface_add_pin";
    surface* s = drape_world_resolve(world, surface_id, caller);
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
    if (!pin) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_NULL_ARGUMENT);
    if (pin->internal_value != DEF_COOKIE)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_DEF, caller, DRAPE_MESSAGE_DEF_NOT_DEFAULTED);
    return add_record(world, s, pin->node, pin->from, pin->until, pin->has_target, pin->target, 1, caller);
}

drape_result drape_surface_add_force(drape_world* world, drape_surface_id surface_id, const drape_force_def* force)
{
    static const char caller[] = "drape_surface_add_force";
    surface* s = drape_world_resolve(world, surface_id, caller);
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
    if (!force) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, DRAPE_MESSAGE_NULL_ARGUMENT);
    if (force->internal_value != DEF_COOKIE)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_DEF, caller, DRAPE_MESSAGE_DEF_NOT_DEFAULTED);
    return add_record(world, s, force->node, force->from, force->until, 0, force->force, 0, caller);
}

drape_result drape_surface_clear_constraints(drape_world* world, drape_surface_id surface_id)
{
    surface* s = drape_world_resolve(world, surface_id, "drape_surface_clear_constraints");
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
    drape_constraints_release(&world->constraints, &s->pins);
    drape_constraints_release(&world->constraints, &s->forces);
    drape_layout_update_effects(s);
    return DRAPE_OK;
}

