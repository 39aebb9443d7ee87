/* drape samples: grids of triangles for drawing colliders (planes, spheres, capsules, boxes)
 * with the cloth renderer or an engine. MIT licence: see LICENSE. */
#ifndef DRAPE_COLLIDER_MESH_H
#define DRAPE_COLLIDER_MESH_H

#include <drape/drape.h>

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/// Grid of a collider mesh: m x n nodes, node k + m l at xyz[3 (k + m l)].
typedef struct drape_collider_grid {
    float* xyz;
    int32_t m, n;
} drape_collider_grid;

/// Floats (3 per node) every grid of drape_collider_mesh together needs at most.
#define DRAPE_COLLIDER_MESH_FLOATS (3 * 6 * 4 + 3 * 33 * 34)

/// Most grids one collider becomes (a box: one per face).
#define DRAPE_COLLIDER_MESH_GRIDS 6

/// Tessellates the collider's geometry (from drape_collider_get_geometry) into grids whose
/// arrays live in storage (DRAPE_COLLIDER_MESH_FLOATS floats); a plane becomes a square of side
/// extent centred on the point of the plane nearest to focus. Returns the number of grids.
int32_t drape_collider_mesh(const drape_collider_def* geometry, const float focus[3], float extent, float* storage,
                            drape_collider_grid grids[DRAPE_COLLIDER_MESH_GRIDS]);

#ifdef __cplusplus
}
#endif

#endif
