/* Contact of grid edges with colliders: see contact_edges.h for the method. */
#include "contact_edges.h"

#include "scheme.h"
#include "world.h"

#include <math.h>

static inline drape_real dot3(const drape_real* a, const drape_real* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static inline drape_real distance3(const drape_real* a, const drape_real* b)
{
    const drape_real d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
    return real_sqrt(dot3(d, d));
}

/* The smallest size of the shape: a stage moves no node farther than this. */
static drape_real smallest_size(const contact_shape* sh)
{
    if (sh->shape != DRAPE_COLLIDER_BOX) return sh->radius;
    drape_real least = sh->half[0];
    for (int a = 1; a < 3; ++a) least = sh->half[a] < least ? sh->half[a] : least;
    return least;
}

/* Edge a-b against one shape; returns the work bound it adds. */
static double contact_edge(surface* s, int32_t a, int32_t b, const contact_shape* sh, drape_real h, int half_step,
                           drape_real size)
{
    const drape_real xa[3] = {s->x[a], s->y[a], s->z[a]}, xb[3] = {s->x[b], s->y[b], s->z[b]};
    drape_real n[3];
    const drape_real da = drape_contact_distance(sh, xa, n), db = drape_contact_distance(sh, xb, n);
    drape_real sa[3], sb[3];
    drape_contact_start(s, a, sh, h, half_step, sa);
    drape_contact_start(s, b, sh, h, half_step, sb);
    const drape_real pa = distance3(xa, sa), pb = distance3(xb, sb);
    const drape_real la = distance3(xa, xb), lb = distance3(sa, sb);
    /* A point of the edge at any stage is within (its length) / 2 of one of its nodes, and each node
     * within its path of its end: the edge stays outside unless this bound says it may not. */
    if (da + db - pa - pb - (la > lb ? la : lb) >= 0) return 0;
    const drape_real path = pa > pb ? pa : pb;
    int32_t stages = 1;
    if (path > size) stages = path >= size * CONTACT_EDGE_STAGES ? CONTACT_EDGE_STAGES : (int32_t)ceil((double)path / (double)size);
    /* The first stage with the edge inside the shape; the nearest point one stage before. */
    drape_real t = 0, before_t = 0, before_d = 0, before_n[3] = {0, 0, 0};
    int32_t entered = -1;
    for (int32_t k = 0; k <= stages && entered < 0; ++k) {
        const drape_real f = (drape_real)k / (drape_real)stages;
        drape_real ea[3], eb[3], nk[3];
        for (int c = 0; c < 3; ++c) {
            ea[c] = sa[c] + f * (xa[c] - sa[c]);
            eb[c] = sb[c] + f * (xb[c] - sb[c]);
        }
        const drape_real d = drape_contact_nearest_on_segment(sh, ea, eb, &t, nk);
        if (d < 0) {
            entered = k;
            if (k == 0) {
                /* Inside from the start: out the nearest way. */
                before_t = t;
                before_d = d;
                for (int c = 0; c < 3; ++c) before_n[c] = nk[c];
            }
        } else {
            before_t = t;
            before_d = d;
            for (int c = 0; c < 3; ++c) before_n[c] = nk[c];
        }
    }
    if (entered < 0) return 0;
    /* The plane: through the shape's point nearest the edge one stage before, normal before_n. */
    const drape_real f0 = entered > 0 ? (drape_real)(entered - 1) / (drape_real)stages : 0;
    drape_real plane[3];
    for (int c = 0; c < 3; ++c) {
        const drape_real ea = sa[c] + f0 * (xa[c] - sa[c]), eb = sb[c] + f0 * (xb[c] - sb[c]);
        plane[c] = ea + before_t * (eb - ea) - before_d * before_n[c];
    }
    const drape_real wa = 1 - before_t, wb = before_t;
    const drape_real ma = s->inv_mass[a], mb = s->inv_mass[b];
    const drape_real weight = wa * wa * ma + wb * wb * mb;
    if (!(weight > 0)) return 0;
    drape_real point[3];
    for (int c = 0; c < 3; ++c) point[c] = wa * xa[c] + wb * xb[c];
    const drape_real gap = (point[0] - plane[0]) * before_n[0] + (point[1] - plane[1]) * before_n[1] +
                           (point[2] - plane[2]) * before_n[2] - sh->thickness;
    if (gap < 0) {
        const drape_real push = -gap / weight;
        s->x[a] += wa * ma * push * before_n[0];
        s->y[a] += wa * ma * push * before_n[1];
        s->z[a] += wa * ma * push * before_n[2];
        s->x[b] += wb * mb * push * before_n[0];
        s->y[b] += wb * mb * push * before_n[1];
        s->z[b] += wb * mb * push * before_n[2];
        for (int c = 0; c < 3; ++c) point[c] += weight * push * before_n[c];
    }
    /* The point's velocity relative to the collider: the part into it removed, Coulomb on the rest. */
    drape_real u[3];
    drape_contact_velocity(sh, point, u);
    const drape_real va[3] = {s->vx[a], s->vy[a], s->vz[a]}, vb[3] = {s->vx[b], s->vy[b], s->vz[b]};
    drape_real rel[3];
    for (int c = 0; c < 3; ++c) rel[c] = wa * va[c] + wb * vb[c] - u[c];
    const drape_real vn = dot3(rel, before_n);
    if (!(vn < 0) && !(gap < 0)) return 0;
    const drape_real removed = vn < 0 ? -vn : 0;
    drape_real tangent[3];
    for (int c = 0; c < 3; ++c) tangent[c] = rel[c] - vn * before_n[c];
    const drape_real vt = real_sqrt(dot3(tangent, tangent));
    const drape_real limit = sh->friction * removed;
    const drape_real slow = vt <= limit ? 1 : limit / vt;
    drape_real dv[3];
    for (int c = 0; c < 3; ++c) dv[c] = (removed * before_n[c] - slow * tangent[c]) / weight;
    drape_real* vel[3] = {s->vx, s->vy, s->vz};
    drape_real* half[3] = {s->wx, s->wy, s->wz};
    for (int c = 0; c < 3; ++c) {
        vel[c][a] += wa * ma * dv[c];
        vel[c][b] += wb * mb * dv[c];
        if (half_step) {
            half[c][a] += wa * ma * dv[c];
            half[c][b] += wb * mb * dv[c];
        }
    }
    if (!sh->moving) return 0;
    /* As for a node (src/contact.c): each node's kinetic energy grows by at most 2 m |u| (|v| + |u|). */
    const double speed_u = (double)real_sqrt(dot3(u, u));
    double work = 0;
    if (ma > 0) work += 2 / (double)ma * speed_u * ((double)real_sqrt(dot3(va, va)) + speed_u);
    if (mb > 0) work += 2 / (double)mb * speed_u * ((double)real_sqrt(dot3(vb, vb)) + speed_u);
    return work;
}

/* The bounds of rows [l0, l1] at the substep's end, grown by the farthest any of their nodes moved. */
static void rows_bounds(const surface* s, int32_t l0, int32_t l1, drape_real h, int half_step, drape_real* lo, drape_real* hi)
{
    const drape_real* r[3] = {s->x, s->y, s->z};
    const drape_real* v[3] = {half_step ? s->wx : s->vx, half_step ? s->wy : s->vy, half_step ? s->wz : s->vz};
    drape_real reach = 0;
    for (int c = 0; c < 3; ++c) {
        lo[c] = REAL_MAX;
        hi[c] = -REAL_MAX;
    }
    for (int32_t i = l0 * s->m; i < (l1 + 1) * s->m; ++i) {
        for (int c = 0; c < 3; ++c) {
            lo[c] = r[c][i] < lo[c] ? r[c][i] : lo[c];
            hi[c] = r[c][i] > hi[c] ? r[c][i] : hi[c];
            const drape_real moved = real_fabs(v[c][i]) * h;
            reach = moved > reach ? moved : reach;
        }
    }
    for (int c = 0; c < 3; ++c) {
        lo[c] -= reach;
        hi[c] += reach;
    }
}

/* 1 if a collider of smallest size r (its radius, a box's smallest half extent) can hide inside
 * an edge of s whose nodes keep thickness t from it: a chord of length L through the band of
 * width t around a ball of radius r dips into the ball only when L / 2 > sqrt(2 r t + t^2). The
 * longest edge is taken as the rest diagonal stretched by a quarter. A larger collider meets the
 * nodes first (the nodes' contact holds it, swept test included), and its edges are not tested. */
static int thin_for(const surface* s, drape_real r)
{
    const drape_real t = s->material.thickness;
    const drape_real longest = (drape_real)1.25 * real_sqrt(s->h1 * s->h1 + s->h2 * s->h2);
    return 4 * (2 * r * t + t * t) < longest * longest;
}

/* The nodes of record e. */
static void record_nodes(const surface* s, const contact_edge_set* set, int32_t e, int32_t* a, int32_t* b)
{
    const int32_t code = set->code[e];
    *a = code / 4;
    const int32_t kind = code % 4;
    *b = *a + (kind == 0 ? 1 : (kind == 1 ? s->m : s->m + 1));
}

/* g of record e at s's positions. */
static drape_real record_gap(const surface* s, const contact_edge_set* set, int32_t e)
{
    int32_t a, b;
    record_nodes(s, set, e, &a, &b);
    const drape_real w = set->w[e];
    const drape_real p[3] = {(1 - w) * s->x[a] + w * s->x[b], (1 - w) * s->y[a] + w * s->y[b], (1 - w) * s->z[a] + w * s->z[b]};
    return p[0] * set->normal[0][e] + p[1] * set->normal[1][e] + p[2] * set->normal[2][e] - set->offset[e];
}

void drape_contact_edges_collect(const surface* s, const contact_set* shapes, const drape_real* const xn[3],
                                 drape_real reach, contact_edge_set* set)
{
    set->count = 0;
    const int32_t m = s->m;
    for (int32_t j = 0; j < shapes->count; ++j) {
        const contact_shape* sh = &shapes->shape[j];
        if (sh->shape == DRAPE_COLLIDER_PLANE || !thin_for(s, smallest_size(sh))) continue;
        const drape_real pad = sh->thickness + reach;
        for (int32_t i = 0; i < s->count && set->count < set->capacity; ++i) {
            const int32_t k = i % m, l = i / m;
            const drape_real xa[3] = {xn[0][i], xn[1][i], xn[2][i]};
            drape_real n[3];
            if (!(drape_contact_distance(sh, xa, n) < pad + (drape_real)1.5 * (s->h1 + s->h2))) continue;
            for (int kind = 0; kind < 3 && set->count < set->capacity; ++kind) {
                if ((kind != 1 && k + 1 >= m) || (kind != 0 && l + 1 >= s->n)) continue;
                const int32_t b = i + (kind == 0 ? 1 : (kind == 1 ? m : m + 1));
                const drape_real xb[3] = {xn[0][b], xn[1][b], xn[2][b]};
                drape_real t;
                const drape_real d = drape_contact_nearest_on_segment(sh, xa, xb, &t, n);
                if (!(d < pad) || !(d > 0)) continue;
                const int32_t e = set->count++;
                set->code[e] = 4 * i + kind;
                set->w[e] = t;
                drape_real offset = 0;
                for (int c = 0; c < 3; ++c) {
                    set->normal[c][e] = n[c];
                    offset += ((1 - t) * xa[c] + t * xb[c] - d * n[c]) * n[c];
                }
                set->offset[e] = offset + sh->thickness;
                set->stiffness[e] = 0;
                set->system[e] = 0;
            }
        }
    }
}

double drape_contact_edges_energy(const surface* s, const contact_edge_set* set, const drape_real* free,
                                  drape_real* const gradient[3])
{
    double energy = 0;
    for (int32_t e = 0; e < set->count; ++e) {
        const drape_real g = record_gap(s, set, e);
        if (!(g < 0)) continue;
        int32_t a, b;
        record_nodes(s, set, e, &a, &b);
        if (free[a] == 0 && free[b] == 0) continue;
        const drape_real kc = set->stiffness[e], w = set->w[e];
        energy += 0.5 * (double)kc * (double)g * (double)g;
        if (!gradient) continue;
        for (int c = 0; c < 3; ++c) {
            const drape_real along = kc * g * set->normal[c][e];
            gradient[c][a] += free[a] * (1 - w) * along;
            gradient[c][b] += free[b] * w * along;
        }
    }
    return energy;
}

void drape_contact_edges_system(const surface* s, contact_edge_set* set, drape_real h, drape_real* block)
{
    for (int32_t e = 0; e < set->count; ++e) {
        set->system[e] = 0;
        if (!(record_gap(s, set, e) < 0)) continue;
        int32_t a, b;
        record_nodes(s, set, e, &a, &b);
        const drape_real k = h * h * set->stiffness[e], w = set->w[e];
        set->system[e] = k;
        block[a] += k * (1 - w) * (1 - w);
        block[b] += k * w * w;
    }
}

void drape_contact_edges_times(const surface* s, const contact_edge_set* set, const drape_real* free,
                               const drape_real* const u[3], drape_real* const out[3])
{
    for (int32_t e = 0; e < set->count; ++e) {
        const drape_real k = set->system[e];
        if (k == 0) continue;
        int32_t a, b;
        record_nodes(s, set, e, &a, &b);
        const drape_real w = set->w[e];
        drape_real along = 0;
        for (int c = 0; c < 3; ++c) along += set->normal[c][e] * ((1 - w) * u[c][a] + w * u[c][b]);
        for (int c = 0; c < 3; ++c) {
            out[c][a] += free[a] * k * (1 - w) * along * set->normal[c][e];
            out[c][b] += free[b] * k * w * along * set->normal[c][e];
        }
    }
}

int drape_contact_edges_newly_touching(const surface* s, const contact_edge_set* set)
{
    for (int32_t e = 0; e < set->count; ++e)
        if (set->system[e] == 0 && record_gap(s, set, e) < 0) return 1;
    return 0;
}

int drape_contact_edges_wanted(const struct drape_world* world, const surface* s)
{
    const collider_store* store = &world->colliders;
    for (uint32_t j = 0; j < store->capacity && store->count > 0; ++j) {
        const collider* c = &store->slots[j];
        if (c->shape < 0 || c->shape == DRAPE_COLLIDER_PLANE) continue;
        drape_real r = (drape_real)c->end.radius;
        if (c->shape == DRAPE_COLLIDER_BOX)
            for (int a = 0; a < 3; ++a) r = a == 0 || (drape_real)c->end.half[a] < r ? (drape_real)c->end.half[a] : r;
        if (thin_for(s, r)) return 1;
    }
    return 0;
}

double drape_contact_edges_apply(const struct drape_world* world, surface* s, const contact_substep* substep)
{
    const collider_store* store = &world->colliders;
    if (store->count == 0) return 0;
    const int half_step = surface_scheme_has(s, SCHEME_HALF_STEP_VELOCITY);
    const int32_t m = s->m;
    double work = 0;
    for (uint32_t j = 0; j < store->capacity; ++j) {
        const collider* c = &store->slots[j];
        if (c->shape < 0 || c->shape == DRAPE_COLLIDER_PLANE) continue;
        contact_shape sh;
        drape_contact_shape_at(s, c, substep, &sh);
        if (!thin_for(s, smallest_size(&sh))) continue;
        const drape_real size = smallest_size(&sh) > 0 ? smallest_size(&sh) : sh.thickness;
        for (int32_t l = 0; l < s->n; ++l) {
            const int32_t last = l + 1 < s->n ? l + 1 : l;
            drape_real lo[3], hi[3];
            rows_bounds(s, l, last, substep->h, half_step, lo, hi);
            if (!drape_contact_box_may_touch(&sh, lo, hi, sh.thickness)) continue;
            for (int32_t k = 0; k < m; ++k) {
                const int32_t i = k + m * l;
                if (k + 1 < m) work += contact_edge(s, i, i + 1, &sh, substep->h, half_step, size);
                if (l + 1 < s->n) work += contact_edge(s, i, i + m, &sh, substep->h, half_step, size);
                if (k + 1 < m && l + 1 < s->n) work += contact_edge(s, i, i + m + 1, &sh, substep->h, half_step, size);
            }
        }
    }
    return work;
}
