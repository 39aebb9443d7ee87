/* Effects: external forces and constraints (DESIGN.md section 2, "Other forces", "Constraints"). */
#include "effects.h"

#include "vectorize.h"

static int active(const constraint_record* c, int64_t iteration)
{
    return iteration >= c->from && (c->until < 0 || iteration < c->until);
}

/* Row kernels, with restrict parameters so that the loops vectorise. */
static DRAPE_ALWAYS_INLINE void gravity_row(drape_real* restrict fx, drape_real* restrict fy, drape_real* restrict fz,
                        const drape_real* restrict area1, int32_t m, drape_real row_mass, const drape_real g[3])
{
    for (int32_t k = 0; k < m; ++k) {
        const drape_real mass = row_mass * area1[k];
        fx[k] += mass * g[0];
        fy[k] += mass * g[1];
        fz[k] += mass * g[2];
    }
}

static DRAPE_ALWAYS_INLINE void damping_row(drape_real* restrict fx, drape_real* restrict fy, drape_real* restrict fz,
                        const drape_real* restrict vx, const drape_real* restrict vy, const drape_real* restrict vz,
                        const drape_real* restrict area1, int32_t m, drape_real row_gamma)
{
    for (int32_t k = 0; k < m; ++k) {
        const drape_real c = row_gamma * area1[k];
        fx[k] -= c * vx[k];
        fy[k] -= c * vy[k];
        fz[k] -= c * vz[k];
    }
}

/* Terzopoulos et al. 1987: nu A [n . (u - v)] n, with the normals of the stress pass. */
static DRAPE_ALWAYS_INLINE void fluid_row(drape_real* restrict fx, drape_real* restrict fy, drape_real* restrict fz,
                      const drape_real* restrict vx, const drape_real* restrict vy, const drape_real* restrict vz,
                      const drape_real* restrict nx, const drape_real* restrict ny, const drape_real* restrict nz,
                      const drape_real* restrict area1, int32_t m, drape_real row_nu, const drape_real u[3])
{
    for (int32_t k = 0; k < m; ++k) {
        const drape_real along = (nx[k] * (u[0] - vx[k]) + ny[k] * (u[1] - vy[k]) + nz[k] * (u[2] - vz[k])) * row_nu * area1[k];
        fx[k] += along * nx[k];
        fy[k] += along * ny[k];
        fz[k] += along * nz[k];
    }
}

static DRAPE_ALWAYS_INLINE void field_forces_body(const drape_world* world, surface* s, uint32_t effects,
                                                  int32_t row_begin, int32_t row_end)
{
    const int32_t m = s->m;
    for (int32_t l = row_begin; l < row_end; ++l) {
        const int32_t o = m * l;
        if (effects & EFFECT_GRAVITY)
            gravity_row(s->fx + o, s->fy + o, s->fz + o, s->area1, m, s->material.density * s->area2[l], world->gravity);
        if (effects & EFFECT_DAMPING)
            damping_row(s->fx + o, s->fy + o, s->fz + o, s->vx + o, s->vy + o, s->vz + o, s->area1, m,
                        s->material.damping * s->area2[l]);
        if (effects & EFFECT_FLUID)
            fluid_row(s->fx + o, s->fy + o, s->fz + o, s->vx + o, s->vy + o, s->vz + o, s->nx + o, s->ny + o, s->nz + o,
                      s->area1, m, world->fluid_viscosity * s->area2[l], world->fluid_velocity);
    }
}

DRAPE_KERNEL_COPIES(field_forces, (const drape_world* world, surface* s, uint32_t effects, int32_t row_begin, int32_t row_end),
                    (world, s, effects, row_begin, row_end))

void drape_effects_add_field_forces(const drape_world* world, surface* s, uint32_t effects, int32_t row_begin,
                                    int32_t row_end, uint32_t wide)
{
    DRAPE_KERNEL_RUN(wide, field_forces, (world, s, effects, row_begin, row_end));
}

void drape_effects_add_point_forces(const drape_world* world, surface* s, int32_t first, int32_t last)
{
    for (uint32_t r = s->force_head; r != 0; r = world->constraints[r - 1].next) {
        const constraint_record* c = &world->constraints[r - 1];
        if (!active(c, s->iteration) || c->node < first || c->node >= last) continue;
        s->fx[c->node] += c->value[0];
        s->fy[c->node] += c->value[1];
        s->fz[c->node] += c->value[2];
    }
}

void drape_effects_apply_pins(const drape_world* world, surface* s, int32_t first, int32_t last)
{
    for (uint32_t r = s->pin_head; r != 0; r = world->constraints[r - 1].next) {
        const constraint_record* c = &world->constraints[r - 1];
        if (!active(c, s->iteration) || c->node < first || c->node >= last) continue;
        const int32_t i = c->node;
        const drape_real x = c->has_target ? c->value[0] : s->rx[i];
        const drape_real y = c->has_target ? c->value[1] : s->ry[i];
        const drape_real z = c->has_target ? c->value[2] : s->rz[i];
        s->x[i] = x;
        s->y[i] = y;
        s->z[i] = z;
        s->vx[i] = s->vy[i] = s->vz[i] = 0;
        s->wx[i] = s->wy[i] = s->wz[i] = 0;
    }
}

void drape_effects_release_constraints(drape_world* world, uint32_t* head, uint32_t* tail, int32_t* count)
{
    while (*head != 0) {
        constraint_record* c = &world->constraints[*head - 1];
        const uint32_t next = c->next;
        c->next = world->free_constraint;
        world->free_constraint = *head;
        *head = next;
        world->constraint_count -= 1;
    }
    *tail = 0;
    *count = 0;
}

static drape_result add_record(drape_world* world, surface* s, const int32_t node[2], int64_t from, int64_t until,
                               int32_t has_target, const drape_real value[3], int pin, const char* caller)
{
    if (node[0] < 0 || node[0] >= s->m || node[1] < 0 || node[1] >= s->n)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "the node lies outside the grid");
    if (from < 0 || (until != DRAPE_FOREVER && until < from))
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller,
                          "the interval must have 0 <= from <= until, or until DRAPE_FOREVER");
    if (has_target != 0 && has_target != 1)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "has_target must be 0 or 1");
    if ((pin == 0 || has_target) && !real_all_finite(value, 3))
        return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "the target or force holds a NaN or an infinity");
    if (world->free_constraint == 0)
        return drape_world_fail(world, DRAPE_ERROR_OUT_OF_MEMORY, caller, "the world's constraint capacity is used up");
    const uint32_t r = world->free_constraint;
    constraint_record* c = &world->constraints[r - 1];
    world->free_constraint = c->next;
    c->node = node[0] + s->m * node[1];
    c->has_target = has_target;
    c->from = from;
    c->until = until;
    for (int a = 0; a < 3; ++a) c->value[a] = (pin == 0 || has_target) ? value[a] : 0;
    /* Append, so records act in the order they were added. */
    uint32_t* head = pin ? &s->pin_head : &s->force_head;
    uint32_t* tail = pin ? &s->pin_tail : &s->force_tail;
    c->next = 0;
    if (*head == 0) *head = r;
    else world->constraints[*tail - 1].next = r;
    *tail = r;
    if (pin) s->pin_count += 1;
    else s->force_count += 1;
    world->constraint_count += 1;
    drape_surface_update_effects(s);
    drape_surface_wake_up(s);
    return DRAPE_OK;
}

drape_result drape_surface_add_pin(drape_world* world, drape_surface_id surface_id, const drape_pin_def* pin)
{
    static const char caller[] = "drape_surface_add_pin";
    surface* s = drape_world_resolve(world, surface_id, caller);
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
    if (!pin) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "pin is NULL");
    if (pin->internal_value != DEF_COOKIE)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_DEF, caller, "the def was not made by drape_default_pin_def()");
    return add_record(world, s, pin->node, pin->from, pin->until, pin->has_target, pin->target, 1, caller);
}

drape_result drape_surface_add_force(drape_world* world, drape_surface_id surface_id, const drape_force_def* force)
{
    static const char caller[] = "drape_surface_add_force";
    surface* s = drape_world_resolve(world, surface_id, caller);
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
    if (!force) return drape_world_fail(world, DRAPE_ERROR_INVALID_ARGUMENT, caller, "force is NULL");
    if (force->internal_value != DEF_COOKIE)
        return drape_world_fail(world, DRAPE_ERROR_INVALID_DEF, caller, "the def was not made by drape_default_force_def()");
    return add_record(world, s, force->node, force->from, force->until, 0, force->force, 0, caller);
}

drape_result drape_surface_clear_constraints(drape_world* world, drape_surface_id surface_id)
{
    surface* s = drape_world_resolve(world, surface_id, "drape_surface_clear_constraints");
    if (!s) return DRAPE_ERROR_INVALID_HANDLE;
    drape_effects_release_constraints(world, &s->pin_head, &s->pin_tail, &s->pin_count);
    drape_effects_release_constraints(world, &s->force_head, &s->force_tail, &s->force_count);
    drape_surface_update_effects(s);
    return DRAPE_OK;
}

int drape_effects_pending(const drape_world* world, const surface* s)
{
    const uint32_t heads[2] = {s->pin_head, s->force_head};
    for (int list = 0; list < 2; ++list)
        for (uint32_t r = heads[list]; r != 0; r = world->constraints[r - 1].next) {
            const constraint_record* c = &world->constraints[r - 1];
            if (c->from > s->iteration || (c->until >= 0 && c->until > s->iteration)) return 1;
        }
    return 0;
}
