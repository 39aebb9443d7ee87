/* Effects: the external force terms and how pins and point forces act in a step (docs/model.md,
 * "Other forces", "Constraints"); the records themselves belong to constraints.c. */
#include "effects.h"

#include "scheme.h"
#include "vectorize.h"

#include <math.h>
#include <string.h>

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
    for (const constraint_record* c = drape_constraints_first(&world->constraints, &s->forces); c;
         c = drape_constraints_next(&world->constraints, c)) {
        if (!drape_constraint_active(c, s->iteration) || c->node < first || c->node >= last) continue;
        s->fx[c->node] += c->value[0];
        s->fy[c->node] += c->value[1];
        s->fz[c->node] += c->value[2];
    }
}

void drape_effects_apply_pins(const drape_world* world, surface* s, int32_t first, int32_t last, const pin_path* path)
{
    const int moving = s->pins_moving;
    for (constraint_record* c = drape_constraints_first(&world->constraints, &s->pins); c;
         c = drape_constraints_next(&world->constraints, c)) {
        if (!drape_constraint_active(c, s->iteration) || c->node < first || c->node >= last) continue;
        const int32_t i = c->node;
        if (moving && c->moving) {
            /* On the straight path from start to value, with its velocity. */
            drape_real p[3], v[3];
            for (int a = 0; a < 3; ++a) {
                const drape_real d = c->value[a] - c->start[a];
                p[a] = path->end ? c->value[a] : c->start[a] + d * path->along;
                v[a] = d * path->inv_dt;
            }
            if (!path->first_pass) {
                /* The pin's reaction is about -f, and over this substep it carries the node a
                 * fraction 1 / S of value - start. */
                const double d2 = (double)(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
                const double fx = (double)s->fx[i], fy = (double)s->fy[i], fz = (double)s->fz[i];
                c->work += sqrt((fx * fx + fy * fy + fz * fz) * d2) * (double)path->substep_time;
            }
            s->x[i] = p[0];
            s->y[i] = p[1];
            s->z[i] = p[2];
            s->vx[i] = s->wx[i] = v[0];
            s->vy[i] = s->wy[i] = v[1];
            s->vz[i] = s->wz[i] = v[2];
            continue;
        }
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

int drape_effects_pins_would_move(const drape_world* world, const surface* s, drape_real inv_dt)
{
    const int moving = s->pins_moving;
    for (const constraint_record* c = drape_constraints_first(&world->constraints, &s->pins); c;
         c = drape_constraints_next(&world->constraints, c)) {
        if (!drape_constraint_active(c, s->iteration)) continue;
        const int32_t i = c->node;
        if (moving && c->moving) {
            /* The first pin pass puts a moving pin at its start with its path's velocity. */
            for (int a = 0; a < 3; ++a) {
                const drape_real* r = a == 0 ? s->x : (a == 1 ? s->y : s->z);
                const drape_real* v = a == 0 ? s->vx : (a == 1 ? s->vy : s->vz);
                const drape_real* w = a == 0 ? s->wx : (a == 1 ? s->wy : s->wz);
                const drape_real velocity = (c->value[a] - c->start[a]) * inv_dt;
                if (r[i] != c->start[a] || v[i] != velocity || w[i] != velocity) return 1;
            }
            continue;
        }
        const drape_real x = c->has_target ? c->value[0] : s->rx[i];
        const drape_real y = c->has_target ? c->value[1] : s->ry[i];
        const drape_real z = c->has_target ? c->value[2] : s->rz[i];
        if (s->x[i] != x || s->y[i] != y || s->z[i] != z || s->vx[i] != 0 || s->vy[i] != 0 || s->vz[i] != 0 ||
            s->wx[i] != 0 || s->wy[i] != 0 || s->wz[i] != 0)
            return 1;
    }
    return 0;
}

void drape_effects_clear_pin_work(const drape_world* world, surface* s)
{
    for (constraint_record* c = drape_constraints_first(&world->constraints, &s->pins); c;
         c = drape_constraints_next(&world->constraints, c))
        c->work = 0;
}

double drape_effects_pin_work(const drape_world* world, const surface* s, drape_real inv_dt)
{
    double work = 0, fastest2 = 0, held[3] = {0, 0, 0};
    for (const constraint_record* c = drape_constraints_first(&world->constraints, &s->pins); c;
         c = drape_constraints_next(&world->constraints, c)) {
        work += c->work;
        if (!c->moving || !drape_constraint_active(c, s->iteration)) continue;
        /* The kinetic energy the path gives the node (the state the guard compares against may
         * be from before the first pin pass). */
        double v2 = 0;
        for (int a = 0; a < 3; ++a) {
            const double v = (double)((c->value[a] - c->start[a]) * inv_dt);
            v2 += v * v;
        }
        work += 0.5 * v2 / (double)s->inv_mass[c->node];
        fastest2 = v2 > fastest2 ? v2 : fastest2;
        for (int a = 0; a < 3; ++a) {
            const drape_real* v = a == 0 ? s->vx : (a == 1 ? s->vy : s->vz);
            held[a] += (double)(v[c->node] - s->backup[3 + a][c->node]) / (double)s->inv_mass[c->node];
        }
    }
    if (!(fastest2 > 0) || !surface_scheme_has(s, SCHEME_PINS_AHEAD)) return work;
    /* Backward Euler moves the held nodes to their end of the substep before the solve, and the
     * force they feel at its end is all the sums above see: a stiff cloth yanked as one ends the
     * step moving along with its edges near the pins barely stretched (the jumping cape: 0.02 J of
     * force times path against 0.7 J the cloth gained, so every step failed). The impulse the pins
     * gave the rest of the cloth is its momentum change less gravity's over the step, and no pin
     * moved faster than the fastest: that bounds their work too. (The explicit schemes keep the
     * sums alone: their forces at the substep's start do bound the pins' work, and the guard's
     * rejections are what raise their substeps when the motion asks for it.) */
    double momentum[3] = {-held[0], -held[1], -held[2]}, mass = 0;
    for (int32_t i = 0; i < s->count; ++i) {
        const double m = 1 / (double)s->inv_mass[i];
        mass += m;
        momentum[0] += m * (double)(s->vx[i] - s->backup[3][i]);
        momentum[1] += m * (double)(s->vy[i] - s->backup[4][i]);
        momentum[2] += m * (double)(s->vz[i] - s->backup[5][i]);
    }
    double impulse2 = 0;
    for (int a = 0; a < 3; ++a) {
        const double j = momentum[a] - mass * (double)world->gravity[a] / (double)inv_dt;
        impulse2 += j * j;
    }
    return work + sqrt(fastest2 * impulse2);
}

void drape_effects_pins_arrived(drape_world* world, surface* s)
{
    for (constraint_record* c = drape_constraints_first(&world->constraints, &s->pins); c;
         c = drape_constraints_next(&world->constraints, c))
        drape_constraints_arrive(c);
    s->pins_moving = 0;
}

int drape_effects_pending(const drape_world* world, const surface* s)
{
    const constraint_list* lists[2] = {&s->pins, &s->forces};
    for (int list = 0; list < 2; ++list)
        for (const constraint_record* c = drape_constraints_first(&world->constraints, lists[list]); c;
             c = drape_constraints_next(&world->constraints, c))
            if (drape_constraint_pending(c, s->iteration)) return 1;
    return 0;
}
