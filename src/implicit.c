/* The implicit integrator (DESIGN.md section 8; docs/implicit.md).
 *
 * Backward Euler of a conservative system is the minimisation over x = r(t + h) of the
 * incremental potential
 *     P(x) = |x - x_n - h v_n|_M^2 / (2 h^2) + E(x) - f_ext . (x - x_n)
 *            + gamma A |x - x_n|^2 / (2 h) + nu A (n_t . (x - x_n - h u))^2 / (2 h),
 * whose gradient set to zero is M (v - v_n) / h = f_int(x) + f_ext - C v + fluid(v), v = (x - x_n) / h:
 * damping enters as a Rayleigh-like dissipation, the fluid with the normals n_t of the state at
 * t (so it stays a potential), f_ext is gravity, the point forces and the custom effect's forces
 * at t; held nodes sit at their targets and drop out. Newton steps on the exact gradient (the
 * force passes of src/model.c) solve H dx = -grad P with the positive-definite part of the
 * Hessian (Gauss-Newton: metric terms J^T (2 A Phi) J with their tension part where a strain is
 * positive and the compression part dropped; curvature with the normal frozen, 2 A Psi n n^T on
 * the second differences; the coupling left out), which makes dx a descent direction; a
 * backtracking line search on P accepts only steps that lower it, so a step can never gain
 * energy from the solver. The linear system, scaled by h^2, is
 *     (M + h C + h^2 K + h nu A n n^T) dx = -h^2 grad P,
 * solved by conjugate gradients preconditioned with one V-cycle of geometric multigrid on the
 * regular grid (rediscretised coarse levels, damped block-Jacobi smoothing, bilinear transfer),
 * whose iteration count does not grow with the grid (measured against block-Jacobi PCG in
 * docs/implicit.md, which needs 3 to 6 times the iterations at 100 x 100 and more as the
 * grid grows). Newton stops when its decrement sqrt(grad . H^-1 grad) falls below newton_tolerance
 * times the step's energy scale (docs/implicit.md, "Stopping"); CG when its relative residual
 * falls below solver_tolerance (an inexact Newton: a loose CG solve still gives a descent
 * direction). The iterate starts from x_n + h (2 v_n - v_n-1), the path at constant
 * acceleration, after a converged step, else from x_n + h v_n (a warm start: at
 * steady state the first gradient is already small). An unconverged step has no energy bound of
 * its own, so its end is held to its start (drape_implicit_finish). */
#include "implicit.h"

#include "bands.h"
#include "constraints.h"
#include "effects.h"
#include "geometry.h"
#include "geometry_centred.h"
#include "log.h"
#include "model.h"
#include "stability.h"
#include "tethers.h"

#include <math.h>
#include <string.h>

/* Smoothing of the V-cycle: damped block Jacobi, NU sweeps before and after the coarse
 * correction (the same both sides, so the preconditioner is symmetric as CG needs), OMEGA below
 * 2 / lambda_max(D^-1 A) for the grid's 13-point stencils; the coarsest level takes more sweeps. */
#ifndef MG_OMEGA
#define MG_OMEGA ((drape_real)0.6)
#endif
#ifndef MG_NU
#define MG_NU 2
#endif
#ifndef MG_COARSEST_SWEEPS
#define MG_COARSEST_SWEEPS 16
#endif
/* A level is coarsened further while both of its sides have at least this many nodes. */
#define MG_MIN_SIDE 5
/* Line search: halvings at most, and the Armijo fraction of the predicted decrease. */
#define LS_HALVINGS 10
#define LS_ARMIJO 1e-4

/* Tethers in the incremental potential: a node past its limit L from its anchor stores
 * kt (d - L)^2 / 2 with kt = TETHER_INERTIA m / h^2, stiff against the step's inertia so that a
 * solve leaves about 1 / (1 + TETHER_INERTIA) of an overshoot (the projection after the solve,
 * src/tethers.c, takes the rest). One-sided and continuously differentiable, it is an energy
 * like the others to Newton and the line search, so tethers cannot make a step gain energy the
 * way a position projection alone does. */
#define TETHER_INERTIA 1000

#ifndef DRAPE_IMPLICIT_PRECONDITIONER
#define DRAPE_IMPLICIT_PRECONDITIONER 1 /* 1: multigrid V-cycle; 0: block Jacobi (for measurements) */
#endif

/* ---- layout ---- */

static int32_t coarse_side(int32_t m) { return (m + 2) / 2; }

static int32_t level_dims(int32_t m, int32_t n, int32_t dims[][2])
{
    int32_t count = 0;
    dims[count][0] = m;
    dims[count][1] = n;
    count += 1;
    while (count < IMPLICIT_MAX_LEVELS && m >= MG_MIN_SIDE && n >= MG_MIN_SIDE) {
        m = coarse_side(m);
        n = coarse_side(n);
        dims[count][0] = m;
        dims[count][1] = n;
        count += 1;
    }
    return count;
}

#define LEVEL_NODE_ARRAYS 29 /* a1 a2 nn (9), t1 t2, diag, fluid, free, inv_block (6), u b r (9) */
#define LEVEL_EDGE_ARRAYS 6
#define FINE_EXTRA_ARRAYS 45 /* xn, vn, xk, fext, grad, ap, tether_k, tether_dir, contact_k, contact_dir, grip, u, xbar, vbar,
                              * the edge records (code, w, normal, offset, stiffness, system) and edge_block */

static size_t reals_bytes(int32_t count) { return memory_align(sizeof(drape_real) * (size_t)count); }

size_t drape_implicit_bytes(int32_t m, int32_t n)
{
    int32_t dims[IMPLICIT_MAX_LEVELS][2];
    const int32_t levels = level_dims(m, n, dims);
    size_t bytes = memory_align(sizeof(implicit_state)) + FINE_EXTRA_ARRAYS * reals_bytes(m * n);
    for (int32_t L = 0; L < levels; ++L) {
        bytes += LEVEL_NODE_ARRAYS * reals_bytes(dims[L][0] * dims[L][1]);
        if (L > 0) bytes += 3 * reals_bytes(dims[L][0]) + 3 * reals_bytes(dims[L][1]);
    }
    return bytes;
}

/* Level L + 1 has at most (m / 2 + 1)(n / 2 + 1) <= 0.49 m n nodes when m, n >= 5, so all the
 * coarse levels together hold fewer nodes than the fine one: with 3 m + 3 n <= 2 m n reals of
 * edges per level, 29 + 29 + FINE_EXTRA_ARRAYS + 2 reals a node bound the arrays, and each array rounds up by
 * less than MEMORY_ALIGN. */
size_t drape_implicit_bytes_fixed(void)
{
    return memory_align(sizeof(implicit_state)) +
           (size_t)(FINE_EXTRA_ARRAYS + IMPLICIT_MAX_LEVELS * (LEVEL_NODE_ARRAYS + LEVEL_EDGE_ARRAYS)) * MEMORY_ALIGN;
}

size_t drape_implicit_bytes_per_node(void)
{
    return sizeof(drape_real) * (size_t)(2 * LEVEL_NODE_ARRAYS + FINE_EXTRA_ARRAYS + 2);
}

size_t drape_implicit_layout(surface* s, unsigned char* cursor)
{
    unsigned char* start = cursor;
    implicit_state* st = (implicit_state*)(void*)cursor;
    cursor += memory_align(sizeof(implicit_state));
    int32_t dims[IMPLICIT_MAX_LEVELS][2];
    st->level_count = level_dims(s->m, s->n, dims);
#define TAKE(field, count) (field = (drape_real*)(void*)cursor, cursor += reals_bytes(count))
    for (int a = 0; a < 3; ++a) {
        TAKE(st->xn[a], s->count);
        TAKE(st->vn[a], s->count);
        TAKE(st->xk[a], s->count);
        TAKE(st->fext[a], s->count);
        TAKE(st->grad[a], s->count);
        TAKE(st->ap[a], s->count);
        TAKE(st->xbar[a], s->count);
        TAKE(st->vbar[a], s->count);
        TAKE(st->level[0].tether_dir[a], s->count);
        TAKE(st->level[0].contact_dir[a], s->count);
        TAKE(st->level[0].contact_u[a], s->count);
    }
    TAKE(st->level[0].contact_grip, s->count);
    TAKE(st->level[0].tether_k, s->count);
    TAKE(st->level[0].contact_k, s->count);
    st->edges.code = (int32_t*)(void*)cursor;
    cursor += reals_bytes(s->count); /* int32_t is no larger than a drape_real */
    TAKE(st->edges.w, s->count);
    for (int a = 0; a < 3; ++a) TAKE(st->edges.normal[a], s->count);
    TAKE(st->edges.offset, s->count);
    TAKE(st->edges.stiffness, s->count);
    TAKE(st->edges.system, s->count);
    TAKE(st->edge_block, s->count);
    st->edges.capacity = s->count;
    st->edges.count = 0;
    for (int32_t L = 0; L < st->level_count; ++L) {
        implicit_level* lv = &st->level[L];
        lv->tethered = 0;
        lv->contacting = 0;
        lv->edged = 0;
        lv->m = dims[L][0];
        lv->n = dims[L][1];
        lv->count = lv->m * lv->n;
        const int32_t c = lv->count;
        for (int a = 0; a < 3; ++a) {
            TAKE(lv->a1[a], c);
            TAKE(lv->a2[a], c);
            TAKE(lv->nn[a], c);
            TAKE(lv->u[a], c);
            TAKE(lv->b[a], c);
            TAKE(lv->r[a], c);
        }
        TAKE(lv->t1, c);
        TAKE(lv->t2, c);
        TAKE(lv->diag, c);
        TAKE(lv->fluid, c);
        TAKE(lv->free, c);
        for (int a = 0; a < 6; ++a) TAKE(lv->inv_block[a], c);
        if (L == 0) {
            lv->area1 = s->area1;
            lv->area2 = s->area2;
            lv->w1 = s->w1;
            lv->w2 = s->w2;
            lv->w11 = s->w11;
            lv->w22 = s->w22;
        } else {
            lv->tether_k = lv->contact_k = lv->contact_grip = NULL;
            for (int a = 0; a < 3; ++a) lv->tether_dir[a] = lv->contact_dir[a] = lv->contact_u[a] = NULL;
            TAKE(lv->area1, lv->m);
            TAKE(lv->w1, lv->m);
            TAKE(lv->w11, lv->m);
            TAKE(lv->area2, lv->n);
            TAKE(lv->w2, lv->n);
            TAKE(lv->w22, lv->n);
        }
    }
#undef TAKE
    st->owner = s;
    for (int32_t L = 0; L < st->level_count; ++L) {
        st->level[L].fine = L == 0 ? s : NULL;
        st->level[L].owner = s;
    }
    s->implicit = st;
    return (size_t)(cursor - start);
}

void drape_implicit_init(surface* s)
{
    implicit_state* st = s->implicit;
    for (int a = 0; a < 3; ++a) memset(st->vn[a], 0, sizeof(drape_real) * (size_t)s->count);
    st->extrapolate = 0;
    st->history = 0;
    st->history_h = 0;
    st->bdf2 = 0;
    /* level_blocks reads every node's tether direction (times 0 where no tether acts): finite from
     * here on, as only unit directions are written. */
    for (int a = 0; a < 3; ++a) {
        memset(st->level[0].tether_dir[a], 0, sizeof(drape_real) * (size_t)s->count);
        memset(st->level[0].contact_dir[a], 0, sizeof(drape_real) * (size_t)s->count);
    }
    memset(st->level[0].contact_k, 0, sizeof(drape_real) * (size_t)s->count);
    memset(st->level[0].contact_grip, 0, sizeof(drape_real) * (size_t)s->count);
    st->contacts.count = 0;
    for (int32_t L = 0; L < st->level_count; ++L) {
        implicit_level* lv = &st->level[L];
        if (L == 0) {
            lv->inv_h1 = s->inv_h1;
            lv->inv_h2 = s->inv_h2;
            continue;
        }
        /* The coarse spacing spans the same length in fewer intervals. */
        const drape_real h1 = s->h1 * (drape_real)(s->m - 1) / (drape_real)(lv->m - 1);
        const drape_real h2 = s->h2 * (drape_real)(s->n - 1) / (drape_real)(lv->n - 1);
        lv->inv_h1 = 1 / h1;
        lv->inv_h2 = 1 / h2;
        const int zeroed = s->boundary == DRAPE_BOUNDARY_ZEROED;
        for (int32_t k = 0; k < lv->m; ++k) {
            const int border = k == 0 || k == lv->m - 1;
            lv->area1[k] = border ? h1 / 2 : h1;
            lv->w1[k] = (zeroed && k == lv->m - 1) ? 0 : 1;
            lv->w11[k] = (zeroed && border) ? 0 : 1;
        }
        for (int32_t l = 0; l < lv->n; ++l) {
            const int border = l == 0 || l == lv->n - 1;
            lv->area2[l] = border ? h2 / 2 : h2;
            lv->w2[l] = (zeroed && l == lv->n - 1) ? 0 : 1;
            lv->w22[l] = (zeroed && border) ? 0 : 1;
        }
    }
}

/* ---- the level operator ---- */

typedef struct node_stencil {
    int32_t row, rq, rd, p, c;
    drape_real e1, e2, e11, e22, e12, area;
} node_stencil;

static inline void stencil_at(const implicit_level* lv, int32_t k, int32_t l, node_stencil* st)
{
    const int32_t m = lv->m, n = lv->n;
    const int32_t q = l < n - 1 ? l : n - 2, d = clamp_index(l, 1, n - 2);
    st->row = m * l;
    st->rq = m * q;
    st->rd = m * d;
    st->p = k < m - 1 ? k : m - 2;
    st->c = clamp_index(k, 1, m - 2);
    st->e1 = lv->inv_h1 * lv->w1[k];
    st->e2 = lv->inv_h2 * lv->w2[l];
    st->e11 = lv->inv_h1 * lv->inv_h1 * lv->w11[k];
    st->e22 = lv->inv_h2 * lv->inv_h2 * lv->w22[l];
    st->e12 = st->e1 * st->e2;
    st->area = lv->area1[k] * lv->area2[l];
}

/* out = K u on a level (K: the Gauss-Newton stiffness with the level's frozen coefficients),
 * scattered node term by node term in a fixed order. */
static void level_stiffness(const implicit_level* lv, const surface_coefficients* co, int curvature,
                            const drape_real* const u[3], drape_real* const out[3])
{
    const int32_t m = lv->m, n = lv->n;
    for (int a = 0; a < 3; ++a) memset(out[a], 0, sizeof(drape_real) * (size_t)lv->count);
    for (int32_t l = 0; l < n; ++l) {
        for (int32_t k = 0; k < m; ++k) {
            node_stencil st;
            stencil_at(lv, k, l, &st);
            const int32_t i = k + m * l, p = st.p, c = st.c;
            drape_real d1[3], d2[3], a1[3], a2[3];
            for (int a = 0; a < 3; ++a) {
                const drape_real* v = u[a];
                d1[a] = (v[p + 1 + st.row] - v[p + st.row]) * st.e1;
                d2[a] = (v[k + st.rq + m] - v[k + st.rq]) * st.e2;
                a1[a] = lv->a1[a][i];
                a2[a] = lv->a2[a][i];
            }
            const drape_real A = st.area;
            const drape_real s0 = 4 * A * co->phi[0] * dot3(a1, d1);
            const drape_real s1 = 2 * A * co->phi[1] * (dot3(a1, d2) + dot3(a2, d1));
            const drape_real s2 = 4 * A * co->phi[2] * dot3(a2, d2);
            const drape_real t1 = A * lv->t1[i], t2 = A * lv->t2[i];
            for (int a = 0; a < 3; ++a) {
                const drape_real g1 = (2 * s0 * a1[a] + s1 * a2[a] + t1 * d1[a]) * st.e1;
                const drape_real g2 = (s1 * a1[a] + 2 * s2 * a2[a] + t2 * d2[a]) * st.e2;
                drape_real* o = out[a];
                o[p + 1 + st.row] += g1;
                o[p + st.row] -= g1;
                o[k + st.rq + m] += g2;
                o[k + st.rq] -= g2;
            }
            if (!curvature) continue;
            const drape_real nrm[3] = {lv->nn[0][i], lv->nn[1][i], lv->nn[2][i]};
            drape_real b11 = 0, b12 = 0, b22 = 0;
            for (int a = 0; a < 3; ++a) {
                const drape_real* v = u[a];
                b11 += nrm[a] * (v[c + 1 + st.row] - 2 * v[c + st.row] + v[c - 1 + st.row]);
                b22 += nrm[a] * (v[k + st.rd + m] - 2 * v[k + st.rd] + v[k + st.rd - m]);
                b12 += nrm[a] * (v[p + 1 + st.rq + m] - v[p + 1 + st.rq] - v[p + st.rq + m] + v[p + st.rq]);
            }
            b11 *= 2 * A * co->psi[0] * st.e11 * st.e11;
            b22 *= 2 * A * co->psi[2] * st.e22 * st.e22;
            b12 *= 2 * A * co->psi[1] * st.e12 * st.e12;
            for (int a = 0; a < 3; ++a) {
                drape_real* o = out[a];
                const drape_real x11 = b11 * nrm[a], x22 = b22 * nrm[a], x12 = b12 * nrm[a];
                o[c + 1 + st.row] += x11;
                o[c + st.row] -= 2 * x11;
                o[c - 1 + st.row] += x11;
                o[k + st.rd + m] += x22;
                o[k + st.rd] -= 2 * x22;
                o[k + st.rd - m] += x22;
                o[p + 1 + st.rq + m] += x12;
                o[p + 1 + st.rq] -= x12;
                o[p + st.rq + m] -= x12;
                o[p + st.rq] += x12;
            }
        }
    }
}

/* The fine level's K u in two passes, like the force: the linearised stress of every node
 * (vectorised along the rows) into the stress arrays, then the model's own gather (its AVX2
 * copy where the CPU has it), which leaves -K u in fx, fy, fz. The stress and force arrays are
 * free while CG runs (src/surface.h). */
static DRAPE_ALWAYS_INLINE void linear_stress_node(surface* s, const implicit_level* lv, const drape_real* const u[3],
                                                   int32_t k, int32_t l, int32_t p, int32_t q, int32_t c, int32_t d,
                                                   int curvature)
{
    const int32_t i = k + s->m * l;
    const surface_coefficients* co = &s->coefficients;
    geometry g;
    differences(s, u, k, l, p, q, c, d, &g);
    const drape_real A = s->area1[k] * s->area2[l];
    drape_real a1[3], a2[3];
    for (int a = 0; a < 3; ++a) {
        a1[a] = lv->a1[a][i];
        a2[a] = lv->a2[a][i];
    }
    const drape_real s0 = 4 * A * co->phi[0] * dot3(a1, g.a1);
    const drape_real s1 = 2 * A * co->phi[1] * (dot3(a1, g.a2) + dot3(a2, g.a1));
    const drape_real s2 = 4 * A * co->phi[2] * dot3(a2, g.a2);
    const drape_real t1 = A * lv->t1[i], t2 = A * lv->t2[i];
    const drape_real e1 = s->inv_h1 * s->w1[k], e2 = s->inv_h2 * s->w2[l];
    for (int a = 0; a < 3; ++a) {
        s->stress.p1[a][i] = (2 * s0 * a1[a] + s1 * a2[a] + t1 * g.a1[a]) * e1;
        s->stress.p2[a][i] = (s1 * a1[a] + 2 * s2 * a2[a] + t2 * g.a2[a]) * e2;
    }
    if (!curvature) return;
    const drape_real e11 = s->inv_h1 * s->inv_h1 * s->w11[k], e22 = s->inv_h2 * s->inv_h2 * s->w22[l];
    const drape_real e12 = e1 * e2;
    const drape_real nrm[3] = {lv->nn[0][i], lv->nn[1][i], lv->nn[2][i]};
    const drape_real b11 = 2 * A * co->psi[0] * dot3(nrm, g.s11) * e11;
    const drape_real b12 = 2 * A * co->psi[1] * dot3(nrm, g.s12) * e12;
    const drape_real b22 = 2 * A * co->psi[2] * dot3(nrm, g.s22) * e22;
    for (int a = 0; a < 3; ++a) {
        s->stress.q11[a][i] = b11 * nrm[a];
        s->stress.q12[a][i] = b12 * nrm[a];
        s->stress.q22[a][i] = b22 * nrm[a];
    }
}

static DRAPE_ALWAYS_INLINE void linear_stress_body(surface* s, const implicit_level* lv, const drape_real* const u[3],
                                                   int curvature)
{
    const int32_t m = s->m, n = s->n;
    for (int32_t l = 0; l < n; ++l) {
        const int32_t q = l < n - 1 ? l : n - 2, d = clamp_index(l, 1, n - 2);
        if (curvature) {
            linear_stress_node(s, lv, u, 0, l, 0, q, 1, d, 1);
            DRAPE_SIMD_LOOP("omp simd")
            for (int32_t k = 1; k < m - 1; ++k) linear_stress_node(s, lv, u, k, l, k, q, k, d, 1);
            linear_stress_node(s, lv, u, m - 1, l, m - 2, q, m - 2, d, 1);
        } else {
            linear_stress_node(s, lv, u, 0, l, 0, q, 1, d, 0);
            DRAPE_SIMD_LOOP("omp simd")
            for (int32_t k = 1; k < m - 1; ++k) linear_stress_node(s, lv, u, k, l, k, q, k, d, 0);
            linear_stress_node(s, lv, u, m - 1, l, m - 2, q, m - 2, d, 0);
        }
    }
}

DRAPE_KERNEL_COPIES(linear_stress, (surface * s, const implicit_level* lv, const drape_real* const u[3], int curvature),
                    (s, lv, u, curvature))

/* out = A u = D u + h^2 K u + h nu A n (n . u), zero on held nodes. */
static void level_apply(const implicit_level* lv, const surface_coefficients* co, int curvature, drape_real h,
                        const drape_real* const u[3], drape_real* const out[3])
{
    const drape_real h2 = h * h;
    (void)co;
    /* Every level runs the two passes; a coarse one through a surface header that describes its
     * grid and borrows the fine surface's stress, force and scratch arrays (free while CG runs,
     * and larger than any coarse level needs). */
    surface* fine = lv->fine ? lv->fine : lv->owner;
    surface coarse;
    surface* s = fine;
    if (!lv->fine) {
        memset(&coarse, 0, sizeof coarse);
        coarse.m = lv->m;
        coarse.n = lv->n;
        coarse.count = lv->count;
        coarse.inv_h1 = lv->inv_h1;
        coarse.inv_h2 = lv->inv_h2;
        coarse.area1 = lv->area1;
        coarse.area2 = lv->area2;
        coarse.w1 = lv->w1;
        coarse.w2 = lv->w2;
        coarse.w11 = lv->w11;
        coarse.w22 = lv->w22;
        coarse.coefficients = fine->coefficients;
        coarse.stress = fine->stress;
        coarse.fx = fine->fx;
        coarse.fy = fine->fy;
        coarse.fz = fine->fz;
        s = &coarse;
    }
    {
        const uint32_t wide = fine->implicit->wide;
        if (lv->fine && fine->geometry == DRAPE_GEOMETRY_CENTRED) {
            /* The centred operator, scattered; the coarse levels keep the paper's stencils on the
             * frozen edges, a preconditioner of it (symmetric, so CG stays correct). */
            drape_real* const k_u[3] = {s->fx, s->fy, s->fz};
            drape_centred_stiffness_times(s, curvature, (const drape_real* const*)lv->a1, (const drape_real* const*)lv->a2,
                                          lv->t1, lv->t2, (const drape_real* const*)lv->nn, u, k_u);
            for (int a = 0; a < 3; ++a)
                for (int32_t i = 0; i < lv->count; ++i) k_u[a][i] = -k_u[a][i];
        } else {
            DRAPE_KERNEL_RUN(wide, linear_stress, (s, lv, u, curvature));
            drape_model_gather_rows(s, 0, s->n, (curvature ? (uint32_t)MODEL_CURVATURE : 0u) | wide, fine->band_scratch);
        }
        const drape_real* const f[3] = {s->fx, s->fy, s->fz};
        for (int32_t i = 0; i < lv->count; ++i) {
            const drape_real nu = lv->nn[0][i] * u[0][i] + lv->nn[1][i] * u[1][i] + lv->nn[2][i] * u[2][i];
            const drape_real fl = lv->fluid[i] * nu, keep = lv->free[i];
            for (int a = 0; a < 3; ++a) out[a][i] = keep * (lv->diag[i] * u[a][i] - h2 * f[a][i] + fl * lv->nn[a][i]);
        }
        if (lv->fine && lv->tethered)
            for (int32_t i = 0; i < lv->count; ++i) {
                const drape_real tk = lv->tether_k[i];
                if (tk == 0) continue;
                const drape_real* const t[3] = {lv->tether_dir[0], lv->tether_dir[1], lv->tether_dir[2]};
                const drape_real along = tk * (t[0][i] * u[0][i] + t[1][i] * u[1][i] + t[2][i] * u[2][i]);
                for (int a = 0; a < 3; ++a) out[a][i] += lv->free[i] * along * t[a][i];
            }
        if (lv->fine && lv->contacting)
            for (int32_t i = 0; i < lv->count; ++i) {
                const drape_real kc = lv->contact_k[i];
                if (kc == 0) continue;
                const drape_real* const c[3] = {lv->contact_dir[0], lv->contact_dir[1], lv->contact_dir[2]};
                const drape_real along = kc * (c[0][i] * u[0][i] + c[1][i] * u[1][i] + c[2][i] * u[2][i]);
                for (int a = 0; a < 3; ++a) out[a][i] += lv->free[i] * along * c[a][i];
            }
        if (lv->fine && lv->edged) drape_contact_edges_times(fine, &fine->implicit->edges, lv->free, u, out);
        return;
    }
}

/* The diagonal blocks are summed term by term: each node's 6 entries of one term into T, then
 * added row by row where the term's differences reach, in loops along the rows that vectorise
 * (the node-by-node scatter took a fifth of a one-Newton-step frame). The entries of a symmetric
 * 3x3 block: xx xy xz yy yz zz. */
static const int block_row[6] = {0, 0, 0, 1, 1, 2}, block_column[6] = {0, 1, 2, 1, 2, 2};

/* out[p] and out[p + 1] += w t[k] (times wk[k] when given), p = min(k, m - 2): a first difference
 * along a row. (Each loop writes every entry once, so that it vectorises.) */
static void add_row_pairs(drape_real* out, const drape_real* t, const drape_real* wk, drape_real w, int32_t m)
{
    DRAPE_SIMD_LOOP("omp simd")
    for (int32_t k = 0; k < m - 1; ++k) out[k] += w * (wk ? wk[k] : 1) * t[k];
    DRAPE_SIMD_LOOP("omp simd")
    for (int32_t k = 0; k < m - 1; ++k) out[k + 1] += w * (wk ? wk[k] : 1) * t[k];
    const drape_real last = w * (wk ? wk[m - 1] : 1) * t[m - 1];
    out[m - 2] += last;
    out[m - 1] += last;
}

/* out[c - 1], out[c], out[c + 1] += (1, 4, 1) wk[k] t[k], c = clamp(k, 1, m - 2): a second
 * difference along a row. */
static void add_row_triples(drape_real* out, const drape_real* t, const drape_real* wk, int32_t m)
{
    DRAPE_SIMD_LOOP("omp simd")
    for (int32_t k = 1; k < m - 1; ++k) out[k - 1] += wk[k] * t[k];
    DRAPE_SIMD_LOOP("omp simd")
    for (int32_t k = 1; k < m - 1; ++k) out[k] += 4 * wk[k] * t[k];
    DRAPE_SIMD_LOOP("omp simd")
    for (int32_t k = 1; k < m - 1; ++k) out[k + 1] += wk[k] * t[k];
    const int32_t ends[2] = {0, m - 1};
    for (int end = 0; end < 2; ++end) {
        const int32_t k = ends[end], c = clamp_index(k, 1, m - 2);
        const drape_real x = wk[k] * t[k];
        out[c - 1] += x;
        out[c] += 4 * x;
        out[c + 1] += x;
    }
}

/* out[k] += w t[k] over a row. */
static void add_row(drape_real* out, const drape_real* t, drape_real w, int32_t m)
{
    DRAPE_SIMD_LOOP("omp simd")
    for (int32_t k = 0; k < m; ++k) out[k] += w * t[k];
}

/* Row l of entry e of a membrane term's block, A (c1 a1 a1^T + c2 a2 a2^T + tension I), into t. */
static void membrane_row(const implicit_level* lv, int32_t l, int e, drape_real c1, drape_real c2, const drape_real* tension,
                         drape_real* t)
{
    const int32_t m = lv->m, row = m * l;
    const int ra = block_row[e], ca = block_column[e];
    const drape_real* a1r = lv->a1[ra] + row, *a1c = lv->a1[ca] + row, *a2r = lv->a2[ra] + row, *a2c = lv->a2[ca] + row;
    const drape_real diagonal = ra == ca ? 1 : 0;
    DRAPE_SIMD_LOOP("omp simd")
    for (int32_t k = 0; k < m; ++k)
        t[k] = lv->area1[k] * lv->area2[l] * (c1 * a1r[k] * a1c[k] + c2 * a2r[k] * a2c[k] + diagonal * tension[row + k]);
}

/* The 3x3 diagonal blocks of A, inverted in place (0 on held nodes). Uses the level's u and r
 * (for T) and b (per-column weights), free until the solve. */
static void level_blocks(const implicit_level* lv, const surface_coefficients* co, int curvature, drape_real h)
{
    int32_t m = lv->m, n = lv->n;
    drape_real* const* B = lv->inv_block;
    drape_real* const T[6] = {lv->u[0], lv->u[1], lv->u[2], lv->r[0], lv->r[1], lv->r[2]};
    drape_real* const e1s = lv->b[0]; /* (w1 / h1)^2 per column */
    drape_real* const w11 = lv->b[1]; /* psi0 (w11 / h1^2)^2 per column */
    for (int e = 0; e < 6; ++e) memset(B[e], 0, sizeof(drape_real) * (size_t)lv->count);
    const drape_real h2 = h * h;
    if (lv->fine && lv->fine->geometry == DRAPE_GEOMETRY_CENTRED) {
        drape_centred_stiffness_blocks(lv->fine, curvature, (const drape_real* const*)lv->a1, (const drape_real* const*)lv->a2,
                                       lv->t1, lv->t2, (const drape_real* const*)lv->nn, 1, B);
        curvature = 0;
        n = 0; /* the paper's terms below add nothing */
    }
    for (int32_t k = 0; k < m; ++k) {
        const drape_real e1 = lv->inv_h1 * lv->w1[k], e11 = lv->inv_h1 * lv->inv_h1 * lv->w11[k];
        e1s[k] = e1 * e1;
        w11[k] = co->psi[0] * e11 * e11;
    }
    /* D1 = (r[p + 1] - r[p]) e1 at every node: 8 A Phi0 a1 a1^T + 2 A Phi1 a2 a2^T + A t1 I, times e1^2, on [p] and [p + 1]. */
    for (int32_t l = 0; l < n; ++l) {
        const int32_t row = m * l;
        for (int e = 0; e < 6; ++e) {
            membrane_row(lv, l, e, 8 * co->phi[0], 2 * co->phi[1], lv->t1, T[e] + row);
            add_row_pairs(B[e] + row, T[e] + row, e1s, 1, m);
        }
    }
    /* D2 = (r[q + 1] - r[q]) e2: 2 A Phi1 a1 a1^T + 8 A Phi2 a2 a2^T + A t2 I, times e2^2, on rows q and q + 1. */
    for (int32_t l = 0; l < n; ++l) {
        const int32_t row = m * l, q = l < n - 1 ? l : n - 2;
        const drape_real e2 = lv->inv_h2 * lv->w2[l], e2s = e2 * e2;
        for (int e = 0; e < 6; ++e) {
            membrane_row(lv, l, e, 2 * co->phi[1], 8 * co->phi[2], lv->t2, T[e] + row);
            add_row(B[e] + m * q, T[e] + row, e2s, m);
            add_row(B[e] + m * (q + 1), T[e] + row, e2s, m);
        }
    }
    /* The shear couples D1 and D2 at the node itself: 2 A Phi1 (a2 a1^T + a1 a2^T), times the signs
     * of the node in each difference (-1 where it is p, or the row q). */
    for (int32_t l = 0; l < n; ++l) {
        const int32_t row = m * l;
        const drape_real e2 = lv->inv_h2 * lv->w2[l], c2 = l < n - 1 ? -e2 : e2;
        for (int e = 0; e < 6; ++e) {
            const int ra = block_row[e], ca = block_column[e];
            const drape_real* a1r = lv->a1[ra] + row, *a1c = lv->a1[ca] + row, *a2r = lv->a2[ra] + row, *a2c = lv->a2[ca] + row;
            drape_real* out = B[e] + row;
            DRAPE_SIMD_LOOP("omp simd")
            for (int32_t k = 0; k < m; ++k) {
                const drape_real A = lv->area1[k] * lv->area2[l], e1 = lv->inv_h1 * lv->w1[k], c1 = k < m - 1 ? -e1 : e1;
                out[k] += c1 * c2 * (2 * A * co->phi[1] * (a1r[k] * a2c[k] + a1c[k] * a2r[k]));
            }
        }
    }
    if (curvature) {
        /* The curvature: 2 A n n^T on the second differences' nodes, with weights psi (e11^2, e22^2,
         * e12^2) and (1, 4, 1) along each second difference, 1 on the mixed one's four nodes. */
        for (int32_t l = 0; l < n; ++l) {
            const int32_t row = m * l, q = l < n - 1 ? l : n - 2, d = clamp_index(l, 1, n - 2);
            const drape_real e2 = lv->inv_h2 * lv->w2[l], e22 = lv->inv_h2 * lv->inv_h2 * lv->w22[l];
            const drape_real w22 = co->psi[2] * e22 * e22, w12 = co->psi[1] * e2 * e2;
            for (int e = 0; e < 6; ++e) {
                const drape_real* nr = lv->nn[block_row[e]] + row, *nc = lv->nn[block_column[e]] + row;
                drape_real* t = T[e] + row;
                DRAPE_SIMD_LOOP("omp simd")
                for (int32_t k = 0; k < m; ++k) t[k] = 2 * lv->area1[k] * lv->area2[l] * nr[k] * nc[k];
                add_row_triples(B[e] + row, t, w11, m);
                add_row(B[e] + m * (d - 1), t, w22, m);
                add_row(B[e] + m * d, t, 4 * w22, m);
                add_row(B[e] + m * (d + 1), t, w22, m);
                /* e12^2 = e1^2 e2^2 */
                add_row_pairs(B[e] + m * q, t, e1s, w12, m);
                add_row_pairs(B[e] + m * (q + 1), t, e1s, w12, m);
            }
        }
    }
    /* Tethers on level 0; elsewhere the same loop adds 0 (tk 0, any array as direction), so that
     * it stays one loop without branches. */
    const int tethers = lv->fine && lv->tethered;
    const drape_real* const tk_of = tethers ? lv->tether_k : lv->diag;
    const drape_real* const td[3] = {tethers ? lv->tether_dir[0] : lv->nn[0], tethers ? lv->tether_dir[1] : lv->nn[1],
                                     tethers ? lv->tether_dir[2] : lv->nn[2]};
    const double tethered = tethers ? 1 : 0;
    /* Contact on level 0 likewise. */
    const int contacts = lv->fine && lv->contacting;
    const drape_real* const kc_of = contacts ? lv->contact_k : lv->diag;
    const drape_real* const cd[3] = {contacts ? lv->contact_dir[0] : lv->nn[0], contacts ? lv->contact_dir[1] : lv->nn[1],
                                     contacts ? lv->contact_dir[2] : lv->nn[2]};
    const double contacted = contacts ? 1 : 0;
    /* The edges' contact on level 0: an isotropic bound of its blocks, for the smoother only (the
     * operator takes the edges' exact terms, src/contact_edges.h). */
    const int edges = lv->fine && lv->edged;
    const drape_real* const eb_of = edges ? lv->fine->implicit->edge_block : lv->diag;
    const double edged = edges ? 1 : 0;
    DRAPE_SIMD_LOOP("omp simd")
    for (int32_t i = 0; i < lv->count; ++i) {
        double b[6];
        for (int e = 0; e < 6; ++e) b[e] = (double)h2 * (double)lv->inv_block[e][i];
        const double nrm[3] = {(double)lv->nn[0][i], (double)lv->nn[1][i], (double)lv->nn[2][i]};
        const double fl = (double)lv->fluid[i], dg = (double)lv->diag[i];
        const double tk = tethered * (double)tk_of[i], t[3] = {(double)td[0][i], (double)td[1][i], (double)td[2][i]};
        const double kc = contacted * (double)kc_of[i], c[3] = {(double)cd[0][i], (double)cd[1][i], (double)cd[2][i]};
        const double eb = edged * (double)eb_of[i];
        b[0] += dg + fl * nrm[0] * nrm[0] + tk * t[0] * t[0] + kc * c[0] * c[0] + eb;
        b[1] += fl * nrm[0] * nrm[1] + tk * t[0] * t[1] + kc * c[0] * c[1];
        b[2] += fl * nrm[0] * nrm[2] + tk * t[0] * t[2] + kc * c[0] * c[2];
        b[3] += dg + fl * nrm[1] * nrm[1] + tk * t[1] * t[1] + kc * c[1] * c[1] + eb;
        b[4] += fl * nrm[1] * nrm[2] + tk * t[1] * t[2] + kc * c[1] * c[2];
        b[5] += dg + fl * nrm[2] * nrm[2] + tk * t[2] * t[2] + kc * c[2] * c[2] + eb;
        /* Inverse of the symmetric [[b0 b1 b2] [b1 b3 b4] [b2 b4 b5]] by cofactors. */
        const double c0 = b[3] * b[5] - b[4] * b[4], c1 = b[2] * b[4] - b[1] * b[5], c2 = b[1] * b[4] - b[2] * b[3];
        const double det = b[0] * c0 + b[1] * c1 + b[2] * c2;
        const double inv = (lv->free[i] != 0 && det > 0) ? 1 / det : 0;
        lv->inv_block[0][i] = (drape_real)(c0 * inv);
        lv->inv_block[1][i] = (drape_real)(c1 * inv);
        lv->inv_block[2][i] = (drape_real)(c2 * inv);
        lv->inv_block[3][i] = (drape_real)((b[0] * b[5] - b[2] * b[2]) * inv);
        lv->inv_block[4][i] = (drape_real)((b[1] * b[2] - b[0] * b[4]) * inv);
        lv->inv_block[5][i] = (drape_real)((b[0] * b[3] - b[1] * b[1]) * inv);
    }
}

/* u += omega B^-1 r (block Jacobi), or u = omega B^-1 r when assign. */
static void jacobi(const implicit_level* lv, drape_real omega, const drape_real* const r[3], drape_real* const u[3], int assign)
{
    const drape_real* const* B = (const drape_real* const*)lv->inv_block;
    for (int32_t i = 0; i < lv->count; ++i) {
        const drape_real x = r[0][i], y = r[1][i], z = r[2][i];
        const drape_real ux = omega * (B[0][i] * x + B[1][i] * y + B[2][i] * z);
        const drape_real uy = omega * (B[1][i] * x + B[3][i] * y + B[4][i] * z);
        const drape_real uz = omega * (B[2][i] * x + B[4][i] * y + B[5][i] * z);
        if (assign) {
            u[0][i] = ux;
            u[1][i] = uy;
            u[2][i] = uz;
        } else {
            u[0][i] += ux;
            u[1][i] += uy;
            u[2][i] += uz;
        }
    }
}

/* ---- transfer between levels: bilinear prolongation P, restriction P^T ---- */

/* Coarse neighbours of fine index k on a side of m fine, mc coarse nodes, with weights. */
static inline int32_t parents(int32_t k, int32_t m, int32_t mc, int32_t* K, drape_real* w)
{
    if (k == m - 1) {
        K[0] = mc - 1;
        w[0] = 1;
        return 1;
    }
    if ((k & 1) == 0) {
        K[0] = k / 2;
        w[0] = 1;
        return 1;
    }
    K[0] = k / 2;
    K[1] = k / 2 + 1;
    w[0] = w[1] = (drape_real)0.5;
    return 2;
}

/* coarse = P^T fine (the fine values taken on free fine nodes only). */
static void restrict_vectors(const implicit_level* fine, const implicit_level* coarse, const drape_real* const f[],
                             drape_real* const c[], int vectors)
{
    for (int a = 0; a < vectors; ++a) memset(c[a], 0, sizeof(drape_real) * (size_t)coarse->count);
    for (int32_t l = 0; l < fine->n; ++l) {
        int32_t L[2];
        drape_real wl[2];
        const int32_t nl = parents(l, fine->n, coarse->n, L, wl);
        for (int32_t k = 0; k < fine->m; ++k) {
            int32_t K[2];
            drape_real wk[2];
            const int32_t nk = parents(k, fine->m, coarse->m, K, wk);
            const int32_t i = k + fine->m * l;
            for (int32_t b = 0; b < nl; ++b)
                for (int32_t a = 0; a < nk; ++a) {
                    const int32_t j = K[a] + coarse->m * L[b];
                    const drape_real w = wk[a] * wl[b] * fine->free[i];
                    for (int v = 0; v < vectors; ++v) c[v][j] += w * f[v][i];
                }
        }
    }
}

/* fine += P coarse on free fine nodes. */
static void prolong_add(const implicit_level* fine, const implicit_level* coarse, const drape_real* const c[3],
                        drape_real* const f[3])
{
    for (int32_t l = 0; l < fine->n; ++l) {
        int32_t L[2];
        drape_real wl[2];
        const int32_t nl = parents(l, fine->n, coarse->n, L, wl);
        for (int32_t k = 0; k < fine->m; ++k) {
            int32_t K[2];
            drape_real wk[2];
            const int32_t nk = parents(k, fine->m, coarse->m, K, wk);
            const int32_t i = k + fine->m * l;
            drape_real sum[3] = {0, 0, 0};
            for (int32_t b = 0; b < nl; ++b)
                for (int32_t a = 0; a < nk; ++a) {
                    const int32_t j = K[a] + coarse->m * L[b];
                    const drape_real w = wk[a] * wl[b];
                    for (int v = 0; v < 3; ++v) sum[v] += w * c[v][j];
                }
            for (int v = 0; v < 3; ++v) f[v][i] += fine->free[i] * sum[v];
        }
    }
}

/* The coarse level's coefficients from the fine one's: tangents, normals and tensions taken at
 * the coincident fine node, masses, damping and fluid weights restricted (P^T, so that the coarse
 * operator has the fine one's scaling), and a coarse node held where a fine node that maps to it
 * with weight 1 or 1/2 is held. */
static void coarsen(const implicit_level* fine, implicit_level* coarse)
{
    for (int32_t L = 0; L < coarse->n; ++L) {
        const int32_t l = L == coarse->n - 1 ? fine->n - 1 : 2 * L;
        for (int32_t K = 0; K < coarse->m; ++K) {
            const int32_t k = K == coarse->m - 1 ? fine->m - 1 : 2 * K;
            const int32_t i = k + fine->m * l, j = K + coarse->m * L;
            for (int a = 0; a < 3; ++a) {
                coarse->a1[a][j] = fine->a1[a][i];
                coarse->a2[a][j] = fine->a2[a][i];
                coarse->nn[a][j] = fine->nn[a][i];
            }
            coarse->t1[j] = fine->t1[i];
            coarse->t2[j] = fine->t2[i];
        }
    }
    const drape_real* const f[2] = {fine->diag, fine->fluid};
    drape_real* const c[2] = {coarse->diag, coarse->fluid};
    restrict_vectors(fine, coarse, f, c, 2);
    for (int32_t j = 0; j < coarse->count; ++j) coarse->free[j] = 1;
    for (int32_t l = 0; l < fine->n; ++l) {
        int32_t Ls[2];
        drape_real wl[2];
        const int32_t nl = parents(l, fine->n, coarse->n, Ls, wl);
        for (int32_t k = 0; k < fine->m; ++k) {
            if (fine->free[k + fine->m * l] != 0) continue;
            int32_t Ks[2];
            drape_real wk[2];
            const int32_t nk = parents(k, fine->m, coarse->m, Ks, wk);
            for (int32_t b = 0; b < nl; ++b)
                for (int32_t a = 0; a < nk; ++a)
                    if (wk[a] * wl[b] >= (drape_real)0.5) coarse->free[Ks[a] + coarse->m * Ls[b]] = 0;
        }
    }
}

/* u = V-cycle(b) on level L and below. */
static void vcycle(const implicit_state* st, int32_t L, const surface_coefficients* co, int curvature, drape_real h)
{
    const implicit_level* lv = &st->level[L];
    drape_real* const* u = lv->u;
    drape_real* const* b = lv->b;
    drape_real* const* r = lv->r;
    const int coarsest = L == st->level_count - 1;
    const int sweeps = coarsest ? MG_COARSEST_SWEEPS : MG_NU;
    jacobi(lv, MG_OMEGA, (const drape_real* const*)b, u, 1);
    for (int sweep = 1; sweep < sweeps; ++sweep) {
        level_apply(lv, co, curvature, h, (const drape_real* const*)u, r);
        for (int a = 0; a < 3; ++a)
            for (int32_t i = 0; i < lv->count; ++i) r[a][i] = b[a][i] - r[a][i];
        jacobi(lv, MG_OMEGA, (const drape_real* const*)r, u, 0);
    }
    if (coarsest) return;
    level_apply(lv, co, curvature, h, (const drape_real* const*)u, r);
    for (int a = 0; a < 3; ++a)
        for (int32_t i = 0; i < lv->count; ++i) r[a][i] = b[a][i] - r[a][i];
    const implicit_level* cl = &st->level[L + 1];
    restrict_vectors(lv, cl, (const drape_real* const*)r, cl->b, 3);
    vcycle(st, L + 1, co, curvature, h);
    prolong_add(lv, cl, (const drape_real* const*)cl->u, u);
    for (int sweep = 0; sweep < sweeps; ++sweep) {
        level_apply(lv, co, curvature, h, (const drape_real* const*)u, r);
        for (int a = 0; a < 3; ++a)
            for (int32_t i = 0; i < lv->count; ++i) r[a][i] = b[a][i] - r[a][i];
        jacobi(lv, MG_OMEGA, (const drape_real* const*)r, u, 0);
    }
}

/* z = preconditioner(r) for the fine level; r is level 0's b. */
static void precondition(const implicit_state* st, const surface_coefficients* co, int curvature, drape_real h)
{
    if (DRAPE_IMPLICIT_PRECONDITIONER == 0 || st->level_count < 2) {
        jacobi(&st->level[0], 1, (const drape_real* const*)st->level[0].b, st->level[0].u, 1);
        return;
    }
    vcycle(st, 0, co, curvature, h);
}

/* ---- freezing the Newton system at the current iterate ---- */

static void freeze_fine(const surface* s, implicit_level* lv)
{
    const int32_t m = s->m, n = s->n;
    const surface_coefficients* co = &s->coefficients;
    const drape_real* const r[3] = {s->x, s->y, s->z};
    if (s->geometry == DRAPE_GEOMETRY_CENTRED) {
        drape_centred_freeze(s, r, lv->a1, lv->a2, lv->t1, lv->t2, lv->nn);
        return;
    }
    for (int32_t l = 0; l < n; ++l) {
        const int32_t q = l < n - 1 ? l : n - 2, d = clamp_index(l, 1, n - 2);
        for (int32_t k = 0; k < m; ++k) {
            const int32_t p = k < m - 1 ? k : m - 2, c = clamp_index(k, 1, m - 2);
            const int32_t i = k + m * l;
            geometry g;
            differences(s, r, k, l, p, q, c, d, &g);
            drape_real normal[3], inv_length;
            const int ok = unit_normal(&g, s->g0[0][i] * s->g0[2][i], normal, &inv_length);
            const drape_real eps0 = dot3(g.a1, g.a1) - s->g0[0][i], eps2 = dot3(g.a2, g.a2) - s->g0[2][i];
            lv->t1[i] = eps0 > 0 ? 4 * co->phi[0] * eps0 : 0;
            lv->t2[i] = eps2 > 0 ? 4 * co->phi[2] * eps2 : 0;
            for (int a = 0; a < 3; ++a) {
                lv->a1[a][i] = g.a1[a];
                lv->a2[a][i] = g.a2[a];
                lv->nn[a][i] = ok ? normal[a] : 0;
            }
        }
    }
}

/* Held nodes: 0 in free, from the active pins. */
static void mark_held(const drape_world* world, const surface* s, uint32_t effects, implicit_level* lv)
{
    for (int32_t i = 0; i < s->count; ++i) lv->free[i] = 1;
    if (!(effects & EFFECT_PINS)) return;
    for (const constraint_record* c = drape_constraints_first(&world->constraints, &s->pins); c;
         c = drape_constraints_next(&world->constraints, c))
        if (drape_constraint_active(c, s->iteration)) lv->free[c->node] = 0;
}

/* ---- the force passes, over the row bands (src/bands.h) ---- */

typedef bands_pass implicit_work;

/* Stress pass at the positions in x, y, z: the internal energy, summed in band order. */
static double stress_pass(implicit_work* work, int parallel, uint32_t flags)
{
    work->flags = flags | MODEL_ENERGY;
    return drape_bands_stress(work, parallel);
}

/* ---- tethers ---- */

static int tethers_in_solve(const surface* s, uint32_t effects)
{
    return (effects & EFFECT_TETHERS) && s->tethered_nodes > 0 && s->tether_anchor != NULL;
}

/* Node i past its tether's limit: its distance d from the anchor, the limit L and the unit
 * direction away from the anchor; 0 when within (or untethered). */
static int tether_excess(const surface* s, int32_t i, drape_real dir[3], drape_real* d, drape_real* L)
{
    const int32_t a = s->tether_anchor[i];
    if (a < 0) return 0;
    const drape_real dx = s->x[i] - s->x[a], dy = s->y[i] - s->y[a], dz = s->z[i] - s->z[a];
    const drape_real d2 = dx * dx + dy * dy + dz * dz, limit = s->tether_limit[i];
    if (!(d2 > limit * limit)) return 0;
    const drape_real length = real_sqrt(d2);
    dir[0] = dx / length;
    dir[1] = dy / length;
    dir[2] = dz / length;
    *d = length;
    *L = limit;
    return 1;
}

/* Free node i's tether energy at the iterate; with pull set, its gradient (0 within the limit). */
static double tether_energy(const surface* s, int32_t i, drape_real h, drape_real pull[3])
{
    drape_real dir[3], d, L;
    if (!tether_excess(s, i, dir, &d, &L)) return 0;
    const drape_real inv_h2 = 1 / (h * h), kt = TETHER_INERTIA * inv_h2 / s->inv_mass[i], over = d - L;
    if (pull)
        for (int a = 0; a < 3; ++a) pull[a] = kt * over * dir[a];
    return 0.5 * (double)kt * (double)over * (double)over;
}

/* 1 when the iterate has a free node past its limit whose tether the system left out. */
static int tether_newly_past(const surface* s, const implicit_level* lv)
{
    for (int32_t i = 0; i < s->count; ++i) {
        drape_real dir[3], d, L;
        if (lv->free[i] != 0 && lv->tether_k[i] == 0 && tether_excess(s, i, dir, &d, &L)) return 1;
    }
    return 0;
}

/* The tethers' Hessian at the iterate, scaled by h^2: the isotropic part into the level's diagonal,
 * the part along each tether into tether_k and tether_dir. */
static void tether_system(const surface* s, implicit_level* lv)
{
    for (int32_t i = 0; i < s->count; ++i) {
        drape_real dir[3], d, L;
        lv->tether_k[i] = 0;
        if (lv->free[i] == 0 || !tether_excess(s, i, dir, &d, &L)) continue;
        const drape_real k = TETHER_INERTIA / s->inv_mass[i];
        lv->diag[i] += k * (1 - L / d);
        lv->tether_k[i] = k * L / d;
        for (int a = 0; a < 3; ++a) lv->tether_dir[a][i] = dir[a];
    }
}

/* Contact inside the solve: a free node within thickness of a collider of the substep's set (at
 * its end pose) stores kc depth^2 / 2, depth = thickness - distance, with kc = CONTACT_STIFFNESS
 * times the node's own stiffness against the step (its mass over h^2 and its membrane's diagonal),
 * so that the solve leaves about 1 / (1 + CONTACT_STIFFNESS) of a push in the collider while the
 * neighbours take up the rest of it; the projection after the solve (src/contact.c) takes that
 * remainder to thickness exactly and filters the velocities. */
#define CONTACT_STIFFNESS 100

static int contacts_in_solve(const surface* s) { return s->implicit->contacts.count > 0; }

static drape_real contact_stiffness(const surface* s, int32_t i, drape_real h)
{
    const surface_coefficients* co = &s->coefficients;
    const drape_real phi = co->phi[0] > co->phi[2] ? co->phi[0] : co->phi[2];
    const int32_t k = i % s->m, l = i / s->m;
    const drape_real area = s->area1[k] * s->area2[l];
    const drape_real membrane = 16 * (phi > co->phi[1] ? phi : co->phi[1]) * area * (s->inv_h1 * s->inv_h1 + s->inv_h2 * s->inv_h2);
    return CONTACT_STIFFNESS * (1 / (s->inv_mass[i] * h * h) + membrane);
}

/* Free node i's contact energy at the iterate; with push set, its gradient (0 outside thickness). */
static double contact_energy(const surface* s, int32_t i, drape_real h, drape_real push[3])
{
    const drape_real x[3] = {s->x[i], s->y[i], s->z[i]};
    const drape_real start[3] = {s->implicit->xn[0][i], s->implicit->xn[1][i], s->implicit->xn[2][i]};
    drape_real n[3];
    int32_t which;
    const drape_real depth = drape_contact_depth(&s->implicit->contacts, x, start, h, &which, n);
    if (!(depth > 0)) return 0;
    const drape_real kc = contact_stiffness(s, i, h);
    if (push)
        for (int a = 0; a < 3; ++a) push[a] = -kc * depth * n[a];
    return 0.5 * (double)kc * (double)depth * (double)depth;
}

/* Friction inside the solve (lagged, as Li et al. 2020 do for IPC): each node in contact at the
 * iterate build_system saw keeps that contact's normal force N and the collider's velocity u there
 * for the Newton step, and its slip over the substep, y = (I - n n^T)(x - x_n - h u), stores
 * mu N f(|y|) with f(y) = y^2 / (2 eps) below eps = FRICTION_SLIP h and y - eps / 2 above: Coulomb's
 * force mu N against the slip, smoothed to a stiff spring within eps (static friction). So the
 * whole cloth around a node that a turning body grips follows it within the solve, where a
 * velocity filter after the solve tore the node from its neighbours (57 % strain on the turning
 * cape, against 9 % without friction). */
#define FRICTION_SLIP ((drape_real)1e-3)

static void contact_slip(const surface* s, const implicit_level* lv, int32_t i, drape_real h, drape_real y[3],
                         drape_real* size)
{
    const implicit_state* st = s->implicit;
    const drape_real x[3] = {s->x[i], s->y[i], s->z[i]};
    drape_real d[3], along = 0;
    for (int a = 0; a < 3; ++a) {
        d[a] = x[a] - st->bx[a][i] - h * lv->contact_u[a][i];
        along += d[a] * lv->contact_dir[a][i];
    }
    drape_real y2 = 0;
    for (int a = 0; a < 3; ++a) {
        y[a] = d[a] - along * lv->contact_dir[a][i];
        y2 += y[a] * y[a];
    }
    *size = real_sqrt(y2);
}

/* Free node i's friction energy at the iterate; with drag set, its gradient. */
static double friction_energy(const surface* s, const implicit_level* lv, int32_t i, drape_real h, drape_real drag[3])
{
    const drape_real grip = lv->contact_grip[i];
    if (!(grip > 0)) return 0;
    drape_real y[3], size;
    contact_slip(s, lv, i, h, y, &size);
    const drape_real eps = FRICTION_SLIP * h;
    if (drag) {
        const drape_real scale = grip / (size < eps ? eps : size);
        for (int a = 0; a < 3; ++a) drag[a] = scale * y[a];
    }
    return (double)grip * (size < eps ? 0.5 * (double)size * (double)size / (double)eps : (double)size - 0.5 * (double)eps);
}

/* The contacts' Gauss-Newton Hessian at the iterate, scaled by h^2: kc n n^T, and friction's
 * kf (I - n n^T) with kf = mu N / max(|y|, eps) (its isotropic part in the diagonal, which the
 * coarse levels see too); the lagged normal force and collider velocity for friction_energy. */
static void contact_system(const surface* s, implicit_level* lv, drape_real h)
{
    const contact_set* set = &s->implicit->contacts;
    for (int32_t i = 0; i < s->count; ++i) {
        const drape_real x[3] = {s->x[i], s->y[i], s->z[i]};
        const drape_real start[3] = {s->implicit->xn[0][i], s->implicit->xn[1][i], s->implicit->xn[2][i]};
        drape_real n[3];
        int32_t which;
        lv->contact_k[i] = 0;
        lv->contact_grip[i] = 0;
        if (lv->free[i] == 0) continue;
        const drape_real depth = drape_contact_depth(set, x, start, h, &which, n);
        if (!(depth > 0)) continue;
        const drape_real kc = contact_stiffness(s, i, h);
        for (int a = 0; a < 3; ++a) lv->contact_dir[a][i] = n[a];
        drape_real u[3];
        drape_contact_velocity(&set->shape[which], x, u);
        for (int a = 0; a < 3; ++a) lv->contact_u[a][i] = u[a];
        lv->contact_grip[i] = set->shape[which].friction * kc * depth;
        drape_real y[3], size;
        contact_slip(s, lv, i, h, y, &size);
        const drape_real eps = FRICTION_SLIP * h;
        const drape_real kf = lv->contact_grip[i] / (size < eps ? eps : size);
        lv->diag[i] += h * h * kf;
        lv->contact_k[i] = h * h * (kc - kf);
    }
}

/* 1 when the iterate has a free node within thickness whose contact the system left out. */
static int contact_newly_touching(const surface* s, const implicit_level* lv, drape_real h)
{
    for (int32_t i = 0; i < s->count; ++i) {
        const drape_real x[3] = {s->x[i], s->y[i], s->z[i]};
        const drape_real start[3] = {s->implicit->xn[0][i], s->implicit->xn[1][i], s->implicit->xn[2][i]};
        drape_real n[3];
        int32_t which;
        if (lv->free[i] != 0 && lv->contact_k[i] == 0 && lv->contact_grip[i] == 0 &&
            drape_contact_depth(&s->implicit->contacts, x, start, h, &which, n) > 0)
            return 1;
    }
    return 0;
}

/* ---- the step ---- */
#ifdef DRAPE_IMPLICIT_DEBUG
#include <stdio.h>
#define IMPLICIT_DEBUG 1
static void implicit_debug(double potential, double trial, double slope, drape_real alpha, double e, double rest)
{
    fprintf(stderr, "P=%.9g trial=%.9g slope=%.4g alpha=%g E=%.6g rest=%.6g\n", potential, trial, slope, (double)alpha, e, rest);
}
#else
#define IMPLICIT_DEBUG 0
#define implicit_debug(a, b, c, d, e, f) ((void)0)
#endif

void drape_implicit_begin(const scheme_substep* sub)
{
    const drape_world* world = sub->world;
    surface* s = sub->s;
    const uint32_t effects = sub->effects;
    implicit_state* st = s->implicit;
    DRAPE_ASSERT(st != NULL);
    /* The stress pass of the state at t ran just before (src/step.c): its normals, the fluid's,
     * stay fixed for the step. */
    st->wide = sub->flags & MODEL_WIDE;
    st->internal_start = sub->internal;
    const size_t bytes = sizeof(drape_real) * (size_t)s->count;
    const drape_real h = sub->h;
    /* BDF2 (docs/implicit.md, "Time schemes"): x_n+1 - 4/3 x_n + 1/3 x_n-1 = 2/3 h v_n+1 and
     * v_n+1 - 4/3 v_n + 1/3 v_n-1 = 2/3 h a_n+1 are backward Euler of step h' = 2 h / 3 from the
     * base xbar = (4 x_n - x_n-1) / 3 with the velocity vbar = (4 v_n - v_n-1) / 3. It needs the
     * previous substep's start at the same step: xn, vn still hold it here. Without it (the first
     * step, a change of step, a state set from outside) the history is that of the path at the
     * acceleration at t, x_n-1 = x_n - h v_n + h^2 a / 2 and v_n-1 = v_n - h a (below, once the
     * external forces are known): a backward Euler first step would leave an O(h) error in v_1
     * (its velocity is the chord's), and the run would be first order. */
    st->bdf2 = s->implicit_scheme == DRAPE_IMPLICIT_BDF2 || s->implicit_scheme == DRAPE_IMPLICIT_BDF2_PROJECTED;
    const int synthesise = st->bdf2 && !(st->history && st->history_h == h);
    if (synthesise) {
        /* The internal force at t, M a less the external forces, into xbar for now (from the
         * stress pass of the state at t). */
        bands_pass work;
        work.world = world;
        work.s = s;
        work.fields = 0;
        work.flags = sub->flags;
        work.save = 0;
        drape_bands_gather(&work, sub->parallel);
        const drape_real* const f[3] = {s->fx, s->fy, s->fz};
        for (int a = 0; a < 3; ++a)
            for (int32_t i = 0; i < s->count; ++i) st->xbar[a][i] = f[a][i] * s->inv_mass[i];
    } else if (st->bdf2) {
        const drape_real* const x[3] = {s->x, s->y, s->z};
        const drape_real* const v[3] = {s->vx, s->vy, s->vz};
        for (int a = 0; a < 3; ++a)
            for (int32_t i = 0; i < s->count; ++i) {
                st->xbar[a][i] = (4 * x[a][i] - st->xn[a][i]) / 3;
                st->vbar[a][i] = (4 * v[a][i] - st->vn[a][i]) / 3;
            }
    }
    /* The state at the start of this substep (the guard's backup holds the step's start). */
    memcpy(st->xn[0], s->x, bytes);
    memcpy(st->xn[1], s->y, bytes);
    memcpy(st->xn[2], s->z, bytes);
    /* The previous substep's start velocity, for the predictor (xk is free until the line search). */
    for (int a = 0; a < 3; ++a) memcpy(st->xk[a], st->vn[a], bytes);
    memcpy(st->vn[0], s->vx, bytes);
    memcpy(st->vn[1], s->vy, bytes);
    memcpy(st->vn[2], s->vz, bytes);
    drape_real* const force[3] = {s->fx, s->fy, s->fz};
    for (int a = 0; a < 3; ++a) memset(force[a], 0, bytes);
    if (effects & EFFECT_GRAVITY) drape_effects_add_field_forces(world, s, EFFECT_GRAVITY, 0, s->n, 0);
    if (effects & EFFECT_FORCES) drape_effects_add_point_forces(world, s, 0, s->count);
    for (int a = 0; a < 3; ++a) {
        memcpy(st->fext[a], force[a], bytes);
        memset(force[a], 0, bytes);
    }
    if (synthesise)
        for (int a = 0; a < 3; ++a)
            for (int32_t i = 0; i < s->count; ++i) {
                const drape_real acc = st->xbar[a][i] + st->fext[a][i] * s->inv_mass[i];
                st->xbar[a][i] = st->xn[a][i] + (h * st->vn[a][i] - h * h * acc / 2) / 3;
                st->vbar[a][i] = st->vn[a][i] + h * acc / 3;
            }
}

/* Sums over the nodes run in SUM_LANES fixed lanes (node i in lane i % SUM_LANES), added up in a
 * fixed order at the end: the same result at every thread count and vector width, without one
 * chain of dependent additions as long as the grid. */
#define SUM_LANES 8

static double lanes_total(const double lane[SUM_LANES])
{
    return ((lane[0] + lane[1]) + (lane[2] + lane[3])) + ((lane[4] + lane[5]) + (lane[6] + lane[7]));
}

/* Adds values[j], the terms of nodes first + j, to their lanes, in the nodes' order. */
static void lanes_add(double lane[SUM_LANES], const double* values, int32_t first, int32_t count)
{
    for (int32_t j = 0; j < count; ++j) lane[(first + j) % SUM_LANES] += values[j];
}

/* The per-node terms of a sum are computed SUM_CHUNK nodes at a time into a buffer, in a loop
 * that vectorises, and then added to their lanes. */
#define SUM_CHUNK 64

/* The gradient of the incremental potential at x (from the internal force in fx, fy, fz) into
 * grad, zero on held nodes. */
static void gradient(const drape_world* world, surface* s, uint32_t effects, drape_real h)
{
    implicit_state* st = s->implicit;
    const implicit_level* lv = &st->level[0];
    const int32_t m = s->m;
    const drape_real gamma = (effects & EFFECT_DAMPING) ? s->material.damping : 0;
    const drape_real nu = (effects & EFFECT_FLUID) ? world->fluid_viscosity : 0;
    const drape_real* u = world->fluid_velocity;
    const drape_real inv_h = 1 / h, inv_h2 = inv_h * inv_h;
    for (int32_t l = 0; l < s->n; ++l) {
        const int32_t row = m * l;
        const drape_real* x = s->x + row, *y = s->y + row, *z = s->z + row;
        const drape_real* xn0 = st->bx[0] + row, *xn1 = st->bx[1] + row, *xn2 = st->bx[2] + row;
        const drape_real* vn0 = st->bv[0] + row, *vn1 = st->bv[1] + row, *vn2 = st->bv[2] + row;
        const drape_real* n0 = s->nx + row, *n1 = s->ny + row, *n2 = s->nz + row, *keep = lv->free + row;
        const drape_real* inv_mass = s->inv_mass + row;
        const drape_real* f[3] = {s->fx + row, s->fy + row, s->fz + row};
        const drape_real* fe[3] = {st->fext[0] + row, st->fext[1] + row, st->fext[2] + row};
        drape_real* g[3] = {st->grad[0] + row, st->grad[1] + row, st->grad[2] + row};
        DRAPE_SIMD_LOOP("omp simd")
        for (int32_t k = 0; k < m; ++k) {
            const drape_real mass = 1 / inv_mass[k], area = s->area1[k] * s->area2[l];
            const drape_real dx[3] = {x[k] - xn0[k], y[k] - xn1[k], z[k] - xn2[k]};
            const drape_real di[3] = {dx[0] - h * vn0[k], dx[1] - h * vn1[k], dx[2] - h * vn2[k]};
            const drape_real nt[3] = {n0[k], n1[k], n2[k]};
            const drape_real along = nt[0] * (dx[0] - h * u[0]) + nt[1] * (dx[1] - h * u[1]) + nt[2] * (dx[2] - h * u[2]);
            for (int a = 0; a < 3; ++a)
                g[a][k] = keep[k] * (mass * inv_h2 * di[a] + gamma * area * inv_h * dx[a] + nu * area * inv_h * along * nt[a] -
                                     f[a][k] - fe[a][k]);
        }
    }
    if (contacts_in_solve(s))
        for (int32_t i = 0; i < s->count; ++i) {
            drape_real push[3] = {0, 0, 0};
            if (lv->free[i] == 0) continue;
            if (contact_energy(s, i, h, push) > 0)
                for (int a = 0; a < 3; ++a) st->grad[a][i] += push[a];
            if (friction_energy(s, lv, i, h, push) > 0)
                for (int a = 0; a < 3; ++a) st->grad[a][i] += push[a];
        }
    if (st->edges.count > 0) (void)drape_contact_edges_energy(s, &st->edges, lv->free, st->grad);
    if (!tethers_in_solve(s, effects)) return;
    for (int32_t i = 0; i < s->count; ++i) {
        drape_real pull[3] = {0, 0, 0};
        if (lv->free[i] != 0 && tether_energy(s, i, h, pull) > 0)
            for (int a = 0; a < 3; ++a) st->grad[a][i] += pull[a];
    }
}

/* P(x) - E(x): the incremental potential's terms besides the internal energy. */
static double potential_rest(const drape_world* world, const surface* s, uint32_t effects, drape_real h)
{
    const implicit_state* st = s->implicit;
    const implicit_level* lv = &st->level[0];
    const int32_t m = s->m;
    const drape_real gamma = (effects & EFFECT_DAMPING) ? s->material.damping : 0;
    const drape_real nu = (effects & EFFECT_FLUID) ? world->fluid_viscosity : 0;
    const drape_real* u = world->fluid_velocity;
    const drape_real* const x[3] = {s->x, s->y, s->z};
    const drape_real inv_h = 1 / h, inv_h2 = inv_h * inv_h;
    const int tethered = tethers_in_solve(s, effects), contacting = contacts_in_solve(s);
    double lane[SUM_LANES] = {0, 0, 0, 0, 0, 0, 0, 0}, node[SUM_CHUNK];
    for (int32_t l = 0; l < s->n; ++l)
        for (int32_t k0 = 0; k0 < m; k0 += SUM_CHUNK) {
            const int32_t first = k0 + m * l, count = m - k0 < SUM_CHUNK ? m - k0 : SUM_CHUNK;
            DRAPE_SIMD_LOOP("omp simd")
            for (int32_t j = 0; j < count; ++j) {
                const int32_t i = first + j;
                const drape_real mass = 1 / s->inv_mass[i], area = s->area1[k0 + j] * s->area2[l];
                drape_real dx[3];
                double e = 0;
                for (int a = 0; a < 3; ++a) {
                    dx[a] = x[a][i] - st->bx[a][i];
                    const drape_real di = dx[a] - h * st->bv[a][i];
                    e += 0.5 * (double)(mass * inv_h2) * (double)di * (double)di +
                         0.5 * (double)(gamma * area * inv_h) * (double)dx[a] * (double)dx[a] - (double)st->fext[a][i] * (double)dx[a];
                }
                const drape_real along = s->nx[i] * (dx[0] - h * u[0]) + s->ny[i] * (dx[1] - h * u[1]) + s->nz[i] * (dx[2] - h * u[2]);
                e += 0.5 * (double)(nu * area * inv_h) * (double)along * (double)along;
                node[j] = lv->free[i] != 0 ? e : 0;
            }
            if (tethered)
                for (int32_t j = 0; j < count; ++j)
                    if (lv->free[first + j] != 0) node[j] += tether_energy(s, first + j, h, NULL);
            if (contacting)
                for (int32_t j = 0; j < count; ++j)
                    if (lv->free[first + j] != 0)
                        node[j] += contact_energy(s, first + j, h, NULL) + friction_energy(s, lv, first + j, h, NULL);
            lanes_add(lane, node, first, count);
        }
    const double edges = st->edges.count > 0 ? drape_contact_edges_energy(s, &st->edges, lv->free, NULL) : 0;
    return lanes_total(lane) + edges;
}

/* The free nodes at x_n + h v_n (extrapolate 0) or at x_n + h (2 v_n - v_n-1) (extrapolate 1;
 * xk holds v_n-1 until the line search). */
static void start_from(surface* s, const implicit_level* lv, drape_real h, int extrapolate)
{
    const implicit_state* st = s->implicit;
    drape_real* const x[3] = {s->x, s->y, s->z};
    for (int a = 0; a < 3; ++a)
        for (int32_t i = 0; i < s->count; ++i)
            if (lv->free[i] != 0)
                x[a][i] = st->bx[a][i] + h * (extrapolate ? 2 * st->bv[a][i] - st->xk[a][i] : st->bv[a][i]);
}

/* The system's per-level data at the current iterate. */
static void build_system(const drape_world* world, surface* s, uint32_t effects, drape_real h, int curvature)
{
    implicit_state* st = s->implicit;
    implicit_level* lv = &st->level[0];
    const int32_t m = s->m;
    const drape_real gamma = (effects & EFFECT_DAMPING) ? s->material.damping : 0;
    const drape_real nu = (effects & EFFECT_FLUID) ? world->fluid_viscosity : 0;
    freeze_fine(s, lv);
    for (int32_t l = 0; l < s->n; ++l)
        for (int32_t k = 0; k < m; ++k) {
            const int32_t i = k + m * l;
            const drape_real area = s->area1[k] * s->area2[l];
            lv->diag[i] = 1 / s->inv_mass[i] + h * gamma * area;
            lv->fluid[i] = h * nu * area;
        }
    /* The fluid's direction is the normal at t. The operator has one normal a node: with the
     * curvature terms it is the iterate's (which moves little within a step), else the one at t. */
    if (nu > 0 && !curvature)
        for (int32_t i = 0; i < s->count; ++i) {
            lv->nn[0][i] = s->nx[i];
            lv->nn[1][i] = s->ny[i];
            lv->nn[2][i] = s->nz[i];
        }
    lv->tethered = tethers_in_solve(s, effects);
    if (lv->tethered) tether_system(s, lv);
    lv->contacting = contacts_in_solve(s);
    if (lv->contacting) contact_system(s, lv, h);
    lv->edged = st->edges.count > 0;
    if (lv->edged) {
        memset(st->edge_block, 0, sizeof(drape_real) * (size_t)s->count);
        drape_contact_edges_system(s, &st->edges, h, st->edge_block);
    }
    level_blocks(lv, &s->coefficients, curvature, h);
    if (DRAPE_IMPLICIT_PRECONDITIONER == 0) return;
    for (int32_t L = 1; L < st->level_count; ++L) {
        coarsen(&st->level[L - 1], &st->level[L]);
        level_blocks(&st->level[L], &s->coefficients, curvature, h);
    }
}

static double dot_free(const implicit_level* lv, drape_real* const a[3], drape_real* const b[3])
{
    double lane[SUM_LANES] = {0, 0, 0, 0, 0, 0, 0, 0};
    for (int c = 0; c < 3; ++c) {
        int32_t i = 0;
        for (; i + SUM_LANES <= lv->count; i += SUM_LANES)
            for (int j = 0; j < SUM_LANES; ++j) lane[j] += (double)a[c][i + j] * (double)b[c][i + j];
        for (; i < lv->count; ++i) lane[i % SUM_LANES] += (double)a[c][i] * (double)b[c][i];
    }
    return lanes_total(lane);
}

/* PCG on A dx = rhs (rhs in level 0's b on entry); returns the iterations, the relative residual
 * in *relative. */
static int32_t solve(surface* s, int curvature, drape_real h, double* relative)
{
    implicit_state* st = s->implicit;
    const implicit_level* lv = &st->level[0];
    const surface_coefficients* co = &s->coefficients;
    drape_real* const dx[3] = {s->solver[0], s->solver[1], s->solver[2]};
    drape_real* const dir[3] = {s->solver[6], s->solver[7], s->solver[8]};
    drape_real* const* res = lv->b;
    drape_real* const* z = lv->u;
    drape_real* const* ap = st->ap;
    const size_t bytes = sizeof(drape_real) * (size_t)s->count;
    for (int a = 0; a < 3; ++a) memset(dx[a], 0, bytes);
    const double b_norm = sqrt(dot_free(lv, res, res));
    *relative = 0;
    if (!(b_norm > 0) || !(b_norm < 1e300)) return 0;
    precondition(st, co, curvature, h);
    for (int a = 0; a < 3; ++a) memcpy(dir[a], z[a], bytes);
    double rz = dot_free(lv, res, z);
    int32_t iterations = 0;
    *relative = 1;
    while (iterations < s->solver_iterations && rz > 0) {
        level_apply(lv, co, curvature, h, (const drape_real* const*)dir, ap);
        const double curv = dot_free(lv, dir, ap);
        if (!(curv > 0)) break;
        const drape_real alpha = (drape_real)(rz / curv);
        for (int a = 0; a < 3; ++a)
            for (int32_t i = 0; i < s->count; ++i) {
                dx[a][i] += alpha * dir[a][i];
                res[a][i] -= alpha * ap[a][i];
            }
        iterations += 1;
        *relative = sqrt(dot_free(lv, res, res)) / b_norm;
        if (*relative <= (double)s->solver_tolerance) break;
        precondition(st, co, curvature, h);
        const double rz_next = dot_free(lv, res, z);
        const drape_real beta = (drape_real)(rz_next / rz);
        rz = rz_next;
        for (int a = 0; a < 3; ++a)
            for (int32_t i = 0; i < s->count; ++i) dir[a][i] = z[a][i] + beta * dir[a][i];
    }
    return iterations;
}

/* The step's energy over the free nodes in a frame that moves at the velocity frame: K + E + T -
 * f_ext . (x - travelled frame), K from the velocities v less frame (into *kinetic when given), E
 * the internal energy given, T the tethers' energy in the solve. */
static double step_energy(const surface* s, const implicit_level* lv, uint32_t effects, drape_real h, double internal,
                          drape_real* const v[3], const drape_real frame[3], drape_real travelled, double* kinetic)
{
    const implicit_state* st = s->implicit;
    const drape_real* const x[3] = {s->x, s->y, s->z};
    const int tethered = tethers_in_solve(s, effects);
    double lane[SUM_LANES] = {0, 0, 0, 0, 0, 0, 0, 0}, moving[SUM_LANES] = {0, 0, 0, 0, 0, 0, 0, 0};
    double node[SUM_CHUNK], kinetic_node[SUM_CHUNK];
    for (int32_t first = 0; first < s->count; first += SUM_CHUNK) {
        const int32_t count = s->count - first < SUM_CHUNK ? s->count - first : SUM_CHUNK;
        DRAPE_SIMD_LOOP("omp simd")
        for (int32_t j = 0; j < count; ++j) {
            const int32_t i = first + j;
            double e = 0, k = 0;
            for (int a = 0; a < 3; ++a) {
                const double w = (double)(v[a][i] - frame[a]);
                k += 0.5 * w * w / (double)s->inv_mass[i];
                e -= (double)st->fext[a][i] * (double)(x[a][i] - travelled * frame[a]);
            }
            node[j] = lv->free[i] != 0 ? e : 0;
            kinetic_node[j] = lv->free[i] != 0 ? k : 0;
        }
        if (tethered)
            for (int32_t j = 0; j < count; ++j)
                if (lv->free[first + j] != 0) node[j] += tether_energy(s, first + j, h, NULL);
        for (int32_t j = 0; j < count; ++j) node[j] += kinetic_node[j];
        lanes_add(lane, node, first, count);
        lanes_add(moving, kinetic_node, first, count);
    }
    if (kinetic) *kinetic = lanes_total(moving);
    return internal + lanes_total(lane);
}

/* The most work the fluid's wind can do on the free nodes over the step, at the end velocities:
 * its power is nu A (n . u)(n . v) less the drag nu A (n . v)^2. */
static double wind_work(const drape_world* world, const surface* s, const implicit_level* lv, uint32_t effects, drape_real h,
                        const drape_real frame[3])
{
    const drape_real nu = (effects & EFFECT_FLUID) ? world->fluid_viscosity : 0;
    /* In the frame, still air is a wind of -frame. */
    const drape_real u[3] = {world->fluid_velocity[0] - frame[0], world->fluid_velocity[1] - frame[1],
                             world->fluid_velocity[2] - frame[2]};
    if (!(nu > 0) || (u[0] == 0 && u[1] == 0 && u[2] == 0)) return 0;
    double work = 0;
    for (int32_t l = 0; l < s->n; ++l)
        for (int32_t k = 0; k < s->m; ++k) {
            const int32_t i = k + s->m * l;
            if (lv->free[i] == 0) continue;
            const double area = (double)(s->area1[k] * s->area2[l]);
            const double nu_n = (double)(s->nx[i] * u[0] + s->ny[i] * u[1] + s->nz[i] * u[2]);
            const double nv = (double)(s->nx[i] * (s->vx[i] - frame[0]) + s->ny[i] * (s->vy[i] - frame[1]) + s->nz[i] * (s->vz[i] - frame[2]));
            work += (double)nu * area * fabs(nu_n * nv);
        }
    return (double)h * work;
}

/* The energy damping and drag take out of the free nodes over the step at the end velocities, in
 * the held nodes' frame: h sum (gamma A |v - frame|^2 + nu A (n . (v - frame))^2). */
static double dissipated(const drape_world* world, const surface* s, const implicit_level* lv, uint32_t effects, drape_real h,
                         drape_real* const v[3], const drape_real frame[3])
{
    const double gamma = (effects & EFFECT_DAMPING) ? (double)s->material.damping : 0;
    const double nu = (effects & EFFECT_FLUID) ? (double)world->fluid_viscosity : 0;
    if (!(gamma > 0) && !(nu > 0)) return 0;
    double total = 0;
    for (int32_t l = 0; l < s->n; ++l)
        for (int32_t k = 0; k < s->m; ++k) {
            const int32_t i = k + s->m * l;
            if (lv->free[i] == 0) continue;
            const double area = (double)(s->area1[k] * s->area2[l]);
            const double w[3] = {(double)(v[0][i] - frame[0]), (double)(v[1][i] - frame[1]), (double)(v[2][i] - frame[2])};
            const double nv = (double)s->nx[i] * w[0] + (double)s->ny[i] * w[1] + (double)s->nz[i] * w[2];
            total += gamma * area * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) + nu * area * nv * nv;
        }
    return (double)h * total;
}

/* Most a projection may scale the deforming velocities by in one step (the kinetic energy they carry
 * by its square): a step that lost more gets the rest back over the next ones, if at all. */
#define PROJECTION_MAX_SCALE 1.25

/* The energy-momentum projection of the free nodes' velocities (Dinev et al. 2018: the smallest
 * change in the mass metric that puts the energy on its target is a scaling): changes the kinetic
 * energy by -gained (gained > 0: take it out; < 0: put it in, the scale at most
 * PROJECTION_MAX_SCALE). With held nodes the velocities are scaled in their frame, as the check does;
 * with none, only their deforming part: v = v_cm + w x (x - c) + d, the rigid part (the centre of
 * mass's velocity and the spin w = I^-1 L) kept, d scaled, so that linear and angular momentum stay
 * what the step left (d carries neither, so the kinetic energy splits as K_rigid + |d|_M^2 / 2). */
static void project_velocities(surface* s, const implicit_level* lv, drape_real* const v[3], const drape_real frame[3],
                               double gained, drape_real h)
{
    const drape_real* const x[3] = {s->x, s->y, s->z};
    int32_t held = 0;
    for (int32_t i = 0; i < s->count; ++i) held += lv->free[i] == 0;
    double centre[3] = {0, 0, 0}, vcm[3] = {0, 0, 0}, spin[3] = {0, 0, 0};
    if (held == 0) {
        double mass = 0, L[3] = {0, 0, 0}, I[6] = {0, 0, 0, 0, 0, 0};
        for (int32_t i = 0; i < s->count; ++i) {
            const double m = 1 / (double)s->inv_mass[i];
            mass += m;
            for (int a = 0; a < 3; ++a) {
                centre[a] += m * (double)x[a][i];
                vcm[a] += m * (double)v[a][i];
            }
        }
        for (int a = 0; a < 3; ++a) {
            centre[a] /= mass;
            vcm[a] /= mass;
        }
        for (int32_t i = 0; i < s->count; ++i) {
            const double m = 1 / (double)s->inv_mass[i];
            const double r[3] = {(double)x[0][i] - centre[0], (double)x[1][i] - centre[1], (double)x[2][i] - centre[2]};
            const double w[3] = {(double)v[0][i] - vcm[0], (double)v[1][i] - vcm[1], (double)v[2][i] - vcm[2]};
            L[0] += m * (r[1] * w[2] - r[2] * w[1]);
            L[1] += m * (r[2] * w[0] - r[0] * w[2]);
            L[2] += m * (r[0] * w[1] - r[1] * w[0]);
            const double rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
            I[0] += m * (rr - r[0] * r[0]);
            I[1] -= m * r[0] * r[1];
            I[2] -= m * r[0] * r[2];
            I[3] += m * (rr - r[1] * r[1]);
            I[4] -= m * r[1] * r[2];
            I[5] += m * (rr - r[2] * r[2]);
        }
        /* w = I^-1 L by cofactors (0 for a degenerate, collinear sheet). */
        const double c0 = I[3] * I[5] - I[4] * I[4], c1 = I[2] * I[4] - I[1] * I[5], c2 = I[1] * I[4] - I[2] * I[3];
        const double det = I[0] * c0 + I[1] * c1 + I[2] * c2;
        const double trace = I[0] + I[3] + I[5];
        if (det > 1e-12 * trace * trace * trace) {
            const double inv[6] = {c0 / det, c1 / det, c2 / det, (I[0] * I[5] - I[2] * I[2]) / det,
                                   (I[1] * I[2] - I[0] * I[4]) / det, (I[0] * I[3] - I[1] * I[1]) / det};
            spin[0] = inv[0] * L[0] + inv[1] * L[1] + inv[2] * L[2];
            spin[1] = inv[1] * L[0] + inv[3] * L[1] + inv[4] * L[2];
            spin[2] = inv[2] * L[0] + inv[4] * L[1] + inv[5] * L[2];
        }
    } else {
        for (int a = 0; a < 3; ++a) vcm[a] = (double)frame[a];
    }
    /* The kinetic energy of the part that is scaled. */
    double deforming = 0;
    for (int32_t i = 0; i < s->count; ++i) {
        if (lv->free[i] == 0) continue;
        const double r[3] = {(double)x[0][i] - centre[0], (double)x[1][i] - centre[1], (double)x[2][i] - centre[2]};
        const double rigid[3] = {vcm[0] + spin[1] * r[2] - spin[2] * r[1], vcm[1] + spin[2] * r[0] - spin[0] * r[2],
                                 vcm[2] + spin[0] * r[1] - spin[1] * r[0]};
        for (int a = 0; a < 3; ++a) {
            const double d = (double)v[a][i] - rigid[a];
            deforming += 0.5 * d * d / (double)s->inv_mass[i];
        }
    }
    if (!(deforming > 0)) return;
    double scale2 = 1 - gained / deforming;
    if (scale2 < 0) scale2 = 0;
    if (scale2 > PROJECTION_MAX_SCALE * PROJECTION_MAX_SCALE) scale2 = PROJECTION_MAX_SCALE * PROJECTION_MAX_SCALE;
    const double scale = sqrt(scale2);
#ifdef LIVELY_TRACE
    fprintf(stderr, "project gained %.5g deforming %.5g scale %.4f held %d\n", gained, deforming, scale, (int)held);
#endif
    /* BDF2 reads the velocity from the positions' history too (xbar = x + (x - x_prev) / 3): the
     * step's displacement and start velocity, which become the next step's history, are scaled in
     * the same way, or the next step would take back what this one gave (or took). */
    implicit_state* st = s->implicit;
    const int bdf2 = s->implicit_scheme == DRAPE_IMPLICIT_BDF2 || s->implicit_scheme == DRAPE_IMPLICIT_BDF2_PROJECTED;
    for (int32_t i = 0; i < s->count; ++i) {
        if (lv->free[i] == 0) continue;
        const double r[3] = {(double)x[0][i] - centre[0], (double)x[1][i] - centre[1], (double)x[2][i] - centre[2]};
        const double rigid[3] = {vcm[0] + spin[1] * r[2] - spin[2] * r[1], vcm[1] + spin[2] * r[0] - spin[0] * r[2],
                                 vcm[2] + spin[0] * r[1] - spin[1] * r[0]};
        for (int a = 0; a < 3; ++a) {
            v[a][i] = (drape_real)(rigid[a] + scale * ((double)v[a][i] - rigid[a]));
            if (!bdf2) continue;
            const double moved = (double)x[a][i] - (double)st->xn[a][i] - (double)h * rigid[a];
            st->xn[a][i] = (drape_real)((double)x[a][i] - (double)h * rigid[a] - scale * moved);
            st->vn[a][i] = (drape_real)(rigid[a] + scale * ((double)st->vn[a][i] - rigid[a]));
        }
    }
}

void drape_implicit_finish(drape_world* world, surface* s, uint32_t effects, uint32_t flags, drape_real h, int parallel,
                           const contact_substep* substep)
{
    implicit_state* st = s->implicit;
    implicit_level* lv = &st->level[0];
    const int curvature = (flags & MODEL_CURVATURE) != 0;
    /* The normals at t stay in nx, ny, nz for the fluid: later passes do not store them. */
    const uint32_t pass_flags = flags & ~(uint32_t)MODEL_NORMALS;
    implicit_work work;
    work.world = world;
    work.s = s;
    work.fields = 0; /* the incremental potential holds gravity, damping and the fluid */
    work.flags = pass_flags | MODEL_ENERGY;
    work.save = 0;
    const size_t bytes = sizeof(drape_real) * (size_t)s->count;
    drape_real* const x[3] = {s->x, s->y, s->z};
    drape_real* const v[3] = {s->vx, s->vy, s->vz};
    drape_real* const dx[3] = {s->solver[0], s->solver[1], s->solver[2]};
    /* A custom effect's forces of the forces phase join the constant ones. */
    for (int a = 0; a < 3; ++a) {
        const drape_real* f = a == 0 ? s->fx : (a == 1 ? s->fy : s->fz);
        for (int32_t i = 0; i < s->count; ++i) st->fext[a][i] += f[i];
    }
    mark_held(world, s, effects, lv);
    /* The energy the step is held to when it does not converge (below), measured in the frame
     * that moves with the held nodes over the substep (their mean velocity; at rest without moving
     * pins). In the world's frame the walking cape's shoulder does work on it every step, and
     * giving back a gain from velocities scaled as one braked the whole cape: it lagged its
     * shoulder by 360 mm (rms of its hem's path) against 43 without the check. In the held nodes'
     * frame, what work the pins still do is first order: a held node that moves by d against the
     * cloth's force f at t does -f . d (the stress of the state at t is still in place; the
     * energy of that state with the held nodes moved would count their move's stretch
     * |d|_K^2 / 2 too, which the cloth never takes up). */
    drape_real frame[3] = {0, 0, 0};
    double pin_work = 0;
    if (s->pins_moving) {
        int32_t held = 0;
        for (int32_t i = 0; i < s->count; ++i)
            if (lv->free[i] == 0) {
                held += 1;
                for (int a = 0; a < 3; ++a) frame[a] += x[a][i] - st->xn[a][i];
            }
        for (int a = 0; a < 3; ++a) frame[a] = held > 0 ? frame[a] / ((drape_real)held * h) : 0;
        drape_bands_gather(&work, parallel);
        const drape_real* const f[3] = {s->fx, s->fy, s->fz};
        for (int32_t i = 0; i < s->count; ++i)
            if (lv->free[i] == 0)
                for (int a = 0; a < 3; ++a) pin_work -= (double)f[a][i] * (double)(x[a][i] - st->xn[a][i] - h * frame[a]);
    }
    const double start_energy = step_energy(s, lv, effects, h, st->internal_start + pin_work, st->vn, frame, 0, NULL);
    /* Start from x_n + h (2 v_n - v_n-1), the path at constant acceleration, after a converged
     * step, else from x_n + h v_n: after a step that stopped short of the tolerance, v_n carries
     * its error and the extrapolation doubles it (at one Newton step a frame the hanging square
     * gained 1e19 J in 2 s that way, each step within the guard's bound, and still 2e7 times the
     * gravity swing with the energy check below, which cannot take back energy put into the
     * positions). One stress pass: choosing the start of lower potential took two or three, and
     * x_n + h v_n + h^2 M^-1 f_ext as the second start, though better on the swinging square at CG
     * to 50 %, let the walking cape lag its shoulder by 380 mm against 52. Held nodes stay where the
     * pins put them for t + h (their targets: a moving pin is already at its end of the substep). */
    /* The solve's base and step: x_n, v_n and h for backward Euler; for BDF2 xbar, vbar and 2 h / 3,
     * starting at the inertia target xbar + h' vbar. Everything that is the step's (the held nodes'
     * frame and work above, the scale, the energy check) keeps x_n, v_n and h. */
    const drape_real hs = st->bdf2 ? h * 2 / 3 : h;
    for (int a = 0; a < 3; ++a) {
        st->bx[a] = st->bdf2 ? st->xbar[a] : st->xn[a];
        st->bv[a] = st->bdf2 ? st->vbar[a] : st->vn[a];
    }
    st->hs = hs;
    start_from(s, lv, hs, st->bdf2 ? 0 : st->extrapolate);
    st->contacts.count = 0;
    if (effects & EFFECT_CONTACT) {
        /* The colliders the free nodes may reach over the substep: their motion from x_n to the start. */
        drape_real reach = 0;
        for (int32_t i = 0; i < s->count; ++i) {
            const drape_real d = real_fabs(x[0][i] - st->xn[0][i]) + real_fabs(x[1][i] - st->xn[1][i]) + real_fabs(x[2][i] - st->xn[2][i]);
            reach = d > reach ? d : reach;
        }
        drape_contact_gather(world, s, substep, 2 * reach, &st->contacts);
        memset(lv->contact_grip, 0, sizeof(drape_real) * (size_t)s->count);
        /* The edges against thin colliders (src/contact_edges.h), planes frozen at the substep's start. */
        drape_contact_edges_collect(s, &st->contacts, (const drape_real* const*)st->xn, 2 * reach, &st->edges);
        for (int32_t e = 0; e < st->edges.count; ++e) st->edges.stiffness[e] = contact_stiffness(s, st->edges.code[e] / 4, hs);
    } else {
        st->edges.count = 0;
    }
    double energy = stress_pass(&work, parallel, pass_flags);

    /* The energy scale of the step: twice the kinetic energy at t in the held nodes' frame plus
     * the energy a free fall under the external forces gains over h, sum (|m (v_n - frame)|^2 +
     * h^2 |f_ext|^2) / m. It depends on the state at t only: neither on the start (a scale that
     * held the first decrement let an extrapolated start that overshot a swing loosen its own
     * tolerance, and each loose step worsened the next start: the walking cape gained up to 0.39 J
     * a "converged" step and crumpled) nor on the walk's speed (in the world's frame, a cape
     * hanging from a shoulder that walks at 1.5 m/s had 9 times a still one's: Galilean invariance). */
    double lane[SUM_LANES] = {0, 0, 0, 0, 0, 0, 0, 0}, node[SUM_CHUNK];
    for (int a = 0; a < 3; ++a)
        for (int32_t first = 0; first < s->count; first += SUM_CHUNK) {
            const int32_t count = s->count - first < SUM_CHUNK ? s->count - first : SUM_CHUNK;
            DRAPE_SIMD_LOOP("omp simd")
            for (int32_t j = 0; j < count; ++j) {
                const int32_t i = first + j;
                const double vr = (double)st->vn[a][i] - (double)frame[a], v2 = vr * vr, hf = (double)h * (double)st->fext[a][i];
                node[j] = (double)lv->free[i] * (v2 / (double)s->inv_mass[i] + hf * hf * (double)s->inv_mass[i]);
            }
            lanes_add(lane, node, first, count);
        }
    const double scale = lanes_total(lane);
    drape_bands_gather(&work, parallel);
    gradient(world, s, effects, hs);
    double potential = energy + potential_rest(world, s, effects, hs);
    int32_t newton = 0, cg_total = 0, converged = 0, stress_current = 1;
    double end_energy = energy; /* E at x while stress_current */
    double cg_relative = 0, decrement = 0, reference = 0;
    while (newton < s->newton_iterations && potential < 1e300) {
        build_system(world, s, effects, hs, curvature);
        if (contacts_in_solve(s)) {
            /* Friction's lagged normal forces and velocities changed with the system: P and its gradient
             * too (end_energy is E at the iterate: the start's, or the accepted trial's). */
            potential = end_energy + potential_rest(world, s, effects, hs);
            gradient(world, s, effects, hs);
        }
        const drape_real h2 = hs * hs;
        for (int a = 0; a < 3; ++a)
            for (int32_t i = 0; i < s->count; ++i) lv->b[a][i] = -h2 * st->grad[a][i];
        cg_total += solve(s, curvature, hs, &cg_relative);
        newton += 1;
        /* -grad . dx = grad^T H^-1 grad: the Newton decrement, squared (an energy). */
        const double slope = dot_free(lv, st->grad, dx);
        if (newton == 1) reference = sqrt(scale);
        decrement = -slope > 0 ? sqrt(-slope) : 0;
        if (!(slope < 0)) {
            converged = !(slope > 0) && reference > 0 ? 1 : 0; /* grad = 0: at the minimum already */
            break;
        }
        int last = decrement <= (double)s->newton_tolerance * reference;
        for (int a = 0; a < 3; ++a) memcpy(st->xk[a], x[a], bytes);
        drape_real alpha = 1;
        int accepted = 0;
        double trial_energy = 0, trial_rest = 0;
        for (int halving = 0; halving <= LS_HALVINGS; ++halving) {
            for (int a = 0; a < 3; ++a)
                for (int32_t i = 0; i < s->count; ++i) x[a][i] = st->xk[a][i] + alpha * dx[a][i];
            /* Within tolerance the step is too small to be worth checking: take it whole, unless it
             * takes a node past a tether the system did not hold (its energy is not in the model). */
            if (last && lv->tethered && tether_newly_past(s, lv)) last = 0; /* and Newton goes on */
            if (last && lv->contacting && contact_newly_touching(s, lv, h)) last = 0;
            if (last && lv->edged && drape_contact_edges_newly_touching(s, &st->edges)) last = 0;
            if (last) {
                accepted = 1;
                break;
            }
            trial_energy = stress_pass(&work, parallel, pass_flags);
            end_energy = trial_energy;
            stress_current = 1;
            trial_rest = potential_rest(world, s, effects, hs);
            const double trial = trial_energy + trial_rest;
            /* Armijo, with room for the rounding of E's sum. */
            const double slack = 16 * (double)REAL_EPSILON * fabs(trial_energy);
            if (IMPLICIT_DEBUG) implicit_debug(potential, trial, slope, alpha, trial_energy, trial_rest);
            if (trial <= potential + LS_ARMIJO * (double)alpha * slope + slack) {
                accepted = 1;
                break;
            }
            alpha /= 2;
        }
        if (!accepted) {
            for (int a = 0; a < 3; ++a) memcpy(x[a], st->xk[a], bytes);
            stress_current = 0;
            break;
        }
        if (last) {
            converged = 1;
            break;
        }
        /* The forces at the iterate: for the next Newton step's gradient, and at the last one for
         * a moving pin's work (src/effects.c), which reads them after the step. */
        if (newton == s->newton_iterations && !s->pins_moving) break;
        drape_bands_gather(&work, parallel);
        if (newton == s->newton_iterations) break;
        gradient(world, s, effects, hs);
        potential = trial_energy + trial_rest;
    }
    /* The accepted iterate is r(t + h); v = (r(t + h) - r(t)) / h (BDF2: (r(t + h) - xbar) / h'). */
    const drape_real inv_h = 1 / h, inv_hs = 1 / hs;
    for (int a = 0; a < 3; ++a)
        for (int32_t i = 0; i < s->count; ++i) v[a][i] = lv->free[i] * (x[a][i] - st->bx[a][i]) * inv_hs;
    int projected = 0;
    if (tethers_in_solve(s, effects)) {
        /* What the solve left past a limit goes back now, so that the energy check below sees
         * where the step ends: an unconverged solve can leave a node well past its limit, and
         * lifting it back towards its pin raises its potential. The projection uses the anchors'
         * velocities over the substep (held nodes: their path; the pins set them again after). */
        int past = 0;
        for (int32_t i = 0; i < s->count && !past; ++i) {
            drape_real dir[3], d, L;
            past = lv->free[i] != 0 && tether_excess(s, i, dir, &d, &L);
        }
        if (past) {
            for (int a = 0; a < 3; ++a)
                for (int32_t i = 0; i < s->count; ++i)
                    if (lv->free[i] == 0) v[a][i] = (x[a][i] - st->xn[a][i]) * inv_h;
            s->tether_work[0] += drape_tethers_project(s, 0, s->count, h);
            for (int a = 0; a < 3; ++a)
                for (int32_t i = 0; i < s->count; ++i) v[a][i] *= lv->free[i];
            stress_current = 0;
            projected = 1;
        }
    }
    /* Energy-momentum projection (DRAPE_IMPLICIT_PROJECTED, _BDF2_PROJECTED; Dinev et al. 2018) and
     * the check of a step that may gain energy (any unconverged step, a BDF2 step, one whose
     * tethers' projection moved a node). */
    const int project = s->implicit_scheme == DRAPE_IMPLICIT_PROJECTED || s->implicit_scheme == DRAPE_IMPLICIT_BDF2_PROJECTED;
    if (!converged || projected || project || st->bdf2) {
        /* A converged backward Euler step of a conservative system cannot gain energy: at the
         * minimum, M (v - v_n) / h = -grad E + f_ext - drag, and the balance loses |v - v_n|_M^2 / 2
         * and more. A step that stopped short of the minimum has no such bound (loose CG solves
         * at one Newton step gained 3 to 10 times the gravity swing in 2 s on the hanging square),
         * nor has BDF2 (not energy-diminishing), so such an end is held to its start (and so is a
         * step whose tethers' projection, outside the minimisation, moved a node): whatever
         * K + E + T - f_ext . x gained beyond the wind's work, in the held nodes' frame (above),
         * the free nodes' velocities in that frame give back, scaled as one. With the projection
         * the target is the start less what damping and drag dissipated over the step, and a step
         * that ended below it gets the difference back the same way (see project_velocities). */
        if (!stress_current) end_energy = stress_pass(&work, parallel, pass_flags);
        double kinetic = 0;
        double gained = step_energy(s, lv, effects, h, end_energy, v, frame, h, &kinetic) - start_energy -
                        wind_work(world, s, lv, effects, h, frame);
        if (project) gained += dissipated(world, s, lv, effects, h, v, frame);
        if (gained > 0 && kinetic > 0) {
            if (s->implicit_scheme != DRAPE_IMPLICIT_BACKWARD_EULER) project_velocities(s, lv, v, frame, gained, h);
            else {
                const drape_real keep = gained < kinetic ? (drape_real)sqrt(1 - gained / kinetic) : 0;
                for (int a = 0; a < 3; ++a)
                    for (int32_t i = 0; i < s->count; ++i) v[a][i] = lv->free[i] * (frame[a] + keep * (v[a][i] - frame[a]));
            }
            s->energy_limited_steps += 1;
        } else if (project && gained < 0 && !contacts_in_solve(s)) {
            /* Give back what the step lost. Not with contact in the solve: its friction's work is
             * not counted (left to the dissipation it is). */
            project_velocities(s, lv, v, frame, gained, h);
        }
    }
    /* What moving colliders may have given the nodes they held within the solve (the guard's budget,
     * src/stability.h): as for the projection (src/contact.c), 2 m |u| (|v_n| + |u|) a node. */
    st->contact_work = 0;
    if (lv->contacting)
        for (int32_t i = 0; i < s->count; ++i) {
            if (lv->free[i] == 0 || (lv->contact_k[i] == 0 && lv->contact_grip[i] == 0)) continue;
            const drape_real u[3] = {lv->contact_u[0][i], lv->contact_u[1][i], lv->contact_u[2][i]};
            const double speed_u = sqrt((double)(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]));
            if (!(speed_u > 0)) continue;
            const double vn = sqrt((double)(st->vn[0][i] * st->vn[0][i] + st->vn[1][i] * st->vn[1][i] + st->vn[2][i] * st->vn[2][i]));
            st->contact_work += 2 / (double)s->inv_mass[i] * speed_u * (vn + speed_u);
        }
    st->history = 1;
    st->history_h = h;
    st->extrapolate = converged;
    s->newton_last_iterations = newton;
    s->newton_last_residual = (drape_real)(reference > 0 ? decrement / reference : 0);
    s->solver_last_iterations = cg_total;
    s->solver_iterations_total += cg_total;
    s->solver_last_residual = (drape_real)cg_relative;
    if (!converged) {
        s->unconverged_steps += 1;
        drape_log_warning(world->def.log, world->def.log_user, "drape_world_step", DRAPE_MESSAGE_IMPLICIT_UNCONVERGED);
    }
}

void drape_implicit_stiffness_times(const drape_world* world, surface* s, uint32_t effects, const drape_real* const u[3],
                                    drape_real* const out[3], int scattered)
{
    implicit_level* lv = &s->implicit->level[0];
    const int curvature = (effects & EFFECT_CURVATURE) != 0;
    freeze_fine(s, lv);
    if (scattered && s->geometry == DRAPE_GEOMETRY_CENTRED) {
        drape_centred_stiffness_times(s, curvature, (const drape_real* const*)lv->a1, (const drape_real* const*)lv->a2, lv->t1,
                                      lv->t2, (const drape_real* const*)lv->nn, u, out);
        return;
    }
    if (scattered) {
        level_stiffness(lv, &s->coefficients, curvature, u, out);
        return;
    }
    /* The fine path of level_apply: with no mass, damping or fluid and nothing held, A u = -h^2 f. */
    for (int32_t i = 0; i < s->count; ++i) {
        lv->diag[i] = 0;
        lv->fluid[i] = 0;
        lv->free[i] = 1;
    }
    s->implicit->wide = world->model_flags & MODEL_WIDE;
    level_apply(lv, &s->coefficients, curvature, 1, u, out);
}

void drape_implicit_block_inverses(surface* s, uint32_t effects, drape_real* const out[6])
{
    implicit_level* lv = &s->implicit->level[0];
    freeze_fine(s, lv);
    for (int32_t i = 0; i < s->count; ++i) {
        lv->diag[i] = 1;
        lv->fluid[i] = 0;
        lv->free[i] = 1;
    }
    lv->tethered = 0;
    level_blocks(lv, &s->coefficients, (effects & EFFECT_CURVATURE) != 0, 1);
    for (int e = 0; e < 6; ++e) memcpy(out[e], lv->inv_block[e], sizeof(drape_real) * (size_t)s->count);
}

/* ---- the scheme (src/scheme.h) ---- */

/* One Newton step leaves tethered nodes past their limits, and the projection after the solve
 * lifts them back against their neighbours: the hanging square gained half its gravity swing in
 * 2 s that way, beyond what the step's energy check can take back (docs/implicit.md). */
static drape_message implicit_def_problem(const drape_surface_def* def)
{
    return def->tethers && def->newton_iterations < 2 ? DRAPE_MESSAGE_TETHERS_NEWTON : DRAPE_MESSAGE_NONE;
}

static void implicit_advance(const scheme_substep* sub)
{
    drape_implicit_finish(sub->world, sub->s, sub->effects, sub->flags, sub->h, sub->parallel, &sub->contact);
    if (sub->work) *sub->work += sub->s->implicit->contact_work;
}

const drape_scheme drape_scheme_implicit = {
    .traits = SCHEME_SOLVE_OWNS_VELOCITY | SCHEME_PINS_AHEAD | SCHEME_ENERGY_EACH_SUBSTEP,
    /* Backward Euler damps and shortens motion past recognition over longer substeps. */
    .longest_substep = (drape_real)0.1,
    .bytes = drape_implicit_bytes,
    .bytes_fixed = drape_implicit_bytes_fixed,
    .bytes_per_node = drape_implicit_bytes_per_node,
    .layout = drape_implicit_layout,
    .init = drape_implicit_init,
    .def_problem = implicit_def_problem,
    .begin = drape_implicit_begin,
    .advance = implicit_advance,
};
