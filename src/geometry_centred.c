/* Centred geometry: the paper's energy density on estimates that are symmetric on the grid.
 *
 * Each part of W is evaluated where its estimate is centred (docs/model.md, "Centred geometry"):
 * - stretch on the grid edges: E_11 = sum over the edges k to k + 1 of h1 A2[l] Phi_11 eps^2,
 *   eps = |D1 r|^2 - G0 (E_22 likewise along l);
 * - shear on the cells: h1 h2 Phi_12 eps_12^2 (counted twice, as in W), eps_12 = a1 . a2 - G0 with
 *   a1, a2 the means of the cell's two edges along each direction;
 * - curvature and coupling at the nodes: A (Psi kappa^2 + Theta eps kappa) with the central
 *   tangents t_a = (r[+1] - r[-1]) / 2h (one-sided on a border, 0 there with "zeroed"),
 *   n = unit(t1 x t2), kappa_ab = n . D_ab r - B0 with the three-point D11, D22 (centres clamped
 *   to the inside, as "inward" does) and D12 = the mean of the four cells' twists around the node,
 *   (r[+1,+1] - r[+1,-1] - r[-1,+1] + r[-1,-1]) / 4 h1 h2; eps there from the central tangents.
 * Every estimate is symmetric under the grid's reflections, so no direction along or across the
 * grid is favoured; every edge's length and every cell's angle is held by its own term, so no
 * in-plane zig-zag is free, and D11, D22 see any out-of-plane one.
 *
 * The force is -dE/dr, exactly. Pass 1 gives each node's derivatives with respect to the
 * differences it owns: its edges forward (p1, p2) and backward (q11, q22), the twist stencil
 * (q12), and its cell's derivative with respect to the far edges of the cell (solver[3..5]: the
 * top edge, solver[6..8]: the right one). The tangents and the second differences are sums of
 * the node's own edges, so their derivatives land on those edges; a border node's second
 * difference is centred one node inwards and goes into its unused edge slot (q11 at k = 0, p1
 * at k = m - 1, likewise along l), which pass 2 moves onto the edges it spans. Pass 2 sums, per
 * edge, the four slots that meet on it and applies the adjoint of the differences, reading the
 * stress arrays only. */
#include "geometry_centred.h"

#include "geometry.h"
#include "model.h"

#include <string.h>

/* The node kernel's loops over x, y, z, unrolled so that the loop over nodes around them
 * vectorises (GCC's own unrolling gives up on a body this size). */
#ifndef DRAPE_CENTRED_METRIC_AT_NODES
#define DRAPE_CENTRED_METRIC_AT_NODES 0 /* 1: the construction with the metric at the nodes, for measurements */
#endif

/* The interior of a row runs in chunks of this many nodes: a multiple of the widest vector. */
#define CENTRED_CHUNK 8

#if defined(__GNUC__) && !defined(__clang__)
#define XYZ _Pragma("GCC unroll 3")
#else
#define XYZ
#endif

typedef struct centred_slots {
    drape_real *f1p[3], *f1m[3], *f2p[3], *f2m[3], *x[3], *c1[3], *c2[3];
} centred_slots;

static void slots_of(surface* s, centred_slots* o)
{
    for (int a = 0; a < 3; ++a) {
        o->f1p[a] = s->stress.p1[a];
        o->f1m[a] = s->stress.q11[a];
        o->f2p[a] = s->stress.p2[a];
        o->f2m[a] = s->stress.q22[a];
        o->x[a] = s->stress.q12[a];
        o->c1[a] = s->solver[3 + a];
        o->c2[a] = s->solver[6 + a];
    }
}

/* The weights of node [k, l]'s tangent along one direction of count nodes: t = cp (r[+1] - r) +
 * cm (r - r[-1]), over the spacing. */
static DRAPE_HELPER_INLINE void tangent_weights(int32_t k, int32_t count, int zeroed, drape_real inv_h, drape_real* cp,
                                                drape_real* cm)
{
    const int forward = k < count - 1, backward = k > 0;
    const drape_real both = (drape_real)0.5 * inv_h;
    if (zeroed) {
        *cp = (forward & backward) ? both : 0;
        *cm = *cp;
        return;
    }
    *cp = forward ? (backward ? both : inv_h) : 0;
    *cm = backward ? (forward ? both : inv_h) : 0;
}

/* The node's local geometry: edges (unscaled differences), tangents, second differences. */
typedef struct centred_geometry {
    drape_real e1p[3], e1m[3], e2p[3], e2m[3], e1top[3], e2right[3];
    drape_real t1[3], t2[3], s11[3], s22[3], x[3];
} centred_geometry;

static DRAPE_HELPER_INLINE void centred_differences_at(const surface* s, const drape_real* const r[3], int32_t k, int32_t l,
                                                       drape_real c1p, drape_real c1m, drape_real c2p, drape_real c2m,
                                                       int inner, centred_geometry* g)
{
    /* inner: 0 < k < m - 1, known where the caller's loop says so, which keeps the indices plain. */
    const int32_t m = s->m, n = s->n, i = k + m * l;
    const int32_t fk = inner ? 1 : k < m - 1, bk = inner ? 1 : k > 0, fl = l < n - 1, bl = l > 0;
    const int32_t ip = i + fk, im = i - bk, jp = i + m * fl, jm = i - m * bl, ijp = i + fk + m * fl;
    const int32_t c = inner ? k : clamp_index(k, 1, m - 2), d = clamp_index(l, 1, n - 2);
    const int32_t ic = c + m * l, id = k + m * d, icd = c + m * d;
    XYZ
    for (int a = 0; a < 3; ++a) {
        const drape_real* v = r[a];
        g->e1p[a] = v[ip] - v[i];
        g->e1m[a] = v[i] - v[im];
        g->e2p[a] = v[jp] - v[i];
        g->e2m[a] = v[i] - v[jm];
        g->e1top[a] = v[ijp] - v[jp];
        g->e2right[a] = v[ijp] - v[ip];
        g->t1[a] = c1p * g->e1p[a] + c1m * g->e1m[a];
        g->t2[a] = c2p * g->e2p[a] + c2m * g->e2m[a];
        g->s11[a] = v[ic + 1] - 2 * v[ic] + v[ic - 1];
        g->s22[a] = v[id + m] - 2 * v[id] + v[id - m];
        g->x[a] = v[icd + 1 + m] - v[icd + 1 - m] - v[icd - 1 + m] + v[icd - 1 - m];
    }
}

static DRAPE_HELPER_INLINE void centred_differences(const surface* s, const drape_real* const r[3], int32_t k, int32_t l,
                                                    drape_real c1p, drape_real c1m, drape_real c2p, drape_real c2m,
                                                    centred_geometry* g)
{
    centred_differences_at(s, r, k, l, c1p, c1m, c2p, c2m, 0, g);
}

/* The unit normal of t1 x t2 with the degenerate rule of geometry.h. */
static DRAPE_HELPER_INLINE int centred_normal(const drape_real* t1, const drape_real* t2, drape_real rest_area2, drape_real* normal,
                                              drape_real* inv_length)
{
    drape_real c[3];
    cross3(t1, t2, c);
    const drape_real cc = dot3(c, c);
    const int ok = cc > DEGENERATE_SIN2 * dot3(t1, t1) * dot3(t2, t2) && cc > DEGENERATE_SIN2 * rest_area2 && cc > REAL_MIN &&
                   cc - cc == 0;
    const drape_real inv = (drape_real)ok * (1 / real_sqrt(cc > REAL_MIN ? cc : REAL_MIN));
    XYZ
    for (int a = 0; a < 3; ++a) normal[a] = c[a] * inv;
    *inv_length = inv;
    return ok;
}

/* The node kernel: every slot of node [k, l] and its energy (edges and cell it owns, its curvature). */
static DRAPE_ALWAYS_INLINE drape_real centred_node(surface* s, const centred_slots* o, const drape_real* const r[3], int32_t k,
                                                   int32_t l, drape_real c2p, drape_real c2m, uint32_t flags, int coupled, int inner,
                                                   int32_t count_from, int32_t* degenerate)
{
    const int32_t m = s->m, n = s->n, i = k + m * l;
    const surface_coefficients* co = &s->coefficients;
    const int32_t fk = inner ? 1 : k < m - 1, fl = l < n - 1;
    drape_real c1p, c1m;
    if (inner) {
        c1p = c1m = (drape_real)0.5 * s->inv_h1;
    } else {
        tangent_weights(k, m, s->boundary == DRAPE_BOUNDARY_ZEROED, s->inv_h1, &c1p, &c1m);
    }
    centred_geometry g;
    centred_differences_at(s, r, k, l, c1p, c1m, c2p, c2m, inner, &g);
    const drape_real ih1 = s->inv_h1, ih2 = s->inv_h2;

    /* Stretch of the forward edges, shear of the forward cell (weights 0 where they do not exist). */
    const drape_real ae1 = (drape_real)fk * s->h1 * s->area2[l], ae2 = (drape_real)fl * (inner ? s->h1 : s->area1[k]) * s->h2;
    const drape_real ac = (drape_real)(fk & fl) * s->h1 * s->h2;
    drape_real u1[3], u2[3], a1c[3], a2c[3];
    XYZ
    for (int a = 0; a < 3; ++a) {
        u1[a] = g.e1p[a] * ih1;
        u2[a] = g.e2p[a] * ih2;
        a1c[a] = (g.e1p[a] + g.e1top[a]) * ((drape_real)0.5 * ih1);
        a2c[a] = (g.e2p[a] + g.e2right[a]) * ((drape_real)0.5 * ih2);
    }
    const drape_real eps1 = dot3(u1, u1) - s->g0[0][i], eps2 = dot3(u2, u2) - s->g0[2][i];
    const drape_real epsc = dot3(a1c, a2c) - s->g0[1][i];
    const drape_real sig1 = 4 * ae1 * co->phi[0] * eps1 * ih1, sig2 = 4 * ae2 * co->phi[2] * eps2 * ih2;
    const drape_real sigc = 2 * ac * co->phi[1] * epsc;
    drape_real f1p[3], f1m[3], f2p[3], f2m[3], cell1[3], cell2[3];
    XYZ
    for (int a = 0; a < 3; ++a) {
        cell1[a] = sigc * a2c[a] * ((drape_real)0.5 * ih1);
        cell2[a] = sigc * a1c[a] * ((drape_real)0.5 * ih2);
        f1p[a] = sig1 * u1[a] + cell1[a];
        f2p[a] = sig2 * u2[a] + cell2[a];
        f1m[a] = 0;
        f2m[a] = 0;
    }
    drape_real energy = ae1 * co->phi[0] * eps1 * eps1 + ae2 * co->phi[2] * eps2 * eps2 + ac * co->phi[1] * epsc * epsc;
#if DRAPE_CENTRED_METRIC_AT_NODES
    {
        /* For measurements only (docs/model.md, "Why this construction"): the metric at the node from
         * the central tangents, G = t . t, instead of the edges and cells. */
        const drape_real* const r0[3] = {s->rx, s->ry, s->rz};
        centred_geometry g0;
        centred_differences_at(s, r0, k, l, c1p, c1m, c2p, c2m, inner, &g0);
        const drape_real A = (inner ? s->h1 : s->area1[k]) * s->area2[l];
        const drape_real n0 = dot3(g.t1, g.t1) - dot3(g0.t1, g0.t1), n1 = dot3(g.t1, g.t2) - dot3(g0.t1, g0.t2);
        const drape_real n2 = dot3(g.t2, g.t2) - dot3(g0.t2, g0.t2);
        energy = A * (co->phi[0] * n0 * n0 + co->phi[1] * n1 * n1 + co->phi[2] * n2 * n2);
        for (int a = 0; a < 3; ++a) {
            const drape_real d1 = A * (4 * co->phi[0] * n0 * g.t1[a] + 2 * co->phi[1] * n1 * g.t2[a]);
            const drape_real d2 = A * (2 * co->phi[1] * n1 * g.t1[a] + 4 * co->phi[2] * n2 * g.t2[a]);
            f1p[a] = c1p * d1;
            f1m[a] = c1m * d1;
            f2p[a] = c2p * d2;
            f2m[a] = c2m * d2;
            cell1[a] = 0;
            cell2[a] = 0;
        }
    }
#endif

    drape_real xs[3] = {0, 0, 0};
    if (flags & (MODEL_CURVATURE | MODEL_NORMALS)) {
        drape_real normal[3], inv_length;
        const int ok = centred_normal(g.t1, g.t2, s->g0[0][i] * s->g0[2][i], normal, &inv_length);
        *degenerate += !ok && (c1p + c1m) * (c2p + c2m) != 0 && k >= count_from;
        const drape_real on = ok ? 1 : 0;
        if (flags & MODEL_NORMALS) {
            s->nx[i] = normal[0];
            s->ny[i] = normal[1];
            s->nz[i] = normal[2];
        }
        if (flags & MODEL_CURVATURE) {
            const int32_t c = inner ? k : clamp_index(k, 1, m - 2), d = clamp_index(l, 1, n - 2);
            const drape_real w11 = inner ? 1 : s->w11[k];
            const drape_real e11 = ih1 * ih1 * w11, e22 = ih2 * ih2 * s->w22[l];
            const drape_real e12 = (drape_real)0.25 * ih1 * ih2 * w11 * s->w22[l];
            const drape_real area = (inner ? s->h1 : s->area1[k]) * s->area2[l];
            drape_real kappa[3], eps[3] = {0, 0, 0};
            kappa[0] = on * (dot3(normal, g.s11) * e11 - s->b0[0][i]);
            kappa[1] = on * (dot3(normal, g.x) * e12 - s->b0[1][i]);
            kappa[2] = on * (dot3(normal, g.s22) * e22 - s->b0[2][i]);
            /* The coupling's strain at the node: along each direction the mean of its edges' strains
             * (a fold that brings r[k - 1] and r[k + 1] together does not shrink an edge, where it
             * would shrink the central tangent), the shear t1 . t2 (the mean of its four corners'). */
            const drape_real w1p = c1p * s->h1, w1m = c1m * s->h1, w2p = c2p * s->h2, w2m = c2m * s->h2;
            drape_real u1m[3], u2m[3];
            XYZ
            for (int a = 0; a < 3; ++a) {
                u1m[a] = g.e1m[a] * ih1;
                u2m[a] = g.e2m[a] * ih2;
            }
            if (coupled) {
                const int32_t im1 = i - (inner ? 1 : (k > 0)), jm1 = i - m * (l > 0);
                eps[0] = w1p * eps1 + w1m * (dot3(u1m, u1m) - s->g0[0][im1]);
                eps[2] = w2p * eps2 + w2m * (dot3(u2m, u2m) - s->g0[2][jm1]);
                /* The rest shear from the rest positions: no array holds it. */
                const drape_real* const r0[3] = {s->rx, s->ry, s->rz};
                centred_geometry g0;
                centred_differences_at(s, r0, k, l, c1p, c1m, c2p, c2m, inner, &g0);
                eps[1] = dot3(g.t1, g.t2) - dot3(g0.t1, g0.t2);
            }
            drape_real tau[3], sc[3];
            XYZ
            for (int e = 0; e < 3; ++e) {
                tau[e] = area * on * (2 * co->psi[e] * kappa[e] + co->theta[e] * eps[e]);
                sc[e] = area * co->theta[e] * kappa[e];
                energy += area * (co->psi[e] * kappa[e] * kappa[e] + co->theta[e] * eps[e] * kappa[e]);
            }
            /* d(n . T)/d(t1 x t2) = (T - (n . T) n) / |t1 x t2|; then d(c . w)/dt1 = t2 x w, d(c . w)/dt2 = w x t1. */
            drape_real t[3], w[3], gt1[3], gt2[3];
            XYZ
            for (int a = 0; a < 3; ++a) t[a] = tau[0] * e11 * g.s11[a] + tau[1] * e12 * g.x[a] + tau[2] * e22 * g.s22[a];
            const drape_real nt = dot3(normal, t);
            XYZ
            for (int a = 0; a < 3; ++a) w[a] = (t[a] - nt * normal[a]) * inv_length;
            cross3(g.t2, w, gt1);
            cross3(w, g.t1, gt2);
            const drape_real inner1 = inner ? 1 : (drape_real)(c == k), inner2 = (drape_real)(d == l);
            const drape_real end1 = inner ? 0 : (drape_real)(k == m - 1), start1 = inner ? 0 : (drape_real)(k == 0);
            const drape_real end2 = (drape_real)(l == n - 1), start2 = (drape_real)(l == 0);
            XYZ
            for (int a = 0; a < 3; ++a) {
                gt1[a] += sc[1] * g.t2[a];
                gt2[a] += sc[1] * g.t1[a];
                const drape_real q11 = tau[0] * e11 * normal[a], q22 = tau[2] * e22 * normal[a];
                f1p[a] += c1p * gt1[a] + (inner1 + end1) * q11 + 2 * sc[0] * w1p * ih1 * u1[a];
                f1m[a] += c1m * gt1[a] + (start1 - inner1) * q11 + 2 * sc[0] * w1m * ih1 * u1m[a];
                f2p[a] += c2p * gt2[a] + (inner2 + end2) * q22 + 2 * sc[2] * w2p * ih2 * u2[a];
                f2m[a] += c2m * gt2[a] + (start2 - inner2) * q22 + 2 * sc[2] * w2m * ih2 * u2m[a];
                xs[a] = tau[1] * e12 * normal[a];
            }
        }
    }
    XYZ
    for (int a = 0; a < 3; ++a) {
        o->f1p[a][i] = f1p[a];
        o->f1m[a][i] = f1m[a];
        o->f2p[a][i] = f2p[a];
        o->f2m[a][i] = f2m[a];
        o->x[a][i] = xs[a];
        o->c1[a][i] = cell1[a];
        o->c2[a][i] = cell2[a];
    }
    return energy;
}

static DRAPE_ALWAYS_INLINE double centred_rows(surface* s, int32_t row_begin, int32_t row_end, uint32_t flags, int32_t* degenerate,
                                               drape_real* energy_row)
{
    const int32_t m = s->m;
    const drape_real* const r[3] = {s->x, s->y, s->z};
    const surface_coefficients* co = &s->coefficients;
    const int coupled = co->theta[0] != 0 || co->theta[1] != 0 || co->theta[2] != 0;
    centred_slots o;
    slots_of(s, &o);
    double energy = 0;
    for (int32_t l = row_begin; l < row_end; ++l) {
        int32_t row_degenerate = 0;
        drape_real c2p, c2m;
        tangent_weights(l, s->n, s->boundary == DRAPE_BOUNDARY_ZEROED, s->inv_h2, &c2p, &c2m);
        energy_row[0] = centred_node(s, &o, r, 0, l, c2p, c2m, flags, coupled, 0, 0, &row_degenerate);
        if (m - 2 >= CENTRED_CHUNK) {
            /* Whole chunks only, the last one moved back to end at m - 2: it recomputes nodes the
             * one before computed, with the same operations and so the same values, instead of
             * leaving a scalar remainder (on a 20-node row, 2 of the 18 interior nodes); only its
             * degenerate count skips them. (The border nodes of several rows as one vector, with
             * strided loads and stores, made the whole step 2.9x slower than two scalar calls a row.) */
            for (int32_t k0 = 1; k0 < m - 1; k0 += CENTRED_CHUNK) {
                const int32_t start = k0 + CENTRED_CHUNK <= m - 1 ? k0 : m - 1 - CENTRED_CHUNK;
                if (coupled) {
                    DRAPE_SIMD_LOOP("omp simd reduction(+:row_degenerate)")
                    for (int32_t q = 0; q < CENTRED_CHUNK; ++q)
                        energy_row[start + q] = centred_node(s, &o, r, start + q, l, c2p, c2m, flags, 1, 1, k0, &row_degenerate);
                } else {
                    DRAPE_SIMD_LOOP("omp simd reduction(+:row_degenerate)")
                    for (int32_t q = 0; q < CENTRED_CHUNK; ++q)
                        energy_row[start + q] = centred_node(s, &o, r, start + q, l, c2p, c2m, flags, 0, 1, k0, &row_degenerate);
                }
            }
        } else if (coupled) {
            DRAPE_SIMD_LOOP("omp simd reduction(+:row_degenerate)")
            for (int32_t k = 1; k < m - 1; ++k) energy_row[k] = centred_node(s, &o, r, k, l, c2p, c2m, flags, 1, 1, 0, &row_degenerate);
        } else {
            DRAPE_SIMD_LOOP("omp simd reduction(+:row_degenerate)")
            for (int32_t k = 1; k < m - 1; ++k) energy_row[k] = centred_node(s, &o, r, k, l, c2p, c2m, flags, 0, 1, 0, &row_degenerate);
        }
        energy_row[m - 1] = centred_node(s, &o, r, m - 1, l, c2p, c2m, flags, coupled, 0, 0, &row_degenerate);
        *degenerate += row_degenerate;
        if (flags & MODEL_ENERGY)
            for (int32_t k = 0; k < m; ++k) energy += (double)energy_row[k];
    }
    return energy;
}

static DRAPE_ALWAYS_INLINE void centred_stress_body(surface* s, int32_t row_begin, int32_t row_end, uint32_t flags,
                                                    int32_t* degenerate, drape_real* scratch, double* energy)
{
    switch (flags & 7u) {
    case 0: *energy = centred_rows(s, row_begin, row_end, 0, degenerate, scratch); break;
    case 1: *energy = centred_rows(s, row_begin, row_end, 1, degenerate, scratch); break;
    case 2: *energy = centred_rows(s, row_begin, row_end, 2, degenerate, scratch); break;
    case 3: *energy = centred_rows(s, row_begin, row_end, 3, degenerate, scratch); break;
    case 4: *energy = centred_rows(s, row_begin, row_end, 4, degenerate, scratch); break;
    case 5: *energy = centred_rows(s, row_begin, row_end, 5, degenerate, scratch); break;
    case 6: *energy = centred_rows(s, row_begin, row_end, 6, degenerate, scratch); break;
    default: *energy = centred_rows(s, row_begin, row_end, 7, degenerate, scratch); break;
    }
}

/* The stress of the edges along l of row r (r to r + 1) into t, from every slot that meets on them. */
static DRAPE_ALWAYS_INLINE void column_edges(const surface* s, const centred_slots* o, int a, int32_t r, drape_real* restrict t)
{
    const int32_t m = s->m, n = s->n;
    const drape_real* f2p = o->f2p[a] + m * r;
    const drape_real* f2m = o->f2m[a] + m * (r + 1);
    const drape_real* c2 = o->c2[a] + m * r;
    t[0] = f2p[0] + f2m[0];
    DRAPE_SIMD_LOOP("omp simd")
    for (int32_t k = 1; k < m; ++k) t[k] = (f2p[k] + f2m[k]) + c2[k - 1];
    /* The border rows' second differences, centred at rows 1 and n - 2. */
    const drape_real* first = o->f2m[a];
    const drape_real* last = o->f2p[a] + m * (n - 1);
    if (r == 1)
        for (int32_t k = 0; k < m; ++k) t[k] += first[k];
    if (r == 0)
        for (int32_t k = 0; k < m; ++k) t[k] -= first[k];
    if (r == n - 2)
        for (int32_t k = 0; k < m; ++k) t[k] += last[k];
    if (r == n - 3)
        for (int32_t k = 0; k < m; ++k) t[k] -= last[k];
}

/* The twist stress of every node centred at row R (1 <= R <= n - 2), folded onto the centres
 * (columns 1 to m - 2). */
static DRAPE_ALWAYS_INLINE void twist_centres(const surface* s, const centred_slots* o, int a, int32_t R, drape_real* restrict t)
{
    const int32_t m = s->m, n = s->n;
    const drape_real* x = o->x[a] + m * R;
    for (int32_t k = 0; k < m; ++k) t[k] = x[k];
    if (R == 1)
        for (int32_t k = 0; k < m; ++k) t[k] += o->x[a][k];
    if (R == n - 2)
        for (int32_t k = 0; k < m; ++k) t[k] += o->x[a][k + m * (n - 1)];
    t[1] += t[0];
    t[m - 2] += t[m - 1];
    t[0] = 0;
    t[m - 1] = 0;
}

static DRAPE_ALWAYS_INLINE void centred_gather_body(surface* s, int32_t row_begin, int32_t row_end, uint32_t flags, drape_real* scratch)
{
    (void)flags;
    const int32_t m = s->m, n = s->n;
    centred_slots o;
    slots_of(s, &o);
    drape_real* const force[3] = {s->fx, s->fy, s->fz};
    drape_real* restrict xm = scratch;
    drape_real* restrict t = scratch + m;
    drape_real* restrict xp = scratch + 2 * m;
    /* The edges along l between rows j - 1 and j, per component: row j - 1's "above", kept. */
    drape_real* const below[3] = {scratch + 3 * m, scratch + 4 * m, scratch + 5 * m};
    drape_real* restrict above = scratch + 6 * m;
    drape_real* zero = scratch + 7 * m;
    for (int32_t k = 0; k < m; ++k) zero[k] = 0;
    for (int32_t j = row_begin; j < row_end; ++j) {
        for (int a = 0; a < 3; ++a) {
            /* The edges along k of row j, with the top edges of the cells below. */
            const drape_real* f1p = o.f1p[a] + m * j;
            const drape_real* f1m = o.f1m[a] + m * j;
            if (j >= 1) {
                const drape_real* c1 = o.c1[a] + m * (j - 1);
                DRAPE_SIMD_LOOP("omp simd")
                for (int32_t k = 0; k < m - 1; ++k) t[k] = (f1p[k] + f1m[k + 1]) + c1[k];
            } else {
                DRAPE_SIMD_LOOP("omp simd")
                for (int32_t k = 0; k < m - 1; ++k) t[k] = f1p[k] + f1m[k + 1];
            }
            t[1] += f1m[0];
            t[0] -= f1m[0];
            t[m - 2] += f1p[m - 1];
            t[m - 3] -= f1p[m - 1];
            /* The edges along l below and above. */
            drape_real* b = below[a];
            if (j >= 1 && j == row_begin) column_edges(s, &o, a, j - 1, b);
            const drape_real* bl = j >= 1 ? b : zero;
            const drape_real* ab = zero;
            if (j <= n - 2) {
                column_edges(s, &o, a, j, above);
                ab = above;
            }
            /* The twists centred on the rows below and above: node [k, j] is their corner
             * (k - c, j - R), of sign (k - c)(j - R). */
            const drape_real* tm = zero;
            const drape_real* tp = zero;
            if (j - 1 >= 1 && j - 1 <= n - 2) {
                twist_centres(s, &o, a, j - 1, xm);
                tm = xm;
            }
            if (j + 1 >= 1 && j + 1 <= n - 2) {
                twist_centres(s, &o, a, j + 1, xp);
                tp = xp;
            }
            /* f = -(the adjoint of the differences), in one pass, in the order of the sums it
             * replaced (one loop a term), so the same bits: the flag of test_centred_f64's Euler
             * energy check is chaotic enough that a relative 1e-13 on the forces moves its drift
             * from 0.3 % to 50 %. Row j's "above" becomes row j + 1's "below". */
            drape_real* out = force[a] + m * j;
            out[0] = -((((-t[0] + bl[0]) - ab[0]) - tm[1]) + tp[1]);
            DRAPE_SIMD_LOOP("omp simd")
            for (int32_t k = 1; k < m - 1; ++k) {
                out[k] = -(((((t[k - 1] - t[k]) + bl[k]) - ab[k]) + (tm[k - 1] - tm[k + 1])) + (tp[k + 1] - tp[k - 1]));
                b[k] = ab[k];
            }
            out[m - 1] = -((((t[m - 2] + bl[m - 1]) - ab[m - 1]) + tm[m - 2]) - tp[m - 2]);
            b[0] = ab[0];
            b[m - 1] = ab[m - 1];
        }
    }
}

DRAPE_KERNEL_COPIES(centred_stress,
                    (surface * s, int32_t row_begin, int32_t row_end, uint32_t flags, int32_t* degenerate,
                     drape_real* scratch, double* energy),
                    (s, row_begin, row_end, flags, degenerate, scratch, energy))
DRAPE_KERNEL_COPIES(centred_gather, (surface * s, int32_t row_begin, int32_t row_end, uint32_t flags, drape_real* scratch),
                    (s, row_begin, row_end, flags, scratch))

double drape_centred_stress_rows(surface* s, int32_t row_begin, int32_t row_end, uint32_t flags, int32_t* degenerate,
                                 drape_real* scratch)
{
    double energy = 0;
    DRAPE_KERNEL_RUN(flags & MODEL_WIDE, centred_stress, (s, row_begin, row_end, flags, degenerate, scratch, &energy));
    return energy;
}

void drape_centred_gather_rows(surface* s, int32_t row_begin, int32_t row_end, uint32_t flags, drape_real* scratch)
{
    DRAPE_KERNEL_RUN(flags & MODEL_WIDE, centred_gather, (s, row_begin, row_end, flags, scratch));
}

void drape_centred_rest_geometry(surface* s)
{
    const int32_t m = s->m, n = s->n;
    const drape_real* const r[3] = {s->rx, s->ry, s->rz};
    const int zeroed = s->boundary == DRAPE_BOUNDARY_ZEROED;
    /* Edges and cells first (the normal's rule reads them); a node past the last edge or cell
     * keeps the nearest one's value, which no term of its own uses. */
    for (int32_t l = 0; l < n; ++l)
        for (int32_t k = 0; k < m; ++k) {
            const int32_t p = k < m - 1 ? k : m - 2, q = l < n - 1 ? l : n - 2, i = k + m * l;
            drape_real e1[3], e2[3], a1[3], a2[3];
            for (int a = 0; a < 3; ++a) {
                const drape_real* v = r[a];
                e1[a] = (v[p + 1 + m * l] - v[p + m * l]) * s->inv_h1;
                e2[a] = (v[k + m * (q + 1)] - v[k + m * q]) * s->inv_h2;
                a1[a] = (v[p + 1 + m * q] - v[p + m * q] + v[p + 1 + m * (q + 1)] - v[p + m * (q + 1)]) * ((drape_real)0.5 * s->inv_h1);
                a2[a] = (v[p + m * (q + 1)] - v[p + m * q] + v[p + 1 + m * (q + 1)] - v[p + 1 + m * q]) * ((drape_real)0.5 * s->inv_h2);
            }
            s->g0[0][i] = dot3(e1, e1);
            s->g0[2][i] = dot3(e2, e2);
            s->g0[1][i] = dot3(a1, a2);
        }
    for (int32_t l = 0; l < n; ++l)
        for (int32_t k = 0; k < m; ++k) {
            const int32_t i = k + m * l, c = clamp_index(k, 1, m - 2), d = clamp_index(l, 1, n - 2);
            drape_real c1p, c1m, c2p, c2m, normal[3], inv_length;
            tangent_weights(k, m, zeroed, s->inv_h1, &c1p, &c1m);
            tangent_weights(l, n, zeroed, s->inv_h2, &c2p, &c2m);
            centred_geometry g;
            centred_differences(s, r, k, l, c1p, c1m, c2p, c2m, &g);
            centred_normal(g.t1, g.t2, s->g0[0][i] * s->g0[2][i], normal, &inv_length);
            (void)c;
            (void)d;
            s->b0[0][i] = dot3(normal, g.s11) * (s->inv_h1 * s->inv_h1 * s->w11[k]);
            s->b0[1][i] = dot3(normal, g.x) * ((drape_real)0.25 * s->inv_h1 * s->inv_h2 * s->w11[k] * s->w22[l]);
            s->b0[2][i] = dot3(normal, g.s22) * (s->inv_h2 * s->inv_h2 * s->w22[l]);
        }
}

/* ---- the Gauss-Newton stiffness ---- */

void drape_centred_freeze(const surface* s, const drape_real* const r[3], drape_real* const e1[3], drape_real* const e2[3],
                          drape_real* t1, drape_real* t2, drape_real* const nn[3])
{
    const int32_t m = s->m, n = s->n;
    const int zeroed = s->boundary == DRAPE_BOUNDARY_ZEROED;
    const surface_coefficients* co = &s->coefficients;
    for (int32_t l = 0; l < n; ++l)
        for (int32_t k = 0; k < m; ++k) {
            const int32_t i = k + m * l;
            drape_real c1p, c1m, c2p, c2m, normal[3], inv_length, u1[3], u2[3];
            tangent_weights(k, m, zeroed, s->inv_h1, &c1p, &c1m);
            tangent_weights(l, n, zeroed, s->inv_h2, &c2p, &c2m);
            centred_geometry g;
            centred_differences(s, r, k, l, c1p, c1m, c2p, c2m, &g);
            const int ok = centred_normal(g.t1, g.t2, s->g0[0][i] * s->g0[2][i], normal, &inv_length);
            for (int a = 0; a < 3; ++a) {
                u1[a] = g.e1p[a] * s->inv_h1;
                u2[a] = g.e2p[a] * s->inv_h2;
            }
            const drape_real eps1 = dot3(u1, u1) - s->g0[0][i], eps2 = dot3(u2, u2) - s->g0[2][i];
            t1[i] = (k < m - 1 && eps1 > 0) ? 4 * co->phi[0] * eps1 : 0;
            t2[i] = (l < n - 1 && eps2 > 0) ? 4 * co->phi[2] * eps2 : 0;
            for (int a = 0; a < 3; ++a) {
                e1[a][i] = u1[a];
                e2[a][i] = u2[a];
                nn[a][i] = ok ? normal[a] : 0;
            }
        }
}

/* The cell tangents of cell [k, l] from the frozen edges: the means of its two edges each way. */
static void cell_tangents(const surface* s, const drape_real* const e1[3], const drape_real* const e2[3], int32_t i,
                          drape_real a1[3], drape_real a2[3])
{
    for (int a = 0; a < 3; ++a) {
        a1[a] = (drape_real)0.5 * (e1[a][i] + e1[a][i + s->m]);
        a2[a] = (drape_real)0.5 * (e2[a][i] + e2[a][i + 1]);
    }
}

void drape_centred_stiffness_times(const surface* s, int curvature, const drape_real* const e1[3], const drape_real* const e2[3],
                                   const drape_real* t1, const drape_real* t2, const drape_real* const nn[3],
                                   const drape_real* const u[3], drape_real* const out[3])
{
    const int32_t m = s->m, n = s->n;
    const surface_coefficients* co = &s->coefficients;
    const drape_real ih1 = s->inv_h1, ih2 = s->inv_h2;
    for (int a = 0; a < 3; ++a) memset(out[a], 0, sizeof(drape_real) * (size_t)s->count);
    for (int32_t l = 0; l < n; ++l)
        for (int32_t k = 0; k < m; ++k) {
            const int32_t i = k + m * l;
            if (k < m - 1) {
                const drape_real A = s->h1 * s->area2[l];
                drape_real d[3], e[3];
                for (int a = 0; a < 3; ++a) {
                    d[a] = (u[a][i + 1] - u[a][i]) * ih1;
                    e[a] = e1[a][i];
                }
                const drape_real se = 8 * A * co->phi[0] * dot3(e, d);
                for (int a = 0; a < 3; ++a) {
                    const drape_real g = (se * e[a] + A * t1[i] * d[a]) * ih1;
                    out[a][i + 1] += g;
                    out[a][i] -= g;
                }
            }
            if (l < n - 1) {
                const drape_real A = s->area1[k] * s->h2;
                drape_real d[3], e[3];
                for (int a = 0; a < 3; ++a) {
                    d[a] = (u[a][i + m] - u[a][i]) * ih2;
                    e[a] = e2[a][i];
                }
                const drape_real se = 8 * A * co->phi[2] * dot3(e, d);
                for (int a = 0; a < 3; ++a) {
                    const drape_real g = (se * e[a] + A * t2[i] * d[a]) * ih2;
                    out[a][i + m] += g;
                    out[a][i] -= g;
                }
            }
            if (k < m - 1 && l < n - 1) {
                const drape_real A = s->h1 * s->h2;
                drape_real a1[3], a2[3], d1[3], d2[3];
                cell_tangents(s, e1, e2, i, a1, a2);
                for (int a = 0; a < 3; ++a) {
                    const drape_real* v = u[a];
                    d1[a] = (v[i + 1] - v[i] + v[i + 1 + m] - v[i + m]) * ((drape_real)0.5 * ih1);
                    d2[a] = (v[i + m] - v[i] + v[i + 1 + m] - v[i + 1]) * ((drape_real)0.5 * ih2);
                }
                const drape_real sc = 2 * A * co->phi[1] * (dot3(a1, d2) + dot3(a2, d1));
                for (int a = 0; a < 3; ++a) {
                    const drape_real U = sc * a2[a] * ((drape_real)0.5 * ih1), V = sc * a1[a] * ((drape_real)0.5 * ih2);
                    out[a][i] -= U + V;
                    out[a][i + 1] += U - V;
                    out[a][i + m] += V - U;
                    out[a][i + 1 + m] += U + V;
                }
            }
            if (!curvature) continue;
            const int32_t c = clamp_index(k, 1, m - 2), d = clamp_index(l, 1, n - 2);
            const int32_t ic = c + m * l, id = k + m * d, icd = c + m * d;
            const drape_real A = s->area1[k] * s->area2[l];
            const drape_real e11 = ih1 * ih1 * s->w11[k], e22 = ih2 * ih2 * s->w22[l];
            const drape_real e12 = (drape_real)0.25 * ih1 * ih2 * s->w11[k] * s->w22[l];
            const drape_real nrm[3] = {nn[0][i], nn[1][i], nn[2][i]};
            drape_real b11 = 0, b22 = 0, b12 = 0;
            for (int a = 0; a < 3; ++a) {
                const drape_real* v = u[a];
                b11 += nrm[a] * (v[ic + 1] - 2 * v[ic] + v[ic - 1]);
                b22 += nrm[a] * (v[id + m] - 2 * v[id] + v[id - m]);
                b12 += nrm[a] * (v[icd + 1 + m] - v[icd + 1 - m] - v[icd - 1 + m] + v[icd - 1 - m]);
            }
            b11 *= 2 * A * co->psi[0] * e11 * e11;
            b22 *= 2 * A * co->psi[2] * e22 * e22;
            b12 *= 2 * A * co->psi[1] * e12 * e12;
            for (int a = 0; a < 3; ++a) {
                drape_real* o = out[a];
                const drape_real x11 = b11 * nrm[a], x22 = b22 * nrm[a], x12 = b12 * nrm[a];
                o[ic + 1] += x11;
                o[ic] -= 2 * x11;
                o[ic - 1] += x11;
                o[id + m] += x22;
                o[id] -= 2 * x22;
                o[id - m] += x22;
                o[icd + 1 + m] += x12;
                o[icd + 1 - m] -= x12;
                o[icd - 1 + m] -= x12;
                o[icd - 1 - m] += x12;
            }
        }
}

static const int centred_block_row[6] = {0, 0, 0, 1, 1, 2}, centred_block_column[6] = {0, 1, 2, 1, 2, 2};

/* out[i] += w v v^T (or w v v^T + z I), entry by entry; NULL entries are skipped. */
static void add_block(drape_real* const out[6], int32_t i, drape_real w, const drape_real* v, drape_real z)
{
    for (int e = 0; e < 6; ++e) {
        if (!out[e]) continue;
        const int ra = centred_block_row[e], ca = centred_block_column[e];
        out[e][i] += w * v[ra] * v[ca] + (ra == ca ? z : 0);
    }
}

void drape_centred_stiffness_blocks(const surface* s, int curvature, const drape_real* const e1[3], const drape_real* const e2[3],
                                    const drape_real* t1, const drape_real* t2, const drape_real* const nn[3], drape_real scale,
                                    drape_real* const out[6])
{
    const int32_t m = s->m, n = s->n;
    const surface_coefficients* co = &s->coefficients;
    const drape_real ih1 = s->inv_h1, ih2 = s->inv_h2;
    for (int32_t l = 0; l < n; ++l)
        for (int32_t k = 0; k < m; ++k) {
            const int32_t i = k + m * l;
            if (k < m - 1) {
                const drape_real A = s->h1 * s->area2[l], w = scale * ih1 * ih1;
                const drape_real e[3] = {e1[0][i], e1[1][i], e1[2][i]};
                add_block(out, i, w * 8 * A * co->phi[0], e, w * A * t1[i]);
                add_block(out, i + 1, w * 8 * A * co->phi[0], e, w * A * t1[i]);
            }
            if (l < n - 1) {
                const drape_real A = s->area1[k] * s->h2, w = scale * ih2 * ih2;
                const drape_real e[3] = {e2[0][i], e2[1][i], e2[2][i]};
                add_block(out, i, w * 8 * A * co->phi[2], e, w * A * t2[i]);
                add_block(out, i + m, w * 8 * A * co->phi[2], e, w * A * t2[i]);
            }
            if (k < m - 1 && l < n - 1) {
                drape_real a1[3], a2[3];
                cell_tangents(s, e1, e2, i, a1, a2);
                const drape_real w = scale * 2 * s->h1 * s->h2 * co->phi[1];
                /* The corners' coefficients in (a1, a2): (-, -), (+, -), (-, +), (+, +) over 2 h. */
                const int32_t corner[4] = {i, i + 1, i + m, i + 1 + m};
                const drape_real s1[4] = {-1, 1, -1, 1}, s2[4] = {-1, -1, 1, 1};
                for (int q = 0; q < 4; ++q) {
                    drape_real b[3];
                    for (int a = 0; a < 3; ++a)
                        b[a] = s1[q] * (drape_real)0.5 * ih1 * a2[a] + s2[q] * (drape_real)0.5 * ih2 * a1[a];
                    add_block(out, corner[q], w, b, 0);
                }
            }
            if (!curvature) continue;
            const int32_t c = clamp_index(k, 1, m - 2), d = clamp_index(l, 1, n - 2);
            const int32_t ic = c + m * l, id = k + m * d, icd = c + m * d;
            const drape_real A = s->area1[k] * s->area2[l];
            const drape_real e11 = ih1 * ih1 * s->w11[k], e22 = ih2 * ih2 * s->w22[l];
            const drape_real e12 = (drape_real)0.25 * ih1 * ih2 * s->w11[k] * s->w22[l];
            const drape_real nrm[3] = {nn[0][i], nn[1][i], nn[2][i]};
            const drape_real w11 = scale * 2 * A * co->psi[0] * e11 * e11, w22 = scale * 2 * A * co->psi[2] * e22 * e22;
            const drape_real w12 = scale * 2 * A * co->psi[1] * e12 * e12;
            add_block(out, ic - 1, w11, nrm, 0);
            add_block(out, ic, 4 * w11, nrm, 0);
            add_block(out, ic + 1, w11, nrm, 0);
            add_block(out, id - m, w22, nrm, 0);
            add_block(out, id, 4 * w22, nrm, 0);
            add_block(out, id + m, w22, nrm, 0);
            add_block(out, icd - 1 - m, w12, nrm, 0);
            add_block(out, icd + 1 - m, w12, nrm, 0);
            add_block(out, icd - 1 + m, w12, nrm, 0);
            add_block(out, icd + 1 + m, w12, nrm, 0);
        }
}

/* ---- the stability bound ---- */

void drape_centred_stability_rates(const surface* s, drape_real* rate)
{
    const int32_t m = s->m, n = s->n;
    const surface_coefficients* co = &s->coefficients;
    const int curvature = (s->effects_own & EFFECT_CURVATURE) != 0;
    const int zeroed = s->boundary == DRAPE_BOUNDARY_ZEROED;
    const drape_real* im = s->inv_mass;
    const drape_real* const r[3] = {s->x, s->y, s->z};
    const double ih1 = (double)s->inv_h1, ih2 = (double)s->inv_h2;
    memset(rate, 0, sizeof(drape_real) * (size_t)s->count);
    for (int32_t l = 0; l < n; ++l)
        for (int32_t k = 0; k < m; ++k) {
            const int32_t i = k + m * l;
            drape_real c1p, c1m, c2p, c2m;
            tangent_weights(k, m, zeroed, s->inv_h1, &c1p, &c1m);
            tangent_weights(l, n, zeroed, s->inv_h2, &c2p, &c2m);
            centred_geometry g;
            centred_differences(s, r, k, l, c1p, c1m, c2p, c2m, &g);
            /* Stretch: the Hessian of A Phi (|e|^2 / h^2 - G0)^2 in e is A Phi (8 e e^T / h^4 + 4 eps I / h^2). */
            if (k < m - 1) {
                const double u2 = (double)dot3(g.e1p, g.e1p) * ih1 * ih1, eps = u2 - (double)s->g0[0][i];
                const double bound = (double)(s->h1 * s->area2[l]) * (double)co->phi[0] * (8 * u2 + 4 * fabs(eps)) * ih1 * ih1 *
                                     (double)(im[i] + im[i + 1]);
                rate[i] += (drape_real)bound;
                rate[i + 1] += (drape_real)bound;
            }
            if (l < n - 1) {
                const double u2 = (double)dot3(g.e2p, g.e2p) * ih2 * ih2, eps = u2 - (double)s->g0[2][i];
                const double bound = (double)(s->area1[k] * s->h2) * (double)co->phi[2] * (8 * u2 + 4 * fabs(eps)) * ih2 * ih2 *
                                     (double)(im[i] + im[i + m]);
                rate[i] += (drape_real)bound;
                rate[i + m] += (drape_real)bound;
            }
            /* Shear: 2 A Phi' (b b^T + eps [[0 I] [I 0]]) in (a1, a2), |J M^-1/2|^2 <= (1/4h1^2 + 1/4h2^2) sum m^-1. */
            if (k < m - 1 && l < n - 1) {
                drape_real a1[3], a2[3];
                for (int a = 0; a < 3; ++a) {
                    a1[a] = (g.e1p[a] + g.e1top[a]) * (drape_real)0.5 * s->inv_h1;
                    a2[a] = (g.e2p[a] + g.e2right[a]) * (drape_real)0.5 * s->inv_h2;
                }
                const double eps = (double)dot3(a1, a2) - (double)s->g0[1][i];
                const double j2 = 0.25 * (ih1 * ih1 + ih2 * ih2) * (double)(im[i] + im[i + 1] + im[i + m] + im[i + 1 + m]);
                const double bound = 2 * (double)(s->h1 * s->h2) * (double)co->phi[1] *
                                     ((double)dot3(a1, a1) + (double)dot3(a2, a2) + fabs(eps)) * j2;
                rate[i] += (drape_real)bound;
                rate[i + 1] += (drape_real)bound;
                rate[i + m] += (drape_real)bound;
                rate[i + 1 + m] += (drape_real)bound;
            }
            if (!curvature) continue;
            drape_real normal[3], inv_length;
            if (!centred_normal(g.t1, g.t2, s->g0[0][i] * s->g0[2][i], normal, &inv_length)) continue;
            const int32_t c = clamp_index(k, 1, m - 2), d = clamp_index(l, 1, n - 2);
            const int32_t ic = c + m * l, id = k + m * d, icd = c + m * d;
            const int32_t ip = i + (k < m - 1), iq = i - (k > 0), jp = i + m * (l < n - 1), jq = i - m * (l > 0);
            /* |J M^-1/2|^2 of each difference: the tangents, then D11, D12, D22. */
            const double ka1 = (double)(c1p * c1p * im[ip] + (c1p - c1m) * (c1p - c1m) * im[i] + c1m * c1m * im[iq]);
            const double ka2 = (double)(c2p * c2p * im[jp] + (c2p - c2m) * (c2p - c2m) * im[i] + c2m * c2m * im[jq]);
            const double e11 = ih1 * ih1 * (double)s->w11[k], e22 = ih2 * ih2 * (double)s->w22[l];
            const double e12 = 0.25 * ih1 * ih2 * (double)(s->w11[k] * s->w22[l]);
            const double ks[3] = {e11 * e11 * (double)(im[ic - 1] + 4 * im[ic] + im[ic + 1]),
                                  e12 * e12 * (double)(im[icd - 1 - m] + im[icd + 1 - m] + im[icd - 1 + m] + im[icd + 1 + m]),
                                  e22 * e22 * (double)(im[id - m] + 4 * im[id] + im[id + m])};
            const double escale[3] = {e11, e12, e22};
            const drape_real* sv[3] = {g.s11, g.x, g.s22};
            const double a1a1 = (double)dot3(g.t1, g.t1), a2a2 = (double)dot3(g.t2, g.t2);
            const double la1 = sqrt(a1a1), la2 = sqrt(a2a2), il = (double)inv_length;
            const double ka = ka1 + ka2, ska = sqrt(ka);
            /* The coupling's strain: the mean of the edges' along each direction, the shear t1 . t2. */
            const drape_real* const r0[3] = {s->rx, s->ry, s->rz};
            centred_geometry g0;
            centred_differences(s, r0, k, l, c1p, c1m, c2p, c2m, &g0);
            const double w1p = (double)(c1p * s->h1), w1m = (double)(c1m * s->h1), w2p = (double)(c2p * s->h2), w2m = (double)(c2m * s->h2);
            const double l1p = sqrt((double)dot3(g.e1p, g.e1p)) * ih1, l1m = sqrt((double)dot3(g.e1m, g.e1m)) * ih1;
            const double l2p = sqrt((double)dot3(g.e2p, g.e2p)) * ih2, l2m = sqrt((double)dot3(g.e2m, g.e2m)) * ih2;
            const double j1p = (double)(im[ip] + im[i]) * ih1 * ih1, j1m = (double)(im[i] + im[iq]) * ih1 * ih1;
            const double j2p = (double)(im[jp] + im[i]) * ih2 * ih2, j2m = (double)(im[i] + im[jq]) * ih2 * ih2;
            const double eps_bound[3] = {w1p * fabs(l1p * l1p - (double)s->g0[0][i]) + w1m * fabs(l1m * l1m - (double)s->g0[0][iq]),
                                         fabs((double)dot3(g.t1, g.t2) - (double)dot3(g0.t1, g0.t2)),
                                         w2p * fabs(l2p * l2p - (double)s->g0[2][i]) + w2m * fabs(l2m * l2m - (double)s->g0[2][jq])};
            const double grad_eps[3] = {2 * (w1p * l1p * sqrt(j1p) + w1m * l1m * sqrt(j1m)), la2 * sqrt(ka1) + la1 * sqrt(ka2),
                                        2 * (w2p * l2p * sqrt(j2p) + w2m * l2m * sqrt(j2m))};
            const double hess_eps[3] = {2 * (w1p * j1p + w1m * j1m), 2 * sqrt(ka1 * ka2), 2 * (w2p * j2p + w2m * j2m)};
            const double area = (double)(s->area1[k] * s->area2[l]);
            double bound[3];
            for (int e = 0; e < 3; ++e) {
                const double ls = (double)sqrt((double)dot3(sv[e], sv[e])) * escale[e];
                const double kappa = fabs((double)dot3(normal, sv[e]) * escale[e] - (double)s->b0[e][i]);
                const double ga = ls * (la1 + la2) * il, haa = 3 * ls * (la1 + la2) * (la1 + la2) * il * il;
                const double has = (la1 + la2) * il, sks = sqrt(ks[e]);
                const double grad_kappa = ga * ska + sks;
                const double hess_kappa = haa * ka + 2 * has * ska * sks;
                bound[e] = 2 * (double)co->psi[e] * (grad_kappa * grad_kappa + kappa * hess_kappa);
                bound[e] += fabs((double)co->theta[e]) *
                            (2 * grad_eps[e] * grad_kappa + eps_bound[e] * hess_kappa + kappa * hess_eps[e]);
                bound[e] *= area;
            }
            /* Each component's bound on the nodes its differences reach: the tangents' cross, and its
             * second difference's stencil where a border moved it inwards (all of it for the twist). */
            const drape_real all = (drape_real)(bound[0] + bound[1] + bound[2]);
            rate[i] += all;
            if (ip != i) rate[ip] += all;
            if (iq != i) rate[iq] += all;
            if (jp != i) rate[jp] += all;
            if (jq != i) rate[jq] += all;
            const int32_t s11[3] = {ic - 1, ic, ic + 1}, s22[3] = {id - m, id, id + m};
            for (int o = 0; o < 3; ++o) {
                if (s11[o] != i && s11[o] != ip && s11[o] != iq) rate[s11[o]] += (drape_real)bound[0];
                if (s22[o] != i && s22[o] != jp && s22[o] != jq) rate[s22[o]] += (drape_real)bound[2];
            }
            const int32_t corners[4] = {icd - 1 - m, icd + 1 - m, icd - 1 + m, icd + 1 + m};
            for (int o = 0; o < 4; ++o)
                if (corners[o] != i && corners[o] != ip && corners[o] != iq && corners[o] != jp && corners[o] != jq)
                    rate[corners[o]] += (drape_real)bound[1];
        }
}
