/* Self-collision: broad phase, proximity with friction, and the fail-safe (src/self_collision.h). */
#include "self_collision.h"

#include "check.h"
#include "constraints.h"
#include "contact.h"
#include "geometry.h"
#include "log.h"
#include "scheme.h"

#include <math.h>
#include <string.h>

/* ---- the pass's state ---- */

/// Most levels of the patch hierarchy: a side of 65536 nodes has 16384 patches of 4, 15 halvings.
#define SELF_MAX_LEVELS 20
/// The traversal's stack: each level pushes at most 16 pairs while deeper ones are pending.
#define SELF_STACK (16 * SELF_MAX_LEVELS + 16)

typedef struct self_pass {
    surface* s;
    const drape_real *x0, *y0, *z0; ///< positions at the start of the step (the guard's backup)
    drape_real distance;            ///< the self-collision distance
    drape_real friction;
    int verlet;                     ///< Verlet's half-step velocity changes with v
    int32_t contacts;
    int flagged_only;               ///< later proximity passes: only cells flagged by a contact
    double tolerance;               ///< fail-safe: distance below which triangles count as meeting
    int32_t crossings;              ///< fail-safe: intersecting pairs found in the current round
    int cones;                      ///< 1: flat regions are not tested (the proximity); 0: every box pair (the fail-safe)
    int32_t levels;                 ///< of the hierarchy; level 0 holds the patches
    int32_t width[SELF_MAX_LEVELS], height[SELF_MAX_LEVELS], offset[SELF_MAX_LEVELS];
    int64_t work;                   ///< of the current phase (proximity or fail-safe), in box tests
    int64_t budget;                 ///< most work a phase may take: SELF_WORK_PER_NODE per node
    int exhausted;                  ///< the current phase ran out of budget and stopped
} self_pass;

typedef void cell_pair_fn(self_pass* P, int32_t a, int32_t b);

/* ---- broad phase: a grid-aligned hierarchy of patches ---- */

/* Cell [k, l] (every node owns one) bounds its quad's nodes (fewer on the last row and column) at
 * the start and at the end of the step, grown by pad, and keeps its two triangles' unit normals
 * at the end (0 for a degenerate triangle or a border cell). */
static void build_boxes(const self_pass* P, drape_real pad)
{
    surface* s = P->s;
    surface_self_scratch* h = &s->self;
    const int32_t m = s->m, n = s->n;
    for (int32_t l = 0; l < n; ++l) {
        for (int32_t k = 0; k < m; ++k) {
            const int32_t i = k + m * l;
            const int32_t dk = k < m - 1 ? 1 : 0, dl = l < n - 1 ? m : 0;
            const int32_t nodes[4] = {i, i + dk, i + dl, i + dk + dl};
            drape_real lo[3] = {REAL_MAX, REAL_MAX, REAL_MAX}, hi[3] = {-REAL_MAX, -REAL_MAX, -REAL_MAX};
            drape_real p[4][3];
            for (int c = 0; c < 4; ++c) {
                const int32_t j = nodes[c];
                const drape_real q[6] = {s->x[j], s->y[j], s->z[j], P->x0[j], P->y0[j], P->z0[j]};
                for (int a = 0; a < 3; ++a) p[c][a] = q[a];
                for (int t = 0; t < 2; ++t)
                    for (int a = 0; a < 3; ++a) {
                        lo[a] = q[3 * t + a] < lo[a] ? q[3 * t + a] : lo[a];
                        hi[a] = q[3 * t + a] > hi[a] ? q[3 * t + a] : hi[a];
                    }
            }
            for (int a = 0; a < 3; ++a) {
                h->box[a][i] = lo[a] - pad;
                h->box[3 + a][i] = hi[a] + pad;
            }
            /* Triangles [0, 1, 3] and [0, 3, 2] of the quad's corners (node, +k, +l, +k+l). */
            for (int t = 0; t < 2; ++t) {
                drape_real e1[3], e2[3], c[3];
                const int32_t second = t == 0 ? 1 : 3, third = t == 0 ? 3 : 2;
                for (int a = 0; a < 3; ++a) {
                    e1[a] = p[second][a] - p[0][a];
                    e2[a] = p[third][a] - p[0][a];
                }
                c[0] = e1[1] * e2[2] - e1[2] * e2[1];
                c[1] = e1[2] * e2[0] - e1[0] * e2[2];
                c[2] = e1[0] * e2[1] - e1[1] * e2[0];
                const drape_real length2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
                const drape_real inv = dk && dl && length2 > REAL_MIN ? 1 / real_sqrt(length2) : 0;
                for (int a = 0; a < 3; ++a) h->normal[3 * t + a][i] = c[a] * inv;
            }
        }
    }
}

static int boxes_overlap(const surface* s, int32_t a, int32_t b)
{
    for (int c = 0; c < 3; ++c)
        if (s->self.box[c][a] > s->self.box[3 + c][b] || s->self.box[c][b] > s->self.box[3 + c][a]) return 0;
    return 1;
}

/* The angle between unit vectors (or 0-length ones: then pi, nothing is known). */
static drape_real angle_between(const drape_real a[3], const drape_real b[3])
{
    const drape_real c[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    const drape_real cosine = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    const drape_real sine = real_sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    return !(sine > 0) && !(cosine > 0) ? (drape_real)SELF_NO_CONE : (drape_real)atan2((double)sine, (double)cosine);
}

static void normalize_or_zero(drape_real v[3])
{
    const drape_real length2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    const drape_real inv = length2 > REAL_MIN ? 1 / real_sqrt(length2) : 0;
    for (int a = 0; a < 3; ++a) v[a] *= inv;
}

/* Levels of the hierarchy over the patches of SELF_PATCH x SELF_PATCH cells: level 0 has
 * ceil(m / SELF_PATCH) x ceil(n / SELF_PATCH) patches, each level above halves both (rounding up)
 * down to one node. Nodes of a level are stored row by row after those of the levels below. */
static void plan_levels(self_pass* P)
{
    const surface* s = P->s;
    int32_t w = (s->m + SELF_PATCH - 1) / SELF_PATCH, hgt = (s->n + SELF_PATCH - 1) / SELF_PATCH, offset = 0;
    P->levels = 0;
    for (;;) {
        DRAPE_ASSERT(P->levels < SELF_MAX_LEVELS);
        P->width[P->levels] = w, P->height[P->levels] = hgt, P->offset[P->levels] = offset;
        P->levels += 1;
        offset += w * hgt;
        if (w == 1 && hgt == 1) break;
        w = (w + 1) / 2, hgt = (hgt + 1) / 2;
    }
    /* The nodes' flags sit after their cones in one array (surface.h). */
    DRAPE_ASSERT(2 * offset <= s->count);
}

/* Boxes and normal cones of the hierarchy, bottom-up: a patch's box holds its cells' boxes, its
 * cone's axis is the mean of its triangles' normals and its half-angle the largest angle from it;
 * a parent's axis is the mean of its children's, its half-angle the largest angle to one of them
 * plus that child's. A degenerate triangle makes the cone SELF_NO_CONE (never flat). */
static void refit(const self_pass* P)
{
    surface* s = P->s;
    surface_self_scratch* h = &s->self;
    const int32_t m = s->m, n = s->n;
    for (int32_t j = 0; j < P->height[0]; ++j)
        for (int32_t i = 0; i < P->width[0]; ++i) {
            const int32_t node = i + P->width[0] * j;
            const int32_t k0 = i * SELF_PATCH, l0 = j * SELF_PATCH;
            const int32_t k1 = k0 + SELF_PATCH < m ? k0 + SELF_PATCH : m, l1 = l0 + SELF_PATCH < n ? l0 + SELF_PATCH : n;
            drape_real lo[3] = {REAL_MAX, REAL_MAX, REAL_MAX}, hi[3] = {-REAL_MAX, -REAL_MAX, -REAL_MAX};
            drape_real axis[3] = {0, 0, 0};
            int degenerate = 0;
            for (int32_t l = l0; l < l1; ++l)
                for (int32_t k = k0; k < k1; ++k) {
                    const int32_t c = k + m * l;
                    for (int a = 0; a < 3; ++a) {
                        lo[a] = h->box[a][c] < lo[a] ? h->box[a][c] : lo[a];
                        hi[a] = h->box[3 + a][c] > hi[a] ? h->box[3 + a][c] : hi[a];
                    }
                    if (k == m - 1 || l == n - 1) continue; /* no triangles */
                    for (int t = 0; t < 2; ++t) {
                        const drape_real* nn[3] = {h->normal[3 * t], h->normal[3 * t + 1], h->normal[3 * t + 2]};
                        if (nn[0][c] == 0 && nn[1][c] == 0 && nn[2][c] == 0) degenerate = 1;
                        for (int a = 0; a < 3; ++a) axis[a] += nn[a][c];
                    }
                }
            normalize_or_zero(axis);
            drape_real angle = 0;
            for (int32_t l = l0; l < l1 && !degenerate; ++l)
                for (int32_t k = k0; k < k1; ++k) {
                    const int32_t c = k + m * l;
                    if (k == m - 1 || l == n - 1) continue;
                    for (int t = 0; t < 2; ++t) {
                        const drape_real nt[3] = {h->normal[3 * t][c], h->normal[3 * t + 1][c], h->normal[3 * t + 2][c]};
                        const drape_real a = angle_between(axis, nt);
                        angle = a > angle ? a : angle;
                    }
                }
            for (int a = 0; a < 3; ++a) {
                h->node_box[a][node] = lo[a];
                h->node_box[3 + a][node] = hi[a];
                h->node_axis[a][node] = axis[a];
            }
            h->node_cone[node] = degenerate ? (drape_real)SELF_NO_CONE : angle;
        }
    for (int32_t level = 1; level < P->levels; ++level)
        for (int32_t j = 0; j < P->height[level]; ++j)
            for (int32_t i = 0; i < P->width[level]; ++i) {
                const int32_t node = P->offset[level] + i + P->width[level] * j;
                int32_t child[4] = {0, 0, 0, 0}, count = 0;
                for (int32_t dj = 0; dj < 2; ++dj)
                    for (int32_t di = 0; di < 2; ++di)
                        if (2 * i + di < P->width[level - 1] && 2 * j + dj < P->height[level - 1])
                            child[count++] = P->offset[level - 1] + 2 * i + di + P->width[level - 1] * (2 * j + dj);
                drape_real axis[3] = {0, 0, 0}, angle = 0;
                for (int a = 0; a < 3; ++a) {
                    drape_real lo = REAL_MAX, hi = -REAL_MAX;
                    for (int c = 0; c < count; ++c) {
                        lo = h->node_box[a][child[c]] < lo ? h->node_box[a][child[c]] : lo;
                        hi = h->node_box[3 + a][child[c]] > hi ? h->node_box[3 + a][child[c]] : hi;
                        axis[a] += h->node_axis[a][child[c]];
                    }
                    h->node_box[a][node] = lo;
                    h->node_box[3 + a][node] = hi;
                }
                normalize_or_zero(axis);
                for (int c = 0; c < count; ++c) {
                    const drape_real ca[3] = {h->node_axis[0][child[c]], h->node_axis[1][child[c]], h->node_axis[2][child[c]]};
                    const drape_real a = angle_between(axis, ca) + h->node_cone[child[c]];
                    angle = a > angle ? a : angle;
                }
                for (int a = 0; a < 3; ++a) h->node_axis[a][node] = axis[a];
                h->node_cone[node] = angle < (drape_real)SELF_NO_CONE ? angle : (drape_real)SELF_NO_CONE;
            }
}

/* Flags of the hierarchy's nodes: 1 when a cell below took part in a contact (the later passes
 * visit only pairs of such cells). */
static void refit_flags(const self_pass* P)
{
    surface* s = P->s;
    surface_self_scratch* h = &s->self;
    drape_real* flag = h->node_cone + P->offset[P->levels - 1] + 1;
    const int32_t m = s->m, n = s->n;
    for (int32_t j = 0; j < P->height[0]; ++j)
        for (int32_t i = 0; i < P->width[0]; ++i) {
            const int32_t k0 = i * SELF_PATCH, l0 = j * SELF_PATCH;
            const int32_t k1 = k0 + SELF_PATCH < m ? k0 + SELF_PATCH : m, l1 = l0 + SELF_PATCH < n ? l0 + SELF_PATCH : n;
            int any = 0;
            for (int32_t l = l0; l < l1; ++l)
                for (int32_t k = k0; k < k1; ++k) any |= h->flag[k + m * l];
            flag[i + P->width[0] * j] = any ? 1 : 0;
        }
    for (int32_t level = 1; level < P->levels; ++level)
        for (int32_t j = 0; j < P->height[level]; ++j)
            for (int32_t i = 0; i < P->width[level]; ++i) {
                drape_real any = 0;
                for (int32_t dj = 0; dj < 2; ++dj)
                    for (int32_t di = 0; di < 2; ++di)
                        if (2 * i + di < P->width[level - 1] && 2 * j + dj < P->height[level - 1] &&
                            flag[P->offset[level - 1] + 2 * i + di + P->width[level - 1] * (2 * j + dj)] != 0)
                            any = 1;
                flag[P->offset[level] + i + P->width[level] * j] = any;
            }
}

/* A pending test of the traversal: node a against node b of one level (a == b: a against itself). */
typedef struct tree_pair {
    int32_t level, a, b;
} tree_pair;

static int nodes_overlap(const surface_self_scratch* h, int32_t a, int32_t b)
{
    for (int c = 0; c < 3; ++c)
        if (h->node_box[c][a] > h->node_box[3 + c][b] || h->node_box[c][b] > h->node_box[3 + c][a]) return 0;
    return 1;
}

/* 1 if the union of two cones stays within SELF_CONE of one axis. */
static int union_flat(const surface_self_scratch* h, int32_t a, int32_t b)
{
    const drape_real ca = h->node_cone[a], cb = h->node_cone[b];
    if (ca > (drape_real)SELF_CONE || cb > (drape_real)SELF_CONE) return 0;
    const drape_real aa[3] = {h->node_axis[0][a], h->node_axis[1][a], h->node_axis[2][a]};
    const drape_real ab[3] = {h->node_axis[0][b], h->node_axis[1][b], h->node_axis[2][b]};
    const drape_real between = angle_between(aa, ab);
    drape_real half = (between + ca + cb) / 2;
    half = half > ca ? half : ca;
    half = half > cb ? half : cb;
    return half <= (drape_real)SELF_CONE;
}

/* Node b is pushed after node a (a == b: a against itself) unless the pair has nothing to test:
 * boxes apart, in the proximity a flat region (a node, or two adjacent ones, within SELF_CONE), or
 * in the later proximity passes a node without a flagged cell. The fail-safe tests every pair of
 * overlapping boxes: a flat region cannot intersect itself unless it overlaps itself in projection
 * (compressed in its plane), which the cone alone does not rule out. */
static void push_pair(const self_pass* P, tree_pair* stack, int32_t* top, int32_t level, int32_t a, int32_t b)
{
    const surface_self_scratch* h = &P->s->self;
    const drape_real* flag = h->node_cone + P->offset[P->levels - 1] + 1;
    if (P->flagged_only && (flag[a] == 0 || flag[b] == 0)) return;
    if (a == b) {
        if (P->cones && h->node_cone[a] <= (drape_real)SELF_CONE) return;
    } else {
        if (!nodes_overlap(h, a, b)) return;
        const int32_t w = P->width[level], base = P->offset[level];
        const int32_t di = (a - base) % w - (b - base) % w, dj = (a - base) / w - (b - base) / w;
        if (P->cones && di >= -1 && di <= 1 && dj >= -1 && dj <= 1 && union_flat(h, a, b)) return;
    }
    DRAPE_ASSERT(*top < SELF_STACK);
    stack[*top].level = level, stack[*top].a = a, stack[*top].b = b;
    *top += 1;
}

/* The cells of patch node (level 0) into cells; returns how many. */
static int32_t patch_cells(const self_pass* P, int32_t node, int32_t cells[SELF_PATCH * SELF_PATCH])
{
    const surface* s = P->s;
    const int32_t i = node % P->width[0], j = node / P->width[0];
    const int32_t k0 = i * SELF_PATCH, l0 = j * SELF_PATCH;
    const int32_t k1 = k0 + SELF_PATCH < s->m ? k0 + SELF_PATCH : s->m, l1 = l0 + SELF_PATCH < s->n ? l0 + SELF_PATCH : s->n;
    int32_t count = 0;
    for (int32_t l = l0; l < l1; ++l)
        for (int32_t k = k0; k < k1; ++k) cells[count++] = k + s->m * l;
    return count;
}

/* Calls visit once for every two cells a < b whose boxes overlap and that the hierarchy does not
 * rule out, in a fixed order (a depth-first traversal from the root), so that the result does not
 * depend on threads. */
static void for_each_pair(self_pass* P, cell_pair_fn* visit)
{
    surface* s = P->s;
    tree_pair stack[SELF_STACK];
    int32_t top = 0;
    const int32_t root = P->offset[P->levels - 1];
    push_pair(P, stack, &top, P->levels - 1, root, root);
    while (top > 0) {
        const tree_pair t = stack[--top];
        if (P->work >= P->budget) {
            P->exhausted = 1;
            return;
        }
        P->work += 1;
        if (t.level == 0) {
            int32_t ca[SELF_PATCH * SELF_PATCH], cb[SELF_PATCH * SELF_PATCH];
            const int32_t na = patch_cells(P, t.a, ca), nb = t.a == t.b ? na : patch_cells(P, t.b, cb);
            const int32_t* other = t.a == t.b ? ca : cb;
            for (int32_t i = 0; i < na; ++i)
                for (int32_t j = t.a == t.b ? i + 1 : 0; j < nb; ++j) {
                    const int32_t a = ca[i], b = other[j];
                    if (P->flagged_only && (!s->self.flag[a] || !s->self.flag[b])) continue;
                    P->work += 1;
                    if (!boxes_overlap(s, a, b)) continue;
                    P->work += SELF_VISIT_WORK;
                    visit(P, a < b ? a : b, a < b ? b : a);
                }
            continue;
        }
        /* The children of a and b one level down. */
        const int32_t below = t.level - 1, w = P->width[t.level], wb = P->width[below], hb = P->height[below];
        int32_t ka[4] = {0, 0, 0, 0}, kb[4] = {0, 0, 0, 0}, na = 0, nb = 0;
        for (int side = 0; side < 2; ++side) {
            const int32_t node = (side ? t.b : t.a) - P->offset[t.level];
            const int32_t i = node % w, j = node / w;
            int32_t* out = side ? kb : ka;
            int32_t* count = side ? &nb : &na;
            for (int32_t dj = 0; dj < 2; ++dj)
                for (int32_t di = 0; di < 2; ++di)
                    if (2 * i + di < wb && 2 * j + dj < hb) out[(*count)++] = P->offset[below] + 2 * i + di + wb * (2 * j + dj);
        }
        if (t.a == t.b) {
            for (int32_t i = 0; i < na; ++i) {
                for (int32_t j = i + 1; j < na; ++j) push_pair(P, stack, &top, below, ka[i], ka[j]);
                push_pair(P, stack, &top, below, ka[i], ka[i]);
            }
        } else {
            for (int32_t i = 0; i < na; ++i)
                for (int32_t j = 0; j < nb; ++j) push_pair(P, stack, &top, below, ka[i], kb[j]);
        }
    }
}

/* ---- the features of a cell ---- */

/* Triangles of cell c = [k, l] (0 or 2) into tri[2][3]; returns how many. */
static int cell_triangles(const surface* s, int32_t c, int32_t tri[2][3])
{
    const int32_t m = s->m, k = c % m, l = c / m;
    if (k >= m - 1 || l >= s->n - 1) return 0;
    tri[0][0] = c, tri[0][1] = c + 1, tri[0][2] = c + m + 1;
    tri[1][0] = c, tri[1][1] = c + m + 1, tri[1][2] = c + m;
    return 2;
}

/* Edges of cell c (up to 3) into edge[3][2]; returns how many. */
static int cell_edges(const surface* s, int32_t c, int32_t edge[3][2])
{
    const int32_t m = s->m, k = c % m, l = c / m;
    int count = 0;
    if (k < m - 1) edge[count][0] = c, edge[count][1] = c + 1, ++count;
    if (l < s->n - 1) edge[count][0] = c, edge[count][1] = c + m, ++count;
    if (k < m - 1 && l < s->n - 1) edge[count][0] = c, edge[count][1] = c + m + 1, ++count;
    return count;
}

/* 1 if nodes i and j lie in each other's 3 x 3 grid neighbourhood (or are the same). */
static int grid_near(int32_t m, int32_t i, int32_t j)
{
    const int32_t dk = i % m - j % m, dl = i / m - j / m;
    return dk >= -1 && dk <= 1 && dl >= -1 && dl <= 1;
}

/* ---- proximity ---- */

static void load(const drape_real* x, const drape_real* y, const drape_real* z, int32_t i, drape_real p[3])
{
    p[0] = x[i];
    p[1] = y[i];
    p[2] = z[i];
}

/* Closest point of triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5) as the
 * barycentric weights w of a, b, c. */
static void closest_on_triangle(const drape_real p[3], const drape_real a[3], const drape_real b[3],
                                const drape_real c[3], drape_real w[3])
{
    drape_real ab[3], ac[3], ap[3], bp[3], cp[3];
    for (int i = 0; i < 3; ++i) {
        ab[i] = b[i] - a[i];
        ac[i] = c[i] - a[i];
        ap[i] = p[i] - a[i];
        bp[i] = p[i] - b[i];
        cp[i] = p[i] - c[i];
    }
    w[0] = 1, w[1] = 0, w[2] = 0;
    const drape_real d1 = dot3(ab, ap), d2 = dot3(ac, ap);
    if (d1 <= 0 && d2 <= 0) return;
    const drape_real d3 = dot3(ab, bp), d4 = dot3(ac, bp);
    if (d3 >= 0 && d4 <= d3) {
        w[0] = 0, w[1] = 1;
        return;
    }
    const drape_real vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        const drape_real v = d1 - d3 > 0 ? d1 / (d1 - d3) : 0;
        w[0] = 1 - v, w[1] = v;
        return;
    }
    const drape_real d5 = dot3(ab, cp), d6 = dot3(ac, cp);
    if (d6 >= 0 && d5 <= d6) {
        w[0] = 0, w[2] = 1;
        return;
    }
    const drape_real vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        const drape_real t = d2 - d6 > 0 ? d2 / (d2 - d6) : 0;
        w[0] = 1 - t, w[2] = t;
        return;
    }
    const drape_real va = d3 * d6 - d5 * d4;
    if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
        const drape_real sum = (d4 - d3) + (d5 - d6);
        const drape_real t = sum > 0 ? (d4 - d3) / sum : 0;
        w[0] = 0, w[1] = 1 - t, w[2] = t;
        return;
    }
    const drape_real total = va + vb + vc;
    if (!(total > 0)) return;
    const drape_real v = vb / total, u = vc / total;
    w[0] = 1 - v - u, w[1] = v, w[2] = u;
}

static drape_real clamp01(drape_real t) { return t < 0 ? 0 : (t > 1 ? 1 : t); }

/* Closest points of segments p1 q1 and p2 q2 (Ericson 5.1.9): p1 + s (q1 - p1), p2 + t (q2 - p2). */
static void closest_on_segments(const drape_real p1[3], const drape_real q1[3], const drape_real p2[3],
                                const drape_real q2[3], drape_real* s_out, drape_real* t_out)
{
    drape_real d1[3], d2[3], r[3];
    for (int i = 0; i < 3; ++i) {
        d1[i] = q1[i] - p1[i];
        d2[i] = q2[i] - p2[i];
        r[i] = p1[i] - p2[i];
    }
    const drape_real a = dot3(d1, d1), e = dot3(d2, d2), f = dot3(d2, r);
    drape_real s = 0, t = 0;
    if (a <= REAL_MIN || e <= REAL_MIN) {
        *s_out = 0, *t_out = 0; /* a degenerate edge: node-triangle covers it */
        return;
    }
    const drape_real c = dot3(d1, r), b = dot3(d1, d2), denom = a * e - b * b;
    s = denom > 0 ? clamp01((b * f - c * e) / denom) : 0;
    t = (b * s + f) / e;
    if (t < 0) {
        t = 0;
        s = clamp01(-c / a);
    } else if (t > 1) {
        t = 1;
        s = clamp01((b - c) / a);
    }
    *s_out = s, *t_out = t;
}

/* One contact of nodes id[0..3] with weights coef (sum coef_j r_j is the separation vector along
 * n, from the second side to the first): pushes them apart to the distance along n, stops their
 * approach and applies Coulomb friction to their sliding. */
static void resolve(self_pass* P, const int32_t id[4], const drape_real coef[4], const drape_real normal[3], int32_t cell_a,
                    int32_t cell_b)
{
    surface* s = P->s;
    drape_real gap = 0, weight = 0, vrel[3] = {0, 0, 0};
    for (int j = 0; j < 4; ++j) {
        const int32_t i = id[j];
        gap += coef[j] * (s->x[i] * normal[0] + s->y[i] * normal[1] + s->z[i] * normal[2]);
        weight += coef[j] * coef[j] * s->self.weight[i];
        vrel[0] += coef[j] * s->vx[i];
        vrel[1] += coef[j] * s->vy[i];
        vrel[2] += coef[j] * s->vz[i];
    }
    if (gap >= P->distance || !(weight > 0)) return;
    P->contacts += 1;
    s->self.flag[cell_a] = 1;
    s->self.flag[cell_b] = 1;
    const drape_real push = (P->distance - gap) / weight;
    const drape_real vn = dot3(vrel, normal);
    drape_real impulse[3] = {0, 0, 0};
    if (vn < 0) {
        const drape_real vt[3] = {vrel[0] - vn * normal[0], vrel[1] - vn * normal[1], vrel[2] - vn * normal[2]};
        const drape_real slide = real_sqrt(dot3(vt, vt));
        const drape_real keep = slide > 0 ? P->friction * -vn / slide : 0;
        const drape_real stop = keep < 1 ? keep : 1;
        for (int a = 0; a < 3; ++a) impulse[a] = (-vn * normal[a] - stop * vt[a]) / weight;
    }
    for (int j = 0; j < 4; ++j) {
        const int32_t i = id[j];
        const drape_real w = coef[j] * s->self.weight[i];
        if (w == 0) continue;
        s->x[i] += w * push * normal[0];
        s->y[i] += w * push * normal[1];
        s->z[i] += w * push * normal[2];
        s->vx[i] += w * impulse[0];
        s->vy[i] += w * impulse[1];
        s->vz[i] += w * impulse[2];
        if (P->verlet) {
            s->wx[i] += w * impulse[0];
            s->wy[i] += w * impulse[1];
            s->wz[i] += w * impulse[2];
        }
    }
}

/* Node p against triangle t: direction and weights from the start of the step. */
static void node_triangle(self_pass* P, int32_t p, const int32_t t[3], int32_t cell_a, int32_t cell_b)
{
    drape_real q[3], a[3], b[3], c[3], w[3], d[3];
    load(P->x0, P->y0, P->z0, p, q);
    load(P->x0, P->y0, P->z0, t[0], a);
    load(P->x0, P->y0, P->z0, t[1], b);
    load(P->x0, P->y0, P->z0, t[2], c);
    closest_on_triangle(q, a, b, c, w);
    for (int i = 0; i < 3; ++i) d[i] = q[i] - (w[0] * a[i] + w[1] * b[i] + w[2] * c[i]);
    const drape_real length2 = dot3(d, d);
    /* Farther at the start than the distance plus both sides' travel: cannot come closer now. */
    if (!(length2 > REAL_MIN)) return;
    const drape_real length = real_sqrt(length2);
    const drape_real normal[3] = {d[0] / length, d[1] / length, d[2] / length};
    const int32_t id[4] = {p, t[0], t[1], t[2]};
    const drape_real coef[4] = {1, -w[0], -w[1], -w[2]};
    resolve(P, id, coef, normal, cell_a, cell_b);
}

/* Edges e and f: their closest interior points at the start of the step (end points are the
 * node-triangle tests' part). */
static void edge_edge(self_pass* P, const int32_t e[2], const int32_t f[2], int32_t cell_a, int32_t cell_b)
{
    drape_real p1[3], q1[3], p2[3], q2[3], s, t, d[3];
    load(P->x0, P->y0, P->z0, e[0], p1);
    load(P->x0, P->y0, P->z0, e[1], q1);
    load(P->x0, P->y0, P->z0, f[0], p2);
    load(P->x0, P->y0, P->z0, f[1], q2);
    closest_on_segments(p1, q1, p2, q2, &s, &t);
    if (s <= 0 || s >= 1 || t <= 0 || t >= 1) return;
    for (int i = 0; i < 3; ++i) d[i] = (p1[i] + s * (q1[i] - p1[i])) - (p2[i] + t * (q2[i] - p2[i]));
    const drape_real length2 = dot3(d, d);
    if (!(length2 > REAL_MIN)) return;
    const drape_real length = real_sqrt(length2);
    const drape_real normal[3] = {d[0] / length, d[1] / length, d[2] / length};
    const int32_t id[4] = {e[0], e[1], f[0], f[1]};
    const drape_real coef[4] = {1 - s, s, -(1 - t), -t};
    resolve(P, id, coef, normal, cell_a, cell_b);
}

/* 1 if node i lies in the 3 x 3 grid block of one of t's vertices. */
static int triangle_near(int32_t m, int32_t i, const int32_t t[3])
{
    return grid_near(m, i, t[0]) || grid_near(m, i, t[1]) || grid_near(m, i, t[2]);
}

static int edges_near(int32_t m, const int32_t e[2], const int32_t f[2])
{
    return grid_near(m, e[0], f[0]) || grid_near(m, e[0], f[1]) || grid_near(m, e[1], f[0]) || grid_near(m, e[1], f[1]);
}

static void proximity_pair(self_pass* P, int32_t a, int32_t b)
{
    const surface* s = P->s;
    const int32_t m = s->m;
    const int32_t dk = a % m - b % m, dl = a / m - b / m;
    /* Cells at most one apart: every feature of one has a vertex next to the other's corner node,
     * which all of the other's features hold, so no pair is tested. */
    if (dk >= -1 && dk <= 1 && dl >= -1 && dl <= 1) return;
    /* Four or more apart along k or l: no feature of one is near one of the other's. */
    const int far = dk >= 4 || dk <= -4 || dl >= 4 || dl <= -4;
    int32_t ta[2][3], tb[2][3], ea[3][2], eb[3][2];
    const int nta = cell_triangles(s, a, ta), ntb = cell_triangles(s, b, tb);
    for (int t = 0; t < ntb; ++t)
        if (far || !triangle_near(m, a, tb[t])) node_triangle(P, a, tb[t], a, b);
    for (int t = 0; t < nta; ++t)
        if (far || !triangle_near(m, b, ta[t])) node_triangle(P, b, ta[t], a, b);
    const int nea = cell_edges(s, a, ea), neb = cell_edges(s, b, eb);
    for (int i = 0; i < nea; ++i)
        for (int j = 0; j < neb; ++j)
            if (far || !edges_near(m, ea[i], eb[j])) edge_edge(P, ea[i], eb[j], a, b);
}

/* ---- the fail-safe: intersecting triangles ---- */

static double ddot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void dcross(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* 2-D: 1 if segments pq and uv meet (touching counts), with tolerance tol on the orientations. */
static int segments_meet_2d(const double p[2], const double q[2], const double u[2], const double v[2], double tol)
{
    const double o1 = (q[0] - p[0]) * (u[1] - p[1]) - (q[1] - p[1]) * (u[0] - p[0]);
    const double o2 = (q[0] - p[0]) * (v[1] - p[1]) - (q[1] - p[1]) * (v[0] - p[0]);
    const double o3 = (v[0] - u[0]) * (p[1] - u[1]) - (v[1] - u[1]) * (p[0] - u[0]);
    const double o4 = (v[0] - u[0]) * (q[1] - u[1]) - (v[1] - u[1]) * (q[0] - u[0]);
    if ((o1 > tol && o2 > tol) || (o1 < -tol && o2 < -tol)) return 0;
    if ((o3 > tol && o4 > tol) || (o3 < -tol && o4 < -tol)) return 0;
    for (int a = 0; a < 2; ++a) { /* collinear ones must overlap too */
        const double lo1 = p[a] < q[a] ? p[a] : q[a], hi1 = p[a] < q[a] ? q[a] : p[a];
        const double lo2 = u[a] < v[a] ? u[a] : v[a], hi2 = u[a] < v[a] ? v[a] : u[a];
        if (lo1 > hi2 + tol || lo2 > hi1 + tol) return 0;
    }
    return 1;
}

/* 1 if segment pq meets triangle abc, touching included (conservative: a true crossing is always
 * found; near misses within tol may be reported too). Positions in double. */
static int segment_meets_triangle(const double p[3], const double q[3], const double a[3], const double b[3],
                                  const double c[3], double tol)
{
    double ab[3], ac[3], normal[3];
    for (int i = 0; i < 3; ++i) {
        ab[i] = b[i] - a[i];
        ac[i] = c[i] - a[i];
    }
    dcross(ab, ac, normal);
    const double area2 = ddot(normal, normal);
    if (!(area2 > 0)) return 0; /* a collapsed triangle: its neighbours' tests stand for it */
    const double inv = 1 / sqrt(area2);
    for (int i = 0; i < 3; ++i) normal[i] *= inv;
    double ap[3], aq[3];
    for (int i = 0; i < 3; ++i) {
        ap[i] = p[i] - a[i];
        aq[i] = q[i] - a[i];
    }
    const double dp = ddot(ap, normal), dq = ddot(aq, normal);
    if ((dp > tol && dq > tol) || (dp < -tol && dq < -tol)) return 0;
    /* In-plane frame: e1 along ab, e2 = normal x e1. */
    double e1[3], e2[3];
    const double inv_ab = 1 / sqrt(ddot(ab, ab));
    for (int i = 0; i < 3; ++i) e1[i] = ab[i] * inv_ab;
    dcross(normal, e1, e2);
    const double a2[2] = {0, 0}, b2[2] = {ddot(ab, e1), ddot(ab, e2)}, c2[2] = {ddot(ac, e1), ddot(ac, e2)};
    double x2[2];
    if (fabs(dp) <= tol && fabs(dq) <= tol) {
        /* In the plane: an end inside, or a crossing of an edge. */
        const double p2[2] = {ddot(ap, e1), ddot(ap, e2)}, q2[2] = {ddot(aq, e1), ddot(aq, e2)};
        if (segments_meet_2d(p2, q2, a2, b2, tol) || segments_meet_2d(p2, q2, b2, c2, tol) ||
            segments_meet_2d(p2, q2, c2, a2, tol))
            return 1;
        x2[0] = p2[0], x2[1] = p2[1];
    } else {
        const double t = fabs(dp - dq) > 0 ? dp / (dp - dq) : 0;
        const double tc = t < 0 ? 0 : (t > 1 ? 1 : t);
        double x[3];
        for (int i = 0; i < 3; ++i) x[i] = ap[i] + tc * (aq[i] - ap[i]);
        x2[0] = ddot(x, e1), x2[1] = ddot(x, e2);
    }
    /* Inside (or on) the triangle: the three edge functions agree. */
    const double f0 = (b2[0] - a2[0]) * (x2[1] - a2[1]) - (b2[1] - a2[1]) * (x2[0] - a2[0]);
    const double f1 = (c2[0] - b2[0]) * (x2[1] - b2[1]) - (c2[1] - b2[1]) * (x2[0] - b2[0]);
    const double f2 = (a2[0] - c2[0]) * (x2[1] - c2[1]) - (a2[1] - c2[1]) * (x2[0] - c2[0]);
    const double edge_tol = tol * sqrt(ddot(ab, ab) + ddot(ac, ac));
    return f0 >= -edge_tol && f1 >= -edge_tol && f2 >= -edge_tol;
}

/* 1 if triangles t and u (sharing no node) meet, by the six segment tests. */
static int triangles_meet(double t[3][3], double u[3][3], double tol)
{
    for (int e = 0; e < 3; ++e) {
        if (segment_meets_triangle(t[e], t[(e + 1) % 3], u[0], u[1], u[2], tol)) return 1;
        if (segment_meets_triangle(u[e], u[(e + 1) % 3], t[0], t[1], t[2], tol)) return 1;
    }
    return 0;
}

static void load_triangle(const drape_real* x, const drape_real* y, const drape_real* z, const int32_t id[3],
                          double out[3][3])
{
    for (int j = 0; j < 3; ++j) {
        out[j][0] = (double)x[id[j]];
        out[j][1] = (double)y[id[j]];
        out[j][2] = (double)z[id[j]];
    }
}

static int share_node(const int32_t t[3], const int32_t u[3])
{
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (t[i] == u[j]) return 1;
    return 0;
}

/* 1 if the direction between the centroids separates the triangles by more than tol: the cheap
 * test that disposes of neighbouring triangles of a smooth sheet. */
static int centroids_separate(double t[3][3], double u[3][3], double tol)
{
    double axis[3];
    for (int a = 0; a < 3; ++a) axis[a] = (u[0][a] + u[1][a] + u[2][a] - t[0][a] - t[1][a] - t[2][a]) / 3;
    double t_max = -HUGE_VAL, u_min = HUGE_VAL;
    for (int j = 0; j < 3; ++j) {
        const double pt = ddot(t[j], axis), pu = ddot(u[j], axis);
        t_max = pt > t_max ? pt : t_max;
        u_min = pu < u_min ? pu : u_min;
    }
    return u_min - t_max > tol * sqrt(ddot(axis, axis));
}

/* Triangle boxes at the end of the step overlap (within tol). */
static int triangle_boxes_overlap(double t[3][3], double u[3][3], double tol)
{
    for (int a = 0; a < 3; ++a) {
        double lo1 = t[0][a], hi1 = t[0][a], lo2 = u[0][a], hi2 = u[0][a];
        for (int j = 1; j < 3; ++j) {
            lo1 = t[j][a] < lo1 ? t[j][a] : lo1;
            hi1 = t[j][a] > hi1 ? t[j][a] : hi1;
            lo2 = u[j][a] < lo2 ? u[j][a] : lo2;
            hi2 = u[j][a] > hi2 ? u[j][a] : hi2;
        }
        if (lo1 > hi2 + tol || lo2 > hi1 + tol) return 0;
    }
    return 1;
}

/* Puts the six nodes back to the start of the step with their mass-weighted mean velocity (zero
 * when one of them is held). */
static void roll_back(self_pass* P, const int32_t t[3], const int32_t u[3])
{
    surface* s = P->s;
    const int32_t id[6] = {t[0], t[1], t[2], u[0], u[1], u[2]};
    double mass = 0, momentum[3] = {0, 0, 0};
    int held = 0;
    for (int j = 0; j < 6; ++j) {
        const int32_t i = id[j];
        if (s->self.weight[i] == 0) held = 1;
        const double mj = 1 / (double)s->inv_mass[i];
        mass += mj;
        momentum[0] += mj * (double)s->vx[i];
        momentum[1] += mj * (double)s->vy[i];
        momentum[2] += mj * (double)s->vz[i];
    }
    drape_real v[3];
    for (int a = 0; a < 3; ++a) v[a] = held ? 0 : (drape_real)(momentum[a] / mass);
    for (int j = 0; j < 6; ++j) {
        const int32_t i = id[j];
        if (s->x[i] != P->x0[i] || s->y[i] != P->y0[i] || s->z[i] != P->z0[i]) s->self_rollbacks += 1;
        s->x[i] = P->x0[i];
        s->y[i] = P->y0[i];
        s->z[i] = P->z0[i];
        s->vx[i] = v[0], s->vy[i] = v[1], s->vz[i] = v[2];
        if (P->verlet) s->wx[i] = v[0], s->wy[i] = v[1], s->wz[i] = v[2];
    }
}

/* Every two triangles of cells a and b that share no node, meet now and did not at the start. */
static void failsafe_pair(self_pass* P, int32_t a, int32_t b)
{
    surface* s = P->s;
    int32_t ta[2][3], tb[2][3];
    const int nta = cell_triangles(s, a, ta), ntb = cell_triangles(s, b, tb);
    for (int i = 0; i < nta; ++i)
        for (int j = 0; j < ntb; ++j) {
            if (share_node(ta[i], tb[j])) continue;
            double t[3][3], u[3][3];
            load_triangle(s->x, s->y, s->z, ta[i], t);
            load_triangle(s->x, s->y, s->z, tb[j], u);
            if (centroids_separate(t, u, P->tolerance) || !triangle_boxes_overlap(t, u, P->tolerance) ||
                !triangles_meet(t, u, P->tolerance))
                continue;
            load_triangle(P->x0, P->y0, P->z0, ta[i], t);
            load_triangle(P->x0, P->y0, P->z0, tb[j], u);
            if (triangles_meet(t, u, P->tolerance)) continue; /* met at the start already: not ours to undo */
            P->crossings += 1;
            roll_back(P, ta[i], tb[j]);
        }
}

static void proximity_visit(self_pass* P, int32_t a, int32_t b) { proximity_pair(P, a, b); }

/* Held nodes (active pins) do not move: weight 0; the others their inverse mass. */
static void node_weights(const drape_world* world, surface* s)
{
    memcpy(s->self.weight, s->inv_mass, sizeof(drape_real) * (size_t)s->count);
    for (const constraint_record* c = drape_constraints_first(&world->constraints, &s->pins); c;
         c = drape_constraints_next(&world->constraints, c))
        if (drape_constraint_active(c, s->iteration)) s->self.weight[c->node] = 0;
}

/* The proximity passes: boxes grown by half the distance, so that features closer than it overlap;
 * returns the contacts of the first pass. */
static int32_t proximity(self_pass* P)
{
    surface* s = P->s;
    build_boxes(P, P->distance / 2);
    refit(P);
    P->cones = 1;
    memset(s->self.flag, 0, sizeof(int32_t) * (size_t)s->count);
    int32_t first = 0;
    for (int pass = 0; pass < SELF_PASSES; ++pass) {
        P->flagged_only = pass > 0;
        if (pass == 1) refit_flags(P);
        P->contacts = 0;
        for_each_pair(P, proximity_visit);
        if (pass == 0) first = P->contacts;
        if (P->contacts == 0 || P->exhausted) break;
    }
    P->flagged_only = 0;
    return first;
}

/* Stages of the final pass of a step without passes between its substeps: as many as keep every
 * node's share of its displacement over the step under half the distance, at most SELF_STAGES. */
static int32_t stage_count(const self_pass* P)
{
    const surface* s = P->s;
    drape_real farthest2 = 0;
    for (int32_t i = 0; i < s->count; ++i) {
        const drape_real dx = s->x[i] - P->x0[i], dy = s->y[i] - P->y0[i], dz = s->z[i] - P->z0[i];
        const drape_real d2 = dx * dx + dy * dy + dz * dz;
        farthest2 = d2 > farthest2 ? d2 : farthest2;
    }
    const double stages = ceil(sqrt((double)farthest2) / (0.5 * (double)P->distance));
    return stages <= 1 ? 1 : (stages >= SELF_STAGES ? SELF_STAGES : (int32_t)stages);
}

int32_t drape_self_collision_interval(const drape_world* world, const surface* s, drape_real h, int32_t substeps)
{
    drape_real fastest2 = 0;
    for (int32_t i = 0; i < s->count; ++i) {
        const drape_real v2 = s->vx[i] * s->vx[i] + s->vy[i] * s->vy[i] + s->vz[i] * s->vz[i];
        fastest2 = v2 > fastest2 ? v2 : fastest2;
    }
    const drape_real* gv = world->gravity;
    const double g = sqrt((double)(gv[0] * gv[0] + gv[1] * gv[1] + gv[2] * gv[2]));
    const double speed = sqrt((double)fastest2) + g * (double)h * substeps;
    const double every = speed > 0 ? 0.5 * (double)s->self_distance / (speed * (double)h) : (double)substeps;
    return every >= (double)substeps ? substeps : (every < 1 ? 1 : (int32_t)every);
}

void drape_self_collision_step(const drape_world* world, surface* s, int final)
{
    DRAPE_ASSERT(s->self_collision && s->count >= 9);
    self_pass P;
    memset(&P, 0, sizeof P);
    P.s = s;
    P.x0 = s->backup[0];
    P.y0 = s->backup[1];
    P.z0 = s->backup[2];
    P.distance = s->self_distance;
    P.friction = s->material.friction;
    P.verlet = surface_scheme_has(s, SCHEME_HALF_STEP_VELOCITY) && s->verlet_started;
    s->self_contacts = 0;
    s->self_rollbacks = 0;
    node_weights(world, s);
    plan_levels(&P);
    P.budget = (int64_t)SELF_WORK_PER_NODE * s->count;

    const int32_t stages = final && s->self_passes == 0 ? stage_count(&P) : 1;
    if (stages == 1) {
        s->self_contacts = proximity(&P);
    } else {
        /* The step moved some node farther than half the distance and no pass ran between its
         * substeps (one implicit substep of a frame): the proximity follows the step's straight
         * path in stages, each from where the last one left the nodes, so that no stage moves a
         * node farther than half the distance. backup[3..8] are free once the guard accepted the
         * step: the stage's start, and the step's displacement. */
        drape_real* const x[3] = {s->x, s->y, s->z};
        drape_real* const* start = &s->backup[3];
        drape_real* const* end = &s->backup[6];
        const drape_real* const x0[3] = {s->backup[0], s->backup[1], s->backup[2]};
        const drape_real fraction = 1 / (drape_real)stages;
        for (int a = 0; a < 3; ++a) {
            memcpy(end[a], x[a], sizeof(drape_real) * (size_t)s->count);
            memcpy(x[a], x0[a], sizeof(drape_real) * (size_t)s->count);
        }
        P.x0 = start[0], P.y0 = start[1], P.z0 = start[2];
        for (int32_t stage = 0; stage < stages; ++stage) {
            for (int a = 0; a < 3; ++a) {
                memcpy(start[a], x[a], sizeof(drape_real) * (size_t)s->count);
                for (int32_t i = 0; i < s->count; ++i) x[a][i] += (end[a][i] - x0[a][i]) * fraction;
            }
            s->self_contacts += proximity(&P);
        }
        /* Held nodes end exactly where the step put them. */
        for (int32_t i = 0; i < s->count; ++i)
            if (s->self.weight[i] == 0) {
                s->x[i] = end[0][i];
                s->y[i] = end[1][i];
                s->z[i] = end[2][i];
            }
        P.x0 = s->backup[0], P.y0 = s->backup[1], P.z0 = s->backup[2];
    }

    s->self_overloaded |= P.exhausted;
    if (!final) {
        s->self_passes += 1;
        return;
    }

    /* The pushes may have moved a node within thickness of a collider: the contact's projection
     * and velocity filter once more at the end of the step (no substep: no swept test, no
     * tangential displacement), before the fail-safe, whose rollback goes to a state free of both. */
    if (drape_world_environment_effects(world) & EFFECT_CONTACT) {
        contact_substep end;
        end.alpha0 = 1;
        end.alpha1 = 1;
        end.h = 0;
        (void)drape_contact_apply(world, s, 0, s->count, &end);
    }

    /* Fail-safe on boxes of the start and the final end: any mix of the two stays inside them. Its
     * rounds share a budget of their own: a proximity that ran out of its budget left the pushes
     * undone, not the guarantee. */
    P.work = 0;
    P.exhausted = 0;
    build_boxes(&P, 0);
    refit(&P);
    P.cones = 0;
    double scale = 0;
    for (int a = 0; a < 6; ++a)
        for (int32_t c = 0; c < s->count; ++c) {
            const double v = fabs((double)s->self.box[a][c]);
            scale = v > scale ? v : scale;
        }
    /* Far below the distance and far above double's rounding of float positions. */
    P.tolerance = 1e-9 * (scale + (double)P.distance);
    for (int round = 0;; ++round) {
        P.crossings = 0;
        for_each_pair(&P, failsafe_pair);
        if (P.crossings == 0 && !P.exhausted) break;
        if (P.exhausted || round + 1 >= SELF_ROLLBACK_ROUNDS) {
            /* The start of the step was free of crossings: back there, all of it, moving as one. A
             * round that ran out of budget did not look at every pair, so it goes there too. */
            double mass = 0, momentum[3] = {0, 0, 0};
            for (int32_t i = 0; i < s->count; ++i) {
                const double mi = 1 / (double)s->inv_mass[i];
                mass += mi;
                momentum[0] += mi * (double)s->vx[i];
                momentum[1] += mi * (double)s->vy[i];
                momentum[2] += mi * (double)s->vz[i];
            }
            for (int32_t i = 0; i < s->count; ++i) {
                const int held = s->self.weight[i] == 0;
                s->x[i] = P.x0[i], s->y[i] = P.y0[i], s->z[i] = P.z0[i];
                for (int a = 0; a < 3; ++a) {
                    const drape_real v = held ? 0 : (drape_real)(momentum[a] / mass);
                    (a == 0 ? s->vx : a == 1 ? s->vy : s->vz)[i] = v;
                    if (P.verlet) (a == 0 ? s->wx : a == 1 ? s->wy : s->wz)[i] = v;
                }
            }
            s->self_rollbacks = s->count;
            break;
        }
    }
    if (s->self_overloaded || P.exhausted) {
        s->self_overloaded_steps += 1;
        drape_log_warning(world->def.log, world->def.log_user, "drape_world_step", DRAPE_MESSAGE_SELF_COLLISION_OVERLOADED);
    }
}
