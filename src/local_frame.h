/* The local frame of a surface: the core keeps positions relative to s->origin (src/surface.h),
 * and moves that origin along when the cloth travels, so that float resolves a cloth kilometres
 * from the world origin as finely as one at it. */
#ifndef DRAPE_LOCAL_FRAME_H
#define DRAPE_LOCAL_FRAME_H

#include "world.h"

/// The larger of largest and every |value| of the array; HUGE_VAL where one is NaN or infinite.
double drape_local_frame_largest(const drape_real* values, int32_t count, double largest);

/// After an accepted step: if the surface has travelled far from its origin (node C1 more than a
/// few surface sizes away), moves the origin to it and every local position (state, rest shape,
/// pin targets) by the same shift, a multiple of the coarsest float spacing among them, so that the
/// world positions stay what they were to the last bit wherever float can tell. Rare and O(nodes).
void drape_local_frame_follow(drape_world* world, surface* s);

#endif
