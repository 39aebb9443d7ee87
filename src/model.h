/* The Cosserat surface model (Wu and Melo): differential geometry by finite differences on the
 * grid, the energy W in eps and kappa, and its exact gradient as the internal force. */
#ifndef DRAPE_MODEL_H
#define DRAPE_MODEL_H

#include "surface.h"

/// What a kernel pass computes besides the metric terms.
enum model_flag {
    MODEL_CURVATURE = 1u << 0, ///< the curvature and coupling terms (needs the normal)
    MODEL_NORMALS = 1u << 1,   ///< store the unit normals (the fluid needs them)
    MODEL_ENERGY = 1u << 2,    ///< sum the energy of the rows
    MODEL_WIDE = 1u << 3       ///< run the AVX2 copy of the kernels (the world sets it when the CPU has it)
};

/// Pass 1 over rows [row_begin, row_end): the stress arrays (and normals if asked).
/// Returns the internal energy of those rows when MODEL_ENERGY is set, else 0; adds the
/// degenerate nodes met to *degenerate. scratch holds m reals (the node energies of a row).
double drape_model_stress_rows(surface* s, int32_t row_begin, int32_t row_end, uint32_t flags, int32_t* degenerate,
                               drape_real* scratch);

/// Pass 2 over rows [row_begin, row_end): f = -dE/dr from the stress arrays of pass 1, which
/// must cover rows row_begin - 2 to row_end + 1. scratch holds 9 m reals.
void drape_model_gather_rows(surface* s, int32_t row_begin, int32_t row_end, uint32_t flags, drape_real* scratch);

/// Both passes over the whole surface on the calling thread. Returns the internal energy if MODEL_ENERGY.
double drape_model_internal_force(surface* s, uint32_t flags);

/// The rest metric G0 and curvature B0 from the rest positions.
void drape_model_rest_geometry(surface* s);

/// The flags a surface's force evaluation needs for the given effect set.
uint32_t drape_model_flags_for(uint32_t effects);

#endif
