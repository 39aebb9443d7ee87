/* Surfaces: memory layout, initial state, and the calls that read and write their state. */
#include "surface.h"

#include "model.h"
#include "stability.h"
#include "world.h"

#include <string.h>

/* Per-node arrays: x y z, v, previous r, rest r, G0, B0, force, normal (24), inverse mass (1),
 * the 15 stress arrays, the guard's 9 backups and the semi-implicit solver's 9 vectors. */
#define NODE_ARRAYS 58
#define EDGE_ARRAYS 6  /* area, w, w2nd along x1 (m) and along x2 (n) */
#define ALL_ARRAYS (NODE_ARRAYS + 1 + EDGE_ARRAYS + 2) /* + band scratch, band energy and count */

/* Every array is rounded up to whole MEMORY_ALIGN bytes. */
static size_t array_bytes(int32_t count) { return memory_align(sizeof(drape_real) * (size_t)count); }

/* The per-node arrays take an odd number of 64-byte lines each, so that the same node of
 * successive arrays falls in different L1 sets. With strides that are a multiple of 4 KB (a
 * 64 x 64 or 128 x 128 float grid) the kernels' 60-odd streams all met in the same sets and
 * thrashed them: those sizes ran 1.7x to 1.9x slower per node than 100 x 100. */
#define NODE_ARRAY_SLACK 128 /* the most node_array_bytes adds to an array's own bytes */
static size_t node_array_bytes(int32_t count)
{
    const size_t lines = (sizeof(drape_real) * (size_t)count + 63) / 64;
    return 64 * (lines | 1u);
}

static int32_t band_count_of(int32_t n) { return (n + SURFACE_BAND_ROWS - 1) / SURFACE_BAND_ROWS; }

size_t drape_surface_bytes(int32_t m, int32_t n)
{
    const int32_t count = m * n, bands = band_count_of(n);
    return memory_align(sizeof(surface)) + NODE_ARRAYS * node_array_bytes(count) + array_bytes(9 * m * bands) +
           3 * array_bytes(m) + 3 * array_bytes(n) + memory_align(sizeof(double) * (size_t)bands) +
           memory_align(sizeof(int32_t) * (size_t)bands);
}

size_t drape_surface_bytes_fixed(void)
{
    return memory_align(sizeof(surface)) + NODE_ARRAYS * NODE_ARRAY_SLACK + (ALL_ARRAYS - NODE_ARRAYS) * MEMORY_ALIGN +
           2 * MEMORY_ALIGN;
}

/* With m, n >= 3 and B = ceil(n / 16) bands: 9 m B <= 9 m n / 16 + 9 m, 9 m + 3 m <= 4 m n,
 * 3 n <= m n and the 12 bytes a band <= one real a node, so NODE_ARRAYS + 7 reals a node bound
 * everything and surface_bytes <= fixed + count * per_node for every shape. */
size_t drape_surface_bytes_per_node(void) { return sizeof(drape_real) * (NODE_ARRAYS + 7); }

void drape_surface_layout(surface* s)
{
    unsigned char* cursor = (unsigned char*)s + memory_align(sizeof(surface));
    const size_t node = node_array_bytes(s->count), column = array_bytes(s->m), rowb = array_bytes(s->n);
#define TAKE(field, bytes) (field = (drape_real*)(void*)cursor, cursor += (bytes))
    TAKE(s->x, node); TAKE(s->y, node); TAKE(s->z, node);
    TAKE(s->vx, node); TAKE(s->vy, node); TAKE(s->vz, node);
    TAKE(s->wx, node); TAKE(s->wy, node); TAKE(s->wz, node);
    TAKE(s->rx, node); TAKE(s->ry, node); TAKE(s->rz, node);
    TAKE(s->fx, node); TAKE(s->fy, node); TAKE(s->fz, node);
    TAKE(s->nx, node); TAKE(s->ny, node); TAKE(s->nz, node);
    TAKE(s->inv_mass, node);
    for (int a = 0; a < 9; ++a) TAKE(s->backup[a], node);
    for (int a = 0; a < 9; ++a) TAKE(s->solver[a], node);
    for (int a = 0; a < 3; ++a) {
        TAKE(s->g0[a], node); TAKE(s->b0[a], node);
        TAKE(s->stress.p1[a], node); TAKE(s->stress.p2[a], node);
        TAKE(s->stress.q11[a], node); TAKE(s->stress.q12[a], node); TAKE(s->stress.q22[a], node);
    }
    s->band_count = band_count_of(s->n);
    TAKE(s->band_scratch, array_bytes(9 * s->m * s->band_count));
    TAKE(s->area1, column); TAKE(s->w1, column); TAKE(s->w11, column);
    TAKE(s->area2, rowb); TAKE(s->w2, rowb); TAKE(s->w22, rowb);
#undef TAKE
    s->band_energy = (double*)(void*)cursor;
    cursor += memory_align(sizeof(double) * (size_t)s->band_count);
    s->band_degenerate = (int32_t*)(void*)cursor;
}

static void edge_weights(int32_t count, drape_real h, int32_t zeroed, drape_real* area, drape_real* w, drape_real* w2nd)
{
    for (int32_t k = 0; k < count; ++k) {
        const int border = k == 0 || k == count - 1;
        area[k] = border ? h / 2 : h;
        w[k] = (zeroed && k == count - 1) ? 0 : 1;
        w2nd[k] = (zeroed && border) ? 0 : 1;
    }
}

void drape_surface_update_effects(surface* s)
{
    const drape_material* mat = &s->material;
    uint32_t e = 0;
    for (int a = 0; a < 3; ++a)
        if (mat->curvature[a] != 0 || mat->coupling[a] != 0) e |= EFFECT_CURVATURE;
    if (mat->damping > 0) e |= EFFECT_DAMPING;
    if (s->pin_count > 0) e |= EFFECT_PINS;
    if (s->force_count > 0) e |= EFFECT_FORCES;
    if (s->effect) e |= EFFECT_CUSTOM;
    s->effects_own = e;
}

void drape_surface_init(surface* s, const drape_surface_def* def)
{
    const int32_t m = s->m, n = s->n;
    s->boundary = def->boundary;
    s->integrator = def->integrator;
    s->substeps = def->substeps;
    s->max_substeps = def->max_substeps;
    s->max_speed = def->max_speed;
    s->sleep_speed = def->sleep_speed;
    s->solver_tolerance = def->solver_tolerance;
    s->solver_iterations = def->solver_iterations;
    s->effect = def->effect;
    s->effect_user = def->effect_user;
    s->last_substeps = def->substeps > 0 ? def->substeps : 1;
    s->material = def->material;
    s->user_data = def->user_data;
    s->h1 = def->size[0] / (drape_real)(m - 1);
    s->h2 = def->size[1] / (drape_real)(n - 1);
    s->inv_h1 = 1 / s->h1;
    s->inv_h2 = 1 / s->h2;
    for (int a = 0; a < 3; ++a) {
        const drape_real twice = a == 1 ? 2 : 1; /* W counts the 12 entry twice */
        s->coefficients.phi[a] = twice * def->material.metric[a];
        s->coefficients.psi[a] = twice * def->material.curvature[a];
        s->coefficients.theta[a] = twice * def->material.coupling[a];
    }
    edge_weights(m, s->h1, def->boundary == DRAPE_BOUNDARY_ZEROED, s->area1, s->w1, s->w11);
    edge_weights(n, s->h2, def->boundary == DRAPE_BOUNDARY_ZEROED, s->area2, s->w2, s->w22);
    const drape_real inv_density = 1 / def->material.density;
    for (int32_t l = 0; l < n; ++l) {
        for (int32_t k = 0; k < m; ++k) {
            const int32_t i = k + m * l;
            const drape_real u = s->h1 * (drape_real)k, v = s->h2 * (drape_real)l;
            s->rx[i] = def->origin[0] + u * def->axis1[0] + v * def->axis2[0];
            s->ry[i] = def->origin[1] + u * def->axis1[1] + v * def->axis2[1];
            s->rz[i] = def->origin[2] + u * def->axis1[2] + v * def->axis2[2];
            s->inv_mass[i] = inv_density / (s->area1[k] * s->area2[l]);
        }
    }
    const size_t node = sizeof(drape_real) * (size_t)s->count;
    memcpy(s->x, s->rx, node);
    memcpy(s->y, s->ry, node);
    memcpy(s->z, s->rz, node);
    memset(s->wx, 0, node);
    memset(s->wy, 0, node);
    memset(s->wz, 0, node);
    memset(s->vx, 0, node);
    memset(s->vy, 0, node);
    memset(s->vz, 0, node);
    memset(s->fx, 0, node);
    memset(s->fy, 0, node);
    memset(s->fz, 0, node);
    memset(s->nx, 0, node);
    memset(s->ny, 0, node);
    memset(s->nz, 0, node);
    drape_model_rest_geometry(s);
    drape_surface_update_effects(s);
}

/* ---- the public calls that read and write a surface ---- */

static drape_result check_capacity(const drape_world* world, const surface* s, const void* xyz, size_t capacity,
                                   const char* caller)
{
    if (!xyz) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "the array is NULL");
    if (capacity < 3 * (size_t)s->count)
        return drape_world_fail(world, DRAPE_ERROR_BUFFER_TOO_SMALL, caller, "the array holds fewer than 3 node_count reals");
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
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "the array holds a NaN or an infinity");
    drape_real *x = positions ? s->x : s->vx, *y = positions ? s->y : s->vy, *z = positions ? s->z : s->vz;
    for (int32_t i = 0; i < s->count; ++i) {
        x[i] = xyz[3 * i];
        y[i] = xyz[3 * i + 1];
        z[i] = xyz[3 * i + 2];
    }
    s->verlet_started = 0; /* Verlet restarts from the new state */
    drape_surface_wake_up(s);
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
    if (!energy) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "energy is NULL");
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
    if (!info) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "info is NULL");
    memset(info, 0, sizeof *info);
    info->resolution[0] = s->m;
    info->resolution[1] = s->n;
    info->node_count = s->count;
    info->boundary = s->boundary;
    info->integrator = s->integrator;
    info->substeps = s->substeps;
    info->pin_count = s->pin_count;
    info->force_count = s->force_count;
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
    if (!time_step) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "time_step is NULL");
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
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "rotation and translation must be finite");
    /* R must be a rotation: R R^T = I and det R = +1, to 1e-4. */
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            const double rr = (double)(rotation[3 * i] * rotation[3 * j] + rotation[3 * i + 1] * rotation[3 * j + 1] +
                                       rotation[3 * i + 2] * rotation[3 * j + 2]);
            if (fabs(rr - (i == j ? 1.0 : 0.0)) > 1e-4)
                return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "rotation is not orthonormal");
        }
    const double det = (double)(rotation[0] * (rotation[4] * rotation[8] - rotation[5] * rotation[7]) -
                                rotation[1] * (rotation[3] * rotation[8] - rotation[5] * rotation[6]) +
                                rotation[2] * (rotation[3] * rotation[7] - rotation[4] * rotation[6]));
    if (det < 0) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "rotation is a reflection");
    const drape_real none[3] = {0, 0, 0};
    /* Refuse a move that would overflow anything, before changing anything. */
    drape_real probe = 0;
    for (int32_t i = 0; i < s->count; ++i) {
        drape_real a = s->x[i], b = s->y[i], c = s->z[i], d = s->rx[i], e = s->ry[i], f = s->rz[i];
        rotate(rotation, &a, &b, &c, translation);
        rotate(rotation, &d, &e, &f, translation);
        probe += (a - a) + (b - b) + (c - c) + (d - d) + (e - e) + (f - f);
    }
    for (uint32_t r = s->pin_head; r != 0; r = world->constraints[r - 1].next) {
        const constraint_record* pin = &world->constraints[r - 1];
        drape_real a = pin->value[0], b = pin->value[1], c = pin->value[2];
        rotate(rotation, &a, &b, &c, translation);
        probe += (a - a) + (b - b) + (c - c);
    }
    if (probe != 0)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "the moved surface would not be finite");
    for (int32_t i = 0; i < s->count; ++i) {
        rotate(rotation, &s->x[i], &s->y[i], &s->z[i], translation);
        rotate(rotation, &s->wx[i], &s->wy[i], &s->wz[i], none);
        rotate(rotation, &s->rx[i], &s->ry[i], &s->rz[i], translation);
        if (keep_velocity) rotate(rotation, &s->vx[i], &s->vy[i], &s->vz[i], none);
        else s->vx[i] = s->vy[i] = s->vz[i] = 0;
    }
    if (!keep_velocity) s->verlet_started = 0;
    drape_surface_wake_up(s);
    for (uint32_t r = s->pin_head; r != 0; r = world->constraints[r - 1].next) {
        constraint_record* c = &world->constraints[r - 1];
        if (c->has_target) rotate(rotation, &c->value[0], &c->value[1], &c->value[2], translation);
    }
    return DRAPE_OK;
}

drape_result drape_surface_wake(drape_world* world, drape_surface_id surface_id)
{
    surface* s = drape_world_resolve(world, surface_id, "drape_surface_wake");
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
    drape_surface_wake_up(s);
    return DRAPE_OK;
}
