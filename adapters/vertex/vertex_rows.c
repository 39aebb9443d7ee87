/* drape vertex adapter: the row writer. Smooth normals that agree with the emitted triangles,
 * tangents along x1, and every attribute in the engine's space and formats.
 *
 * The grid is handled in chunks of up to CHUNK columns, each walked up its rows in
 * structure-of-arrays form: a ring of three position rows (below, at and above the current one),
 * the corner shares of the quads between them (each quad computed once, for both of its rows), the
 * frames, then one attribute at a time into the vertex buffer (vertex_encode.c). Each pass is a
 * plain loop of independent iterations that the compiler vectorises (the geometry also in an AVX2
 * copy chosen at run time); a node whose normal or tangent does not take the common path (a
 * degenerate or extreme neighbourhood) is redone by the scalar code that handles every case. The
 * arithmetic on each value, and its order, is that of the per-node definition, so the bytes do not
 * depend on the chunking or the copy. */
#include "vertex_encode.h"
#include "vertex_plan.h"
#include "vertex_simd.h"

#include <float.h>
#include <math.h>
#include <string.h>

#define CHUNK 64

/* One grid row of a chunk at columns k0 - 1 .. k0 + count (clamped to the grid), as
 * [axis][column - k0 + 1]; non-finite coordinates read as 0. */
typedef double row_values[3][CHUNK + 2];
/* One corner share (a doubled area vector, see quad_shares()) of quads k0 - 1 + j, as [axis][j];
 * 0 for quads outside the grid. */
typedef double quad_values[3][CHUNK + 1];

/* The state of one chunk at grid row l. */
typedef struct row_chunk {
    row_values rows[3];          /* ring of rows l - 1, l, l + 1 (clamped); see row_ring */
    uint32_t row_nonfinite[3];   /* non-finite coordinates among each slot's own nodes */
    quad_values share00;         /* quad row l towards its corners 00 and 10 (on row l) */
    quad_values share10;
    quad_values share01[2];      /* quad rows l - 1 and l towards their corners 01 and 11, a ring */
    quad_values share11[2];
    /* Unit normal and tangent in drape space, and the squared lengths they were normalised from
     * (outside the common range, the scalar path redoes the node); rare_nodes counts those nodes. */
    double normal[3][CHUNK];
    double tangent[3][CHUNK];
    double normal_square[CHUNK];
    double tangent_square[CHUNK];
    double rare_nodes;
    /* The chunk's column numbers k0 + i, and its colours (RGBA) for both copies. */
    double column[CHUNK];
    double color[4][CHUNK];
} row_chunk;

/* ---- Loading -------------------------------------------------------------------------------- */

static inline double finite_or_zero(double value)
{
    return fabs(value) <= DBL_MAX ? value : 0.0;
}

/* Fills out with row `row` at columns k0 - 1 .. k0 + count, clamped to [0, m - 1]. Returns the
 * number of non-finite coordinates among the chunk's own nodes (not the clamped neighbours). */
static VERTEX_INLINE uint32_t load_row(row_values* out, const drape_real* positions, int32_t m, int32_t row, int32_t k0,
                         size_t count)
{
    const drape_real* base = positions + 3u * (size_t)m * (size_t)row;
    double* restrict x = (*out)[0];
    double* restrict y = (*out)[1];
    double* restrict z = (*out)[2];
    const drape_real* own = base + 3u * (size_t)k0;
    for (size_t i = 0; i < count; ++i) {
        x[i + 1u] = (double)own[3u * i];
        y[i + 1u] = (double)own[3u * i + 1u];
        z[i + 1u] = (double)own[3u * i + 2u];
    }
    /* 64-bit counters, the width of the comparison masks, so that this loop vectorises too. */
    uint64_t nonfinite = 0;
    for (size_t i = 1; i <= count; ++i) {
        nonfinite += (uint64_t)!(fabs(x[i]) <= DBL_MAX) + (uint64_t)!(fabs(y[i]) <= DBL_MAX) +
                     (uint64_t)!(fabs(z[i]) <= DBL_MAX);
        x[i] = finite_or_zero(x[i]);
        y[i] = finite_or_zero(y[i]);
        z[i] = finite_or_zero(z[i]);
    }
    size_t before = (size_t)(k0 > 0 ? k0 - 1 : 0);
    size_t after = (size_t)k0 + count < (size_t)m ? (size_t)k0 + count : (size_t)m - 1u;
    x[0] = finite_or_zero((double)base[3u * before]);
    y[0] = finite_or_zero((double)base[3u * before + 1u]);
    z[0] = finite_or_zero((double)base[3u * before + 2u]);
    x[count + 1u] = finite_or_zero((double)base[3u * after]);
    y[count + 1u] = finite_or_zero((double)base[3u * after + 1u]);
    z[count + 1u] = finite_or_zero((double)base[3u * after + 2u]);
    return (uint32_t)nonfinite;
}

/* ---- Quads ---------------------------------------------------------------------------------- */

/* The triangles of quad (qk, ql) with corners 00 = [qk, ql], 10, 01, 11 are oriented so that their
 * area vectors point along a1 x a2. A corner's share is the doubled area vector of the triangles
 * that contain it: where the corner is on the quad's diagonal it is in both triangles, whose sum
 * is the cross product of the diagonals D = (p11 - p00) x (p01 - p10).
 *   forward (00, 10, 11) + (00, 11, 01): 00, 11: D; 10: (p10 - p00) x (p11 - p00); 01: (p11 - p00) x (p01 - p00)
 *   backward (00, 10, 01) + (10, 11, 01): 10, 01: D; 00: (p10 - p00) x (p01 - p00); 11: (p11 - p10) x (p01 - p10)
 * quad_shares() computes the four shares of quads j = 0 .. quads - 1 of quad row ql, between the
 * grid rows r0 (corners 00, 10 at j, j + 1) and r1 (01, 11). */
static VERTEX_INLINE void quad_shares(row_values* r0, row_values* r1, size_t quads, int32_t diagonal,
                                      int32_t qk0, int32_t ql, quad_values* s00, quad_values* s10, quad_values* s01,
                                      quad_values* s11)
{
    const double* x0 = (*r0)[0];
    const double* y0 = (*r0)[1];
    const double* z0 = (*r0)[2];
    const double* x1 = (*r1)[0];
    const double* y1 = (*r1)[1];
    const double* z1 = (*r1)[2];
    double* restrict s00x = (*s00)[0];
    double* restrict s00y = (*s00)[1];
    double* restrict s00z = (*s00)[2];
    double* restrict s10x = (*s10)[0];
    double* restrict s10y = (*s10)[1];
    double* restrict s10z = (*s10)[2];
    double* restrict s01x = (*s01)[0];
    double* restrict s01y = (*s01)[1];
    double* restrict s01z = (*s01)[2];
    double* restrict s11x = (*s11)[0];
    double* restrict s11y = (*s11)[1];
    double* restrict s11z = (*s11)[2];
    VERTEX_SIMD("omp simd")
    for (size_t j = 0; j < quads; ++j) {
        double p00x = x0[j], p00y = y0[j], p00z = z0[j];
        double p10x = x0[j + 1u], p10y = y0[j + 1u], p10z = z0[j + 1u];
        double p01x = x1[j], p01y = y1[j], p01z = z1[j];
        double p11x = x1[j + 1u], p11y = y1[j + 1u], p11z = z1[j + 1u];
        /* e = p11 - p00 and f = p01 - p10 (the diagonals), g = p10 - p00, h = p01 - p00. */
        double ex = p11x - p00x, ey = p11y - p00y, ez = p11z - p00z;
        double fx = p01x - p10x, fy = p01y - p10y, fz = p01z - p10z;
        double gx = p10x - p00x, gy = p10y - p00y, gz = p10z - p00z;
        double hx = p01x - p00x, hy = p01y - p00y, hz = p01z - p00z;
        double dx = ey * fz - ez * fy, dy = ez * fx - ex * fz, dz = ex * fy - ey * fx;
        int forward = drape_vx_quad_forward(diagonal, qk0 + (int32_t)j, ql);
        /* The share of the corner off the diagonal on row 0 (forward 10: g x e; backward 00: g x h)
         * and on row 1 (forward 01: e x h; backward 11: (p11 - p10) x f). */
        double bx = forward ? ex : hx, by = forward ? ey : hy, bz = forward ? ez : hz;
        double lower_x = gy * bz - gz * by, lower_y = gz * bx - gx * bz, lower_z = gx * by - gy * bx;
        double ax = forward ? ex : p11x - p10x, ay = forward ? ey : p11y - p10y, az = forward ? ez : p11z - p10z;
        double cx = forward ? hx : fx, cy = forward ? hy : fy, cz = forward ? hz : fz;
        double upper_x = ay * cz - az * cy, upper_y = az * cx - ax * cz, upper_z = ax * cy - ay * cx;
        s00x[j] = forward ? dx : lower_x;
        s00y[j] = forward ? dy : lower_y;
        s00z[j] = forward ? dz : lower_z;
        s10x[j] = forward ? lower_x : dx;
        s10y[j] = forward ? lower_y : dy;
        s10z[j] = forward ? lower_z : dz;
        s01x[j] = forward ? upper_x : dx;
        s01y[j] = forward ? upper_y : dy;
        s01z[j] = forward ? upper_z : dz;
        s11x[j] = forward ? dx : upper_x;
        s11y[j] = forward ? dy : upper_y;
        s11z[j] = forward ? dz : upper_z;
    }
}

static VERTEX_INLINE void zero_shares(quad_values* share, size_t j_begin, size_t j_end)
{
    for (int a = 0; a < 3; ++a) {
        for (size_t j = j_begin; j < j_end; ++j) {
            (*share)[a][j] = 0.0;
        }
    }
}

/* The shares of quad row ql (between grid rows r0 = ql and r1 = ql + 1) for the chunk's quads
 * k0 - 1 .. k0 + count - 1, with those outside the grid set to 0; one specialised copy of the loop
 * per diagonal mode so that the choice leaves it. */
static VERTEX_INLINE void quad_row(row_values* r0, row_values* r1, int32_t m, int32_t k0, size_t count,
                                   int32_t diagonal, int32_t ql, quad_values* s00, quad_values* s10,
                                   quad_values* s01, quad_values* s11)
{
    size_t quads = count + 1u;
    if (diagonal == DRAPE_VERTEX_DIAGONAL_FORWARD) {
        quad_shares(r0, r1, quads, DRAPE_VERTEX_DIAGONAL_FORWARD, k0 - 1, ql, s00, s10, s01, s11);
    } else if (diagonal == DRAPE_VERTEX_DIAGONAL_BACKWARD) {
        quad_shares(r0, r1, quads, DRAPE_VERTEX_DIAGONAL_BACKWARD, k0 - 1, ql, s00, s10, s01, s11);
    } else {
        quad_shares(r0, r1, quads, DRAPE_VERTEX_DIAGONAL_ALTERNATE, k0 - 1, ql, s00, s10, s01, s11);
    }
    /* Quad k0 - 1 is outside when k0 = 0, quad k0 + count - 1 when the chunk ends at column m - 1. */
    size_t j_begin = k0 == 0 ? 1u : 0u;
    size_t j_end = (size_t)k0 + count == (size_t)m ? count : quads;
    quad_values* shares[4] = {s00, s10, s01, s11};
    for (int c = 0; c < 4; ++c) {
        zero_shares(shares[c], 0u, j_begin);
        zero_shares(shares[c], j_end, quads);
    }
}

/* ---- Frames --------------------------------------------------------------------------------- */

/* The rare path works on vectors by value, so that the compiler keeps them in registers. */
typedef struct vec3 {
    double x;
    double y;
    double z;
} vec3;

static inline vec3 vec3_make(double x, double y, double z)
{
    vec3 v;
    v.x = x;
    v.y = y;
    v.z = z;
    return v;
}

static inline vec3 vec3_sub(vec3 a, vec3 b)
{
    return vec3_make(a.x - b.x, a.y - b.y, a.z - b.z);
}

static inline vec3 vec3_scale(vec3 a, double s)
{
    return vec3_make(a.x * s, a.y * s, a.z * s);
}

static inline vec3 vec3_cross(vec3 a, vec3 b)
{
    return vec3_make(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

static inline double vec3_dot(vec3 a, vec3 b)
{
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

/* The common path of normalize(): a squared length whose square root and reciprocal are exact enough. */
static inline int square_in_range(double square)
{
    return square > 1e-200 && square < 1e200;
}

/* Makes *v unit length; 0 if it is zero or not finite. Squares of components outside about
 * 1e-100..1e100 could underflow or overflow, so those vectors are scaled by their largest component
 * first. */
static int normalize(vec3* v)
{
    double square = vec3_dot(*v, *v);
    if (square_in_range(square)) {
        *v = vec3_scale(*v, 1.0 / sqrt(square));
        return 1;
    }
    if (!isfinite(v->x) || !isfinite(v->y) || !isfinite(v->z)) {
        return 0;
    }
    double largest = fabs(v->x);
    if (fabs(v->y) > largest) {
        largest = fabs(v->y);
    }
    if (fabs(v->z) > largest) {
        largest = fabs(v->z);
    }
    if (!(largest > 0.0)) {
        return 0;
    }
    vec3 w = vec3_scale(*v, 1.0 / largest);
    *v = vec3_scale(w, 1.0 / sqrt(vec3_dot(w, w)));
    return 1;
}

/* The unit normal and tangent of a node from the sum of its quads' shares and its central
 * differences along k and l, in every case; returns 1 when either came from a fallback. */
static int frame_any_case(vec3 normal, vec3 along_k, vec3 along_l, vec3* normal_out, vec3* tangent_out)
{
    int fallback = 0;
    if (!normalize(&normal)) {
        fallback = 1;
        normal = vec3_cross(along_k, along_l);
        if (!normalize(&normal)) {
            normal = vec3_make(0.0, 0.0, 1.0);
        }
    }
    vec3 tangent = vec3_sub(along_k, vec3_scale(normal, vec3_dot(normal, along_k)));
    if (!normalize(&tangent)) {
        fallback = 1;
        tangent = vec3_cross(along_l, normal);
        if (!normalize(&tangent)) {
            /* Any direction perpendicular to the normal: project the axis it is least aligned with. */
            vec3 axis = vec3_make(1.0, 0.0, 0.0);
            if (fabs(normal.y) < fabs(normal.x) && fabs(normal.y) <= fabs(normal.z)) {
                axis = vec3_make(0.0, 1.0, 0.0);
            } else if (fabs(normal.z) < fabs(normal.x) && fabs(normal.z) < fabs(normal.y)) {
                axis = vec3_make(0.0, 0.0, 1.0);
            }
            tangent = vec3_sub(axis, vec3_scale(normal, vec3_dot(normal, axis)));
            (void)normalize(&tangent);
        }
    }
    *normal_out = normal;
    *tangent_out = tangent;
    return fallback;
}

/* What the frames of a chunk's row l are made of, from the ring's slots (read only; plain pointers,
 * since C99 has no implicit conversion to pointers to const arrays). */
typedef struct frame_inputs {
    row_values* below;  /* row l - 1 (clamped) */
    row_values* at;     /* row l */
    row_values* above;  /* row l + 1 (clamped) */
    quad_values* lower01; /* quad row l - 1 towards its corners 01 and 11, on row l */
    quad_values* lower11;
    quad_values* upper00; /* quad row l towards its corners 00 and 10, on row l */
    quad_values* upper10;
} frame_inputs;

/* The sum of node i's four quad shares along axis a, lower row first, left quad first; a quad
 * outside the grid adds +0, which changes nothing, since the sum starts at +0 and so is never -0. */
static inline double share_sum(const frame_inputs* in, int a, size_t i)
{
    return 0.0 + (*in->lower11)[a][i] + (*in->lower01)[a][i + 1u] + (*in->upper10)[a][i] + (*in->upper00)[a][i + 1u];
}

/* The common path of the normals and tangents of the chunk's nodes on row l, with the squared
 * lengths that tell frames_rare() which nodes it must redo. One vectorised loop (the omp simd
 * pragma: the loop touches more arrays than GCC checks for overlap at run time). */
static VERTEX_INLINE void frames_common(row_chunk* chunk, const frame_inputs* in, size_t count)
{
    const double* kx = (*in->at)[0];
    const double* ky = (*in->at)[1];
    const double* kz = (*in->at)[2];
    const double* l11x = (*in->lower11)[0];
    const double* l11y = (*in->lower11)[1];
    const double* l11z = (*in->lower11)[2];
    const double* l01x = (*in->lower01)[0] + 1;
    const double* l01y = (*in->lower01)[1] + 1;
    const double* l01z = (*in->lower01)[2] + 1;
    const double* u10x = (*in->upper10)[0];
    const double* u10y = (*in->upper10)[1];
    const double* u10z = (*in->upper10)[2];
    const double* u00x = (*in->upper00)[0] + 1;
    const double* u00y = (*in->upper00)[1] + 1;
    const double* u00z = (*in->upper00)[2] + 1;
    double* restrict nx_out = chunk->normal[0];
    double* restrict ny_out = chunk->normal[1];
    double* restrict nz_out = chunk->normal[2];
    double* restrict tx_out = chunk->tangent[0];
    double* restrict ty_out = chunk->tangent[1];
    double* restrict tz_out = chunk->tangent[2];
    double* restrict normal_squares = chunk->normal_square;
    double* restrict tangent_squares = chunk->tangent_square;
    /* Counted in a double, so that the sum vectorises with the rest (the count is exact). */
    double rare = 0.0;
    VERTEX_SIMD("omp simd reduction(+ : rare)")
    for (size_t i = 0; i < count; ++i) {
        /* As share_sum(). */
        double nx = 0.0 + l11x[i] + l01x[i] + u10x[i] + u00x[i];
        double ny = 0.0 + l11y[i] + l01y[i] + u10y[i] + u00y[i];
        double nz = 0.0 + l11z[i] + l01z[i] + u10z[i] + u00z[i];
        double ax = kx[i + 2u] - kx[i], ay = ky[i + 2u] - ky[i], az = kz[i + 2u] - kz[i];
        double normal_square = nx * nx + ny * ny + nz * nz;
        double normal_scale = 1.0 / sqrt(normal_square);
        nx = nx * normal_scale;
        ny = ny * normal_scale;
        nz = nz * normal_scale;
        double along = nx * ax + ny * ay + nz * az;
        double tx = ax - nx * along, ty = ay - ny * along, tz = az - nz * along;
        double tangent_square = tx * tx + ty * ty + tz * tz;
        double tangent_scale = 1.0 / sqrt(tangent_square);
        nx_out[i] = nx;
        ny_out[i] = ny;
        nz_out[i] = nz;
        tx_out[i] = tx * tangent_scale;
        ty_out[i] = ty * tangent_scale;
        tz_out[i] = tz * tangent_scale;
        normal_squares[i] = normal_square;
        tangent_squares[i] = tangent_square;
        rare += square_in_range(normal_square) && square_in_range(tangent_square) ? 0.0 : 1.0;
    }
    chunk->rare_nodes = rare;
}

/* Redoes, with the code for every case, the nodes whose squared normal or tangent length left the
 * common range; returns the number of fallback frames. */
static uint32_t frames_rare(row_chunk* chunk, const frame_inputs* in, size_t count)
{
    const double* kx = (*in->at)[0];
    const double* ky = (*in->at)[1];
    const double* kz = (*in->at)[2];
    const double* normal_squares = chunk->normal_square;
    const double* tangent_squares = chunk->tangent_square;
    uint32_t fallbacks = 0;
    if (!(chunk->rare_nodes > 0.0)) {
        return 0;
    }
    for (size_t i = 0; i < count; ++i) {
        if (!square_in_range(normal_squares[i]) || !square_in_range(tangent_squares[i])) {
            vec3 sum = vec3_make(share_sum(in, 0, i), share_sum(in, 1, i), share_sum(in, 2, i));
            vec3 along_k = vec3_make(kx[i + 2u] - kx[i], ky[i + 2u] - ky[i], kz[i + 2u] - kz[i]);
            vec3 along_l = vec3_make((*in->above)[0][i + 1u] - (*in->below)[0][i + 1u],
                                     (*in->above)[1][i + 1u] - (*in->below)[1][i + 1u],
                                     (*in->above)[2][i + 1u] - (*in->below)[2][i + 1u]);
            vec3 normal, tangent;
            fallbacks += (uint32_t)frame_any_case(sum, along_k, along_l, &normal, &tangent);
            chunk->normal[0][i] = normal.x;
            chunk->normal[1][i] = normal.y;
            chunk->normal[2][i] = normal.z;
            chunk->tangent[0][i] = tangent.x;
            chunk->tangent[1][i] = tangent.y;
            chunk->tangent[2][i] = tangent.z;
        }
    }
    return fallbacks;
}

/* The ring slots of a chunk at row l: the position rows below, at and above it, and which of the
 * two share01/share11 entries holds quad row l - 1 (the other takes quad row l). */
typedef struct row_ring {
    int below;
    int at;
    int above;
    int lower;
} row_ring;

static frame_inputs ring_inputs(row_chunk* chunk, const row_ring* ring)
{
    frame_inputs in;
    in.below = &chunk->rows[ring->below];
    in.at = &chunk->rows[ring->at];
    in.above = &chunk->rows[ring->above];
    in.lower01 = &chunk->share01[ring->lower];
    in.lower11 = &chunk->share11[ring->lower];
    in.upper00 = &chunk->share00;
    in.upper10 = &chunk->share10;
    return in;
}

/* The vectorised part of one step up a chunk's rows, to row l: loads grid row `load` into ring slot
 * `slot` (none when slot < 0), then, when the plan needs frames, the shares of quad row l and the
 * common path of row l's frames. */
static VERTEX_INLINE void chunk_step_body(row_chunk* chunk, const vertex_plan* plan, const drape_real* positions,
                                          int32_t k0, size_t count, int32_t l, const row_ring* ring, int32_t load,
                                          int slot)
{
    if (slot >= 0) {
        chunk->row_nonfinite[slot] = load_row(&chunk->rows[slot], positions, plan->m, load, k0, count);
    }
    if (plan->needs_frame) {
        if (l < plan->n - 1) {
            quad_row(&chunk->rows[ring->at], &chunk->rows[ring->above], plan->m, k0, count, plan->diagonal, l,
                     &chunk->share00, &chunk->share10, &chunk->share01[ring->lower ^ 1],
                     &chunk->share11[ring->lower ^ 1]);
        } else {
            zero_shares(&chunk->share00, 0u, count + 1u);
            zero_shares(&chunk->share10, 0u, count + 1u);
        }
        frame_inputs in = ring_inputs(chunk, ring);
        frames_common(chunk, &in, count);
    }
}

static void chunk_step_baseline(row_chunk* chunk, const vertex_plan* plan, const drape_real* positions, int32_t k0,
                                size_t count, int32_t l, const row_ring* ring, int32_t load, int slot)
{
    chunk_step_body(chunk, plan, positions, k0, count, l, ring, load, slot);
}

#if VERTEX_AVX2
static VERTEX_TARGET_AVX2 void chunk_step_avx2(row_chunk* chunk, const vertex_plan* plan, const drape_real* positions,
                                               int32_t k0, size_t count, int32_t l, const row_ring* ring,
                                               int32_t load, int slot)
{
    chunk_step_body(chunk, plan, positions, k0, count, l, ring, load, slot);
}
#endif

static void chunk_step(int wide, row_chunk* chunk, const vertex_plan* plan, const drape_real* positions, int32_t k0,
                       size_t count, int32_t l, const row_ring* ring, int32_t load, int slot)
{
#if VERTEX_AVX2
    if (wide) {
        chunk_step_avx2(chunk, plan, positions, k0, count, l, ring, load, slot);
        return;
    }
#else
    (void)wide;
#endif
    chunk_step_baseline(chunk, plan, positions, k0, count, l, ring, load, slot);
}

/* ---- Engine space and output ---------------------------------------------------------------- */

/* Writes an attribute whose engine component e (e < 3) is factor[e] drape[axis[e]] + 0, times sign
 * for the first `signed_components`: the signed permutation of the axes, times a scale. The product
 * is the one the per-node definition rounds (scale (sign v) = (sign scale) v, exactly), and adding
 * +0 turns a -0 into +0, so that equal inputs give equal bytes. A fourth component is w. */
static void put_attribute(const vertex_attr* attr, const vertex_plan* plan, const double* const drape[3],
                          double scale, size_t count, unsigned char* first, size_t vertex_stride, double sign,
                          uint32_t signed_components, double w, uint32_t* clamped)
{
    vertex_stream streams[4];
    for (uint32_t e = 0; e < 4u; ++e) {
        streams[e].values = e < 3u ? drape[plan->axis[e]] : NULL;
        streams[e].factor = e < 3u ? plan->axis_sign[e] * scale : 1.0;
        streams[e].bias = 0.0;
        streams[e].sign = e < signed_components ? sign : 1.0;
        streams[e].constant = w;
    }
    drape_vx_encode_attribute(attr->format, streams, attr->components, count, first + attr->offset, vertex_stride,
                              clamped);
}

/* Writes nodes [k0, k0 + count) of row l, whose frames are in chunk (when the plan needs them).
 * first is the first vertex of node [k0, l]. */
static void chunk_output(const vertex_plan* plan, row_chunk* chunk, row_values* at,
                         const drape_real* colors, int32_t k0, int32_t l, double v, size_t count, unsigned char* first,
                         vertex_counts* counts)
{
    const vertex_attr* attr = plan->attr;
    size_t vertex_stride = (size_t)plan->stride * plan->copies;
    for (uint32_t copy = 0; copy < plan->copies; ++copy) {
        unsigned char* out = first + (size_t)copy * plan->stride;
        /* The back copy faces the other way: normal negated, tangent w (handedness) negated. */
        double back = copy == 1u ? -1.0 : 1.0;
        if (attr[ATTR_POSITION].format) {
            const double* const drape[3] = {(*at)[0] + 1, (*at)[1] + 1, (*at)[2] + 1};
            put_attribute(&attr[ATTR_POSITION], plan, drape, plan->unit_scale, count, out, vertex_stride, 1.0, 0u,
                          1.0, &counts->clamped);
        }
        if (attr[ATTR_NORMAL].format) {
            const double* const drape[3] = {chunk->normal[0], chunk->normal[1], chunk->normal[2]};
            put_attribute(&attr[ATTR_NORMAL], plan, drape, 1.0, count, out, vertex_stride, back, 3u, 0.0,
                          &counts->clamped);
        }
        if (attr[ATTR_TANGENT].format) {
            const double* const drape[3] = {chunk->tangent[0], chunk->tangent[1], chunk->tangent[2]};
            put_attribute(&attr[ATTR_TANGENT], plan, drape, plan->tangent_direction, count, out, vertex_stride, 1.0,
                          0u, back * plan->handedness, &counts->clamped);
        }
        if (attr[ATTR_UV].format) {
            /* u = uv_offset + u_step k, v constant along the row. */
            vertex_stream streams[4];
            memset(streams, 0, sizeof streams);
            for (int c = 0; c < 4; ++c) {
                streams[c].sign = 1.0;
            }
            streams[0].values = chunk->column;
            streams[0].factor = plan->uv_scale[0] / (double)(plan->m - 1);
            streams[0].bias = plan->uv_offset[0];
            streams[1].constant = v;
            drape_vx_encode_attribute(attr[ATTR_UV].format, streams, 2u, count, out + attr[ATTR_UV].offset,
                                      vertex_stride, &counts->clamped);
        }
        if (copy == 0u && colors != NULL) {
            /* Read once for both copies; every channel counts, whether or not the layout has colours. */
            const drape_real* in = colors + 4u * ((size_t)k0 + (size_t)plan->m * (size_t)l);
            uint32_t nonfinite = 0;
            for (int c = 0; c < 4; ++c) {
                double* restrict channel = chunk->color[c];
                for (size_t i = 0; i < count; ++i) {
                    double value = (double)in[4u * i + (size_t)c];
                    nonfinite += (uint32_t)!(fabs(value) <= DBL_MAX);
                    channel[i] = finite_or_zero(value);
                }
            }
            counts->nonfinite += nonfinite;
        } else if (copy == 0u && attr[ATTR_COLOR].format) {
            for (int c = 0; c < 4; ++c) {
                for (size_t i = 0; i < count; ++i) {
                    chunk->color[c][i] = plan->color[c];
                }
            }
        }
        if (attr[ATTR_COLOR].format == DRAPE_VERTEX_FORMAT_ARGB8_U32) {
            const double* const rgba[4] = {chunk->color[0], chunk->color[1], chunk->color[2], chunk->color[3]};
            drape_vx_encode_argb(rgba, count, out + attr[ATTR_COLOR].offset, vertex_stride, &counts->clamped);
        } else if (attr[ATTR_COLOR].format) {
            /* 1 c + -0 is c, for every c. */
            vertex_stream streams[4];
            for (int c = 0; c < 4; ++c) {
                streams[c].values = chunk->color[c];
                streams[c].factor = 1.0;
                streams[c].bias = -0.0;
                streams[c].sign = 1.0;
                streams[c].constant = 0.0;
            }
            drape_vx_encode_attribute(attr[ATTR_COLOR].format, streams, attr[ATTR_COLOR].components, count,
                                      out + attr[ATTR_COLOR].offset, vertex_stride, &counts->clamped);
        }
    }
}

void drape_vx_write_rows(const vertex_plan* plan, const drape_real* positions, const drape_real* colors,
                         int32_t row_begin, int32_t row_end, unsigned char* vertices, vertex_counts* counts)
{
    row_chunk chunk;
    int32_t m = plan->m;
    int32_t n = plan->n;
    double v_step = plan->uv_scale[1] / (double)(n - 1);
    int wide = drape_vx_wide();
    if (row_begin >= row_end) {
        return;
    }
    for (int32_t k0 = 0; k0 < m; k0 += CHUNK) {
        size_t count = (size_t)(m - k0 < CHUNK ? m - k0 : CHUNK);
        for (size_t i = 0; i < count; ++i) {
            chunk.column[i] = (double)(k0 + (int32_t)i);
        }
        row_ring ring;
        ring.below = 0;
        ring.at = 1;
        ring.above = 2;
        ring.lower = 0;
        int32_t load = row_begin;
        int slot = ring.at;
        if (plan->needs_frame) {
            (void)load_row(&chunk.rows[ring.below], positions, m, row_begin > 0 ? row_begin - 1 : 0, k0, count);
            chunk.row_nonfinite[ring.at] = load_row(&chunk.rows[ring.at], positions, m, row_begin, k0, count);
            if (row_begin > 0) {
                /* Only its shares towards row_begin are used; share00 and share10 are overwritten below. */
                quad_row(&chunk.rows[ring.below], &chunk.rows[ring.at], m, k0, count, plan->diagonal, row_begin - 1,
                         &chunk.share00, &chunk.share10, &chunk.share01[ring.lower], &chunk.share11[ring.lower]);
            } else {
                zero_shares(&chunk.share01[ring.lower], 0u, count + 1u);
                zero_shares(&chunk.share11[ring.lower], 0u, count + 1u);
            }
            load = row_begin + 1 < n ? row_begin + 1 : n - 1;
            slot = ring.above;
        }
        for (int32_t l = row_begin; l < row_end; ++l) {
            if (l > row_begin) {
                /* Slide the ring up one row: the old row below takes row l + 1. */
                int free_slot = ring.below;
                ring.below = ring.at;
                ring.at = ring.above;
                ring.above = free_slot;
                ring.lower ^= 1;
                load = plan->needs_frame ? (l + 1 < n ? l + 1 : n - 1) : l;
                slot = plan->needs_frame ? ring.above : ring.at;
            }
            chunk_step(wide, &chunk, plan, positions, k0, count, l, &ring, load, slot);
            counts->nonfinite += chunk.row_nonfinite[ring.at];
            if (plan->needs_frame) {
                frame_inputs in = ring_inputs(&chunk, &ring);
                counts->fallbacks += frames_rare(&chunk, &in, count);
            }
            double v = plan->uv_offset[1] + v_step * (double)l;
            if (plan->uv_top_left) {
                v = 1.0 - v;
            }
            size_t node = (size_t)k0 + (size_t)m * (size_t)l;
            chunk_output(plan, &chunk, &chunk.rows[ring.at], colors, k0, l, v, count,
                         vertices + node * plan->copies * plan->stride, counts);
        }
    }
}
