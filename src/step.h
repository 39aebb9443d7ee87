/* The step of one surface: its substeps, the guard's attempts around them, and what follows an
 * accepted step (the last self-collision pass, pins arrived, sleep, the local frame). Each
 * substep walks a plan: the list of stages below that the surface's scheme (src/scheme.h) and its
 * effects call for, built once per step. */
#ifndef DRAPE_STEP_H
#define DRAPE_STEP_H

#include "scheme.h"

/// Advances one surface by dt in its substeps and counts one iteration; with parallel set, its
/// row bands go through the world's task callbacks.
drape_result drape_step_surface(drape_world* world, surface* s, drape_real dt, int parallel);

/// The stages of a substep, in the order they run: a plan lists some of them, in this order.
typedef enum step_stage {
    STAGE_STRESS,           ///< stress pass of the state at t (the guard's copy first, on the step's first substep)
    STAGE_BEGIN,            ///< the scheme's begin: its state at t
    STAGE_GATHER,           ///< gather pass with the field forces
    STAGE_POINT_FORCES,     ///< the point forces
    STAGE_CUSTOM_FORCES,    ///< the custom effect's forces phase
    STAGE_PINS_AHEAD,       ///< held nodes to their end of the substep (SCHEME_PINS_AHEAD)
    STAGE_ADVANCE,          ///< the scheme's update
    STAGE_CLAMP,            ///< the speed clamp (max_speed)
    STAGE_CONTACT,          ///< contact with the colliders
    STAGE_CONTACT_EDGES,    ///< contact of the grid's edges with thin colliders (EFFECT_CONTACT_EDGES)
    STAGE_CUSTOM_CONSTRAIN, ///< the custom effect's constrain phase
    STAGE_PINS,             ///< the pins, so that held nodes end exactly in place
    STAGE_BAND_FUSED,       ///< GATHER to PINS, band by band (a SCHEME_BAND_LOCAL scheme without a custom effect)
    STAGE_TETHERS,          ///< the tethers' limit
    STAGE_BAND_TETHERS,     ///< the tethers' limit, band by band (after STAGE_BAND_FUSED)
    STAGE_SELF_COLLISION,   ///< the self-collision pass, when one is due between two substeps
    STAGE_GUARD_SUMS,       ///< after the last substep, the guard's sums of the state (where no band stage took them)
    STAGE_COUNT             ///< the number of stages
} step_stage;

/// Most stages of a plan.
#define STEP_PLAN_CAPACITY 16

/// The stages of every substep of one step.
typedef struct step_plan {
    int32_t count; ///< stages in the plan
    int32_t sums; ///< index of the band stage that also takes the guard's sums on the last substep; -1: STAGE_GUARD_SUMS does
    uint8_t stage[STEP_PLAN_CAPACITY]; ///< step_stage values, in increasing order
} step_plan;

/// For tests: the plan of a surface of this integrator that steps with these effects
/// (EFFECT_TETHERS: with tethered nodes) and, with clamp set, a max_speed.
void drape_step_plan_of(int32_t integrator, uint32_t effects, int clamp, step_plan* plan);

#endif
