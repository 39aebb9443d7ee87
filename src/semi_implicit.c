/* The semi-implicit integrator (DESIGN.md section 2, after Wu and Melo 2004 and Baraff and
 * Witkin 1998). Per substep h, a linearised backward Euler step:
 *     (M + h C + h^2 K) dv = h (f(t) - h K v),   v += dv,   r += h v,
 * where f(t) holds every force at the state at t, C = gamma A is the damping and K a positive
 * semi-definite part of the tangent stiffness -df/dr, with its coefficients frozen at t:
 * - metric: E = A Phi eps^2 has Hessian 2 A Phi (grad eps)(grad eps)^T + 2 A Phi eps Hess eps
 *   in (a1, a2); K keeps the first (Gauss-Newton) term and, for stretch (eps_11, eps_22), the
 *   second one 4 A Phi eps I only while it is tensile (eps > 0);
 * - curvature: with the normal frozen, kappa = n . D_ab r is linear in r and A Psi kappa^2 has
 *   Hessian 2 A Psi n n^T in D_ab r.
 * Everything else (compressive stretch and the shear eps term, the variation of the normal, the
 * coupling Theta, the fluid) stays explicit in f(t). K is a sum of J^T D J with D >= 0 (J: the
 * difference operators), so M + h C + h^2 K is symmetric positive definite and conjugate
 * gradients apply. K is never formed: each product runs the stencils and their adjoints over the
 * grid, O(nodes). The preconditioner is the diagonal of M + h C + h^2 K without the cross terms
 * between different difference operators (any positive diagonal keeps PCG correct).
 *
 * Storage: the stress arrays are free between the force gather and the next stress pass, so
 * they hold the frozen coefficients (a1 in p1, a2 in p2, the normal in q11, the tensile factors
 * in q12[0], q12[1]) and the inverse preconditioner (q22); the force arrays hold the matrix
 * products once f(t) has gone into the right-hand side; s->solver holds dv, the residual and the
 * search direction. */
#include "semi_implicit.h"

#include "geometry_centred.h"
#include "log.h"
#include "scheme.h"

#include <string.h>

/* The stencil of node [k, l]: anchors and the scaled weights of D1, D2, D11, D22, D12. */
typedef struct si_stencil {
    int32_t i, row, rq, rd, p, c;
    drape_real e1, e2, e11, e22, e12;
} si_stencil;

static inline void stencil_of(const surface* s, int32_t k, int32_t l, si_stencil* st)
{
    const int32_t m = s->m, n = s->n;
    const int32_t q = l < n - 1 ? l : n - 2, d = l < 1 ? 1 : (l > n - 2 ? n - 2 : l);
    st->i = k + m * l;
    st->row = m * l;
    st->rq = m * q;
    st->rd = m * d;
    st->p = k < m - 1 ? k : m - 2;
    st->c = k < 1 ? 1 : (k > m - 2 ? m - 2 : k);
    st->e1 = s->inv_h1 * s->w1[k];
    st->e2 = s->inv_h2 * s->w2[l];
    st->e11 = s->inv_h1 * s->inv_h1 * s->w11[k];
    st->e22 = s->inv_h2 * s->inv_h2 * s->w22[l];
    st->e12 = st->e1 * st->e2;
}

typedef struct si_diffs {
    drape_real d1[3], d2[3], d11[3], d22[3], d12[3];
} si_diffs;

static inline void diffs_of(const surface* s, const drape_real* const u[3], int32_t k, const si_stencil* st, si_diffs* o)
{
    const int32_t m = s->m, p = st->p, c = st->c;
    for (int a = 0; a < 3; ++a) {
        const drape_real* v = u[a];
        o->d1[a] = (v[p + 1 + st->row] - v[p + st->row]) * st->e1;
        o->d2[a] = (v[k + st->rq + m] - v[k + st->rq]) * st->e2;
        o->d11[a] = (v[c + 1 + st->row] - 2 * v[c + st->row] + v[c - 1 + st->row]) * st->e11;
        o->d22[a] = (v[k + st->rd + m] - 2 * v[k + st->rd] + v[k + st->rd - m]) * st->e22;
        o->d12[a] = (v[p + 1 + st->rq + m] - v[p + 1 + st->rq] - v[p + st->rq + m] + v[p + st->rq]) * st->e12;
    }
}

static inline drape_real dot(const drape_real* a, const drape_real* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* The frozen coefficients of every node from the positions at t, and the inverse of the
 * preconditioner diag(M + h C + h^2 K). */
static void freeze(surface* s, int curvature, drape_real gamma, drape_real h)
{
    const int32_t m = s->m, n = s->n;
    const surface_coefficients* co = &s->coefficients;
    const drape_real* const r[3] = {s->x, s->y, s->z};
    drape_real* const* a1 = s->stress.p1;
    drape_real* const* a2 = s->stress.p2;
    drape_real* const* nn = s->stress.q11;
    drape_real* const* inv_diag = s->stress.q22;
    /* The stiffness diagonal accumulates in the force arrays, then turns into inv_diag. */
    drape_real* const kd[3] = {s->fx, s->fy, s->fz};
    for (int a = 0; a < 3; ++a) memset(kd[a], 0, sizeof(drape_real) * (size_t)s->count);
    if (s->geometry == DRAPE_GEOMETRY_CENTRED) {
        drape_centred_freeze(s, r, a1, a2, s->stress.q12[0], s->stress.q12[1], nn);
        drape_real* const blocks[6] = {kd[0], NULL, NULL, kd[1], NULL, kd[2]};
        drape_centred_stiffness_blocks(s, curvature, (const drape_real* const*)a1, (const drape_real* const*)a2, s->stress.q12[0],
                                       s->stress.q12[1], (const drape_real* const*)nn, 1, blocks);
    }
    for (int32_t l = 0; l < n && s->geometry != DRAPE_GEOMETRY_CENTRED; ++l) {
        for (int32_t k = 0; k < m; ++k) {
            si_stencil st;
            si_diffs g;
            stencil_of(s, k, l, &st);
            diffs_of(s, r, k, &st, &g);
            const int32_t i = st.i;
            const drape_real area = s->area1[k] * s->area2[l];
            const drape_real eps0 = dot(g.d1, g.d1) - s->g0[0][i], eps2 = dot(g.d2, g.d2) - s->g0[2][i];
            const drape_real t1 = eps0 > 0 ? 4 * area * co->phi[0] * eps0 : 0;
            const drape_real t2 = eps2 > 0 ? 4 * area * co->phi[2] * eps2 : 0;
            drape_real normal[3] = {0, 0, 0};
            if (curvature) {
                drape_real cr[3];
                cr[0] = g.d1[1] * g.d2[2] - g.d1[2] * g.d2[1];
                cr[1] = g.d1[2] * g.d2[0] - g.d1[0] * g.d2[2];
                cr[2] = g.d1[0] * g.d2[1] - g.d1[1] * g.d2[0];
                const drape_real cc = dot(cr, cr);
                /* The degenerate-normal rule of the force kernel (geometry.h, DEGENERATE_SIN2 = 1e-10). */
                const drape_real tiny = (drape_real)1e-10;
                if (cc > tiny * dot(g.d1, g.d1) * dot(g.d2, g.d2) && cc > tiny * s->g0[0][i] * s->g0[2][i] && cc > REAL_MIN) {
                    const drape_real inv = 1 / real_sqrt(cc);
                    for (int a = 0; a < 3; ++a) normal[a] = cr[a] * inv;
                }
            }
            for (int a = 0; a < 3; ++a) {
                a1[a][i] = g.d1[a];
                a2[a][i] = g.d2[a];
                nn[a][i] = normal[a];
            }
            s->stress.q12[0][i] = t1;
            s->stress.q12[1][i] = t2;
            for (int a = 0; a < 3; ++a) {
                const drape_real h1 = area * (8 * co->phi[0] * g.d1[a] * g.d1[a] + 2 * co->phi[1] * g.d2[a] * g.d2[a]) + t1;
                const drape_real h2 = area * (2 * co->phi[1] * g.d1[a] * g.d1[a] + 8 * co->phi[2] * g.d2[a] * g.d2[a]) + t2;
                const drape_real c1 = h1 * st.e1 * st.e1, c2 = h2 * st.e2 * st.e2;
                drape_real* out = kd[a];
                out[st.p + st.row] += c1;
                out[st.p + 1 + st.row] += c1;
                out[k + st.rq] += c2;
                out[k + st.rq + m] += c2;
                if (!curvature) continue;
                const drape_real nn2 = 2 * area * normal[a] * normal[a];
                const drape_real b11 = nn2 * co->psi[0] * st.e11 * st.e11, b22 = nn2 * co->psi[2] * st.e22 * st.e22;
                const drape_real b12 = nn2 * co->psi[1] * st.e12 * st.e12;
                out[st.c - 1 + st.row] += b11;
                out[st.c + st.row] += 4 * b11;
                out[st.c + 1 + st.row] += b11;
                out[k + st.rd - m] += b22;
                out[k + st.rd] += 4 * b22;
                out[k + st.rd + m] += b22;
                out[st.p + st.rq] += b12;
                out[st.p + 1 + st.rq] += b12;
                out[st.p + st.rq + m] += b12;
                out[st.p + 1 + st.rq + m] += b12;
            }
        }
    }
    for (int32_t l = 0; l < n; ++l) {
        for (int32_t k = 0; k < m; ++k) {
            const int32_t i = k + m * l;
            const drape_real diag0 = 1 / s->inv_mass[i] + h * gamma * s->area1[k] * s->area2[l];
            for (int a = 0; a < 3; ++a) inv_diag[a][i] = 1 / (diag0 + h * h * kd[a][i]);
        }
    }
}

/* out = K u, with the frozen coefficients. */
static void stiffness_times(const surface* s, int curvature, const drape_real* const u[3], drape_real* const out[3])
{
    const int32_t m = s->m, n = s->n;
    const surface_coefficients* co = &s->coefficients;
    if (s->geometry == DRAPE_GEOMETRY_CENTRED) {
        drape_centred_stiffness_times(s, curvature, (const drape_real* const*)s->stress.p1, (const drape_real* const*)s->stress.p2,
                                      s->stress.q12[0], s->stress.q12[1], (const drape_real* const*)s->stress.q11, u, out);
        return;
    }
    for (int a = 0; a < 3; ++a) memset(out[a], 0, sizeof(drape_real) * (size_t)s->count);
    for (int32_t l = 0; l < n; ++l) {
        for (int32_t k = 0; k < m; ++k) {
            si_stencil st;
            si_diffs du;
            stencil_of(s, k, l, &st);
            diffs_of(s, u, k, &st, &du);
            const int32_t i = st.i;
            const drape_real area = s->area1[k] * s->area2[l];
            const drape_real a1[3] = {s->stress.p1[0][i], s->stress.p1[1][i], s->stress.p1[2][i]};
            const drape_real a2[3] = {s->stress.p2[0][i], s->stress.p2[1][i], s->stress.p2[2][i]};
            /* The linearised strains and their Gauss-Newton stresses 2 A Phi d(eps). */
            const drape_real s0 = 2 * area * co->phi[0] * 2 * dot(a1, du.d1);
            const drape_real s1 = 2 * area * co->phi[1] * (dot(a1, du.d2) + dot(a2, du.d1));
            const drape_real s2 = 2 * area * co->phi[2] * 2 * dot(a2, du.d2);
            const drape_real t1 = s->stress.q12[0][i], t2 = s->stress.q12[1][i];
            drape_real bend[3] = {0, 0, 0}, normal[3] = {0, 0, 0};
            if (curvature) {
                for (int a = 0; a < 3; ++a) normal[a] = s->stress.q11[a][i];
                bend[0] = 2 * area * co->psi[0] * dot(normal, du.d11) * st.e11;
                bend[1] = 2 * area * co->psi[1] * dot(normal, du.d12) * st.e12;
                bend[2] = 2 * area * co->psi[2] * dot(normal, du.d22) * st.e22;
            }
            for (int a = 0; a < 3; ++a) {
                const drape_real g1 = (2 * s0 * a1[a] + s1 * a2[a] + t1 * du.d1[a]) * st.e1;
                const drape_real g2 = (s1 * a1[a] + 2 * s2 * a2[a] + t2 * du.d2[a]) * st.e2;
                drape_real* o = out[a];
                o[st.p + 1 + st.row] += g1;
                o[st.p + st.row] -= g1;
                o[k + st.rq + m] += g2;
                o[k + st.rq] -= g2;
                if (!curvature) continue;
                const drape_real b11 = bend[0] * normal[a], b12 = bend[1] * normal[a], b22 = bend[2] * normal[a];
                o[st.c + 1 + st.row] += b11;
                o[st.c + st.row] -= 2 * b11;
                o[st.c - 1 + st.row] += b11;
                o[k + st.rd + m] += b22;
                o[k + st.rd] -= 2 * b22;
                o[k + st.rd - m] += b22;
                o[st.p + 1 + st.rq + m] += b12;
                o[st.p + 1 + st.rq] -= b12;
                o[st.p + st.rq + m] -= b12;
                o[st.p + st.rq] += b12;
            }
        }
    }
}

/* Pinned nodes keep dv = 0: their rows drop out of the system. */
static void zero_pinned(const drape_world* world, const surface* s, uint32_t effects, drape_real* const v[3])
{
    if (!(effects & EFFECT_PINS)) return;
    for (const constraint_record* c = drape_constraints_first(&world->constraints, &s->pins); c;
         c = drape_constraints_next(&world->constraints, c)) {
        if (drape_constraint_active(c, s->iteration)) v[0][c->node] = v[1][c->node] = v[2][c->node] = 0;
    }
}

static double dot_all(const surface* s, drape_real* const a[3], drape_real* const b[3])
{
    double sum = 0;
    for (int c = 0; c < 3; ++c)
        for (int32_t i = 0; i < s->count; ++i) sum += (double)(a[c][i] * b[c][i]);
    return sum;
}

/* out = (M + h C) u + h^2 out, where out came in as K u. */
static void system_times(const surface* s, drape_real gamma, drape_real h, drape_real* const u[3], drape_real* const out[3])
{
    const int32_t m = s->m;
    for (int a = 0; a < 3; ++a)
        for (int32_t i = 0; i < s->count; ++i) {
            const drape_real diag = 1 / s->inv_mass[i] + h * gamma * s->area1[i % m] * s->area2[i / m];
            out[a][i] = diag * u[a][i] + h * h * out[a][i];
        }
}

void drape_semi_implicit_update(const drape_world* world, surface* s, uint32_t effects, drape_real h)
{
    const int curvature = (effects & EFFECT_CURVATURE) != 0;
    const drape_real gamma = (effects & EFFECT_DAMPING) ? s->material.damping : 0;
    const int32_t count = s->count;
    drape_real* const dv[3] = {s->solver[0], s->solver[1], s->solver[2]};
    drape_real* const res[3] = {s->solver[3], s->solver[4], s->solver[5]};
    drape_real* const dir[3] = {s->solver[6], s->solver[7], s->solver[8]};
    drape_real* const force[3] = {s->fx, s->fy, s->fz};
    drape_real* const vel[3] = {s->vx, s->vy, s->vz};
    drape_real* const pos[3] = {s->x, s->y, s->z};
    drape_real* const* inv_diag = s->stress.q22;
    const size_t bytes = sizeof(drape_real) * (size_t)count;

    /* f(t) moves into the residual before freeze() uses the force arrays as scratch. */
    for (int a = 0; a < 3; ++a) memcpy(res[a], force[a], bytes);
    freeze(s, curvature, gamma, h);
    /* b = h (f(t) - h K v), and dv starts at 0, so the first residual is b. */
    stiffness_times(s, curvature, (const drape_real* const*)vel, force);
    for (int a = 0; a < 3; ++a) {
        memset(dv[a], 0, bytes);
        for (int32_t i = 0; i < count; ++i) res[a][i] = h * (res[a][i] - h * force[a][i]);
    }
    zero_pinned(world, s, effects, res);
    const double b_norm = sqrt(dot_all(s, res, res));
    int32_t iterations = 0;
    double relative = 0;
    if (b_norm > 0 && b_norm < 1e300) {
        for (int a = 0; a < 3; ++a)
            for (int32_t i = 0; i < count; ++i) dir[a][i] = inv_diag[a][i] * res[a][i];
        double rz = 0;
        for (int a = 0; a < 3; ++a)
            for (int32_t i = 0; i < count; ++i) rz += (double)(res[a][i] * dir[a][i]);
        relative = 1;
        while (iterations < s->solver_iterations) {
            stiffness_times(s, curvature, (const drape_real* const*)dir, force);
            system_times(s, gamma, h, dir, force);
            zero_pinned(world, s, effects, force);
            const double curv = dot_all(s, dir, force);
            if (!(curv > 0)) break;
            const drape_real alpha = (drape_real)(rz / curv);
            for (int a = 0; a < 3; ++a)
                for (int32_t i = 0; i < count; ++i) {
                    dv[a][i] += alpha * dir[a][i];
                    res[a][i] -= alpha * force[a][i];
                }
            iterations += 1;
            relative = sqrt(dot_all(s, res, res)) / b_norm;
            if (relative <= (double)s->solver_tolerance) break;
            double rz_next = 0;
            for (int a = 0; a < 3; ++a)
                for (int32_t i = 0; i < count; ++i) rz_next += (double)(res[a][i] * inv_diag[a][i] * res[a][i]);
            const drape_real beta = (drape_real)(rz_next / rz);
            rz = rz_next;
            for (int a = 0; a < 3; ++a)
                for (int32_t i = 0; i < count; ++i) dir[a][i] = inv_diag[a][i] * res[a][i] + beta * dir[a][i];
        }
    }
    s->solver_last_iterations = iterations;
    s->solver_iterations_total += iterations;
    s->solver_last_residual = (drape_real)relative;
    /* Said, not hidden: a substep whose CG stopped short of its tolerance is counted and logged
     * (this scheme has no line search; use "implicit" for stiff cloth at large steps). */
    if (relative > (double)s->solver_tolerance) {
        s->unconverged_steps += 1;
        drape_log_warning(world->def.log, world->def.log_user, "drape_world_step", DRAPE_MESSAGE_SEMI_IMPLICIT_UNCONVERGED);
    }
    for (int a = 0; a < 3; ++a)
        for (int32_t i = 0; i < count; ++i) {
            vel[a][i] += dv[a][i];
            pos[a][i] += h * vel[a][i];
        }
}

static void semi_implicit_advance(const scheme_substep* sub)
{
    drape_semi_implicit_update(sub->world, sub->s, sub->effects, sub->h);
}

const drape_scheme drape_scheme_semi_implicit = {
    .traits = SCHEME_FORCES_AT_T,
    .advance = semi_implicit_advance,
};
