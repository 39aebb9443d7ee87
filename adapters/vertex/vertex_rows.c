/* drape vertex adapter: the row writer. Smooth normals that agree with the emitted triangles,
 * tangents along x1, and every attribute in the engine's space and formats.
 *
 * A row is handled in chunks of up to CHUNK nodes, in structure-of-arrays form: the positions of
 * the row and its two neighbours, the area vectors of the quads on either side, then the frames,
 * then one attribute component at a time into the vertex buffer. Each pass is a plain loop of
 * independent iterations that the compiler vectorises; a node whose normal or tangent does not
 * take the common path (a degenerate or extreme neighbourhood) is redone by the scalar code that
 * handles every case. The arithmetic on each value, and its order, is that of the per-node
 * definition, so the bytes do not depend on the chunking. */
#include "vertex_encode.h"
#include "vertex_plan.h"

#include <float.h>
#include <math.h>
#include <string.h>

#define CHUNK 64

#if defined(__GNUC__) || defined(__clang__)
#define VERTEX_INLINE __attribute__((always_inline)) inline
#else
#define VERTEX_INLINE inline
#endif

/* One chunk: nodes [k0, k0 + count) of row l. */
typedef struct row_chunk {
    /* Positions of rows l - 1, l, l + 1 (clamped to the grid) at columns k0 - 1 .. k0 + count
     * (clamped), as p[row][axis][column - k0 + 1]; non-finite coordinates read as 0. */
    double p[3][3][CHUNK + 2];
    /* Doubled area vectors of quads (k0 - 1 + j, l - 1) towards their corners 01 and 11, and of quads
     * (k0 - 1 + j, l) towards their corners 00 and 10, as [axis][j]; 0 for quads outside the grid. */
    double lower01[3][CHUNK + 1];
    double lower11[3][CHUNK + 1];
    double upper00[3][CHUNK + 1];
    double upper10[3][CHUNK + 1];
    /* Unit normal and tangent in drape space; slow[i] marks the nodes the scalar path redoes. */
    double normal[3][CHUNK];
    double tangent[3][CHUNK];
    unsigned char slow[CHUNK];
    /* One attribute in engine space, as [component][i]; the colours (RGBA) kept for both copies. */
    double engine[4][CHUNK];
    double color[4][CHUNK];
} row_chunk;

/* ---- Loading -------------------------------------------------------------------------------- */

static inline double finite_or_zero(double value)
{
    return fabs(value) <= DBL_MAX ? value : 0.0;
}

/* Fills p[slot] with row `row` at columns k0 - 1 .. k0 + count, clamped to [0, m - 1]. Returns the
 * number of non-finite coordinates among the chunk's own nodes (not the clamped neighbours). */
static uint32_t load_row(row_chunk* chunk, int slot, const drape_real* positions, int32_t m, int32_t row,
                         int32_t k0, size_t count)
{
    const drape_real* base = positions + 3u * (size_t)m * (size_t)row;
    double* restrict x = chunk->p[slot][0];
    double* restrict y = chunk->p[slot][1];
    double* restrict z = chunk->p[slot][2];
    const drape_real* own = base + 3u * (size_t)k0;
    uint32_t nonfinite = 0;
    for (size_t i = 0; i < count; ++i) {
        double cx = (double)own[3u * i];
        double cy = (double)own[3u * i + 1u];
        double cz = (double)own[3u * i + 2u];
        nonfinite += (uint32_t)!(fabs(cx) <= DBL_MAX) + (uint32_t)!(fabs(cy) <= DBL_MAX) +
                     (uint32_t)!(fabs(cz) <= DBL_MAX);
        x[i + 1u] = finite_or_zero(cx);
        y[i + 1u] = finite_or_zero(cy);
        z[i + 1u] = finite_or_zero(cz);
    }
    size_t before = (size_t)(k0 > 0 ? k0 - 1 : 0);
    size_t after = (size_t)k0 + count < (size_t)m ? (size_t)k0 + count : (size_t)m - 1u;
    x[0] = finite_or_zero((double)base[3u * before]);
    y[0] = finite_or_zero((double)base[3u * before + 1u]);
    z[0] = finite_or_zero((double)base[3u * before + 2u]);
    x[count + 1u] = finite_or_zero((double)base[3u * after]);
    y[count + 1u] = finite_or_zero((double)base[3u * after + 1u]);
    z[count + 1u] = finite_or_zero((double)base[3u * after + 2u]);
    return nonfinite;
}

/* ---- Quads ---------------------------------------------------------------------------------- */

/* The triangles of quad (qk, ql) with corners 00 = [qk, ql], 10, 01, 11 are oriented so that their
 * area vectors point along a1 x a2. A corner's share is the doubled area vector of the triangles
 * that contain it: where the corner is on the quad's diagonal it is in both triangles, whose sum
 * is the cross product of the diagonals D = (p11 - p00) x (p01 - p10).
 *   forward (00, 10, 11) + (00, 11, 01): 00, 11: D; 10: (p10 - p00) x (p11 - p00); 01: (p11 - p00) x (p01 - p00)
 *   backward (00, 10, 01) + (10, 11, 01): 10, 01: D; 00: (p10 - p00) x (p01 - p00); 11: (p11 - p10) x (p01 - p10)
 * quad_shares() computes the shares of the two corners on one row of the quad, for quads
 * j = 0 .. quads - 1 whose corner 00 is p0[.][j] and corner 01 is p1[.][j]; top selects the corners
 * on the quad's row 1 (01, 11) instead of its row 0 (00, 10). */
static VERTEX_INLINE void quad_shares(double (*restrict left)[CHUNK + 1], double (*restrict right)[CHUNK + 1],
                                      const double (*p0)[CHUNK + 2], const double (*p1)[CHUNK + 2], size_t quads,
                                      int32_t diagonal, int32_t qk0, int32_t ql, int top)
{
    for (size_t j = 0; j < quads; ++j) {
        double p00x = p0[0][j], p00y = p0[1][j], p00z = p0[2][j];
        double p10x = p0[0][j + 1u], p10y = p0[1][j + 1u], p10z = p0[2][j + 1u];
        double p01x = p1[0][j], p01y = p1[1][j], p01z = p1[2][j];
        double p11x = p1[0][j + 1u], p11y = p1[1][j + 1u], p11z = p1[2][j + 1u];
        /* e = p11 - p00 and f = p01 - p10, the diagonals. */
        double ex = p11x - p00x, ey = p11y - p00y, ez = p11z - p00z;
        double fx = p01x - p10x, fy = p01y - p10y, fz = p01z - p10z;
        double dx = ey * fz - ez * fy, dy = ez * fx - ex * fz, dz = ex * fy - ey * fx;
        /* The other triangle's share: forward and backward, with the edges a, b of its cross product a x b. */
        double ax, ay, az, bx, by, bz;
        int forward = drape_vx_quad_forward(diagonal, qk0 + (int32_t)j, ql);
        if (top) {
            /* forward 01: (p11 - p00) x (p01 - p00); backward 11: (p11 - p10) x (p01 - p10). */
            ax = forward ? ex : p11x - p10x;
            ay = forward ? ey : p11y - p10y;
            az = forward ? ez : p11z - p10z;
            bx = forward ? p01x - p00x : fx;
            by = forward ? p01y - p00y : fy;
            bz = forward ? p01z - p00z : fz;
        } else {
            /* forward 10: (p10 - p00) x (p11 - p00); backward 00: (p10 - p00) x (p01 - p00). */
            ax = p10x - p00x;
            ay = p10y - p00y;
            az = p10z - p00z;
            bx = forward ? ex : p01x - p00x;
            by = forward ? ey : p01y - p00y;
            bz = forward ? ez : p01z - p00z;
        }
        double ox = ay * bz - az * by, oy = az * bx - ax * bz, oz = ax * by - ay * bx;
        /* Row 1: left = 01, right = 11; row 0: left = 00, right = 10. D goes to 11 and 00 when forward. */
        int d_right = top ? forward : !forward;
        left[0][j] = d_right ? ox : dx;
        left[1][j] = d_right ? oy : dy;
        left[2][j] = d_right ? oz : dz;
        right[0][j] = d_right ? dx : ox;
        right[1][j] = d_right ? dy : oy;
        right[2][j] = d_right ? dz : oz;
    }
}

/* The shares of quad row ql towards node row ql + 1 (top: 01, 11) or ql (00, 10), with one
 * specialised copy per diagonal mode so that the choice leaves the loop. */
static void quad_row(double (*left)[CHUNK + 1], double (*right)[CHUNK + 1], const double (*p0)[CHUNK + 2],
                     const double (*p1)[CHUNK + 2], size_t quads, int32_t diagonal, int32_t qk0, int32_t ql, int top)
{
    if (diagonal == DRAPE_VERTEX_DIAGONAL_FORWARD) {
        quad_shares(left, right, p0, p1, quads, DRAPE_VERTEX_DIAGONAL_FORWARD, qk0, ql, top);
    } else if (diagonal == DRAPE_VERTEX_DIAGONAL_BACKWARD) {
        quad_shares(left, right, p0, p1, quads, DRAPE_VERTEX_DIAGONAL_BACKWARD, qk0, ql, top);
    } else {
        quad_shares(left, right, p0, p1, quads, DRAPE_VERTEX_DIAGONAL_ALTERNATE, qk0, ql, top);
    }
}

static void zero_shares(double (*share)[CHUNK + 1], size_t j_begin, size_t j_end)
{
    for (int a = 0; a < 3; ++a) {
        for (size_t j = j_begin; j < j_end; ++j) {
            share[a][j] = 0.0;
        }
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

/* The sum of node i's four quad shares, lower row first, left quad first; a quad outside the grid
 * adds +0, which changes nothing, since the sum starts at +0 and so is never -0. */
static inline double share_sum(const row_chunk* chunk, int a, size_t i)
{
    return 0.0 + chunk->lower11[a][i] + chunk->lower01[a][i + 1u] + chunk->upper10[a][i] + chunk->upper00[a][i + 1u];
}

/* Normals and tangents of the chunk's nodes; returns the number of fallback frames. */
static uint32_t chunk_frames(row_chunk* chunk, size_t count)
{
    const double (*p)[3][CHUNK + 2] = (const double (*)[3][CHUNK + 2])chunk->p;
    double* restrict nx_out = chunk->normal[0];
    double* restrict ny_out = chunk->normal[1];
    double* restrict nz_out = chunk->normal[2];
    double* restrict tx_out = chunk->tangent[0];
    double* restrict ty_out = chunk->tangent[1];
    double* restrict tz_out = chunk->tangent[2];
    unsigned char* restrict slow = chunk->slow;
    for (size_t i = 0; i < count; ++i) {
        double nx = share_sum(chunk, 0, i), ny = share_sum(chunk, 1, i), nz = share_sum(chunk, 2, i);
        double ax = p[1][0][i + 2u] - p[1][0][i];
        double ay = p[1][1][i + 2u] - p[1][1][i];
        double az = p[1][2][i + 2u] - p[1][2][i];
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
        slow[i] = (unsigned char)!(square_in_range(normal_square) & square_in_range(tangent_square));
    }
    uint32_t fallbacks = 0;
    for (size_t i = 0; i < count; ++i) {
        if (slow[i]) {
            vec3 sum = vec3_make(share_sum(chunk, 0, i), share_sum(chunk, 1, i), share_sum(chunk, 2, i));
            vec3 along_k = vec3_make(p[1][0][i + 2u] - p[1][0][i], p[1][1][i + 2u] - p[1][1][i],
                                     p[1][2][i + 2u] - p[1][2][i]);
            vec3 along_l = vec3_make(p[2][0][i + 1u] - p[0][0][i + 1u], p[2][1][i + 1u] - p[0][1][i + 1u],
                                     p[2][2][i + 1u] - p[0][2][i + 1u]);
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

/* ---- Engine space and output ---------------------------------------------------------------- */

/* engine[e] = factor[e] drape[axis[e]] + 0: the signed permutation of the axes, times a scale. The
 * product is the one the per-node definition rounds (scale (sign v) = (sign scale) v, exactly), and
 * adding +0 turns a -0 into +0, so that equal inputs give equal bytes. */
static void to_engine(row_chunk* chunk, const vertex_plan* plan, const double* const drape[3], double scale,
                      size_t count)
{
    for (int e = 0; e < 3; ++e) {
        const double* restrict in = drape[plan->axis[e]];
        double* restrict out = chunk->engine[e];
        double factor = plan->axis_sign[e] * scale;
        for (size_t i = 0; i < count; ++i) {
            out[i] = factor * in[i] + 0.0;
        }
    }
}

/* Writes components [0, components) of an attribute from chunk->engine (sign times it for the first
 * `signed_components`), then the constant w for a fourth component. */
static void put_attribute(const vertex_attr* attr, const row_chunk* chunk, size_t count, unsigned char* first,
                          size_t vertex_stride, double sign, uint32_t signed_components, double w,
                          uint32_t* clamped)
{
    size_t size = attr->bytes / attr->components;
    unsigned char* out = first + attr->offset;
    uint32_t streamed = attr->components < 3u ? attr->components : 3u;
    for (uint32_t c = 0; c < streamed; ++c) {
        drape_vx_encode(attr->format, chunk->engine[c], c < signed_components ? sign : 1.0, count, out + c * size,
                        vertex_stride, clamped);
    }
    if (attr->components == 4u) {
        drape_vx_encode_constant(attr->format, w, count, out + 3u * size, vertex_stride, clamped);
    }
}

/* Writes nodes [k0, k0 + count) of row l, whose frames are in chunk (when the plan needs them).
 * first is the first vertex of node [k0, l]. */
static void chunk_output(const vertex_plan* plan, row_chunk* chunk, const drape_real* colors, int32_t k0,
                         int32_t l, double v, size_t count, unsigned char* first, vertex_counts* counts)
{
    const vertex_attr* attr = plan->attr;
    size_t vertex_stride = (size_t)plan->stride * plan->copies;
    for (uint32_t copy = 0; copy < plan->copies; ++copy) {
        unsigned char* out = first + (size_t)copy * plan->stride;
        /* The back copy faces the other way: normal negated, tangent w (handedness) negated. */
        double back = copy == 1u ? -1.0 : 1.0;
        if (attr[ATTR_POSITION].format) {
            const double* const drape[3] = {chunk->p[1][0] + 1, chunk->p[1][1] + 1, chunk->p[1][2] + 1};
            to_engine(chunk, plan, drape, plan->unit_scale, count);
            put_attribute(&attr[ATTR_POSITION], chunk, count, out, vertex_stride, 1.0, 0u, 1.0, &counts->clamped);
        }
        if (attr[ATTR_NORMAL].format) {
            const double* const drape[3] = {chunk->normal[0], chunk->normal[1], chunk->normal[2]};
            to_engine(chunk, plan, drape, 1.0, count);
            put_attribute(&attr[ATTR_NORMAL], chunk, count, out, vertex_stride, back, 3u, 0.0, &counts->clamped);
        }
        if (attr[ATTR_TANGENT].format) {
            const double* const drape[3] = {chunk->tangent[0], chunk->tangent[1], chunk->tangent[2]};
            to_engine(chunk, plan, drape, plan->tangent_direction, count);
            put_attribute(&attr[ATTR_TANGENT], chunk, count, out, vertex_stride, 1.0, 0u, back * plan->handedness,
                          &counts->clamped);
        }
        if (attr[ATTR_UV].format) {
            double u_step = plan->uv_scale[0] / (double)(plan->m - 1);
            double* restrict u = chunk->engine[0];
            for (size_t i = 0; i < count; ++i) {
                u[i] = plan->uv_offset[0] + u_step * (double)(k0 + (int32_t)i);
            }
            size_t size = attr[ATTR_UV].bytes / 2u;
            unsigned char* uv_out = out + attr[ATTR_UV].offset;
            drape_vx_encode(attr[ATTR_UV].format, u, 1.0, count, uv_out, vertex_stride, &counts->clamped);
            drape_vx_encode_constant(attr[ATTR_UV].format, v, count, uv_out + size, vertex_stride, &counts->clamped);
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
            size_t size = attr[ATTR_COLOR].bytes / attr[ATTR_COLOR].components;
            for (uint32_t c = 0; c < attr[ATTR_COLOR].components; ++c) {
                drape_vx_encode(attr[ATTR_COLOR].format, chunk->color[c], 1.0, count,
                                out + attr[ATTR_COLOR].offset + c * size, vertex_stride, &counts->clamped);
            }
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
    for (int32_t l = row_begin; l < row_end; ++l) {
        double v = plan->uv_offset[1] + v_step * (double)l;
        if (plan->uv_top_left) {
            v = 1.0 - v;
        }
        int32_t below = l > 0 ? l - 1 : 0;
        int32_t above = l + 1 < n ? l + 1 : n - 1;
        for (int32_t k0 = 0; k0 < m; k0 += CHUNK) {
            size_t count = (size_t)(m - k0 < CHUNK ? m - k0 : CHUNK);
            counts->nonfinite += load_row(&chunk, 1, positions, m, l, k0, count);
            if (plan->needs_frame) {
                (void)load_row(&chunk, 0, positions, m, below, k0, count);
                (void)load_row(&chunk, 2, positions, m, above, k0, count);
                const double (*p)[3][CHUNK + 2] = (const double (*)[3][CHUNK + 2])chunk.p;
                /* Quads k0 - 1 + j for j = 0 .. count; those left of column 0 or right of column m - 2 are 0. */
                size_t quads = count + 1u;
                size_t j_begin = k0 == 0 ? 1u : 0u;
                size_t j_end = (size_t)k0 + count == (size_t)m ? count : quads;
                if (l > 0) {
                    quad_row(chunk.lower01, chunk.lower11, p[0], p[1], quads, plan->diagonal, k0 - 1, l - 1, 1);
                    zero_shares(chunk.lower01, 0u, j_begin);
                    zero_shares(chunk.lower01, j_end, quads);
                    zero_shares(chunk.lower11, 0u, j_begin);
                    zero_shares(chunk.lower11, j_end, quads);
                } else {
                    zero_shares(chunk.lower01, 0u, quads);
                    zero_shares(chunk.lower11, 0u, quads);
                }
                if (l < n - 1) {
                    quad_row(chunk.upper00, chunk.upper10, p[1], p[2], quads, plan->diagonal, k0 - 1, l, 0);
                    zero_shares(chunk.upper00, 0u, j_begin);
                    zero_shares(chunk.upper00, j_end, quads);
                    zero_shares(chunk.upper10, 0u, j_begin);
                    zero_shares(chunk.upper10, j_end, quads);
                } else {
                    zero_shares(chunk.upper00, 0u, quads);
                    zero_shares(chunk.upper10, 0u, quads);
                }
                counts->fallbacks += chunk_frames(&chunk, count);
            }
            size_t node = (size_t)k0 + (size_t)m * (size_t)l;
            unsigned char* first = vertices + node * plan->copies * plan->stride;
            chunk_output(plan, &chunk, colors, k0, l, v, count, first, counts);
        }
    }
}
