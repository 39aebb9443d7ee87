/* Effects: the external force terms (gravity, damping, the viscous fluid, point forces) and
 * the pins. Each is added only when the surface's effect set holds it. */
#ifndef DRAPE_EFFECTS_H
#define DRAPE_EFFECTS_H

#include "world.h"

/// Adds the field forces of the effect set (gravity, damping, fluid) to rows [row_begin, row_end);
/// wide non-zero runs the AVX2 copy (src/vectorize.h).
void drape_effects_add_field_forces(const drape_world* world, surface* s, uint32_t effects, int32_t row_begin,
                                    int32_t row_end, uint32_t wide);

/// Adds the point forces active at the surface's current iteration on nodes [first, last).
void drape_effects_add_point_forces(const drape_world* world, surface* s, int32_t first, int32_t last);

/// Holds every pin active at the surface's current iteration on nodes [first, last): position at
/// its target, velocity 0.
void drape_effects_apply_pins(const drape_world* world, surface* s, int32_t first, int32_t last);

/// 1 if holding the pins active at the surface's current iteration would change any node (its
/// position is not the target, or it moves).
int drape_effects_pins_would_move(const drape_world* world, const surface* s);

/// 1 if a pin or force of the surface starts or ends at a later iteration (a sleeping surface
/// must not miss it).
int drape_effects_pending(const drape_world* world, const surface* s);

#endif
