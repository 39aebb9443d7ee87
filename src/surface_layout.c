/* A surface's memory: the layout of its arrays in its block, and its initial state from a def.
 * The public drape_surface_* calls live in surface.c. */
#include "surface.h"

#include "model.h"
#include "scheme.h"
#include "stability.h"
#include "tethers.h"
#include "world.h"

#include <string.h>

/* Per-node arrays: x y z, v, previous r, rest r, G0, B0, force, normal (24), inverse mass (1),
 * the 15 stress arrays, the guard's 9 backups and the semi-implicit solver's 9 vectors. */
#define NODE_ARRAYS 58
#define EDGE_ARRAYS 6  /* area, w, w2nd along x1 (m) and along x2 (n) */
#define ALL_ARRAYS (NODE_ARRAYS + 1 + EDGE_ARRAYS + 2) /* + band scratch, band energy and count */

/* Every array is rounded up to whole MEMORY_ALIGN bytes. */
static size_t array_bytes(int32_t count) { return memory_align(sizeof(drape_real) * (size_t)count); }

/* The per-node arrays take an odd number of 64-byte lines each, so that the same node of
 * successive arrays falls in different L1 sets. With strides that are a multiple of 4 KB (a
 * 64 x 64 or 128 x 128 float grid) the kernels' 60-odd streams all met in the same sets and
 * thrashed them: those sizes ran 1.7x to 1.9x slower per node than 100 x 100. */
#define NODE_ARRAY_SLACK 128 /* the most node_array_bytes adds to an array's own bytes */
static size_t node_array_bytes(int32_t count)
{
    const size_t lines = (sizeof(drape_real) * (size_t)count + 63) / 64;
    return 64 * (lines | 1u);
}

static int32_t band_count_of(int32_t n) { return (n + SURFACE_BAND_ROWS - 1) / SURFACE_BAND_ROWS; }

size_t drape_layout_bytes(int32_t m, int32_t n, int32_t integrator, int32_t tethers)
{
    const int32_t count = m * n, bands = band_count_of(n);
    const drape_scheme* scheme = drape_scheme_of(integrator);
    return memory_align(sizeof(surface)) + NODE_ARRAYS * node_array_bytes(count) + array_bytes(9 * m * bands) +
           3 * array_bytes(m) + 3 * array_bytes(n) + memory_align(sizeof(double) * (size_t)bands) +
           memory_align(2 * sizeof(int32_t) * (size_t)bands) +
           (scheme->bytes ? scheme->bytes(m, n) : 0) +
           (tethers ? drape_tethers_bytes(count, bands) : 0);
}

/* The bounds cover every scheme's arrays (the implicit solver's) and the tethers', which any
 * surface of the world may ask for. */
size_t drape_layout_bytes_fixed(void)
{
    size_t scheme_fixed, scheme_per_node;
    drape_scheme_bytes_bound(&scheme_fixed, &scheme_per_node);
    return memory_align(sizeof(surface)) + NODE_ARRAYS * NODE_ARRAY_SLACK + (ALL_ARRAYS - NODE_ARRAYS) * MEMORY_ALIGN +
           2 * MEMORY_ALIGN + scheme_fixed + drape_tethers_bytes_fixed();
}

/* With m, n >= 3 and B = ceil(n / 16) bands: 9 m B <= 9 m n / 16 + 9 m, 9 m + 3 m <= 4 m n,
 * 3 n <= m n and the 16 bytes a band <= one real a node, so NODE_ARRAYS + 7 reals a node bound
 * everything and surface_bytes <= fixed + count * per_node for every shape. */
size_t drape_layout_bytes_per_node(void)
{
    size_t scheme_fixed, scheme_per_node;
    drape_scheme_bytes_bound(&scheme_fixed, &scheme_per_node);
    return sizeof(drape_real) * (NODE_ARRAYS + 7) + scheme_per_node + drape_tethers_bytes_per_node();
}

void drape_layout_arrays(surface* s)
{
    unsigned char* cursor = (unsigned char*)s + memory_align(sizeof(surface));
    const size_t node = node_array_bytes(s->count), column = array_bytes(s->m), rowb = array_bytes(s->n);
#define TAKE(field, bytes) (field = (drape_real*)(void*)cursor, cursor += (bytes))
    TAKE(s->x, node); TAKE(s->y, node); TAKE(s->z, node);
    TAKE(s->vx, node); TAKE(s->vy, node); TAKE(s->vz, node);
    TAKE(s->wx, node); TAKE(s->wy, node); TAKE(s->wz, node);
    TAKE(s->rx, node); TAKE(s->ry, node); TAKE(s->rz, node);
    TAKE(s->fx, node); TAKE(s->fy, node); TAKE(s->fz, node);
    TAKE(s->nx, node); TAKE(s->ny, node); TAKE(s->nz, node);
    TAKE(s->inv_mass, node);
    for (int a = 0; a < 9; ++a) TAKE(s->backup[a], node);
    for (int a = 0; a < 9; ++a) TAKE(s->solver[a], node);
    for (int a = 0; a < 3; ++a) {
        TAKE(s->g0[a], node); TAKE(s->b0[a], node);
        TAKE(s->stress.p1[a], node); TAKE(s->stress.p2[a], node);
        TAKE(s->stress.q11[a], node); TAKE(s->stress.q12[a], node); TAKE(s->stress.q22[a], node);
    }
    /* The self-collision pass's scratch: stress and solver arrays, free between substeps (src/surface.h). */
    for (int a = 0; a < 3; ++a) {
        s->self.box[a] = s->stress.p1[a];
        s->self.box[3 + a] = s->stress.p2[a];
    }
    s->self.weight = s->stress.q11[0];
    s->self.flag = (int32_t*)(void*)s->stress.q12[1];
    drape_real* const normals[6] = {s->stress.q11[1], s->stress.q11[2], s->stress.q12[0],
                                    s->stress.q12[2], s->stress.q22[0], s->stress.q22[1]};
    for (int a = 0; a < 6; ++a) s->self.normal[a] = normals[a];
    for (int a = 0; a < 6; ++a) s->self.node_box[a] = s->solver[a];
    for (int a = 0; a < 3; ++a) s->self.node_axis[a] = s->solver[6 + a];
    s->self.node_cone = s->stress.q22[2];
    s->band_count = band_count_of(s->n);
    TAKE(s->band_scratch, array_bytes(9 * s->m * s->band_count));
    TAKE(s->area1, column); TAKE(s->w1, column); TAKE(s->w11, column);
    TAKE(s->area2, rowb); TAKE(s->w2, rowb); TAKE(s->w22, rowb);
#undef TAKE
    s->band_energy = (double*)(void*)cursor;
    cursor += memory_align(sizeof(double) * (size_t)s->band_count);
    s->band_degenerate = (int32_t*)(void*)cursor;
    s->band_inside = s->band_degenerate + s->band_count;
    cursor += memory_align(2 * sizeof(int32_t) * (size_t)s->band_count);
    s->implicit = NULL;
    if (s->scheme->layout) cursor += s->scheme->layout(s, cursor);
    if (s->tethers) drape_tethers_layout(s, cursor);
}

static void edge_weights(int32_t count, drape_real h, int32_t zeroed, drape_real* area, drape_real* w, drape_real* w2nd)
{
    for (int32_t k = 0; k < count; ++k) {
        const int border = k == 0 || k == count - 1;
        area[k] = border ? h / 2 : h;
        w[k] = (zeroed && k == count - 1) ? 0 : 1;
        w2nd[k] = (zeroed && border) ? 0 : 1;
    }
}

void drape_layout_update_effects(surface* s)
{
    const drape_material* mat = &s->material;
    uint32_t e = 0;
    for (int a = 0; a < 3; ++a)
        if (mat->curvature[a] != 0 || mat->coupling[a] != 0) e |= EFFECT_CURVATURE;
    if (mat->damping > 0) e |= EFFECT_DAMPING;
    if (s->pins.count > 0) e |= EFFECT_PINS;
    if (s->forces.count > 0) e |= EFFECT_FORCES;
    if (s->effect) e |= EFFECT_CUSTOM;
    if (s->tethers && s->pins.count > 0) e |= EFFECT_TETHERS;
    if (s->self_collision) e |= EFFECT_SELF_COLLISION;
    s->effects_own = e;
}

void drape_layout_init(surface* s, const drape_surface_def* def)
{
    const int32_t m = s->m, n = s->n;
    s->boundary = def->boundary;
    s->geometry = def->geometry;
    s->tethers_dirty = 1;
    s->integrator = def->integrator;
    s->substeps = def->substeps;
    s->max_substeps = def->max_substeps;
    s->max_speed = def->max_speed;
    s->sleep_speed = def->sleep_speed;
    s->solver_tolerance = def->solver_tolerance;
    s->solver_iterations = def->solver_iterations;
    s->newton_tolerance = def->newton_tolerance;
    s->strain_limit = def->strain_limit;
    s->strain_retry = def->strain_retry;
    s->newton_iterations = def->newton_iterations;
    s->implicit_scheme = def->implicit_scheme;
    s->effect = def->effect;
    s->effect_user = def->effect_user;
    s->last_substeps = def->substeps > 0 ? def->substeps : 1;
    s->material = def->material;
    s->user_data = def->user_data;
    for (int a = 0; a < 3; ++a) s->origin[a] = (double)def->origin[a];
    s->h1 = def->size[0] / (drape_real)(m - 1);
    s->h2 = def->size[1] / (drape_real)(n - 1);
    s->inv_h1 = 1 / s->h1;
    s->inv_h2 = 1 / s->h2;
    /* Layers keep thickness apart, but never more than half the smaller spacing: the pass skips
     * the triangles around a node's grid neighbours, and every other one is at least about one
     * spacing away in the rest state, so a flat sheet at rest never pushes itself. */
    s->self_collision = def->self_collision;
    {
        const drape_real half = (s->h1 < s->h2 ? s->h1 : s->h2) / 2;
        s->self_distance = def->material.thickness < half ? def->material.thickness : half;
    }
    for (int a = 0; a < 3; ++a) {
        const drape_real twice = a == 1 ? 2 : 1; /* W counts the 12 entry twice */
        s->coefficients.phi[a] = twice * def->material.metric[a];
        s->coefficients.psi[a] = twice * def->material.curvature[a];
        s->coefficients.theta[a] = twice * def->material.coupling[a];
    }
    edge_weights(m, s->h1, def->boundary == DRAPE_BOUNDARY_ZEROED, s->area1, s->w1, s->w11);
    edge_weights(n, s->h2, def->boundary == DRAPE_BOUNDARY_ZEROED, s->area2, s->w2, s->w22);
    const drape_real inv_density = 1 / def->material.density;
    for (int32_t l = 0; l < n; ++l) {
        for (int32_t k = 0; k < m; ++k) {
            const int32_t i = k + m * l;
            const drape_real u = s->h1 * (drape_real)k, v = s->h2 * (drape_real)l;
            /* Local frame: node C1's rest position is the origin (surface.h). */
            s->rx[i] = u * def->axis1[0] + v * def->axis2[0];
            s->ry[i] = u * def->axis1[1] + v * def->axis2[1];
            s->rz[i] = u * def->axis1[2] + v * def->axis2[2];
            s->inv_mass[i] = inv_density / (s->area1[k] * s->area2[l]);
        }
    }
    const size_t node = sizeof(drape_real) * (size_t)s->count;
    memcpy(s->x, s->rx, node);
    memcpy(s->y, s->ry, node);
    memcpy(s->z, s->rz, node);
    memset(s->wx, 0, node);
    memset(s->wy, 0, node);
    memset(s->wz, 0, node);
    memset(s->vx, 0, node);
    memset(s->vy, 0, node);
    memset(s->vz, 0, node);
    memset(s->fx, 0, node);
    memset(s->fy, 0, node);
    memset(s->fz, 0, node);
    memset(s->nx, 0, node);
    memset(s->ny, 0, node);
    memset(s->nz, 0, node);
    drape_model_rest_geometry(s);
    drape_layout_update_effects(s);
    if (s->scheme->init) s->scheme->init(s);
}
