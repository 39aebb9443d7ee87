/* Test helper, independent of the core's code: counts the pairs of triangles of an m x n grid
 * (each quad [k..k+1] x [l..l+1] split along [k, l]-[k+1, l+1], like the vertex adapter's default
 * and the OBJ export) that share no node and whose interiors cross, and measures how close nodes
 * come to the triangles around other nodes.
 *
 * A crossing: an edge of one triangle passes through the interior of the other, i.e. its two ends
 * lie strictly on opposite sides of the other's plane and the three orientations of the edge's
 * line against the other's edges agree strictly. Each orientation is a 3 x 3 determinant in double
 * whose sign is taken only when Shewchuk's static error bound certifies it (with float positions
 * the differences are exact in double); a determinant within the bound is a touching, not a
 * crossing. Broad phase: a hash grid of the triangles' boxes (malloc'd, test code). */
#ifndef DRAPE_TEST_CROSSINGS_H
#define DRAPE_TEST_CROSSINGS_H

#include <drape/drape.h>

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct crossing_report {
    long crossings;        ///< triangle pairs sharing no node whose interiors cross
    double min_distance;   ///< smallest distance of a node to a triangle with no vertex in its 3 x 3 grid block
    long close_nodes;      ///< nodes within close_limit of such a triangle
} crossing_report;

/* Sign of det[a - d, b - d, c - d]: +1, -1, or 0 when the bound cannot certify it. */
static inline int crossing_orient(const double a[3], const double b[3], const double c[3], const double d[3])
{
    const double adx = a[0] - d[0], ady = a[1] - d[1], adz = a[2] - d[2];
    const double bdx = b[0] - d[0], bdy = b[1] - d[1], bdz = b[2] - d[2];
    const double cdx = c[0] - d[0], cdy = c[1] - d[1], cdz = c[2] - d[2];
    const double m1 = bdx * cdy - cdx * bdy, m2 = cdx * ady - adx * cdy, m3 = adx * bdy - bdx * ady;
    const double det = adz * m1 + bdz * m2 + cdz * m3;
    const double permanent = (fabs(bdx * cdy) + fabs(cdx * bdy)) * fabs(adz) +
                             (fabs(cdx * ady) + fabs(adx * cdy)) * fabs(bdz) +
                             (fabs(adx * bdy) + fabs(bdx * ady)) * fabs(cdz);
    const double eps = 1.1102230246251565e-16;
    const double bound = (7.0 + 56.0 * eps) * eps * permanent;
    if (det > bound) return 1;
    if (det < -bound) return -1;
    return 0;
}

/* 1 if the open segment pq passes through the open triangle abc. */
static inline int crossing_segment_triangle(const double p[3], const double q[3], const double a[3], const double b[3],
                                            const double c[3])
{
    const int sp = crossing_orient(a, b, c, p), sq = crossing_orient(a, b, c, q);
    if (sp == 0 || sq == 0 || sp == sq) return 0;
    const int s1 = crossing_orient(p, q, a, b), s2 = crossing_orient(p, q, b, c), s3 = crossing_orient(p, q, c, a);
    return s1 != 0 && s1 == s2 && s2 == s3;
}

static inline double crossing_point_triangle(const double p[3], const double a[3], const double b[3], const double c[3])
{
    /* Closest point by projection onto the plane, else onto the edges. */
    double ab[3], ac[3], ap[3], nrm[3];
    for (int i = 0; i < 3; ++i) ab[i] = b[i] - a[i], ac[i] = c[i] - a[i], ap[i] = p[i] - a[i];
    nrm[0] = ab[1] * ac[2] - ab[2] * ac[1];
    nrm[1] = ab[2] * ac[0] - ab[0] * ac[2];
    nrm[2] = ab[0] * ac[1] - ab[1] * ac[0];
    const double nn = nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2];
    double best = INFINITY;
    if (nn > 0) {
        const double t = (ap[0] * nrm[0] + ap[1] * nrm[1] + ap[2] * nrm[2]) / nn;
        double x[3];
        for (int i = 0; i < 3; ++i) x[i] = p[i] - t * nrm[i];
        const double* v[3] = {a, b, c};
        int inside = 1;
        for (int e = 0; e < 3; ++e) {
            const double* u = v[e];
            const double* w = v[(e + 1) % 3];
            double uw[3], ux[3], cr[3];
            for (int i = 0; i < 3; ++i) uw[i] = w[i] - u[i], ux[i] = x[i] - u[i];
            cr[0] = uw[1] * ux[2] - uw[2] * ux[1];
            cr[1] = uw[2] * ux[0] - uw[0] * ux[2];
            cr[2] = uw[0] * ux[1] - uw[1] * ux[0];
            if (cr[0] * nrm[0] + cr[1] * nrm[1] + cr[2] * nrm[2] < 0) inside = 0;
        }
        if (inside) return fabs(t) * sqrt(nn);
    }
    const double* v[3] = {a, b, c};
    for (int e = 0; e < 3; ++e) {
        const double* u = v[e];
        const double* w = v[(e + 1) % 3];
        double uw[3], up[3];
        for (int i = 0; i < 3; ++i) uw[i] = w[i] - u[i], up[i] = p[i] - u[i];
        const double ll = uw[0] * uw[0] + uw[1] * uw[1] + uw[2] * uw[2];
        double t = ll > 0 ? (up[0] * uw[0] + up[1] * uw[1] + up[2] * uw[2]) / ll : 0;
        t = t < 0 ? 0 : (t > 1 ? 1 : t);
        double d2 = 0;
        for (int i = 0; i < 3; ++i) {
            const double d = up[i] - t * uw[i];
            d2 += d * d;
        }
        if (sqrt(d2) < best) best = sqrt(d2);
    }
    return best;
}

static inline void crossing_triangle(int32_t m, int32_t t, int32_t out[3])
{
    const int32_t q = t / 2, k = q % (m - 1), l = q / (m - 1), i = k + m * l;
    if (t % 2 == 0) out[0] = i, out[1] = i + 1, out[2] = i + m + 1;
    else out[0] = i, out[1] = i + m + 1, out[2] = i + m;
}

static inline int crossing_near(int32_t m, int32_t i, int32_t j)
{
    const int32_t dk = i % m - j % m, dl = i / m - j / m;
    return dk >= -1 && dk <= 1 && dl >= -1 && dl <= 1;
}

/* xyz: 3 m n reals, node i = k + m l at xyz[3 i]. Node distances are measured to triangles within
 * reach (larger reach: slower); close_limit counts the nodes closer than it to such a triangle. */
static inline crossing_report crossing_count(int32_t m, int32_t n, const drape_real* xyz, double reach, double close_limit)
{
    crossing_report report = {0, INFINITY, 0};
    const int32_t tris = 2 * (m - 1) * (n - 1), count = m * n;
    double* box = (double*)malloc(sizeof(double) * 6 * (size_t)tris);
    int32_t* head = NULL;
    int32_t* next = (int32_t*)malloc(sizeof(int32_t) * (size_t)tris);
    int64_t* key = (int64_t*)malloc(sizeof(int64_t) * 3 * (size_t)tris);
    double* node_best = (double*)malloc(sizeof(double) * (size_t)count);
    uint32_t buckets = 1;
    while (buckets < (uint32_t)tris * 2) buckets *= 2;
    head = (int32_t*)malloc(sizeof(int32_t) * buckets);
    for (int32_t i = 0; i < count; ++i) node_best[i] = INFINITY;
    double cube = 0;
    for (int32_t t = 0; t < tris; ++t) {
        int32_t id[3];
        crossing_triangle(m, t, id);
        for (int a = 0; a < 3; ++a) {
            double lo = INFINITY, hi = -INFINITY;
            for (int j = 0; j < 3; ++j) {
                const double v = (double)xyz[3 * id[j] + a];
                lo = v < lo ? v : lo;
                hi = v > hi ? v : hi;
            }
            box[6 * t + a] = lo - reach / 2;
            box[6 * t + 3 + a] = hi + reach / 2;
            if (hi - lo + reach > cube) cube = hi - lo + reach;
        }
    }
    if (!(cube > 0)) cube = 1;
    for (uint32_t b = 0; b < buckets; ++b) head[b] = -1;
    for (int32_t t = 0; t < tris; ++t) {
        for (int a = 0; a < 3; ++a) key[3 * t + a] = (int64_t)floor(box[6 * t + a] / cube);
        const uint64_t h = ((uint64_t)key[3 * t] * 73856093u) ^ ((uint64_t)key[3 * t + 1] * 19349663u) ^
                           ((uint64_t)key[3 * t + 2] * 83492791u);
        const uint32_t b = (uint32_t)(h & (buckets - 1));
        next[t] = head[b];
        head[b] = t;
    }
    for (int32_t t = 0; t < tris; ++t) {
        int64_t lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = (int64_t)floor((box[6 * t + a] - cube) / cube);
            hi[a] = (int64_t)floor(box[6 * t + 3 + a] / cube);
        }
        int32_t ti[3];
        crossing_triangle(m, t, ti);
        double tp[3][3];
        for (int j = 0; j < 3; ++j)
            for (int a = 0; a < 3; ++a) tp[j][a] = (double)xyz[3 * ti[j] + a];
        for (int64_t z = lo[2]; z <= hi[2]; ++z)
            for (int64_t y = lo[1]; y <= hi[1]; ++y)
                for (int64_t x = lo[0]; x <= hi[0]; ++x) {
                    const uint64_t h = ((uint64_t)x * 73856093u) ^ ((uint64_t)y * 19349663u) ^ ((uint64_t)z * 83492791u);
                    for (int32_t u = head[h & (buckets - 1)]; u >= 0; u = next[u]) {
                        if (u <= t || key[3 * u] != x || key[3 * u + 1] != y || key[3 * u + 2] != z) continue;
                        int overlap = 1;
                        for (int a = 0; a < 3; ++a)
                            if (box[6 * t + a] > box[6 * u + 3 + a] || box[6 * u + a] > box[6 * t + 3 + a]) overlap = 0;
                        if (!overlap) continue;
                        int32_t ui[3];
                        crossing_triangle(m, u, ui);
                        double up[3][3];
                        for (int j = 0; j < 3; ++j)
                            for (int a = 0; a < 3; ++a) up[j][a] = (double)xyz[3 * ui[j] + a];
                        int shared = 0;
                        for (int i = 0; i < 3; ++i)
                            for (int j = 0; j < 3; ++j) shared |= ti[i] == ui[j];
                        if (!shared) {
                            int crossing = 0;
                            for (int e = 0; e < 3 && !crossing; ++e)
                                crossing = crossing_segment_triangle(tp[e], tp[(e + 1) % 3], up[0], up[1], up[2]) ||
                                           crossing_segment_triangle(up[e], up[(e + 1) % 3], tp[0], tp[1], tp[2]);
                            report.crossings += crossing;
                        }
                        /* Node distances both ways, to triangles away from the node's 3 x 3 block. */
                        for (int side = 0; side < 2; ++side) {
                            const int32_t* nodes = side ? ui : ti;
                            const int32_t* other = side ? ti : ui;
                            double(*op)[3] = side ? tp : up;
                            double(*np)[3] = side ? up : tp;
                            for (int j = 0; j < 3; ++j) {
                                if (crossing_near(m, nodes[j], other[0]) || crossing_near(m, nodes[j], other[1]) ||
                                    crossing_near(m, nodes[j], other[2]))
                                    continue;
                                const double d = crossing_point_triangle(np[j], op[0], op[1], op[2]);
                                if (d < node_best[nodes[j]]) node_best[nodes[j]] = d;
                            }
                        }
                    }
                }
    }
    for (int32_t i = 0; i < count; ++i) {
        if (node_best[i] < report.min_distance) report.min_distance = node_best[i];
        if (node_best[i] < close_limit) report.close_nodes += 1;
    }
    free(box);
    free(head);
    free(next);
    free(key);
    free(node_best);
    return report;
}

#endif
