/* Contact of nodes against colliders: see contact.h for the method. */
#include "contact.h"

#include "rotation.h"
#include "scheme.h"
#include "vectorize.h"
#include "world.h"

#include <math.h>
#include <string.h>

static inline drape_real dot(const drape_real* a, const drape_real* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* The geometry of a turning collider at fraction alpha of the step, in world coordinates: its
 * start geometry turned by that fraction of the step's turn about the centre, which moves on a line. */
static void turned_geometry(const collider* c, double alpha, double* p, double* q, double* axes, double* centre)
{
    const collider_geometry* g0 = &c->start;
    const collider_geometry* g1 = &c->end;
    double r[9], d[3];
    drape_rotation_of_turn(c->turn, alpha, r);
    for (int a = 0; a < 3; ++a) centre[a] = g0->origin[a] + alpha * (g1->origin[a] - g0->origin[a]);
    memcpy(p, centre, 3 * sizeof *p);
    memcpy(q, g0->q, 3 * sizeof *q);
    for (int i = 0; i < 3; ++i) drape_rotation_apply(r, g0->axes + 3 * i, axes + 3 * i);
    if (c->shape == DRAPE_COLLIDER_PLANE) {
        drape_rotation_apply(r, g0->q, q);
    } else if (c->shape == DRAPE_COLLIDER_CAPSULE) {
        for (int a = 0; a < 3; ++a) d[a] = g0->p[a] - g0->origin[a];
        drape_rotation_apply(r, d, p);
        for (int a = 0; a < 3; ++a) d[a] = g0->q[a] - g0->origin[a];
        drape_rotation_apply(r, d, q);
        for (int a = 0; a < 3; ++a) {
            p[a] += centre[a];
            q[a] += centre[a];
        }
    }
}

/* The geometry at fraction alpha1 of the step, in the surface's local frame; alpha0 is where the
 * substep started (a turning collider maps the nodes' starts through the substep's motion). */
static void shape_at(const surface* s, const collider* c, double alpha0, double alpha1, contact_shape* out)
{
    const collider_geometry* g0 = &c->start;
    const collider_geometry* g1 = &c->end;
    double p[3], q[3], axes[9], origin[3];
    if (c->turning) {
        /* Interpolating the rotation entry by entry would shrink a half turn to nothing midway. */
        if (alpha1 >= 1) {
            memcpy(p, g1->p, sizeof p);
            memcpy(q, g1->q, sizeof q);
            memcpy(axes, g1->axes, sizeof axes);
            memcpy(origin, g1->origin, sizeof origin);
        } else {
            turned_geometry(c, alpha1, p, q, axes, origin);
        }
        double r[9];
        drape_rotation_of_turn(c->turn, alpha1 - alpha0, r);
        for (int i = 0; i < 9; ++i) out->sub_rotation[i] = (drape_real)r[i];
        for (int a = 0; a < 3; ++a)
            out->sub_centre[a] = (drape_real)(g0->origin[a] + alpha0 * (g1->origin[a] - g0->origin[a]) - s->origin[a]);
    } else {
        for (int a = 0; a < 3; ++a) {
            p[a] = g0->p[a] + alpha1 * (g1->p[a] - g0->p[a]);
            q[a] = g0->q[a] + alpha1 * (g1->q[a] - g0->q[a]);
            origin[a] = g0->origin[a] + alpha1 * (g1->origin[a] - g0->origin[a]);
        }
        for (int i = 0; i < 9; ++i) axes[i] = g0->axes[i] + alpha1 * (g1->axes[i] - g0->axes[i]);
    }
    if (c->shape == DRAPE_COLLIDER_PLANE) {
        const double nn = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
        for (int a = 0; a < 3; ++a) q[a] /= nn;
    } else if (c->shape == DRAPE_COLLIDER_BOX) {
        /* Rounding leaves the axes a hair from orthonormal: Gram-Schmidt them back. */
        for (int i = 0; i < 3; ++i) {
            double* e = axes + 3 * i;
            for (int j = 0; j < i; ++j) {
                const double* f = axes + 3 * j;
                const double d = e[0] * f[0] + e[1] * f[1] + e[2] * f[2];
                for (int a = 0; a < 3; ++a) e[a] -= d * f[a];
            }
            const double len = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
            for (int a = 0; a < 3; ++a) e[a] /= len;
        }
    }
    out->shape = c->shape;
    out->moving = c->moving;
    out->turning = c->turning;
    for (int a = 0; a < 3; ++a) {
        out->p[a] = (drape_real)(p[a] - s->origin[a]);
        out->q[a] = (drape_real)(c->shape == DRAPE_COLLIDER_CAPSULE ? q[a] - s->origin[a] : q[a]);
        out->origin[a] = (drape_real)(origin[a] - s->origin[a]);
        out->velocity[a] = (drape_real)c->velocity[a];
        out->spin[a] = (drape_real)c->spin[a];
        out->half[a] = (drape_real)g1->half[a];
    }
    for (int i = 0; i < 9; ++i) out->axes[i] = (drape_real)axes[i];
    out->radius = (drape_real)g1->radius;
    out->thickness = s->material.thickness;
    out->friction = c->friction >= 0 ? c->friction : s->material.friction;
}

/* Signed distance from x to the shape's surface (negative inside) and the outward normal there. */
static drape_real distance_to(const contact_shape* sh, const drape_real* x, drape_real* n)
{
    switch (sh->shape) {
    case DRAPE_COLLIDER_PLANE: {
        const drape_real d[3] = {x[0] - sh->p[0], x[1] - sh->p[1], x[2] - sh->p[2]};
        for (int a = 0; a < 3; ++a) n[a] = sh->q[a];
        return dot(d, sh->q);
    }
    case DRAPE_COLLIDER_BOX: {
        const drape_real d[3] = {x[0] - sh->p[0], x[1] - sh->p[1], x[2] - sh->p[2]};
        drape_real local[3], outside[3], out2 = 0;
        int deepest = 0;
        drape_real deepest_gap = -REAL_MAX;
        for (int i = 0; i < 3; ++i) {
            local[i] = dot(d, sh->axes + 3 * i);
            const drape_real gap = real_fabs(local[i]) - sh->half[i];
            outside[i] = gap > 0 ? (local[i] > 0 ? gap : -gap) : 0;
            out2 += outside[i] * outside[i];
            if (gap > deepest_gap) {
                deepest_gap = gap;
                deepest = i;
            }
        }
        if (out2 > 0) {
            const drape_real len = real_sqrt(out2);
            for (int a = 0; a < 3; ++a)
                n[a] = (outside[0] * sh->axes[a] + outside[1] * sh->axes[3 + a] + outside[2] * sh->axes[6 + a]) / len;
            return len;
        }
        const drape_real sign = local[deepest] >= 0 ? 1 : -1;
        for (int a = 0; a < 3; ++a) n[a] = sign * sh->axes[3 * deepest + a];
        return deepest_gap;
    }
    default: {
        /* Sphere (a segment of one point) or capsule. */
        drape_real c[3];
        if (sh->shape == DRAPE_COLLIDER_CAPSULE) {
            const drape_real ab[3] = {sh->q[0] - sh->p[0], sh->q[1] - sh->p[1], sh->q[2] - sh->p[2]};
            const drape_real ax[3] = {x[0] - sh->p[0], x[1] - sh->p[1], x[2] - sh->p[2]};
            drape_real t = dot(ax, ab) / dot(ab, ab);
            t = t < 0 ? 0 : (t > 1 ? 1 : t);
            for (int a = 0; a < 3; ++a) c[a] = sh->p[a] + t * ab[a];
        } else {
            for (int a = 0; a < 3; ++a) c[a] = sh->p[a];
        }
        const drape_real d[3] = {x[0] - c[0], x[1] - c[1], x[2] - c[2]};
        const drape_real len2 = dot(d, d);
        if (len2 > REAL_MIN) {
            const drape_real len = real_sqrt(len2);
            for (int a = 0; a < 3; ++a) n[a] = d[a] / len;
            return len - sh->radius;
        }
        /* On the axis itself: any direction is as near; take one perpendicular to the capsule. */
        n[0] = 0;
        n[1] = 1;
        n[2] = 0;
        if (sh->shape == DRAPE_COLLIDER_CAPSULE) {
            const drape_real ab[3] = {sh->q[0] - sh->p[0], sh->q[1] - sh->p[1], sh->q[2] - sh->p[2]};
            const drape_real e[3] = {real_fabs(ab[0]) < real_fabs(ab[1]) ? (drape_real)1 : (drape_real)0,
                                     real_fabs(ab[0]) < real_fabs(ab[1]) ? (drape_real)0 : (drape_real)1, 0};
            n[0] = ab[1] * e[2] - ab[2] * e[1];
            n[1] = ab[2] * e[0] - ab[0] * e[2];
            n[2] = ab[0] * e[1] - ab[1] * e[0];
            const drape_real len = real_sqrt(dot(n, n));
            for (int a = 0; a < 3; ++a) n[a] /= len;
        }
        return -sh->radius;
    }
    }
}

/* Axis-aligned bounds of a shape (not a plane), grown by pad. */
static void shape_bounds(const contact_shape* sh, drape_real pad, drape_real* lo, drape_real* hi)
{
    for (int a = 0; a < 3; ++a) {
        drape_real l = sh->p[a], h = sh->p[a], r = sh->radius;
        if (sh->shape == DRAPE_COLLIDER_CAPSULE) {
            l = sh->q[a] < l ? sh->q[a] : l;
            h = sh->q[a] > h ? sh->q[a] : h;
        } else if (sh->shape == DRAPE_COLLIDER_BOX) {
            r = real_fabs(sh->axes[a]) * sh->half[0] + real_fabs(sh->axes[3 + a]) * sh->half[1] +
                real_fabs(sh->axes[6 + a]) * sh->half[2];
        }
        lo[a] = l - r - pad;
        hi[a] = h + r + pad;
    }
}

/* 1 if the box [lo, hi] may come within pad of the shape. */
int drape_contact_box_may_touch(const contact_shape* sh, const drape_real lo[3], const drape_real hi[3], drape_real pad)
{
    if (sh->shape == DRAPE_COLLIDER_PLANE) {
        drape_real centre[3], spread = 0;
        for (int a = 0; a < 3; ++a) {
            centre[a] = (lo[a] + hi[a]) / 2 - sh->p[a];
            spread += real_fabs(sh->q[a]) * (hi[a] - lo[a]) / 2;
        }
        return dot(centre, sh->q) - spread < pad;
    }
    drape_real slo[3], shi[3];
    shape_bounds(sh, pad, slo, shi);
    for (int a = 0; a < 3; ++a)
        if (hi[a] < slo[a] || lo[a] > shi[a]) return 0;
    return 1;
}

/* The collider's velocity at x. */
static void velocity_at(const contact_shape* sh, const drape_real* x, drape_real* u)
{
    const drape_real r[3] = {x[0] - sh->origin[0], x[1] - sh->origin[1], x[2] - sh->origin[2]};
    u[0] = sh->velocity[0] + sh->spin[1] * r[2] - sh->spin[2] * r[1];
    u[1] = sh->velocity[1] + sh->spin[2] * r[0] - sh->spin[0] * r[2];
    u[2] = sh->velocity[2] + sh->spin[0] * r[1] - sh->spin[1] * r[0];
}

/* Steps of the swept test's searches: bisection for the entry, golden section for the deepest
 * point of a segment; both to about 1e-5 of the substep's relative motion. */
#define CONTACT_SWEEP_STEPS 16
#define CONTACT_GOLDEN_STEPS 24

/* The point where the segment start -> end (start outside, the shape convex) first meets the
 * shape, searched within [0, t_in] where the segment is inside at t_in; its outward normal in ne. */
static void entry_point(const contact_shape* sh, const drape_real* start, const drape_real* end, drape_real t_in,
                        drape_real* e, drape_real* ne)
{
    drape_real t_out = 0;
    for (int step = 0; step < CONTACT_SWEEP_STEPS; ++step) {
        const drape_real t = (t_out + t_in) / 2;
        for (int a = 0; a < 3; ++a) e[a] = start[a] + t * (end[a] - start[a]);
        if (distance_to(sh, e, ne) > 0) t_out = t;
        else t_in = t;
    }
    for (int a = 0; a < 3; ++a) e[a] = start[a] + t_out * (end[a] - start[a]);
    distance_to(sh, e, ne);
}

/* Where on the segment start -> end the distance is smallest (it is convex along a line for a
 * convex shape), as the fraction t; returns that distance. With stop_inside, the search ends at
 * the first point found inside the shape. */
static drape_real deepest_on_segment(const contact_shape* sh, const drape_real* start, const drape_real* end,
                                     drape_real* t_best, int stop_inside)
{
    const drape_real ratio = (drape_real)0.6180339887498949;
    drape_real lo = 0, hi = 1, p[3], n[3];
    drape_real t1 = hi - ratio * (hi - lo), t2 = lo + ratio * (hi - lo);
    for (int a = 0; a < 3; ++a) p[a] = start[a] + t1 * (end[a] - start[a]);
    drape_real f1 = distance_to(sh, p, n);
    for (int a = 0; a < 3; ++a) p[a] = start[a] + t2 * (end[a] - start[a]);
    drape_real f2 = distance_to(sh, p, n);
    for (int step = 0; step < CONTACT_GOLDEN_STEPS && (!stop_inside || (f1 >= 0 && f2 >= 0)); ++step) {
        if (f1 < f2) {
            hi = t2;
            t2 = t1;
            f2 = f1;
            t1 = hi - ratio * (hi - lo);
            for (int a = 0; a < 3; ++a) p[a] = start[a] + t1 * (end[a] - start[a]);
            f1 = distance_to(sh, p, n);
        } else {
            lo = t1;
            t1 = t2;
            f1 = f2;
            t2 = lo + ratio * (hi - lo);
            for (int a = 0; a < 3; ++a) p[a] = start[a] + t2 * (end[a] - start[a]);
            f2 = distance_to(sh, p, n);
        }
    }
    *t_best = f1 < f2 ? t1 : t2;
    return f1 < f2 ? f1 : f2;
}

void drape_contact_start(const surface* s, int32_t i, const contact_shape* sh, drape_real h, int half_step, drape_real start[3])
{
    const drape_real* moved[3] = {half_step ? s->wx : s->vx, half_step ? s->wy : s->vy, half_step ? s->wz : s->vz};
    const drape_real x[3] = {s->x[i], s->y[i], s->z[i]};
    for (int a = 0; a < 3; ++a) start[a] = x[a] - moved[a][i] * h;
    if (sh->turning) {
        /* The rigid motion itself, not its velocity: a fast turn carries a point along an arc. */
        const drape_real r[3] = {start[0] - sh->sub_centre[0], start[1] - sh->sub_centre[1], start[2] - sh->sub_centre[2]};
        for (int a = 0; a < 3; ++a)
            start[a] = sh->origin[a] + sh->sub_rotation[3 * a] * r[0] + sh->sub_rotation[3 * a + 1] * r[1] +
                       sh->sub_rotation[3 * a + 2] * r[2];
    } else if (sh->moving) {
        drape_real u0[3];
        velocity_at(sh, start, u0);
        for (int a = 0; a < 3; ++a) start[a] += u0[a] * h;
    }
}

void drape_contact_shape_at(const surface* s, const collider* c, const contact_substep* substep, contact_shape* out)
{
    shape_at(s, c, substep->alpha0, substep->alpha1, out);
}

drape_real drape_contact_release_target(drape_real thickness, drape_real start_distance, drape_real h)
{
    const drape_real reached = start_distance + (drape_real)CONTACT_RELEASE_SPEED * h;
    return reached < thickness ? reached : thickness;
}

double drape_contact_release_allowance(const surface* s)
{
    double mass = 0;
    for (int32_t i = 0; i < s->count; ++i) mass += 1 / (double)s->inv_mass[i];
    return 0.5 * mass * CONTACT_RELEASE_SPEED * CONTACT_RELEASE_SPEED;
}

double drape_contact_calm(surface* s, double start_kinetic)
{
    double kinetic = 0;
    for (int32_t i = 0; i < s->count; ++i)
        kinetic += 0.5 / (double)s->inv_mass[i] * (double)(s->vx[i] * s->vx[i] + s->vy[i] * s->vy[i] + s->vz[i] * s->vz[i]);
    const double allowance = drape_contact_release_allowance(s), cap = start_kinetic + allowance;
    if (!(kinetic > cap)) return allowance;
    const drape_real scale = (drape_real)sqrt(cap / kinetic);
    const int verlet = surface_scheme_has(s, SCHEME_HALF_STEP_VELOCITY) && s->verlet_started;
    for (int32_t i = 0; i < s->count; ++i) {
        s->vx[i] *= scale;
        s->vy[i] *= scale;
        s->vz[i] *= scale;
        if (verlet) {
            s->wx[i] *= scale;
            s->wy[i] *= scale;
            s->wz[i] *= scale;
        }
    }
    return allowance;
}

drape_real drape_contact_distance(const contact_shape* sh, const drape_real x[3], drape_real normal[3])
{
    return distance_to(sh, x, normal);
}

/* The closest points of the segments p + s (q - p) and a + t (b - a), s and t in [0, 1] (the
 * clamped minimisation of the squared distance; a degenerate segment is its point). */
static void segments_closest(const drape_real* p, const drape_real* q, const drape_real* a, const drape_real* b,
                             drape_real* s_out, drape_real* t_out)
{
    const drape_real d1[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]};
    const drape_real d2[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const drape_real r[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    const drape_real aa = dot(d1, d1), ee = dot(d2, d2), f = dot(d2, r);
    drape_real sv = 0, tv = 0;
    if (!(aa > REAL_MIN)) {
        tv = ee > REAL_MIN ? f / ee : 0;
    } else {
        const drape_real c = dot(d1, r);
        if (!(ee > REAL_MIN)) {
            sv = -c / aa;
        } else {
            const drape_real bb = dot(d1, d2), denom = aa * ee - bb * bb;
            sv = denom > REAL_MIN * aa * ee ? (bb * f - c * ee) / denom : 0;
            sv = sv < 0 ? 0 : (sv > 1 ? 1 : sv);
            tv = (bb * sv + f) / ee;
            if (tv < 0 || tv > 1) {
                tv = tv < 0 ? (drape_real)0 : (drape_real)1;
                sv = (bb * tv - c) / aa;
            }
        }
    }
    *s_out = sv < 0 ? 0 : (sv > 1 ? 1 : sv);
    *t_out = tv < 0 ? 0 : (tv > 1 ? 1 : tv);
}

drape_real drape_contact_nearest_on_segment(const contact_shape* sh, const drape_real a[3], const drape_real b[3],
                                            drape_real* t, drape_real normal[3])
{
    drape_real p[3];
    if (sh->shape == DRAPE_COLLIDER_SPHERE || sh->shape == DRAPE_COLLIDER_CAPSULE) {
        drape_real along = 0;
        const drape_real* q = sh->shape == DRAPE_COLLIDER_CAPSULE ? sh->q : sh->p;
        segments_closest(sh->p, q, a, b, &along, t);
    } else {
        /* The distance to a convex shape is convex along a line. */
        (void)deepest_on_segment(sh, a, b, t, 0);
    }
    for (int c = 0; c < 3; ++c) p[c] = a[c] + *t * (b[c] - a[c]);
    return distance_to(sh, p, normal);
}

/* The velocity filter of node i at x (its end of the substep), relative to the collider's
 * velocity there (into u): the normal part into the collider is removed, and the tangential part
 * obeys Coulomb with the budget friction (removed + pressed), pressed being a normal impulse per
 * unit mass that a solve already applied; the substep's tangential displacement follows the
 * change, and x is stored as the node's position. */
static void coulomb_filter(surface* s, int32_t i, drape_real x[3], const contact_shape* sh, const drape_real n[3],
                           drape_real pressed, drape_real h, int settle, drape_real u[3])
{
    const drape_real v[3] = {s->vx[i], s->vy[i], s->vz[i]};
    drape_contact_velocity(sh, x, u);
    const drape_real rel[3] = {v[0] - u[0], v[1] - u[1], v[2] - u[2]};
    const drape_real vn = dot(rel, n);
    const drape_real removed = vn < 0 ? -vn : 0;
    drape_real tangent[3];
    for (int a = 0; a < 3; ++a) tangent[a] = rel[a] - vn * n[a];
    const drape_real vt = real_sqrt(dot(tangent, tangent));
    const drape_real limit = sh->friction * (removed + pressed);
    const drape_real keep = vt <= limit ? 0 : 1 - limit / vt;
    drape_real dv[3];
    for (int a = 0; a < 3; ++a) {
        const drape_real after = u[a] + keep * tangent[a] + (vn > 0 && !settle ? vn : 0) * n[a];
        dv[a] = after - v[a];
    }
    /* This substep's tangential displacement follows the filtered velocity. */
    const drape_real dvn = dot(dv, n);
    for (int a = 0; a < 3; ++a) x[a] += (dv[a] - dvn * n[a]) * h;
    s->x[i] = x[0];
    s->y[i] = x[1];
    s->z[i] = x[2];
    s->vx[i] += dv[0];
    s->vy[i] += dv[1];
    s->vz[i] += dv[2];
    if (surface_scheme_has(s, SCHEME_HALF_STEP_VELOCITY)) {
        s->wx[i] += dv[0];
        s->wy[i] += dv[1];
        s->wz[i] += dv[2];
    }
}

/* Node i against one shape; returns the work bound it adds. */
/* Where a node that began the step inside the collider is taken to at this substep's end: from
 * its distance at the step's start (the guard's backup, against the collider's pose then) out at
 * CONTACT_RELEASE_SPEED over the time elapsed since; thickness for a node that began outside. */
static drape_real release_target(const surface* s, int32_t i, const contact_shape* step_start, drape_real elapsed)
{
    const drape_real b[3] = {s->backup[0][i], s->backup[1][i], s->backup[2][i]};
    drape_real n[3];
    const drape_real d = distance_to(step_start, b, n);
    return d < 0 ? drape_contact_release_target(step_start->thickness, d, elapsed) : step_start->thickness;
}

static double contact_node(surface* s, int32_t i, const contact_shape* sh, const contact_shape* step_start,
                           drape_real h, drape_real elapsed, int half_step)
{
    drape_real x[3] = {s->x[i], s->y[i], s->z[i]}, n[3];
    drape_real d = distance_to(sh, x, n);
    const drape_real thick = sh->thickness;
    /* Only a node that ends the substep within thickness, or one whose motion relative to the
     * collider is longer than its distance (it may have crossed it), needs more. */
    if (!(d < thick) && (sh->shape == DRAPE_COLLIDER_PLANE || !sh->moving)) return 0;
    /* The node's start of the substep, seen from the collider at its end (swept test). */
    drape_real start[3];
    drape_contact_start(s, i, sh, h, half_step, start);
    const drape_real path[3] = {x[0] - start[0], x[1] - start[1], x[2] - start[2]};
    const drape_real path2 = dot(path, path);
    drape_real inside = thick; /* below thickness: the node began the substep inside, and goes out to this */
    if (!(d < thick)) {
        /* Distance is 1-Lipschitz: the segment stays outside unless d0 + d < its length. */
        if (d * d >= path2) return 0;
        drape_real n0[3];
        const drape_real d0 = distance_to(sh, start, n0);
        if (!(d0 > 0) || (d0 + d) * (d0 + d) >= path2) return 0;
        drape_real t_in;
        if (deepest_on_segment(sh, start, x, &t_in, 1) >= 0) return 0;
        drape_real e[3];
        entry_point(sh, start, x, t_in, e, n);
        /* A convex shape lies behind its tangent plane: thickness in front of it is outside. */
        const drape_real depth = thick - ((x[0] - e[0]) * n[0] + (x[1] - e[1]) * n[1] + (x[2] - e[2]) * n[2]);
        if (depth > 0)
            for (int a = 0; a < 3; ++a) x[a] += depth * n[a];
        d = thick;
    } else if (d < 0) {
        drape_real n0[3];
        const drape_real d0 = distance_to(sh, start, n0);
        if (d0 > 0) {
            drape_real e[3], ne[3];
            entry_point(sh, start, x, 1, e, ne);
            const drape_real depth = thick - ((x[0] - e[0]) * ne[0] + (x[1] - e[1]) * ne[1] + (x[2] - e[2]) * ne[2]);
            if (depth > 0)
                for (int a = 0; a < 3; ++a) x[a] += depth * ne[a];
            d = distance_to(sh, x, n);
        } else {
            /* Inside at both ends of the substep: it may have begun the step inside. */
            inside = release_target(s, i, step_start, elapsed);
        }
    }
    const drape_real v[3] = {s->vx[i], s->vy[i], s->vz[i]};
    const drape_real target = inside < thick ? inside : thick;
    if (d < target)
        for (int a = 0; a < 3; ++a) x[a] += (target - d) * n[a];
    if (inside < thick) s->band_inside[i / (SURFACE_BAND_ROWS * s->m)] += 1;
    drape_real u[3];
    coulomb_filter(s, i, x, sh, n, 0, h, inside < thick, u);
    if (!sh->moving) return 0;
    /* |v_after - u| <= |v_before - u|, so |v_after| <= |v_before| + 2 |u|, and the kinetic energy
     * grows by at most 2 m |u| (|v_before| + |u|). */
    const double speed_u = (double)real_sqrt(dot(u, u)), speed_v = (double)real_sqrt(dot(v, v));
    return 2 / (double)s->inv_mass[i] * speed_u * (speed_v + speed_u);
}

/* The range of v over [first, last): a reduction the compiler vectorises (min and max are exact
 * in any order, so the bounds do not depend on it). */
static void range_of(const drape_real* restrict v, int32_t first, int32_t last, drape_real* lo, drape_real* hi)
{
    drape_real l = REAL_MAX, u = -REAL_MAX;
    DRAPE_SIMD_LOOP("omp simd reduction(min : l) reduction(max : u)")
    for (int32_t i = first; i < last; ++i) {
        l = v[i] < l ? v[i] : l;
        u = v[i] > u ? v[i] : u;
    }
    *lo = l;
    *hi = u;
}

double drape_contact_apply(const struct drape_world* world, surface* s, int32_t first, int32_t last,
                           const contact_substep* substep)
{
    const collider_store* store = &world->colliders;
    if (store->count == 0 || first >= last) return 0;
    drape_real lo[3], hi[3];
    range_of(s->x, first, last, &lo[0], &hi[0]);
    range_of(s->y, first, last, &lo[1], &hi[1]);
    range_of(s->z, first, last, &lo[2], &hi[2]);
    const int half_step = surface_scheme_has(s, SCHEME_HALF_STEP_VELOCITY);
    double work = 0;
    for (uint32_t j = 0; j < store->capacity; ++j) {
        const collider* c = &store->slots[j];
        if (c->shape < 0) continue;
        contact_shape sh;
        shape_at(s, c, substep->alpha0, substep->alpha1, &sh);
        /* Only nodes within thickness at the substep's end are touched (the swept test starts
         * from those), so the bound at the end is the whole broad phase. */
        if (!drape_contact_box_may_touch(&sh, lo, hi, sh.thickness)) continue;
        contact_shape step_start;
        shape_at(s, c, 0, 0, &step_start);
        /* The time since the step's start; 0 for the pass after the step (self-collision's), which
         * takes no node past where it began. */
        const drape_real elapsed =
            substep->alpha1 > substep->alpha0 ? (drape_real)(substep->alpha1 / (substep->alpha1 - substep->alpha0)) * substep->h : 0;
        for (int32_t i = first; i < last; ++i) work += contact_node(s, i, &sh, &step_start, substep->h, elapsed, half_step);
    }
    return work;
}

int drape_contact_may_touch(const surface* s, const collider* c)
{
    drape_real lo[3], hi[3];
    range_of(s->x, 0, s->count, &lo[0], &hi[0]);
    range_of(s->y, 0, s->count, &lo[1], &hi[1]);
    range_of(s->z, 0, s->count, &lo[2], &hi[2]);
    contact_shape sh;
    shape_at(s, c, 0, 0, &sh);
    if (c->turning) {
        /* A turning plane sweeps everything; another shape stays within its reach of its centre,
         * which moves on a line: a capsule from the centre at the start to that at the end. */
        if (c->shape == DRAPE_COLLIDER_PLANE) return 1;
        const collider_geometry* g = &c->start;
        double reach2 = 0;
        for (int a = 0; a < 3; ++a) {
            const double d = c->shape == DRAPE_COLLIDER_CAPSULE ? g->p[a] - g->origin[a] : g->half[a];
            reach2 += c->shape == DRAPE_COLLIDER_SPHERE ? 0 : d * d;
        }
        sh.shape = DRAPE_COLLIDER_CAPSULE;
        for (int a = 0; a < 3; ++a) {
            sh.p[a] = (drape_real)(c->start.origin[a] - s->origin[a]);
            sh.q[a] = (drape_real)(c->end.origin[a] - s->origin[a]);
        }
        sh.radius = (drape_real)(sqrt(reach2) + g->radius);
        return drape_contact_box_may_touch(&sh, lo, hi, sh.thickness);
    }
    if (drape_contact_box_may_touch(&sh, lo, hi, sh.thickness)) return 1;
    shape_at(s, c, 1, 1, &sh);
    return drape_contact_box_may_touch(&sh, lo, hi, sh.thickness);
}

void drape_contact_gather(const struct drape_world* world, const surface* s, const contact_substep* substep,
                          drape_real reach, contact_set* set)
{
    const collider_store* store = &world->colliders;
    set->count = 0;
    if (store->count == 0) return;
    drape_real lo[3], hi[3];
    range_of(s->x, 0, s->count, &lo[0], &hi[0]);
    range_of(s->y, 0, s->count, &lo[1], &hi[1]);
    range_of(s->z, 0, s->count, &lo[2], &hi[2]);
    for (uint32_t j = 0; j < store->capacity && set->count < CONTACT_SET_CAPACITY; ++j) {
        const collider* c = &store->slots[j];
        if (c->shape < 0) continue;
        contact_shape* sh = &set->shape[set->count];
        shape_at(s, c, substep->alpha0, substep->alpha1, sh);
        if (drape_contact_box_may_touch(sh, lo, hi, sh->thickness + reach)) set->count += 1;
    }
}

drape_real drape_contact_depth(const contact_set* set, const drape_real x[3], const drape_real* start, drape_real h,
                               int32_t* index, drape_real normal[3])
{
    drape_real deepest = 0;
    *index = -1;
    for (int32_t j = 0; j < set->count; ++j) {
        drape_real n[3];
        const drape_real d = distance_to(&set->shape[j], x, n), thick = set->shape[j].thickness;
        if (!(d < thick)) continue;
        drape_real d0 = thick;
        if (start) {
            /* The start seen from the collider at the substep's end: a moving collider carries it. */
            drape_real carried[3] = {start[0], start[1], start[2]}, u[3], n0[3];
            drape_contact_velocity(&set->shape[j], start, u);
            for (int a = 0; a < 3; ++a) carried[a] += u[a] * h;
            d0 = distance_to(&set->shape[j], carried, n0);
        }
        const drape_real depth = (d0 < 0 ? drape_contact_release_target(thick, d0, h) : thick) - d;
        if (depth > deepest) {
            deepest = depth;
            *index = j;
            for (int a = 0; a < 3; ++a) normal[a] = n[a];
        }
    }
    return deepest;
}

void drape_contact_velocity(const contact_shape* sh, const drape_real x[3], drape_real u[3])
{
    u[0] = u[1] = u[2] = 0;
    if (sh->moving) velocity_at(sh, x, u);
}
