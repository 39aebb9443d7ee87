/* Discrete differential geometry at one node: the difference operators of DESIGN.md section 2
 * with the inward stencils and the zeroed weights, the unit normal and small vector helpers.
 * Shared by the force kernel (model.c) and the stability estimate (stability.c). */
#ifndef DRAPE_GEOMETRY_H
#define DRAPE_GEOMETRY_H

#include "surface.h"
#include "vectorize.h"

/// Threshold of the degenerate-normal rule (see unit_normal).
#define DEGENERATE_SIN2 ((drape_real)1e-10)

typedef struct geometry {
    drape_real a1[3], a2[3], s11[3], s12[3], s22[3];
} geometry;

static DRAPE_HELPER_INLINE int32_t clamp_index(int32_t v, int32_t lo, int32_t hi) { return v < lo ? lo : (v > hi ? hi : v); }

/* The difference operators at node [k, l] with the stencil anchors of the inward convention:
 * p, q for forward differences, c, d for the centres of second differences; the weights w*
 * are 1, or 0 where the zeroed convention drops a stencil that leaves the grid. */
static DRAPE_HELPER_INLINE void differences(const surface* s, const drape_real* const r[3], int32_t k, int32_t l,
                               int32_t p, int32_t q, int32_t c, int32_t d, geometry* g)
{
    const int32_t m = s->m;
    const drape_real e1 = s->inv_h1 * s->w1[k], e2 = s->inv_h2 * s->w2[l];
    const drape_real e11 = s->inv_h1 * s->inv_h1 * s->w11[k], e22 = s->inv_h2 * s->inv_h2 * s->w22[l];
    const drape_real e12 = e1 * e2;
    const int32_t row = m * l, rq = m * q, rd = m * d;
    for (int a = 0; a < 3; ++a) {
        const drape_real* v = r[a];
        g->a1[a] = (v[p + 1 + row] - v[p + row]) * e1;
        g->a2[a] = (v[k + rq + m] - v[k + rq]) * e2;
        g->s11[a] = (v[c + 1 + row] - 2 * v[c + row] + v[c - 1 + row]) * e11;
        g->s22[a] = (v[k + rd + m] - 2 * v[k + rd] + v[k + rd - m]) * e22;
        g->s12[a] = (v[p + 1 + rq + m] - v[p + 1 + rq] - v[p + rq + m] + v[p + rq]) * e12;
    }
}

static DRAPE_HELPER_INLINE drape_real dot3(const drape_real* a, const drape_real* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static DRAPE_HELPER_INLINE void cross3(const drape_real* a, const drape_real* b, drape_real* out)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/// sin^2 of the smallest angle between a1 and a2 for which the normal is trusted.
/// (The same threshold bounds |a1 x a2|^2 against its rest value rest_area2 = G0_11 G0_22.)
static DRAPE_HELPER_INLINE int unit_normal(const geometry* g, drape_real rest_area2, drape_real* normal, drape_real* inv_length)
{
    drape_real c[3];
    cross3(g->a1, g->a2, c);
    const drape_real cc = dot3(c, c);
    /* Bitwise & and a select, not && and a branch, so that loops over nodes vectorise. */
    const int ok = (cc > DEGENERATE_SIN2 * dot3(g->a1, g->a1) * dot3(g->a2, g->a2)) & (cc > DEGENERATE_SIN2 * rest_area2) &
                   (cc > REAL_MIN) & (cc - cc == 0); /* an overflowed |a1 x a2|^2 is degenerate too */
    const drape_real inv = (drape_real)ok * (1 / real_sqrt(cc > REAL_MIN ? cc : REAL_MIN));
    for (int a = 0; a < 3; ++a) normal[a] = c[a] * inv;
    *inv_length = inv;
    return ok;
}

#endif
