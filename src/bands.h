/* Row bands: the unit of work the world's task callbacks share out (SURFACE_BAND_ROWS rows each,
 * fixed, so that no result depends on the thread count). The runner, the range of one band, and
 * the two force passes every scheme runs over them: stress (with the guard's copy of the state)
 * and gather (with the field forces). A leaf of the step: it calls the model, the effects and the
 * guard, never a scheme. */
#ifndef DRAPE_BANDS_H
#define DRAPE_BANDS_H

#include "world.h"

/// The rows [row0, row1) and nodes [first, last) of one band.
typedef struct band_range {
    int32_t row0, row1;  ///< rows [row0, row1)
    int32_t first, last; ///< nodes [first, last)
} band_range;

/// The rows and nodes of band b of s.
static inline band_range band_range_of(const surface* s, int32_t b)
{
    DRAPE_ASSERT(b >= 0 && b < s->band_count);
    band_range r;
    r.row0 = b * SURFACE_BAND_ROWS;
    r.row1 = r.row0 + SURFACE_BAND_ROWS < s->n ? r.row0 + SURFACE_BAND_ROWS : s->n;
    r.first = r.row0 * s->m;
    r.last = r.row1 * s->m;
    return r;
}

/// Runs task over the surface's row bands, through the world's task callbacks when parallel is
/// set and the world has them, else on the calling thread (the sums stay in band order).
void drape_bands_run(const drape_world* world, const surface* s, int parallel, drape_task_fn* task, void* context);

/// What a force pass over the bands reads.
typedef struct bands_pass {
    const drape_world* world; ///< the surface's world
    surface* s;               ///< the surface
    uint32_t fields;  ///< the gather adds the field forces of these effects (gravity, damping, fluid); 0: none
    uint32_t flags;   ///< the kernels' MODEL_* flags
    int save;         ///< the stress pass keeps each band's state first (the guard's backup) and sums it
} bands_pass;

/// The stress pass over every band: with save, each band's state goes to the guard's copy and sums
/// first; each band's energy and degenerate nodes go to band_energy and band_degenerate. Returns
/// the internal energy summed in band order (0 without MODEL_ENERGY), counts the degenerate nodes
/// when the normals were computed, and clears save.
double drape_bands_stress(bands_pass* pass, int parallel);

/// The gather pass of one band: fx fy fz = the internal force -dE/dr (from the stress arrays),
/// plus the field forces of pass->fields.
void drape_bands_gather_band(const bands_pass* pass, int32_t b);

/// The gather pass over every band.
void drape_bands_gather(bands_pass* pass, int parallel);

#endif
