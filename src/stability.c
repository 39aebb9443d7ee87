/* Stability.
 *
 * The estimate. The step of the explicit schemes is stable while dt < 2 / omega_max (with
 * damping rate beta: dt < (2 / omega)(sqrt(1 + zeta^2) - zeta), zeta = beta / (2 omega)),
 * where omega_max^2 is the largest eigenvalue of M^-1 K, K the tangent stiffness. K is a sum
 * of node terms J^T D J (J: the differences a1, a2, D11 r, D12 r, D22 r of the node, D: the
 * Hessian of A W in them). For positive semi-definite terms
 *     lambda_max(M^-1/2 K M^-1/2) <= max over nodes p of sum over terms t touching p of
 *                                   ||D_t|| ||J_t M^-1/2||^2,
 * since v^T K v <= sum_t lambda_t |v on t|^2 = sum_p |v_p|^2 sum_{t touching p} lambda_t.
 * ||J M^-1/2||^2 is sum over the stencil of coefficient^2 / mass. ||D|| is bounded per term
 * from the current geometry (stretch, shear, bending with the normal's variation, coupling);
 * negative (compressive) curvature of W is counted by its absolute value, so the bound holds
 * for any state. On a 1-D chain of springs it is exact; on a grid it overestimates omega^2
 * by up to the number of directions that meet at a node (about 2).
 *
 * The guard. After a step it checks that every position and velocity is finite and that
 *     K_after <= 2 (K_before + U_before) + 2 W_sources + floor,
 * where W_sources bounds the work gravity, point forces and the fluid can do over the step's
 * displacement (sum |f| |dr|, bounded by Cauchy-Schwarz so that one vector pass gives it) plus
 * the bounds a custom effect reports, and floor = 1e-9 J plus 1e-6 of the mass times g times the
 * grid spacing. A stable step conserves or dissipates K + U up to the sources, so this holds
 * with a factor 2 to spare; an explicit blow-up grows K geometrically and breaks it within a
 * few steps, long before anything overflows. With colliders, U_before is the larger of U at the
 * start and U after the first substep: a surface that starts the step within thickness of a
 * collider (at rest on it, or put there) is moved out by that substep's projection, which stores
 * elastic energy the later substeps turn into motion; one substep later a blow-up has not grown. */
#include "stability.h"

#include "bands.h"
#include "geometry.h"
#include "geometry_centred.h"
#include "scheme.h"
#include "vectorize.h"

#include <string.h>

static inline drape_real length3(const drape_real* a) { return real_sqrt(dot3(a, a)); }

/* Stencil anchors of node [k, l] and the squared mass-weighted norms of its differences. */
typedef struct stencil {
    int32_t p, q, c, d;
    double ka1, ka2, ks[3];
} stencil;

static void stencil_at(const surface* s, int32_t k, int32_t l, stencil* st)
{
    const int32_t m = s->m, n = s->n;
    const drape_real* im = s->inv_mass;
    st->p = k < m - 1 ? k : m - 2;
    st->q = l < n - 1 ? l : n - 2;
    st->c = clamp_index(k, 1, m - 2);
    st->d = clamp_index(l, 1, n - 2);
    const double i1 = (double)s->inv_h1, i2 = (double)s->inv_h2;
    const double w1 = (double)s->w1[k], w2 = (double)s->w2[l];
    st->ka1 = w1 * i1 * i1 * (double)(im[st->p + m * l] + im[st->p + 1 + m * l]);
    st->ka2 = w2 * i2 * i2 * (double)(im[k + m * st->q] + im[k + m * (st->q + 1)]);
    st->ks[0] = (double)s->w11[k] * i1 * i1 * i1 * i1 *
                (double)(im[st->c - 1 + m * l] + 4 * im[st->c + m * l] + im[st->c + 1 + m * l]);
    st->ks[2] = (double)s->w22[l] * i2 * i2 * i2 * i2 *
                (double)(im[k + m * (st->d - 1)] + 4 * im[k + m * st->d] + im[k + m * (st->d + 1)]);
    st->ks[1] = w1 * w2 * i1 * i1 * i2 * i2 *
                (double)(im[st->p + m * st->q] + im[st->p + 1 + m * st->q] + im[st->p + m * (st->q + 1)] +
                         im[st->p + 1 + m * (st->q + 1)]);
}

static void add_a1(drape_real* rate, const surface* s, const stencil* st, int32_t l, double v)
{
    rate[st->p + s->m * l] += (drape_real)v;
    rate[st->p + 1 + s->m * l] += (drape_real)v;
}

static void add_a2(drape_real* rate, const surface* s, const stencil* st, int32_t k, double v)
{
    rate[k + s->m * st->q] += (drape_real)v;
    rate[k + s->m * (st->q + 1)] += (drape_real)v;
}

/* The union of the a1 and a2 stencils: both hold the node itself, counted once. */
static void add_a1_a2(drape_real* rate, const surface* s, const stencil* st, int32_t k, int32_t l, double v)
{
    add_a1(rate, s, st, l, v);
    add_a2(rate, s, st, k, v);
    rate[k + s->m * l] -= (drape_real)v;
}

static void add_second(drape_real* rate, const surface* s, const stencil* st, int32_t k, int32_t l, int e, double v)
{
    const int32_t m = s->m;
    if (e == 0) {
        for (int32_t o = -1; o <= 1; ++o) rate[st->c + o + m * l] += (drape_real)v;
    } else if (e == 2) {
        for (int32_t o = -1; o <= 1; ++o) rate[k + m * (st->d + o)] += (drape_real)v;
    } else {
        for (int32_t a = 0; a <= 1; ++a)
            for (int32_t b = 0; b <= 1; ++b) rate[st->p + a + m * (st->q + b)] += (drape_real)v;
    }
}

double drape_stable_time_step(const drape_world* world, surface* s)
{
    const int32_t m = s->m, n = s->n;
    const surface_coefficients* co = &s->coefficients;
    const int curvature = (s->effects_own & EFFECT_CURVATURE) != 0;
    drape_real* rate = s->fx;
    memset(rate, 0, sizeof(drape_real) * (size_t)s->count);
    const drape_real* const r[3] = {s->x, s->y, s->z};
    if (s->geometry == DRAPE_GEOMETRY_CENTRED) drape_centred_stability_rates(s, rate);
    for (int32_t l = 0; l < n && s->geometry != DRAPE_GEOMETRY_CENTRED; ++l) {
        for (int32_t k = 0; k < m; ++k) {
            const int32_t i = k + m * l;
            stencil st;
            stencil_at(s, k, l, &st);
            geometry g;
            differences(s, r, k, l, st.p, st.q, st.c, st.d, &g);
            const double area = (double)(s->area1[k] * s->area2[l]);
            const double a1a1 = (double)dot3(g.a1, g.a1), a2a2 = (double)dot3(g.a2, g.a2);
            const double e11 = a1a1 - (double)s->g0[0][i], e22 = a2a2 - (double)s->g0[2][i];
            const double e12 = (double)dot3(g.a1, g.a2) - (double)s->g0[1][i];
            /* Stretch: Hessian of phi (a.a - g0)^2 in a is phi (4 eps I + 8 a a^T). */
            add_a1(rate, s, &st, l, area * (double)co->phi[0] * (4 * fabs(e11) + 8 * a1a1) * st.ka1);
            add_a2(rate, s, &st, k, area * (double)co->phi[2] * (4 * fabs(e22) + 8 * a2a2) * st.ka2);
            /* Shear: phi' (a1.a2 - g0)^2 has Hessian phi' (2 eps [[0 I] [I 0]] + 2 b b^T), b = (a2, a1). */
            const double shear = area * (double)co->phi[1] * (2 * fabs(e12) + 2 * (a1a1 + a2a2)) * (st.ka1 + st.ka2);
            add_a1_a2(rate, s, &st, k, l, shear);
            if (!curvature) continue;
            drape_real normal[3], inv_length;
            if (!unit_normal(&g, s->g0[0][i] * s->g0[2][i], normal, &inv_length)) continue;
            const double la1 = sqrt(a1a1), la2 = sqrt(a2a2), il = (double)inv_length;
            const double ka = st.ka1 + st.ka2, ska = sqrt(ka);
            const drape_real* sv[3] = {g.s11, g.s12, g.s22};
            const double eps[3] = {e11, e12, e22};
            const double grad_eps[3] = {2 * la1 * sqrt(st.ka1), la2 * sqrt(st.ka1) + la1 * sqrt(st.ka2), 2 * la2 * sqrt(st.ka2)};
            for (int e = 0; e < 3; ++e) {
                const double ls = (double)length3(sv[e]);
                const double kappa = fabs((double)dot3(normal, sv[e]) - (double)s->b0[e][i]);
                /* kappa = n . s: d/ds = n, |d/da| <= |s| (|a1| + |a2|) / |a1 x a2|, and second
                 * derivatives in a of order |s| ((|a1| + |a2|) / |a1 x a2|)^2. */
                const double ga = ls * (la1 + la2) * il, haa = 3 * ls * (la1 + la2) * (la1 + la2) * il * il;
                const double has = (la1 + la2) * il, sks = sqrt(st.ks[e]);
                const double grad_kappa = ga * ska + sks;
                const double hess_kappa = haa * ka + 2 * has * ska * sks;
                double bound = 2 * (double)co->psi[e] * (grad_kappa * grad_kappa + kappa * hess_kappa);
                bound += fabs((double)co->theta[e]) * (2 * grad_eps[e] * grad_kappa + fabs(eps[e]) * hess_kappa + 2 * kappa * ka);
                bound *= area;
                add_a1_a2(rate, s, &st, k, l, bound);
                add_second(rate, s, &st, k, l, e, bound);
            }
        }
    }
    /* A rate past drape_real is infinite, and the sum of two becomes NaN, which a plain maximum skips:
     * at metric 4.25e37 the estimate came out as the no-stiffness 1e30 s. */
    double lambda = 0;
    int finite = 1;
    for (int32_t i = 0; i < s->count; ++i) {
        finite &= (double)rate[i] <= (double)REAL_MAX;
        lambda = (double)rate[i] > lambda ? (double)rate[i] : lambda;
    }
    if (!finite) return 0;
    /* Damping and the fluid add a velocity drag beta = (gamma + nu) / mu per unit mass. */
    double beta = (double)s->material.damping;
    if (world->fluid_viscosity > 0) beta += (double)world->fluid_viscosity;
    beta /= (double)s->material.density;
    if (!(lambda > 0) || !real_is_finite((drape_real)lambda)) return lambda == 0 ? 1e30 : 0;
    const double omega = sqrt(lambda), zeta = beta / (2 * omega);
    /* (sqrt(1 + z^2) - z) written as 1 / (sqrt(1 + z^2) + z): no cancellation for large z. */
    return 2 / omega / (sqrt(1 + zeta * zeta) + zeta);
}

/* ---- the guard ---- */

/* The state a rejected step restores: positions and velocities, and the half-step velocities
 * of a scheme that keeps them (Verlet). */
static int guard_arrays(surface* s, drape_real* out[9])
{
    drape_real* list[9] = {s->x, s->y, s->z, s->vx, s->vy, s->vz, s->wx, s->wy, s->wz};
    memcpy(out, list, sizeof list);
    return surface_scheme_has(s, SCHEME_HALF_STEP_VELOCITY) ? 9 : 6;
}

void drape_guard_save_band(surface* s, int32_t band)
{
    drape_real* arrays[9];
    const int count = guard_arrays(s, arrays);
    const band_range r = band_range_of(s, band);
    const int32_t first = r.first, last = r.last;
    for (int a = 0; a < count; ++a)
        memcpy(s->backup[a] + first, arrays[a] + first, sizeof(drape_real) * (size_t)(last - first));
    if (band == 0) s->backup_verlet_started = s->verlet_started;
}

void drape_guard_restore(surface* s)
{
    drape_real* arrays[9];
    const int count = guard_arrays(s, arrays);
    for (int a = 0; a < count; ++a) memcpy(arrays[a], s->backup[a], sizeof(drape_real) * (size_t)s->count);
    s->verlet_started = s->backup_verlet_started;
}

/* The guard's sums run in GUARD_LANES fixed lanes: node first + i adds into lane i % GUARD_LANES
 * and the lanes are summed in order at the end, so the sums are the same whatever the width of
 * the vectors that carry the lanes (two of SSE2, one of AVX2). */
#define GUARD_LANES 8

typedef struct guard_lanes {
    drape_real kinetic[GUARD_LANES], moved[GUARD_LANES], fastest[GUARD_LANES], not_finite[GUARD_LANES], far[GUARD_LANES];
} guard_lanes;

typedef struct guard_view {
    const drape_real *x, *y, *z, *vx, *vy, *vz, *bx, *by, *bz, *inv_mass;
} guard_view;

static DRAPE_ALWAYS_INLINE void guard_add_node(const guard_view* v, int32_t i, int lane, guard_lanes* sums)
{
    const drape_real mass = 1 / v->inv_mass[i];
    const drape_real v2 = v->vx[i] * v->vx[i] + v->vy[i] * v->vy[i] + v->vz[i] * v->vz[i];
    const drape_real dx = v->x[i] - v->bx[i], dy = v->y[i] - v->by[i], dz = v->z[i] - v->bz[i];
    sums->kinetic[lane] += mass * v2;
    sums->moved[lane] += mass * (dx * dx + dy * dy + dz * dz);
    sums->fastest[lane] = v2 > sums->fastest[lane] ? v2 : sums->fastest[lane];
    const drape_real ax = real_fabs(v->x[i]), ay = real_fabs(v->y[i]), az = real_fabs(v->z[i]);
    const drape_real far = ax > ay ? (ax > az ? ax : az) : (ay > az ? ay : az);
    sums->far[lane] = far > sums->far[lane] ? far : sums->far[lane];
    /* x - x is 0 for a finite x and NaN otherwise. */
    sums->not_finite[lane] += (v->x[i] - v->x[i]) + (v->y[i] - v->y[i]) + (v->z[i] - v->z[i]) + (v2 - v2);
}

/* Per band, one pass over the state: 2 K = sum m v^2, sum m |dr|^2 against the step's start,
 * the largest v^2, and a NaN where any position or velocity is not finite; kept in the band's
 * scratch (free between steps) and summed over the bands in order by guard_totals. */
static DRAPE_ALWAYS_INLINE void sum_band_body(surface* s, int32_t band, int against_backup)
{
    const band_range r = band_range_of(s, band);
    const int32_t first = r.first, last = r.last;
    guard_view v;
    v.x = s->x;
    v.y = s->y;
    v.z = s->z;
    v.vx = s->vx;
    v.vy = s->vy;
    v.vz = s->vz;
    v.bx = against_backup ? s->backup[0] : s->x;
    v.by = against_backup ? s->backup[1] : s->y;
    v.bz = against_backup ? s->backup[2] : s->z;
    v.inv_mass = s->inv_mass;
    guard_lanes sums;
    memset(&sums, 0, sizeof sums);
    int32_t i = first;
    for (; i + GUARD_LANES <= last; i += GUARD_LANES) {
        DRAPE_SIMD_LOOP("omp simd")
        for (int lane = 0; lane < GUARD_LANES; ++lane) guard_add_node(&v, i + lane, lane, &sums);
    }
    for (int lane = 0; i < last; ++i, ++lane) guard_add_node(&v, i, lane, &sums);
    drape_real* out = s->band_scratch + 9 * s->m * band + s->m; /* past the row the stress pass uses */
    out[0] = out[1] = out[2] = out[3] = out[4] = 0;
    for (int lane = 0; lane < GUARD_LANES; ++lane) {
        out[0] += sums.kinetic[lane];
        out[1] += sums.moved[lane];
        out[2] = sums.fastest[lane] > out[2] ? sums.fastest[lane] : out[2];
        out[3] += sums.not_finite[lane];
        out[4] = sums.far[lane] > out[4] ? sums.far[lane] : out[4];
    }
}

DRAPE_KERNEL_COPIES(sum_band, (surface * s, int32_t band, int against_backup), (s, band, against_backup))

void drape_guard_sum_band(surface* s, int32_t band, int against_backup, uint32_t wide)
{
    DRAPE_KERNEL_RUN(wide, sum_band, (s, band, against_backup));
}

typedef struct state_sums {
    double kinetic, moved, fastest, far;
    int finite;
} state_sums;

static state_sums guard_totals(const surface* s)
{
    state_sums sums = {0, 0, 0, 0, 1};
    for (int32_t b = 0; b < s->band_count; ++b) {
        const drape_real* in = s->band_scratch + 9 * s->m * b + s->m;
        sums.kinetic += 0.5 * (double)in[0];
        sums.moved += (double)in[1];
        sums.fastest = (double)in[2] > sums.fastest ? (double)in[2] : sums.fastest;
        sums.far = (double)in[4] > sums.far ? (double)in[4] : sums.far;
        sums.finite &= in[3] == 0 && real_is_finite(in[0]) && real_is_finite(in[1]);
    }
    return sums;
}

double drape_guard_kinetic(const surface* s) { return guard_totals(s).kinetic; }

/* The extreme ratios (length / rest)^2 of one direction's edges, from node i to i + stride over
 * count nodes of a row; a NaN position makes the ratio NaN, which the caller reads as failed. */
static void edge_ratios(const drape_real* const x[3], const surface* s, int32_t first, int32_t count, int32_t stride,
                        drape_real* lo, drape_real* hi)
{
    drape_real l = *lo, u = *hi;
    DRAPE_SIMD_LOOP("omp simd reduction(min : l) reduction(max : u)")
    for (int32_t j = 0; j < count; ++j) {
        const int32_t i = first + j;
        const drape_real dx = x[0][i + stride] - x[0][i], dy = x[1][i + stride] - x[1][i], dz = x[2][i + stride] - x[2][i];
        const drape_real rx = s->rx[i + stride] - s->rx[i], ry = s->ry[i + stride] - s->ry[i], rz = s->rz[i + stride] - s->rz[i];
        const drape_real ratio = (dx * dx + dy * dy + dz * dz) / (rx * rx + ry * ry + rz * rz);
        l = ratio < l ? ratio : l;
        u = ratio > u ? ratio : u;
    }
    *lo = l;
    *hi = u;
}

/* The largest of d2 - hi2 r2 and lo2 r2 - d2 over one direction's edges of a row: > 0 where an edge
 * is past the limit (no division, so that it vectorises). */
static drape_real edge_excess(const drape_real* const x[3], const surface* s, int32_t first, int32_t count, int32_t stride,
                              drape_real lo2, drape_real hi2, drape_real worst)
{
    DRAPE_SIMD_LOOP("omp simd reduction(max : worst)")
    for (int32_t j = 0; j < count; ++j) {
        const int32_t i = first + j;
        const drape_real dx = x[0][i + stride] - x[0][i], dy = x[1][i + stride] - x[1][i], dz = x[2][i + stride] - x[2][i];
        const drape_real rx = s->rx[i + stride] - s->rx[i], ry = s->ry[i + stride] - s->ry[i], rz = s->rz[i + stride] - s->rz[i];
        const drape_real d2 = dx * dx + dy * dy + dz * dz, r2 = rx * rx + ry * ry + rz * rz;
        const drape_real over = d2 - hi2 * r2 > lo2 * r2 - d2 ? d2 - hi2 * r2 : lo2 * r2 - d2;
        worst = over > worst ? over : worst;
    }
    return worst;
}

int drape_guard_strain_past(const surface* s, drape_real limit)
{
    const drape_real* const x[3] = {s->x, s->y, s->z};
    const drape_real hi = 1 + limit, lo = limit < 1 ? 1 - limit : 0;
    drape_real worst = -REAL_MAX;
    for (int32_t l = 0; l < s->n; ++l) {
        worst = edge_excess(x, s, s->m * l, s->m - 1, 1, lo * lo, hi * hi, worst);
        if (l + 1 < s->n) worst = edge_excess(x, s, s->m * l, s->m, s->m, lo * lo, hi * hi, worst);
    }
    return !(worst <= 0);
}

drape_real drape_guard_max_strain(const surface* s, int start)
{
    const drape_real* const x[3] = {start ? s->backup[0] : s->x, start ? s->backup[1] : s->y, start ? s->backup[2] : s->z};
    drape_real lo = REAL_MAX, hi = 0;
    for (int32_t l = 0; l < s->n; ++l) {
        edge_ratios(x, s, s->m * l, s->m - 1, 1, &lo, &hi);
        if (l + 1 < s->n) edge_ratios(x, s, s->m * l, s->m, s->m, &lo, &hi);
    }
    if (!(hi >= lo)) return REAL_MAX;
    const drape_real stretched = real_sqrt(hi) - 1, shrunk = 1 - real_sqrt(lo);
    return stretched > shrunk ? stretched : shrunk;
}

int drape_guard_in_range(const surface* s, double fastest2)
{
    if (!(fastest2 <= DRAPE_MAX_VELOCITY * DRAPE_MAX_VELOCITY)) return 0;
    /* The guard's pass has the largest local coordinate: far from the limit, nothing more to look at. */
    const double origin = fabs(s->origin[0]) > fabs(s->origin[1]) ? fabs(s->origin[0]) : fabs(s->origin[1]);
    if ((origin > fabs(s->origin[2]) ? origin : fabs(s->origin[2])) + guard_totals(s).far < 0.5 * DRAPE_MAX_COORDINATE)
        return 1;
    const drape_real* const x[3] = {s->x, s->y, s->z};
    for (int a = 0; a < 3; ++a) {
        drape_real lo = REAL_MAX, hi = -REAL_MAX;
        DRAPE_SIMD_LOOP("omp simd reduction(min : lo) reduction(max : hi)")
        for (int32_t i = 0; i < s->count; ++i) {
            lo = x[a][i] < lo ? x[a][i] : lo;
            hi = x[a][i] > hi ? x[a][i] : hi;
        }
        /* As the API adds them: in double, from the surface's origin. */
        if (!(fabs(s->origin[a] + (double)lo) <= DRAPE_MAX_COORDINATE && fabs(s->origin[a] + (double)hi) <= DRAPE_MAX_COORDINATE))
            return 0;
    }
    return 1;
}

int drape_guard_accept(const drape_world* world, const surface* s, const guard_budget* budget, uint32_t effects,
                       double* max_speed2)
{
    const state_sums sums = guard_totals(s);
    if (!sums.finite) return 0;
    if (max_speed2) *max_speed2 = (double)sums.fastest;
    const double g = sqrt((double)(world->gravity[0] * world->gravity[0] + world->gravity[1] * world->gravity[1] +
                                   world->gravity[2] * world->gravity[2]));
    const double fluid = (effects & EFFECT_FLUID) ? (double)world->fluid_viscosity / (double)s->material.density : 0;
    const double wind = sqrt((double)(world->fluid_velocity[0] * world->fluid_velocity[0] +
                                      world->fluid_velocity[1] * world->fluid_velocity[1] +
                                      world->fluid_velocity[2] * world->fluid_velocity[2]));
    /* By Cauchy-Schwarz, with M the total mass: sum m g |dr| <= g sqrt(M sum m dr^2), and the
     * fluid's sum nu A |u - v| |dr| <= (nu / mu) (|u| sqrt(M S) + sqrt(2 K S)), S = sum m dr^2. */
    const double mass = (double)s->material.density * (double)(s->h1 * s->h2) * (double)((s->m - 1) * (s->n - 1));
    /* The motion float shows can be far less than the motion the velocities made: where a
     * substep's v h is below half an ulp of the coordinates, positions do not change at all, and
     * a bound from them alone refused every step (80 substeps of the paper's flag). The
     * velocities bound it too: sum m |dr|^2 <= dt^2 sum m ((|v0| + |v1|) / 2)^2 <= dt^2 (K0 + K1). */
    const double step = (double)budget->time_step;
    const double kinematic = step * step * (budget->kinetic + sums.kinetic);
    const double root_moved = sqrt(sums.moved > kinematic ? sums.moved : kinematic);
    double sources = root_moved * (g * sqrt(mass) + fluid * (wind * sqrt(mass) + sqrt(2 * sums.kinetic)));
    if (effects & EFFECT_FORCES) {
        for (const constraint_record* c = drape_constraints_first(&world->constraints, &s->forces); c;
             c = drape_constraints_next(&world->constraints, c)) {
            const int32_t i = c->node;
            const double dx = (double)(s->x[i] - s->backup[0][i]), dy = (double)(s->y[i] - s->backup[1][i]),
                         dz = (double)(s->z[i] - s->backup[2][i]);
            const double v0 = sqrt((double)(s->backup[3][i] * s->backup[3][i] + s->backup[4][i] * s->backup[4][i] +
                                            s->backup[5][i] * s->backup[5][i]));
            const double v1 = sqrt((double)(s->vx[i] * s->vx[i] + s->vy[i] * s->vy[i] + s->vz[i] * s->vz[i]));
            const double shown = sqrt(dx * dx + dy * dy + dz * dz), travelled = step * (v0 + v1) / 2;
            sources += (shown > travelled ? shown : travelled) *
                       sqrt((double)(c->value[0] * c->value[0] + c->value[1] * c->value[1] + c->value[2] * c->value[2]));
        }
    }
    const double floor = 1e-9 + 1e-6 * mass * (g > 0 ? g : 1) * (double)(s->h1 < s->h2 ? s->h1 : s->h2);
    return sums.kinetic <= 2 * (budget->kinetic + budget->internal) + 2 * (sources + budget->custom + budget->pins + budget->tethers) + floor;
}
