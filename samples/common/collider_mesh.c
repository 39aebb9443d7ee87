/* Collider meshes for drawing: latitude-longitude grids for spheres and capsules, one grid per
 * face of a box, a square for a plane. */
#include "collider_mesh.h"

#include <math.h>

#define AROUND 33   /* nodes around a sphere or capsule (the first and last coincide) */
#define HALF_ROWS 17 /* rows of a hemisphere, pole to equator */

static void unit_perpendiculars(const double* axis, double* e1, double* e2)
{
    const double pick[3] = {fabs(axis[0]) < 0.9 ? 1.0 : 0.0, fabs(axis[0]) < 0.9 ? 0.0 : 1.0, 0.0};
    e1[0] = axis[1] * pick[2] - axis[2] * pick[1];
    e1[1] = axis[2] * pick[0] - axis[0] * pick[2];
    e1[2] = axis[0] * pick[1] - axis[1] * pick[0];
    const double len = sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
    for (int a = 0; a < 3; ++a) e1[a] /= len;
    e2[0] = axis[1] * e1[2] - axis[2] * e1[1];
    e2[1] = axis[2] * e1[0] - axis[0] * e1[2];
    e2[2] = axis[0] * e1[1] - axis[1] * e1[0];
}

/* Sphere (a == b) or capsule: rows from the pole below a, up the hemisphere at a, across to b and
 * over the hemisphere at b; wound so that the grid's normal points outwards. */
static int32_t round_mesh(const double* a, const double* b, double radius, float* xyz, drape_collider_grid* grid)
{
    double axis[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double len = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    if (len > 0) {
        for (int c = 0; c < 3; ++c) axis[c] /= len;
    } else {
        axis[0] = 0;
        axis[1] = 1;
        axis[2] = 0;
    }
    double e1[3], e2[3];
    unit_perpendiculars(axis, e1, e2);
    const double pi = 3.14159265358979323846;
    const int32_t rows = 2 * HALF_ROWS;
    for (int32_t l = 0; l < rows; ++l) {
        const int upper = l >= HALF_ROWS;
        const double latitude = upper ? (double)(l - HALF_ROWS) / (HALF_ROWS - 1) * (pi / 2)
                                      : -pi / 2 + (double)l / (HALF_ROWS - 1) * (pi / 2);
        const double* centre = upper ? b : a;
        for (int32_t k = 0; k < AROUND; ++k) {
            const double longitude = -2 * pi * (double)k / (AROUND - 1);
            float* p = xyz + 3 * (k + AROUND * l);
            for (int c = 0; c < 3; ++c)
                p[c] = (float)(centre[c] + radius * (cos(latitude) * (cos(longitude) * e1[c] + sin(longitude) * e2[c]) +
                                                     sin(latitude) * axis[c]));
        }
    }
    grid->xyz = xyz;
    grid->m = AROUND;
    grid->n = rows;
    return 1;
}

int32_t drape_collider_mesh(const drape_collider_def* g, const float focus[3], float extent, float* storage,
                            drape_collider_grid grids[DRAPE_COLLIDER_MESH_GRIDS])
{
    double p[3], q[3];
    switch (g->shape) {
    case DRAPE_COLLIDER_PLANE: {
        double n[3], e1[3], e2[3], d = 0;
        for (int c = 0; c < 3; ++c) n[c] = (double)g->normal[c];
        for (int c = 0; c < 3; ++c) d += ((double)focus[c] - (double)g->point[c]) * n[c];
        for (int c = 0; c < 3; ++c) p[c] = (double)focus[c] - d * n[c];
        unit_perpendiculars(n, e1, e2);
        for (int32_t l = 0; l < 2; ++l)
            for (int32_t k = 0; k < 2; ++k)
                for (int c = 0; c < 3; ++c)
                    storage[3 * (k + 2 * l) + c] =
                        (float)(p[c] + (double)extent * (((double)k - 0.5) * e1[c] + ((double)l - 0.5) * e2[c]));
        grids[0].xyz = storage;
        grids[0].m = 2;
        grids[0].n = 2;
        return 1;
    }
    case DRAPE_COLLIDER_SPHERE:
        for (int c = 0; c < 3; ++c) p[c] = q[c] = (double)g->center[c];
        return round_mesh(p, q, (double)g->radius, storage, &grids[0]);
    case DRAPE_COLLIDER_CAPSULE:
        for (int c = 0; c < 3; ++c) {
            p[c] = (double)g->a[c];
            q[c] = (double)g->b[c];
        }
        return round_mesh(p, q, (double)g->radius, storage, &grids[0]);
    default: {
        /* Face f: axis f / 3 on side +-; corners spanned by the other two axes, wound outwards. */
        for (int32_t f = 0; f < 6; ++f) {
            const int32_t i = f / 2, j = (i + 1) % 3, k = (i + 2) % 3;
            const double side = (f % 2) ? -1.0 : 1.0;
            float* out = storage + 12 * f;
            for (int32_t l = 0; l < 2; ++l)
                for (int32_t kk = 0; kk < 2; ++kk) {
                    const double sj = (2.0 * kk - 1) * side, sk = 2.0 * l - 1;
                    for (int c = 0; c < 3; ++c)
                        out[3 * (kk + 2 * l) + c] =
                            (float)((double)g->center[c] + side * (double)g->half_extents[i] * (double)g->axes[3 * i + c] +
                                    sj * (double)g->half_extents[j] * (double)g->axes[3 * j + c] +
                                    sk * (double)g->half_extents[k] * (double)g->axes[3 * k + c]);
                }
            grids[f].xyz = out;
            grids[f].m = 2;
            grids[f].n = 2;
        }
        return 6;
    }
    }
}
