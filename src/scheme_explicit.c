/* The explicit schemes: the paper's Euler (eqs. 17-19) and Verlet (eq. 20). Each node advances
 * from its own force alone, so the update runs band by band, fused into the gather pass
 * (src/step.c). */
#include "scheme.h"

#include "vectorize.h"

/* Eqs. 17-19: a from the state at t; v += a dt; r += v dt. */
static DRAPE_ALWAYS_INLINE void euler_band_body(surface* s, drape_real h, int32_t begin, int32_t end)
{
    drape_real* restrict x = s->x;
    drape_real* restrict y = s->y;
    drape_real* restrict z = s->z;
    drape_real* restrict vx = s->vx;
    drape_real* restrict vy = s->vy;
    drape_real* restrict vz = s->vz;
    const drape_real* restrict fx = s->fx;
    const drape_real* restrict fy = s->fy;
    const drape_real* restrict fz = s->fz;
    const drape_real* restrict inv_mass = s->inv_mass;
    /* Inlined into the band task, GCC leaves this loop scalar without the pragma. */
    DRAPE_SIMD_LOOP("omp simd")
    for (int32_t i = begin; i < end; ++i) {
        const drape_real c = inv_mass[i] * h;
        vx[i] += fx[i] * c;
        vy[i] += fy[i] * c;
        vz[i] += fz[i] * c;
        x[i] += vx[i] * h;
        y[i] += vy[i] * h;
        z[i] += vz[i] * h;
    }
}

DRAPE_KERNEL_COPIES(euler_band, (surface* s, drape_real h, int32_t begin, int32_t end), (s, h, begin, end))

static void euler_advance_band(surface* s, drape_real h, uint32_t wide, int32_t first, int32_t last)
{
    DRAPE_KERNEL_RUN(wide, euler_band, (s, h, first, last));
}

/* Eq. 20, r(t + h) = 2 r(t) - r(t - h) + a h^2, in its leapfrog form: with the half-step
 * velocity w = (r(t) - r(t - h)) / h it reads w += a h, r += w h, which gives the same
 * positions in exact arithmetic but, unlike 2 r - r(t - h), does not subtract two nearly equal
 * positions (in float that lost the step's digits at small h). A changed step needs nothing
 * special (w is a velocity). The first step starts from r(-h) = r(0) - v(0) h + a(0) h^2 / 2,
 * i.e. w = v + a h / 2, which makes it second order. s->verlet_started says w holds it. */
static DRAPE_ALWAYS_INLINE void verlet_axis(drape_real* restrict r, drape_real* restrict w, drape_real* restrict v,
                                            const drape_real* restrict f, const drape_real* restrict inv_mass,
                                            int32_t begin, int32_t end, drape_real h, int started)
{
    const drape_real half_h = h / 2;
    for (int32_t i = begin; i < end; ++i) {
        const drape_real a = f[i] * inv_mass[i];
        const drape_real half = (started ? w[i] : v[i] - a * half_h) + a * h;
        r[i] += half * h;
        w[i] = half;
        /* v(t + h) = w(t + h / 2) + a(t) h / 2 + O(h^2): second order, for damping, the fluid
         * and the kinetic energy. */
        v[i] = half + a * half_h;
    }
}

static DRAPE_ALWAYS_INLINE void verlet_band_body(surface* s, drape_real h, int32_t begin, int32_t end)
{
    const int started = s->verlet_started;
    verlet_axis(s->x, s->wx, s->vx, s->fx, s->inv_mass, begin, end, h, started);
    verlet_axis(s->y, s->wy, s->vy, s->fy, s->inv_mass, begin, end, h, started);
    verlet_axis(s->z, s->wz, s->vz, s->fz, s->inv_mass, begin, end, h, started);
}

DRAPE_KERNEL_COPIES(verlet_band, (surface* s, drape_real h, int32_t begin, int32_t end), (s, h, begin, end))

static void verlet_advance_band(surface* s, drape_real h, uint32_t wide, int32_t first, int32_t last)
{
    DRAPE_KERNEL_RUN(wide, verlet_band, (s, h, first, last));
}

const drape_scheme drape_scheme_euler = {
    .traits = SCHEME_BAND_LOCAL | SCHEME_FORCES_AT_T | SCHEME_EXPLICIT_LIMIT,
    .advance_band = euler_advance_band,
};

/* The step sets s->verlet_started after the first advance of a SCHEME_HALF_STEP_VELOCITY scheme. */
const drape_scheme drape_scheme_verlet = {
    .traits = SCHEME_BAND_LOCAL | SCHEME_FORCES_AT_T | SCHEME_EXPLICIT_LIMIT | SCHEME_HALF_STEP_VELOCITY,
    .advance_band = verlet_advance_band,
};
