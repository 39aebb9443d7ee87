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

/// Where the pins are within a step: a moving pin sits at start + along (value - start) (exactly at
/// value when end is 1) with the path's velocity (value - start) inv_dt.
typedef struct pin_path {
    drape_real along;  ///< fraction of the step done: 0 before the first substep, (j + 1) / S after substep j
    drape_real inv_dt; ///< 1 / the step's dt
    drape_real substep_time; ///< h, the substep (the path moves v h in it)
    int end;           ///< 1 after the last substep
    int first_pass;    ///< 1 for the pass before the first substep (no work is counted)
} pin_path;

/// Holds every pin active at the surface's current iteration on nodes [first, last): a still pin at
/// its target (or rest), velocity 0; a moving pin (s->pins_moving) on its path, with its velocity,
/// adding |f| |its substep's displacement| to the record's work.
void drape_effects_apply_pins(const drape_world* world, surface* s, int32_t first, int32_t last, const pin_path* path);

/// Clears the moving pins' work (before each attempt of a step).
void drape_effects_clear_pin_work(const drape_world* world, surface* s);
/// The moving pins' work bound over the step, plus the kinetic energy their paths give their nodes,
/// summed in list order.
double drape_effects_pin_work(const drape_world* world, const surface* s, drape_real inv_dt);
/// After an accepted step: every pin starts the next step where this one carried it.
void drape_effects_pins_arrived(drape_world* world, surface* s);

/// 1 if holding the pins active at the surface's current iteration would change any node (its
/// position is not the target, or it moves; a moving pin's node is not at its start, or does not
/// have its path's velocity (value - start) inv_dt).
int drape_effects_pins_would_move(const drape_world* world, const surface* s, drape_real inv_dt);

/// 1 if a pin or force of the surface starts or ends at a later iteration (a sleeping surface
/// must not miss it).
int drape_effects_pending(const drape_world* world, const surface* s);

#endif
